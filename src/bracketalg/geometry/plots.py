"""Pictures of the geometry wing (matplotlib, PNG): the dependence graph of a constructive
order, drawn in the paper's style (columns by construction rank; shape by kind, grey by
degrees of freedom)."""

from __future__ import annotations

import os
from pathlib import Path

import networkx as nx

from bracketalg.geometry.planner import Plan
from bracketalg.pictures import new_figure, save_png

__all__ = ["construction_ranks", "plot_dependence_graph"]

_MARKERS = {"point": "o", "line": "D", "plane": "s", "circle": "h", "sphere": "8"}
_GREYS = {0: "white", 1: "0.85", 2: "0.65", 3: "0.45"}  # darker: more degrees of freedom


def construction_ranks(plan: Plan) -> dict[str, int]:
    r"""Each object's construction rank: 0 for an object with no parent, else one more than
    its highest-ranked parent (the columns of the paper's figure 5).

    Examples
    --------
    >>> from bracketalg.geometry.config import parse_configuration
    >>> from bracketalg.geometry.planner import plan
    >>> text = "dimension 2\npoint A B M N\nmidpoint M A B\nmidpoint N A M\n"
    >>> construction_ranks(plan(parse_configuration(text, "<s>", "geo")))
    {'A': 0, 'B': 0, 'M': 1, 'N': 2}
    """
    g = plan.graph()
    rank: dict[str, int] = {}
    for n in nx.topological_sort(g):
        rank[n] = 1 + max((rank[m] for m in g.predecessors(n)), default=-1)
    return rank


def plot_dependence_graph(plan: Plan, path: str | os.PathLike) -> Path:
    """The DAG of ``plan.graph()`` laid out by construction rank: one column per rank (left to
    right), the objects of a column in constructive order; shape by kind and grey by degrees
    of freedom, both explained in a legend; the members of each coupled block of a plan
    (``plan.blocks``) ringed in the block's colour, its degree of freedom in the legend.  The
    figure grows with the graph so that nodes never overlap."""
    from matplotlib.lines import Line2D

    g = plan.graph()
    rank = construction_ranks(plan)
    position = {n: k for k, n in enumerate(plan.order)}
    columns: dict[int, list[str]] = {}
    for n in sorted(g.nodes, key=lambda n: (rank[n], position.get(n, len(position)), n)):
        columns.setdefault(rank[n], []).append(n)
    tallest = max(len(c) for c in columns.values())
    pos = {}
    for r, names in columns.items():
        offset = (tallest - len(names)) / 2  # centre each column
        for i, n in enumerate(names):
            pos[n] = (float(r), -(offset + i))
    width, height = max(6.0, 0.9 * len(columns) + 2.5), max(3.5, 0.9 * tallest + 1.5)
    plt, fig = new_figure(figsize=(width, height))
    ax = fig.add_subplot()
    kinds = [k for k in _MARKERS if any(d["kind"] == k for _, d in g.nodes(data=True))]
    for kind in kinds:
        nodes = [n for n, d in g.nodes(data=True) if d["kind"] == kind]
        nx.draw_networkx_nodes(
            g, pos, nodelist=nodes, node_shape=_MARKERS[kind], ax=ax, node_size=520,
            edgecolors="black", node_color=[_grey(g.nodes[n]["dof"]) for n in nodes],
        )
    nx.draw_networkx_edges(g, pos, ax=ax, arrows=True, node_size=520, arrowsize=9,
                           edge_color="0.35", width=0.8, connectionstyle="arc3,rad=0.12")
    nx.draw_networkx_labels(g, pos, ax=ax, font_size=6)
    colours = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
    for k, block in enumerate(plan.blocks):  # a coupled block: its members ringed in colour
        for kind in kinds:
            nodes = [n for n in block.objects if g.nodes[n]["kind"] == kind]
            if nodes:
                nx.draw_networkx_nodes(g, pos, nodelist=nodes, node_shape=_MARKERS[kind], ax=ax,
                                       node_size=700, node_color="none", linewidths=2.2,
                                       edgecolors=colours[k % len(colours)])
    dofs = sorted({int(d["dof"]) for _, d in g.nodes(data=True)})
    handles = [Line2D([], [], marker=_MARKERS[k], ls="", color="white", markeredgecolor="black",
                      markersize=8, label=k) for k in kinds]
    handles += [Line2D([], [], marker="o", ls="", color=_grey(d), markeredgecolor="black",
                       markersize=8, label=f"{d} degree{'s' if d != 1 else ''} of freedom")
                for d in dofs]
    handles += [Line2D([], [], marker="o", ls="", color="white", markeredgewidth=2.2,
                       markeredgecolor=colours[k % len(colours)], markersize=8,
                       label=f"block {k}: {len(b.objects)} objects, dof {b.dof}")
                for k, b in enumerate(plan.blocks)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7,
              frameon=False)
    ax.set_xticks(sorted(columns))
    ax.tick_params(axis="x", bottom=True, labelbottom=True, labelsize=7)  # networkx hid them
    ax.set_xlabel("construction rank")
    ax.set_yticks([])
    for side in ("left", "right", "top"):
        ax.spines[side].set_visible(False)
    ax.set_title(f"dependence graph: {len(g)} objects, {plan.free_parameters} free parameters",
                 fontsize=9)
    return save_png(plt, fig, path, dpi=100)


def _grey(dof: int) -> str:
    return _GREYS.get(int(dof), "0.3")
