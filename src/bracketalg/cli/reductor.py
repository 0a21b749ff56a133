"""``bracketalg reductor FILE``: the sparse reductor set (triangular set and explicit rules)."""

from __future__ import annotations

import json

from bracketalg.cli._options import SEED
from bracketalg.geometry.blocks import block_plan
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.planner import DegenerateOrderError
from bracketalg.geometry.reductor import reductor_set
from bracketalg.geometry.triangular import TriangularSet

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
    p = subparsers.add_parser(
        "reductor",
        help="sparse reductor set of a configuration",
        description="Print the sparse triangular set of a configuration along "
        "its constructive order, with the rewriting rules and their sparsity (without a "
        "constructive order: along a plan with coupled blocks, each block's triangular set).",
    )
    p.add_argument("file", help="configuration (.geo or .mpl)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instantiation")
    p.add_argument("--no-gauge", dest="gauge", action="store_false",
                   help="every free coordinate a parameter (default: the first free points "
                   "fixed by the configuration's symmetry group, geometry.gauge)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Print the reductor set of ``args.file`` (``geometry.reductor.reductor_set``; the
    triangular sets of ``geometry.triangular`` when the configuration needs blocks)."""
    config = read_configuration(args.file)
    try:
        rs = reductor_set(config, seed=args.seed, gauge=args.gauge)
    except DegenerateOrderError:
        rs = TriangularSet(block_plan(config, seed=args.seed))
    data = rs.to_json()
    if args.json:
        print(json.dumps(data, indent=1))
        return 0
    gauge = getattr(rs, "gauge", None)  # (the block triangular sets have none)
    if gauge is not None:
        print(gauge.describe())
    print(f"free variables ({len(data['free_variables'])}): {' '.join(data['free_variables'])}")
    print(
        f"dependent variables ({len(data['dependent_variables'])}): "
        f"{' '.join(data['dependent_variables'])}"
    )
    print(
        f"triangular set: {data['count']} polynomials, at most "
        f"{data['max_variables_per_polynomial']} variables each"
    )
    for entry in data["polynomials"]:
        print(f"  [{entry['variables']:>2} vars] {entry['polynomial']}")
    if "blocks" in data:  # a plan with blocks: one triangular set per step
        print(f"blocks: {'; '.join(' '.join(b) for b in data['blocks'])}")
        print("non-degeneracy conditions:")
        for text in data["nondegeneracy"]:
            print(f"  {text}")
        return 0
    print("rules:")
    for rule in data["rules"]:
        print(
            f"  {rule['object']} ({rule['type']})"
            + (f": provided {rule['nondegeneracy']}" if rule["nondegeneracy"] else "")
        )
        for line in rule["rules"]:
            print(f"    {line}")
        if rule["implicit"]:
            print(f"    0 = {rule['implicit']}")
    return 0
