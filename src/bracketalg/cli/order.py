"""``bracketalg order FILE``: constructive order, degrees of freedom, dependence graph."""

from __future__ import annotations

import json
import sys

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.cli._options import SEED, output_path
from bracketalg.fileio import atomic_write_text
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.planner import (
    DegenerateOrderError,
    NoOrderError,
    explain_no_order,
    plan,
)
from bracketalg.geometry.plots import plot_dependence_graph

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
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
    p.add_argument("--verbose", action="store_true",
                   help="when no order exists, print every failure of the search")
    p.set_defaults(func=run)


def run(args) -> int:
    """Plan the configuration and print the order (exit 1 with the cause when none exists)."""
    config = read_configuration(args.file)
    field = None if args.exact else DEFAULT_PRIME
    try:
        result = plan(config, seed=args.seed, p=field)
    except DegenerateOrderError as exc:
        cause = explain_no_order(config, seed=args.seed, p=field)
        if args.verbose:
            print(exc.trace, file=sys.stderr)
        if not cause.order:
            raise NoOrderError(cause, exc.trace) from None
        print("the search gave up; the objects are built one at a time instead",
              file=sys.stderr)
        result = plan(config, seed=args.seed, p=field, order=cause.order)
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

