"""Benchmark of theorem checking (issue 5): sparse reductor sets against a dense approach.

For each scene and goal, in separate processes (so that peak memory, ru_maxrss, is each
one's own):

* ``sparse-exact``: reductor set + exact reduction (bracketalg);
* ``sparse-prob``: the probabilistic check mod p (2 random instances), per goal, once the
  instances and degree bounds shared by all goals of the scene are made (in ``setup_s``);
* ``dense``: sympy's ``groebner`` of all hypotheses (grevlex) and reduction of the goal --
  cut off after ``--limit`` seconds.

Scenes: the planar classics, prefixes of the arcades scene along the paper's order (growing
sub-scenes containing the theorem (p4 p6) perpendicular to (p8 p9)), and the whole scene.

    python scripts/bench_prove.py [--limit 60]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER_ORDER = (
    "p6 l1 p4 l2 p3 H2 H1 H11 H3 p10 H5 l4 l15 p11 p2 p7 p12 p14 l6 l3 p8 H4 l5 p9 H6 l8 p13 l7 "
    "l9 p16 l10 p15 H10 l12 p20 l11 p23 l14 l16 p21 l13 p22 p17 p18 l17 p19 p1 p5"
).split()
SCENES = [
    ("triangle_medians.geo", None, "concurrent A A1 B B1 C C1"),
    ("orthocentre.geo", None, "perpendicular C H A B"),
    ("pappus.geo", None, "collinear X Y Z"),
    ("desargues.geo", None, "collinear P Q R"),
    ("simson.geo", None, "collinear D E F"),
    ("place_des_arcades.mpl", 24, "perpendicular p4 p6 p8 p9"),
    ("place_des_arcades.mpl", 36, "perpendicular p4 p6 p8 p9"),
    ("place_des_arcades.mpl", 48, "perpendicular p4 p6 p8 p9"),
]


def load(name: str, prefix: int | None):
    from bracketalg.geometry.config import Configuration, read_configuration

    cfg = read_configuration(ROOT / "examples" / name)
    if prefix is None:
        return cfg, None
    keep = set(PAPER_ORDER[:prefix])
    objs = tuple(o for o in cfg.objects if o.name in keep)
    cons = tuple(c for c in cfg.constraints if set(c.args) <= keep)
    return Configuration(3, objs, cons, (), f"arcades[:{prefix}]"), PAPER_ORDER[:prefix]


def sparse(name, prefix, goal, exact: bool) -> dict:
    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.prove import Prover

    cfg, order = load(name, prefix)
    t0 = time.perf_counter()
    prover = Prover(cfg, plan=plan(cfg, order=order) if order else None)
    prover.instances(2)  # instances and degree bounds are shared by all goals of a scene
    prover.reductor.degree_bounds  # noqa: B018
    setup = time.perf_counter() - t0
    res = prover.check(goal, exact=True if exact else False)
    return {
        "setup_s": round(setup, 4),
        "check_s": round(res.seconds, 5),
        "holds": res.holds,
        "method": res.method,
        "variables": prover.reductor.ring.nvars - 1,
        "polynomials": len(prover.reductor.polynomials()),
    }


def dense(name, prefix, goal) -> dict:
    import sympy

    from bracketalg.geometry.dof import constraint_equations
    from bracketalg.geometry.goals import goal_polynomials, parse_goal
    from bracketalg.geometry.reductor import reductor_set

    cfg, order = load(name, prefix)
    from bracketalg.geometry.planner import plan

    rs = reductor_set(cfg, plan=plan(cfg, order=order) if order else None)
    norm = rs.config
    hyps = []
    for c in norm.constraints:
        coords = [rs.symbols[a] for a in c.args]
        hyps += [
            rs.as_poly(e)
            for e in constraint_equations(
                c.kind, [norm.kind_of(a) for a in c.args], coords, norm.dimension
            )
        ]
    g = rs.as_poly(goal_polynomials(norm, parse_goal(goal, cfg), rs.symbols)[0])
    names = [n for n in rs.ring.names if n not in ("i_unit", "s_tmp")]
    syms = sympy.symbols(names)
    loc = dict(zip(names, syms, strict=False))
    to_sym = lambda p: sympy.sympify(str(p).replace("^", "**"), locals=loc)  # noqa: E731
    t0 = time.perf_counter()
    basis = sympy.groebner([to_sym(h) for h in hyps], *syms, order="grevlex")
    _, rem = basis.reduce(to_sym(g))
    return {
        "check_s": round(time.perf_counter() - t0, 3),
        "variables": len(names),
        "hypotheses": len(hyps),
        "reduced_to_zero": rem == 0,
    }


def child(args) -> None:
    name, prefix, goal = SCENES[args.scene]
    out = {
        "sparse-exact": lambda: sparse(name, prefix, goal, True),
        "sparse-prob": lambda: sparse(name, prefix, goal, False),
        "dense": lambda: dense(name, prefix, goal),
    }[args.method]()
    out["peak_rss_mib"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
    print(json.dumps(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=60.0, help="seconds before the dense run is cut")
    ap.add_argument("--scene", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--method", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.scene is not None:
        child(args)
        return
    arcades_goals()
    for i, (name, prefix, goal) in enumerate(SCENES):
        label = f"{name}{'' if prefix is None else f'[:{prefix}]'}"
        for method in ("sparse-prob", "sparse-exact", "dense"):
            cmd = [sys.executable, __file__, "--scene", str(i), "--method", method]
            try:
                out = subprocess.run(
                    cmd,
                    capture_output=True,
                    text=True,
                    check=True,
                    timeout=args.limit if method == "dense" else None,
                )
                print(f"{label:>28} {goal:<28} {method:<13} {out.stdout.strip()}", flush=True)
            except subprocess.TimeoutExpired:
                print(
                    f"{label:>28} {goal:<28} {method:<13} gave up after {args.limit:.0f} s",
                    flush=True,
                )


ARCADES_GOALS = [
    "perpendicular p4 p6 p8 p9",  # the paper's Example 6: a consequence
    "parallel p6 p10 p8 p9",
    "coplanar p6 p8 p9 p10",
    "on p9 H4",
    "perpendicular l4 l6",
    "perpendicular p4 p6 p6 p8",  # not a consequence
    "parallel l3 l5",  # not a consequence
]


def arcades_goals() -> None:
    """Every goal above on the whole scene, along the planner's own order."""
    from bracketalg.geometry.config import read_configuration
    from bracketalg.geometry.prove import Prover

    prover = Prover(read_configuration(ROOT / "examples" / "place_des_arcades.mpl"))
    prover.instances(2)
    prover.reductor.degree_bounds  # noqa: B018
    for goal in ARCADES_GOALS:
        fast = prover.check(goal, exact=False)
        exact = prover.check(goal, exact=True)
        print(
            f"{'arcades (own order)':>28} {goal:<28} prob {fast.seconds * 1e3:7.2f} ms "
            f"exact {exact.seconds:6.3f} s  holds {exact.holds}",
            flush=True,
        )


if __name__ == "__main__":
    main()
