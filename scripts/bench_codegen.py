"""Benchmark generated invariant evaluators against sympy / symengine / numba peers.

Workloads: the discriminants of the binary quintic and septic (59 and 1,103 terms; flint
resultants) and every catalog given with ``--catalog`` (default: the committed affine
quartic-curve and binary sextic catalogs under ``catalogs/`` when present).  For each
backend: set-up seconds (generation + compilation + first call), evaluations per second on
``--rows`` random rows (best of 3), flops per evaluation, GFLOP/s, and the maximum relative
error against exact rational evaluation (flint) on 200 of the rows (overall, and over rows
whose condition number M/|p| is at most 1e3).  Peers (``--peers``) are timed on
``--peer-rows`` rows and skipped above ``--peer-max-terms`` terms (sympy's horner alone takes
minutes there).

    python scripts/bench_codegen.py --rows 1000000 --peers
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import flint
import numpy as np

from bracketalg.evaluators.codegen import compile_polynomials, load_evaluator
from bracketalg.invariants.catalog import read_catalog

REPO = Path(__file__).resolve().parent.parent


def discriminant(n):
    names = tuple(f"a{i}" for i in range(n + 1))
    ctx = flint.fmpz_mpoly_ctx.get(names + ("x",), "degrevlex")
    g = ctx.gens()
    d = sum(g[i] * g[-1] ** i for i in range(n + 1)).discriminant("x")
    qq = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    return {f"disc{n}": qq.from_dict({e[:-1]: c for e, c in d.to_dict().items()})}, names


def default_catalogs():
    found = []
    for path in sorted((REPO / "catalogs").glob("*.json")):
        cat = read_catalog(path)
        f = cat.form
        if (cat.group == "affine" and f.get("kind") == "ternary" and f.get("degrees") == [4]) or (
                f.get("kind") == "binary" and f.get("degrees") == [6]):
            found.append(path)
    return found


def workloads(args):
    for n in () if args.catalogs_only else (5, 7):
        polys, names = discriminant(n)
        yield f"disc{n}", polys, names, None
    for path in args.catalog or default_catalogs():
        cat = read_catalog(path)
        yield Path(path).stem, cat.polynomials(), cat.coefficient_names, cat


def build(backend, polys, names, catalog):
    if catalog is not None:
        m = load_evaluator(catalog, backend=backend)
        return m.evaluate, m.error_bound, sum(m.OPS_AFTER.values())
    f = compile_polynomials(polys, names, backend=backend)
    return f, f.error_bound, f.plan.after.flops


def timed(fn, *a):
    t = time.perf_counter()
    out = fn(*a)
    return out, time.perf_counter() - t


def max_rel_error(values, bounds, gammas, polys, X):
    ctx_vals = [[flint.fmpq(*float(v).as_integer_ratio()) for v in row] for row in X]
    worst = worst_ok = 0.0
    for k, p in enumerate(polys.values()):
        for i, row in enumerate(ctx_vals):
            ex = float(p(*row))
            if ex == 0:
                continue
            rel = abs(values[i, k] - ex) / abs(ex)
            worst = max(worst, rel)
            if bounds[i, k] / gammas[k] / abs(ex) <= 1e3:
                worst_ok = max(worst_ok, rel)
    return worst, worst_ok


def bench_ours(name, polys, names, catalog, X, backends, max_numba):
    sample = X[:200]
    for backend in backends:
        if backend == "numba" and sum(len(p.to_dict()) for p in polys.values()) > max_numba:
            print(f"  {name:>16} {backend:>8}: skipped (over --numba-max-terms {max_numba}: "
                  "numba's front end takes about 2.5 ms per statement)")
            continue
        try:
            (f, bound, flops), t_build = timed(build, backend, polys, names, catalog)
        except ImportError as exc:
            print(f"  {name:>16} {backend:>8}: skipped ({exc})")
            continue
        _, t_first = timed(f, X[:8])
        bound(X[:8])
        t_eval = min(timed(f, X)[1] for _ in range(3))
        values, bounds = f(sample), bound(sample)
        rel, rel_ok = max_rel_error(values, bounds, _gammas(polys, names, catalog), polys, sample)
        rate = len(X) / t_eval
        print(f"  {name:>16} {backend:>8}: setup {t_build + t_first:6.2f} s  "
              f"{rate / 1e6:8.2f} M eval/s  {flops:6d} flops/eval  "
              f"{flops * rate / 1e9:6.2f} GFLOP/s  max rel err {rel:.1e} "
              f"(cond<=1e3: {rel_ok:.1e})")


def _gammas(polys, names, catalog):
    if catalog is not None:
        return load_evaluator(catalog, backend="numpy").GAMMA
    return compile_polynomials(polys, names).module.GAMMA


def bench_peers(name, polys, names, X, max_terms):
    import sympy

    terms = max(len(p.to_dict()) for p in polys.values())
    if terms > max_terms:
        print(f"  {name:>16} peers skipped: {terms} terms > --peer-max-terms {max_terms}")
        return
    syms = sympy.symbols(names)
    ring_names = list(polys.values())[0].context().names()
    rsyms = sympy.symbols(ring_names)
    exprs = []
    for p in polys.values():
        exprs.append(sympy.Add(*[sympy.Rational(int(flint.fmpq(c).p), int(flint.fmpq(c).q))
                                 * sympy.Mul(*[s**int(k) for s, k in zip(rsyms, e, strict=True)])
                                 for e, c in zip(p.monoms(), p.coeffs(), strict=True)]))
    exprs = [e.subs(dict(zip(rsyms, [sympy.Symbol(n) for n in ring_names], strict=True)))
             for e in exprs]
    cols = list(X.T)

    def report(label, make, run):
        try:
            f, t_setup = timed(make)
            _, t = timed(run, f)
        except Exception as exc:  # a peer failing is a result, not an error of the bench
            print(f"  {name:>16} {label:>22}: failed ({type(exc).__name__}: {str(exc)[:60]})")
            return
        print(f"  {name:>16} {label:>22}: setup {t_setup:6.2f} s  {len(X) / t / 1e6:8.3f} M eval/s")

    report("sympy.lambdify", lambda: sympy.lambdify(syms, exprs, "numpy"), lambda f: f(*cols))
    report("lambdify cse", lambda: sympy.lambdify(syms, exprs, "numpy", cse=True),
           lambda f: f(*cols))
    horner, t_h = timed(lambda: [sympy.horner(e) for e in exprs])
    print(f"  {name:>16} {'sympy.horner':>22}: {t_h:6.2f} s")
    report("lambdify horner+cse", lambda: sympy.lambdify(syms, horner, "numpy", cse=True),
           lambda f: f(*cols))
    try:
        import symengine

        report("symengine LLVM", lambda: symengine.Lambdify(
            [symengine.Symbol(n) for n in names], [symengine.sympify(e) for e in exprs],
            backend="llvm", cse=True), lambda f: f(X))
    except ImportError:
        print(f"  {name:>16} {'symengine LLVM':>22}: skipped (symengine not installed)")
    try:
        import numba  # noqa: F401

        report("numba horner+cse", lambda: _numba_peer(horner, syms), lambda f: f(X.T.copy()))
    except ImportError:
        print(f"  {name:>16} {'numba horner+cse':>22}: skipped (numba not installed)")


def _numba_peer(exprs, syms):
    """sympy's cse of the Horner forms, printed as a numba row loop."""
    import numba
    import sympy

    reps, reduced = sympy.cse(exprs)
    lines = ["def kernel(X):", "    n = X.shape[1]", f"    out = np.empty(({len(exprs)}, n))",
             "    for i in range(n):"]
    lines += [f"        {s} = X[{j}, i]" for j, s in enumerate(syms)]
    lines += [f"        {v} = {sympy.pycode(e)}" for v, e in reps]
    lines += [f"        out[{k}, i] = {sympy.pycode(e)}" for k, e in enumerate(reduced)]
    lines.append("    return out")
    scope = {"np": np}
    exec("\n".join(lines), scope)  # text printed by sympy from our own expressions
    f = numba.njit(scope["kernel"])
    f(np.ones((len(syms), 2)))
    return f


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=10**6)
    ap.add_argument("--catalog", action="append", help="catalog JSON (repeatable)")
    ap.add_argument("--backends", default="numpy,c,numba")
    ap.add_argument("--peers", action="store_true", help="also time the peers")
    ap.add_argument("--peer-rows", type=int, default=10**5)
    ap.add_argument("--peer-max-terms", type=int, default=1200)
    ap.add_argument("--numba-max-terms", type=int, default=5000)
    ap.add_argument("--catalogs-only", action="store_true", help="skip the discriminants")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    tempfile.tempdir = tempfile.mkdtemp(prefix="bench-codegen-")  # C set-up includes compiling
    rng = np.random.default_rng(args.seed)
    print(f"rows {args.rows}, seed {args.seed}; backends {args.backends}")
    for name, polys, names, catalog in workloads(args):
        X = rng.standard_normal((args.rows, len(names)))
        terms = sum(len(p.to_dict()) for p in polys.values())
        print(f"{name}: {len(polys)} polynomials, {terms} terms, {len(names)} coefficients")
        bench_ours(name, polys, names, catalog, X, args.backends.split(","), args.numba_max_terms)
        if args.peers:
            bench_peers(name, polys, names, X[: args.peer_rows], args.peer_max_terms)


if __name__ == "__main__":
    main()
