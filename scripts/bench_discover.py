"""Benchmark of theorem discovery (``bracketalg discover``), issue 6.

For the median (Example 4), rectangle (Example 5) and arcades sub-configuration (Example 6)
at degrees 1..3: components, seconds and components per second of the search (without
verification), serially, on a pool of 2 processes and on a local Dask cluster of 2 workers;
the time with the default verification; then the Gröbner baseline the paper cites
(sympy: a lex Gröbner basis of the hypothesis ideal, eliminating the coordinates of the
points not searched, and the normal forms of each component's standard monomials) on the
same question, with its relation dimensions compared to ours.

    python scripts/bench_discover.py [--degrees 1 2 3] [--no-dask] [--no-groebner]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import sympy

from bracketalg.geometry.config import Configuration, read_configuration
from bracketalg.geometry.discover import discover, plan_components
from bracketalg.parallel import make_executor

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def arcades_13() -> Configuration:
    """Figure 9: points p1..p13 of the arcades scene, the lines and planes through them."""
    full = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    keep = {f"p{k}" for k in range(1, 14)}
    objects = keep | {c.args[1] for c in full.constraints if c.kind == "on" and c.args[0] in keep}
    cons = tuple(c for c in full.constraints if set(c.args) <= objects)
    return Configuration(full.dimension, tuple(o for o in full.objects if o.name in objects),
                         cons, (), "arcades-13")


CASES = {
    "median": (lambda: read_configuration(EXAMPLES / "triangle_medians.geo"), "projective",
               None),
    "rectangle": (lambda: read_configuration(EXAMPLES / "rectangle.geo"), "euclidean",
                  ["A", "B", "C", "D"]),
    "example6": (arcades_13, "euclidean", ["p4", "p6", "p8", "p9"]),
}


def run_discovery(degrees, use_dask: bool) -> dict:
    executors = [("serial", None), ("processes-2", "processes")]
    if use_dask:
        executors.append(("dask-2", "dask"))
    out = {}
    print(f"{'case':10} {'deg':>3} {'executor':12} {'components':>10} {'seconds':>8} "
          f"{'comp/s':>8} {'relations':>9}")
    for label, kind in executors:
        t0 = time.perf_counter()
        with make_executor(kind or "serial", 2) as ex:
            # start the workers and import the package there before timing
            discover(CASES["median"][0](), 2, executor=ex, verification="none")
            print(f"({label}: started and warmed in {time.perf_counter() - t0:.2f} s)")
            for name, (make, group, points) in CASES.items():
                config = make()
                for d in degrees:
                    t = time.perf_counter()
                    res = discover(config, d, group=group, points=points, executor=ex, seed=0,
                                   verification="none")
                    sec = time.perf_counter() - t
                    n = len(res.components)
                    out[(name, d, label)] = res
                    print(f"{name:10} {d:>3} {label:12} {n:>10} {sec:>8.2f} {n / sec:>8.0f} "
                          f"{len(res.theorems):>9}")
                    sys.stdout.flush()
    print("\nverification of the relations found (default --verify auto), serial:")
    for name, (make, group, points) in CASES.items():
        d = max(degrees)
        t = time.perf_counter()
        res = discover(make(), d, group=group, points=points, seed=0)
        kinds = sorted({r.verification for c in res.components for r in c.relations})
        print(f"{name:10} {d:>3} {time.perf_counter() - t:8.2f} s in all, "
              f"{len(res.theorems)} theorems, verification: {', '.join(map(str, kinds))}")
    return out


# -- the Gröbner baseline -----------------------------------------------------------------

def _median_ideal():
    names = ["A", "B", "C", "A1", "B1", "C1"]
    xs = {n: sympy.symbols(f"{n}x {n}y") for n in names}
    eqs = []
    for m, (p, q) in {"A1": "BC", "B1": "AC", "C1": "AB"}.items():
        eqs += [2 * xs[m][k] - xs[p][k] - xs[q][k] for k in range(2)]
    return names, xs, eqs, []


def _rectangle_ideal():
    names = ["A", "B", "C", "D", "O"]
    xs = {n: sympy.symbols(f"{n}x {n}y") for n in names}
    eqs = [2 * xs["O"][k] - xs["A"][k] - xs["C"][k] for k in range(2)]
    eqs += [2 * xs["O"][k] - xs["B"][k] - xs["D"][k] for k in range(2)]
    eqs.append(sum((xs["O"][k] - xs["A"][k]) ** 2 - (xs["O"][k] - xs["B"][k]) ** 2
                   for k in range(2)))
    return names, xs, eqs, ["O"]


def groebner_baseline(case: str, degree: int, ours) -> tuple[float, int, int]:
    """(seconds, components, components whose relation dimension differs from ours)."""
    names, xs, eqs, eliminate = {"median": _median_ideal, "rectangle": _rectangle_ideal}[case]()
    _, group, points = CASES[case]
    points = points or names
    i = sympy.Symbol("i")
    kept = [v for n in points for v in xs[n]]
    gone = [v for n in names if n not in points for v in xs[n]]
    t = time.perf_counter()
    gb = sympy.groebner(eqs + [i**2 + 1], *gone, *kept, i, order="lex")
    elim = [g for g in gb.exprs if not (g.free_symbols & set(gone))]
    gens = (*kept, i)
    layers = plan_components(points, 2, degree, group)
    coords = {n: (*xs[n], sympy.Integer(1)) for n in points}
    mismatches = count = 0
    by_support = {c.support: c for c in ours.components}
    for layer in layers:
        for comp in layer:
            count += 1
            mine = by_support[comp.support]
            forms = [sympy.expand(m.evaluate(coords, 2, i)) for m in mine.monomials]
            nfs = [sympy.reduced(f, elim, *gens, order="lex")[1] if elim else f for f in forms]
            polys = [sympy.Poly(f, *gens) for f in nfs]
            monos = sorted({m for p in polys for m in p.monoms()})
            mat = sympy.Matrix([[p.coeff_monomial(m) for p in polys] for m in monos]) \
                if monos else sympy.zeros(0, len(polys))
            dim = len(polys) - (mat.rank() if monos else 0)
            mismatches += dim != mine.relation_dimension
    return time.perf_counter() - t, count, mismatches


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degrees", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--no-groebner", action="store_true")
    args = ap.parse_args()
    results = run_discovery(args.degrees, not args.no_dask)
    if not args.no_groebner:
        print("\nGröbner baseline (sympy, lex elimination + normal forms), degree <= 2:")
        for case in ("median", "rectangle"):
            ours = results[(case, max(d for d in args.degrees if d <= 2), "serial")]
            sec, n, bad = groebner_baseline(case, 2, ours)
            mine = ours.seconds
            print(f"{case:10} {n} components in {sec:.2f} s (ours {mine:.2f} s); "
                  f"relation dimensions differing from ours: {bad}")
        print("example6   not attempted: 36 objects / 100+ coordinates (the paper: coordinate "
              "methods ran out of memory)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
