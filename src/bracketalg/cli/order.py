"""``bracketalg order FILE``: constructive order, degrees of freedom, dependence graph."""

from __future__ import annotations

import argparse
import json
import sys

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.cli._options import SEED, output_path
from bracketalg.errors import InfeasibleError
from bracketalg.fileio import atomic_write_text
from bracketalg.geometry.blocks import InconsistentBlockError, block_plan, the_cause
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


def _names(text: str) -> list[str]:
    """A comma-separated list of object names (``A,B,line_A_B``)."""
    names = [x.strip() for x in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"expected object names separated by commas, got "
                                         f"{text!r}")
    return names


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
    p = subparsers.add_parser(
        "order",
        help="constructive order and degrees of freedom of a configuration",
        description="Sort the objects of a .geo/.mpl configuration into a "
        "constructive order (with backtracking) and report degrees of freedom; objects "
        "that cannot be built one at a time are placed together as coupled blocks.",
    )
    p.add_argument("file", help="configuration (.geo or .mpl)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--dot", metavar="FILE", type=output_path,
                   help="write the dependence graph (graphviz DOT)")
    p.add_argument("--png", metavar="FILE", type=output_path,
                   help="draw the dependence graph (needs matplotlib)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instantiation")
    p.add_argument("--exact", action="store_true", help="compute over QQ instead of GF(p)")
    p.add_argument("--order", metavar="A,B,...", type=_names,
                   help="impose the whole order (comma-separated names; auxiliary objects "
                        "left out are inserted by the planner)")
    p.add_argument("--prefer", metavar="A,B,...", type=_names, default=[],
                   help="objects to try first whenever they are unbuilt (a hint the search "
                        "backs out of when it leads to a degenerate component)")
    p.add_argument("--verbose", action="store_true",
                   help="when no order exists, print every failure of the search")
    p.set_defaults(func=run)


def run(args) -> int:
    """Plan the configuration and print the order (exit 1 with the cause when none exists)."""
    config = read_configuration(args.file)
    field = None if args.exact else DEFAULT_PRIME
    order = getattr(args, "order", None)
    prefer = getattr(args, "prefer", [])
    try:
        result = plan(config, seed=args.seed, p=field, order=order, prefer=prefer)
    except DegenerateOrderError as exc:
        if args.verbose:
            print(exc.trace, file=sys.stderr)
        if order is not None:  # the order leaves coupled objects: blocks along it
            try:
                result = block_plan(config, seed=args.seed, p=field, prefer=prefer, order=order)
            except InconsistentBlockError:
                raise exc from None
            print("the given order leaves coupled objects: placed together as blocks",
                  file=sys.stderr)
            return _report(args, result)
        cause = explain_no_order(config, seed=args.seed, p=field)
        if cause.order:
            print("the search gave up; the objects are built one at a time instead",
                  file=sys.stderr)
            result = plan(config, seed=args.seed, p=field, order=cause.order)
        else:
            no_order = NoOrderError(cause, exc.trace)
            try:
                result = block_plan(config, seed=args.seed, p=field, prefer=prefer)
            except InfeasibleError as failure:
                raise the_cause(no_order, failure) from None
            print("no constructive order: coupled objects placed together as blocks",
                  file=sys.stderr)
    return _report(args, result)


def _report(args, result) -> int:
    """Print (and draw) the plan."""
    if args.dot:
        atomic_write_text(args.dot, result.to_dot())
    if args.png:
        plot_dependence_graph(result, args.png)
    if args.json:
        print(json.dumps(result.to_json(), indent=1))
        return 0
    print(f"order: {' '.join(result.order)}")
    shown: set[int] = set()
    for name in result.order:
        o = result.objects[name]
        if o.block is not None:
            if o.block in shown:
                continue
            shown.add(o.block)
            b = result.blocks[o.block]
            parents = ", ".join(b.depends_on) or "-"
            roots = f", {b.roots} roots (branches)" if b.roots > 1 else ""
            print(f"  {'block ' + str(o.block):>12} {len(b.objects)} objects dof {b.dof}  "
                  f"from {parents}{roots}")
            print(f"  {'':>12} {' '.join(b.objects)}; free: {' '.join(b.free) or 'none'}")
            continue
        parents = ", ".join(o.depends_on) or "-"
        print(f"  {name:>12} {o.kind:<7} dof {o.dof}  from {parents}")
    if result.extension is not None:
        print(f"field: {result.extension.name} (a block has no point in "
              f"{'GF(%d)' % result.p if result.p else 'QQ'}; z is a root it adjoins)")
    print(f"free parameters: {result.free_parameters} ({' '.join(result.free_variables)})")
    red = result.redundant_constraints
    print(f"redundant constraints: {', '.join(map(str, red)) if red else 'none'}")
    print(f"backtracks: {result.backtracks}  seed: {result.seed}")
    return 0
