"""Pictures of the geometry wing (matplotlib, PNG): the dependence graph of a constructive
order, drawn in the paper's style (layers by depth; shape by kind, grey by degrees of
freedom)."""

from __future__ import annotations

import os
from pathlib import Path

import networkx as nx

from bracketalg.geometry.planner import Plan
from bracketalg.pictures import new_figure, save_png

_MARKERS = {"point": "o", "line": "D", "plane": "s", "circle": "h", "sphere": "8"}
_GREYS = {0: "white", 1: "lightgrey", 2: "grey", 3: "darkgrey"}


def plot_dependence_graph(plan: Plan, path: str | os.PathLike) -> Path:
    """The DAG of ``plan.graph()``, each object one layer below its deepest parent."""
    g = plan.graph()
    depth: dict[str, int] = {}
    for n in nx.topological_sort(g):
        depth[n] = 1 + max((depth[m] for m in g.predecessors(n)), default=-1)
    for n in g.nodes:
        g.nodes[n]["layer"] = depth[n]
    pos = nx.multipartite_layout(g, subset_key="layer", align="horizontal")
    pos = {n: (x, -y) for n, (x, y) in pos.items()}
    plt, fig = new_figure(figsize=(max(6, len(g) * 0.35), 8))
    ax = fig.add_subplot()
    for kind, marker in _MARKERS.items():
        nodes = [n for n, d in g.nodes(data=True) if d["kind"] == kind]
        if nodes:
            nx.draw_networkx_nodes(
                g,
                pos,
                nodelist=nodes,
                node_shape=marker,
                ax=ax,
                edgecolors="black",
                node_color=[_GREYS.get(g.nodes[n]["dof"], "dimgrey") for n in nodes],
            )
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=True)
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=7)
    ax.set_axis_off()
    return save_png(plt, fig, path, dpi=100)
