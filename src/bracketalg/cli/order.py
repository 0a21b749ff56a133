"""``bracketalg order FILE``: constructive order, degrees of freedom, dependence graph."""

from __future__ import annotations

import json

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.cli._options import SEED, output_path
from bracketalg.fileio import atomic_write_text
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.planner import plan
from bracketalg.geometry.plots import plot_dependence_graph


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "order",
        help="constructive order and degrees of freedom of a configuration",
        description="Sort the objects of a .geo/.mpl configuration into a "
        "constructive order (with backtracking) and report degrees of freedom.",
    )
    p.add_argument("file", help="configuration (.geo or .mpl)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--dot", metavar="FILE", type=output_path,
                   help="write the dependence graph (graphviz DOT)")
    p.add_argument("--png", metavar="FILE", type=output_path,
                   help="draw the dependence graph (needs matplotlib)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instantiation")
    p.add_argument("--exact", action="store_true", help="compute over QQ instead of GF(p)")
    p.set_defaults(func=run)


def run(args) -> int:
    config = read_configuration(args.file)
    result = plan(config, seed=args.seed, p=None if args.exact else DEFAULT_PRIME)
    if args.dot:
        atomic_write_text(args.dot, result.to_dot())
    if args.png:
        plot_dependence_graph(result, args.png)
    if args.json:
        print(json.dumps(result.to_json(), indent=1))
        return 0
    print(f"order: {' '.join(result.order)}")
    for name in result.order:
        o = result.objects[name]
        parents = ", ".join(o.depends_on) or "-"
        print(f"  {name:>12} {o.kind:<7} dof {o.dof}  from {parents}")
    print(f"free parameters: {result.free_parameters} ({' '.join(result.free_variables)})")
    red = result.redundant_constraints
    print(f"redundant constraints: {', '.join(map(str, red)) if red else 'none'}")
    print(f"backtracks: {result.backtracks}  seed: {result.seed}")
    return 0

