"""Benchmark generated invariant evaluators: speed, set-up, GFLOP/s against the measured FMA
peak and accuracy of the default (checked) call, beside sympy / symengine / numba peers.

Workloads: the discriminants of the binary quintic and septic (59 and 1,103 terms; flint
resultants) and every committed catalog under ``catalogs/`` (or those given with
``--catalog``).  For each backend (``--backends``):

* ``setup``: the cold set-up of the default (checked) module: parsing the catalog's
  polynomials, planning, rendering, compiling and the first call, in a fresh cache (C: until
  the main library is loaded; ``compiled`` is when a large kernel's background build, or the
  double-double kernel started by the first refinements, was ready, see ``docs/codegen.md``);
* ``raw``: seconds per 10^6 random rows of the unchecked kernel on 1 thread and on all
  ``--threads``, and its GFLOP/s as a fraction of the FMA peak measured here first (a C loop of
  independent vector FMAs, 1 thread and all threads);
* ``default``: the checked call ``evaluate(C)`` on the same random rows (error bounds, then
  double-double / exact re-evaluation of the entries whose bound exceeds 1e-12), on 1 and
  on all threads, with the fraction of entries refined and of rows evaluated exactly; the
  same call on the well-conditioned rows (no entry refined), and ``overhead``, checked /
  raw on those rows, 1 thread;
* ``tiers``: the fractions of the rows that the a-priori bound by max |x_i| would certify
  (``optimize.a_priori_bounds``; per row and per block of 4 rows), that the running bound
  certifies, and that need double-double;
* ``cached``: the set-up again from the per-user cache (rendered module and libraries) in
  the same process; set-up CPU counts this thread and the finished compilers;
* ``max rel err``: of the default call against exact rational evaluation (python-flint, with
  integer arithmetic on homogeneous polynomials) over ``--check-rows`` random rows, or as many
  as ``--exact-seconds`` allow (the count is printed).

Timings on large catalogs use fewer rows (about ``--work`` flops per timing) and are scaled to
10^6 rows.  ``--clock thread`` times one-thread calls by the CPU time of the calling thread
(for a loaded machine; threaded calls stay on the wall clock).  ``--baseline SRC`` times the C
backend of another source tree (e.g. ``/work/main/src``) on the same workloads in a
subprocess: raw 1 thread, raw all threads and its checked/raw overhead.  A summary table (one
line per workload and backend) ends the run.

Peers (``--peers``): sympy lambdify (plain, cse, Horner + cse), symengine's LLVM Lambdify
(``pip install symengine``; the ``bench`` extra) and a numba loop over sympy's Horner + cse,
timed on ``--peer-rows`` rows and skipped above ``--peer-max-terms`` terms.  The load of the
machine (``os.getloadavg``) is printed: compare ratios within one run.

    python scripts/bench_codegen.py --acceptance            # every figure, ~8 min on 2 cores
    python scripts/bench_codegen.py --peers --baseline /work/main/src
    python scripts/bench_codegen.py --backends c --catalog catalogs/binary2_projective.json \
        --rows 100000 --work 3e8 --exact-seconds 3 --check-rows 2000  # a short run
"""

from __future__ import annotations

import argparse
import atexit
import ctypes
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import flint
import numpy as np

from bracketalg.errors import TooExpensiveError
from bracketalg.evaluators.codegen import compile_polynomials, load_evaluator
from bracketalg.evaluators.codegen import load as LOAD
from bracketalg.evaluators.codegen import plan as PLAN
from bracketalg.evaluators.optimize import a_priori_bounds
from bracketalg.invariants.catalog import read_catalog

REPO = Path(__file__).resolve().parent.parent

PEAK_C = r"""
#include <omp.h>
typedef double vd __attribute__((vector_size(32)));
/* 12 independent chains of 4-wide vector FMAs in registers (2 flops per lane per FMA); the
   empty asm keeps them in registers and stops the compiler from folding the loop. */
#define CHAINS(F) F(0) F(1) F(2) F(3) F(4) F(5) F(6) F(7) F(8) F(9) F(10) F(11)
double peak(long iters, int threads)
{
    double total = 0.0;
#pragma omp parallel num_threads(threads) reduction(+:total)
    {
        vd x = (vd){0} + 1.0000001, y = (vd){0} + 1e-9;
#define DECL(k) vd a##k = (vd){0} + (double)k;
        CHAINS(DECL)
        for (long i = 0; i < iters; ++i) {
#define STEP(k) a##k = a##k * x + y;
            CHAINS(STEP)
#define KEEP(k) __asm__ volatile("" : "+x"(a##k));
            CHAINS(KEEP)
        }
#define SUM(k) total += a##k[0] + a##k[1] + a##k[2] + a##k[3];
        CHAINS(SUM)
    }
    return total;
}
"""


def fma_peak(threads: int) -> float:
    """GFLOP/s of independent 4-wide FMAs on ``threads`` threads (0 when no compiler)."""
    cc = os.environ.get("CC", "cc")
    if not shutil.which(cc):
        return 0.0
    d = Path(tempfile.mkdtemp(prefix="bench-peak-"))
    (d / "peak.c").write_text(PEAK_C)
    subprocess.run([cc, "-O2", "-mavx2", "-mfma", "-ffp-contract=fast", "-fopenmp",
                    "-shared", "-fPIC", str(d / "peak.c"), "-o", str(d / "peak.so")], check=True)
    fn = ctypes.CDLL(str(d / "peak.so")).peak
    shutil.rmtree(d)
    fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_long, ctypes.c_int]
    iters = 20_000_000
    if threads == 1:  # the calling thread: the --clock applies
        seconds = best(lambda: fn(iters, 1), repeat=5)
    else:
        seconds = min(timed(fn, iters, threads)[1] for _ in range(5))
    return iters * 12 * 4 * 2 * threads / seconds / 1e9


def discriminant(n):
    names = tuple(f"a{i}" for i in range(n + 1))
    ctx = flint.fmpz_mpoly_ctx.get(names + ("x",), "degrevlex")
    g = ctx.gens()
    d = sum(g[i] * g[-1] ** i for i in range(n + 1)).discriminant("x")
    qq = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    return {f"disc{n}": qq.from_dict({e[:-1]: c for e, c in d.to_dict().items()})}, names


def workloads(args):
    for n in () if args.catalogs_only else (5, 7):
        polys, names = discriminant(n)
        yield f"disc{n}", polys, names, None
    paths = args.catalog or sorted((REPO / "catalogs").glob("*.json"))
    for path in paths:
        cat = read_catalog(path)
        yield Path(path).stem, cat.polynomials(), cat.coefficient_names, cat


def timed(fn, *a, **k):
    t = time.perf_counter()
    out = fn(*a, **k)
    return out, time.perf_counter() - t


CLOCK = {"name": "wall"}


def best(fn, *a, repeat=3, **k):
    """Fastest of ``repeat`` calls.  With ``--clock thread`` a one-thread call (``threads=1``,
    or a peer: all single-threaded) is timed by the CPU time of the calling thread, which a
    loaded machine inflates far less than the wall clock."""
    if CLOCK["name"] == "thread" and k.get("threads", 1) == 1:
        def one():
            t = time.thread_time()
            fn(*a, **k)
            return time.thread_time() - t
        return min(one() for _ in range(repeat + 2))
    return min(timed(fn, *a, **k)[1] for _ in range(repeat))


def exact_values(polys, X, seconds):
    """Exact values (as floats of the exact rationals) of every polynomial at the rows of X
    until ``seconds`` are spent: (rows done, values)."""
    plist = list(polys.values())
    homogeneous = []
    for p in plist:
        degs = {sum(m) for m in p.monoms()}
        homogeneous.append(len(degs) == 1 and (degs.pop(), p))
    out = np.empty((len(X), len(plist)))
    start = time.perf_counter()
    for i, row in enumerate(X):
        if i and time.perf_counter() - start > seconds:
            return i, out[:i]
        ratios = [float(v).as_integer_ratio() for v in row]
        shift = max(q.bit_length() - 1 for _, q in ratios)  # row = M / 2^shift, M integers
        ints = [flint.fmpz(p * (1 << (shift - q.bit_length() + 1))) for p, q in ratios]
        fracs = None
        for k, p in enumerate(plist):
            if homogeneous[k]:
                d, _ = homogeneous[k]
                out[i, k] = float(flint.fmpq(p(*ints)) / flint.fmpq(2) ** (shift * d))
            else:
                fracs = fracs or [flint.fmpq(a, b) for a, b in ratios]
                out[i, k] = float(p(*fracs))
    return len(X), out


def max_rel_error(values, exact):
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(values - exact) / np.abs(exact)
    rel = rel[np.isfinite(rel)]
    return float(rel.max()) if rel.size else 0.0


def build(backend, polys, names, catalog, checked):
    if catalog is not None:
        m = load_evaluator(catalog, backend=backend, checked=checked)
        return m, sum(m.OPS_AFTER.values())
    f = compile_polynomials(polys, names, backend=backend, checked=checked)
    return f.module, f.plan.after.flops


def program_of(polys, names, catalog):
    """The optimised program (planned again if need be: the timings are done)."""
    if catalog is not None:
        return PLAN.plan_catalog(catalog).program
    return PLAN.plan_polynomials(polys, names).program


def a_priori_accepts(program, X, raw_values, rtol=1e-12):
    """Fraction of the rows, and of the blocks of 4 rows (the C kernels' unit), whose every
    entry the a-priori bound (``optimize.a_priori_bounds``: by max |x_i| alone) certifies."""
    bounds = a_priori_bounds(program)[: raw_values.shape[1]]
    m = np.abs(X).max(axis=1)
    with np.errstate(over="ignore", invalid="ignore"):
        apri = np.stack([b.factor * (m if b.homogeneous else np.maximum(m, 1.0)) ** b.degree
                         for b in bounds], axis=1)
        ok = (apri <= rtol * np.abs(raw_values)).all(axis=1)
    blocks = ok[: len(ok) // 4 * 4].reshape(-1, 4).all(axis=1)
    return (float(ok.mean()) if len(ok) else float("nan"),
            float(blocks.mean()) if len(blocks) else float("nan"))


def wait_compiled(module, limit=600.0):
    """Seconds until every background-compiled kernel of a C module is ready (0 if none),
    at most ``limit`` (``--compile-wait``; then the module still interprets them)."""
    kernels = [k for k in vars(module).values() if callable(getattr(k, "ready", None))
               and getattr(k, "started", lambda: True)()]  # a dd kernel starts when needed
    start = time.perf_counter()
    while (any(k.building() for k in kernels if hasattr(k, "building"))
           and time.perf_counter() - start < limit):
        time.sleep(0.1)
    return time.perf_counter() - start if kernels else 0.0


def cpu_now():
    """CPU seconds of this thread plus those of finished child processes (the compilers run
    in the foreground; a background compile still running is not counted)."""
    t = os.times()
    return time.thread_time() + t.children_user + t.children_system


def _clear_caches():
    """Forget the in-process plans and modules: the next build reads the per-user cache."""
    PLAN._PLANS.clear()
    LOAD._CACHE.clear()


def _count_exact(module):
    """Wrap the module's exact refinement to count the rows it evaluates (tier 3)."""
    count = [0]
    exact = module._exact_row

    def counted(*a):
        count[0] += 1
        return exact(*a)

    module._exact_row = counted
    return count


def _ready(module):
    """Whether none of the module's kernels is interpreted any more."""
    kernels = [k for k in vars(module).values() if callable(getattr(k, "ready", None))
               and getattr(k, "started", lambda: True)()]
    return all(k.ready() for k in kernels)


def bench_ours(name, polys, names, catalog, X, args, peaks, exact):
    rows_done, ex = exact
    out = {}
    for backend in args.backends.split(","):
        try:
            _clear_caches()  # a cold set-up: parsing and planning included
            c0 = cpu_now()
            (mod, flops), t_build = timed(build, backend, polys, names, catalog, True)
            _, t_first = timed(mod.evaluate, X[:8])
            cpu_cold = cpu_now() - c0
            _clear_caches()  # cached: rendered files (and libraries) from the per-user cache
            c0 = cpu_now()
            (mod, flops), t_build2 = timed(build, backend, polys, names, catalog, True)
            _, t_first2 = timed(mod.evaluate, X[:8])
            cpu_cached = cpu_now() - c0
            raw, _ = build(backend, polys, names, catalog, False)
            raw.evaluate(X[:8])
        except (ImportError, TooExpensiveError) as exc:
            print(f"  {name:>20} {backend:>6}: skipped ({type(exc).__name__}: {exc})")
            continue
        t_ready = wait_compiled(mod, args.compile_wait) if backend == "c" else 0.0
        wait_compiled(raw, args.compile_wait) if backend == "c" else None
        n = int(min(len(X), max(2000, args.work / max(flops, 1))))
        Xn = X[:n]
        scale = 1e6 / n
        t1 = best(raw.evaluate, Xn, threads=1) * scale
        tt = best(raw.evaluate, Xn, threads=args.threads) * scale
        values, flags = mod.evaluate(Xn[: min(n, 20000)], check=True)
        if backend == "c":  # a dd kernel, if started
            t_ready += wait_compiled(mod, max(args.compile_wait - t_ready, 0.0))
        interpreted = backend == "c" and not (_ready(mod) and _ready(raw))
        nd = max(1000, min(n, int(args.work / 20 / max(flops, 1))))  # refinement is slower
        exact_rows = _count_exact(mod) if backend != "numba" else [0]
        d1 = best(mod.evaluate, Xn[:nd], threads=1, repeat=1) * 1e6 / nd
        exact_rows[0] = 0
        td = best(mod.evaluate, Xn[:nd], threads=args.threads, repeat=1) * 1e6 / nd
        exact_frac = exact_rows[0] / nd
        Xs = Xn[: min(n, 20000)]
        good = Xs[~flags.any(axis=1)]
        program = program_of(polys, names, catalog)
        apri_rows, apri_blocks = a_priori_accepts(program, Xs, raw.evaluate(Xs))
        apri_good, apri_good_blocks = a_priori_accepts(program, good, raw.evaluate(good))
        dd_rows = float(flags.any(axis=1).mean())
        print(f"  {name:>20} {backend:>6}: tiers on {len(Xs)} random rows: a priori bound "
              f"(max |x|) would accept {apri_rows:.1%} of the rows ({apri_blocks:.1%} of "
              f"4-row blocks), the running bound accepts {1 - dd_rows:.1%}, double-double "
              f"{dd_rows:.1%} of the rows ({flags.mean():.2%} of the entries); on the "
              f"well-conditioned rows the a priori bound accepts {apri_good:.1%} "
              f"({apri_good_blocks:.1%} of blocks)", flush=True)
        TIERS.append((name, apri_rows, apri_blocks, 1 - dd_rows, dd_rows, apri_good,
                      apri_good_blocks))
        if len(good) >= 200:
            g1 = best(mod.evaluate, good, threads=1)
            overhead = g1 / best(raw.evaluate, good, threads=1)
            tg = best(mod.evaluate, good, threads=args.threads) * 1e6 / len(good)
            overhead_n = tg / (best(raw.evaluate, good, threads=args.threads) * 1e6 / len(good))
        else:
            overhead = overhead_n = tg = float("nan")
        err = max_rel_error(mod.evaluate(X[:rows_done]), ex)
        g1 = flops / t1 * 1e6 / 1e9
        gt = flops / tt * 1e6 / 1e9
        note = " [kernels still interpreted: timings of the bridge]" if interpreted else ""
        print(f"  {name:>20} {backend:>6}: setup cold {t_build + t_first:6.2f} s wall "
              f"({cpu_cold:.2f} s CPU), cached {t_build2 + t_first2:5.2f} s ({cpu_cached:.2f} CPU)"
              + (f" (compiled +{t_ready:.1f} s)" if t_ready > 0.05 else "")
              + f"  raw {t1:8.4f} s/1e6 (1 thr, {g1:5.1f} GFLOP/s = {g1 / peaks[0]:4.0%} of "
              f"peak) {tt:8.4f} s/1e6 ({args.threads} thr, {gt / peaks[1]:4.0%}; "
              f"{args.threads}thr/1thr {tt / t1:4.2f})  default random rows {d1:8.4f} (1 thr) "
              f"{td:8.4f} ({args.threads} thr) s/1e6 ({flags.mean():.1%} entries refined, "
              f"{exact_frac:.2%} rows exact), well-conditioned rows {tg:8.4f} s/1e6 "
              f"({args.threads} thr), overhead {overhead:4.2f}x (1 thr) {overhead_n:4.2f}x "
              f"({args.threads} thr)  "
              f"max rel err {err:.1e} ({rows_done} rows)  [{flops} flops/eval, timed on {n}]"
              + note, flush=True)
        out[backend] = t1
        SUMMARY.append((name, backend, t_build + t_first, cpu_cold, t_build2 + t_first2,
                        cpu_cached, t_ready, t1, tt, g1, d1, td, tg, flags.mean(), exact_frac,
                        overhead, overhead_n, err, rows_done, interpreted))
    return out


SUMMARY: list[tuple] = []

WORKER = r"""
import sys, time
import numpy as np
sys.path.insert(0, {scripts!r})
import bench_codegen as b
from bracketalg.evaluators.codegen import compile_polynomials, load_evaluator
from bracketalg.evaluators.codegen import plan as PLAN
from bracketalg.invariants.catalog import read_catalog
name, rows, threads, work = {name!r}, {rows!r}, {threads!r}, {work!r}
b.CLOCK["name"] = {clock!r}
if name.startswith("disc"):
    polys, names = b.discriminant(int(name[4:]))
    mods = [compile_polynomials(polys, names, backend="c", checked=c).module for c in (0, 1)]
else:
    cat = read_catalog(name)
    names = cat.coefficient_names
    mods = [load_evaluator(cat, backend="c", checked=c) for c in (0, 1)]
raw, mod = mods
flops = sum(raw.OPS_AFTER.values())
X = np.random.default_rng(0).standard_normal((int(min(rows, max(2000, work / flops))), len(names)))
raw.evaluate(X[:8]), mod.evaluate(X[:8]), b.wait_compiled(raw), b.wait_compiled(mod)
t1 = b.best(raw.evaluate, X, threads=1) * 1e6 / len(X)
tt = b.best(raw.evaluate, X, threads=threads) * 1e6 / len(X)
_, flags = mod.evaluate(X[:20000], check=True)
good = X[:20000][~flags.any(axis=1)]
ov = b.best(mod.evaluate, good, threads=1) / b.best(raw.evaluate, good, threads=1)
print("BASELINE", t1, tt, ov)
"""


def bench_baseline(name, src, args):
    """The C backend of another source tree (``--baseline``, e.g. the main checkout) on the
    same workload in a subprocess: raw s/1e6 on 1 and all threads, checked/raw overhead."""
    env = dict(os.environ, PYTHONPATH=str(src), TMPDIR=tempfile.gettempdir())
    code = WORKER.format(scripts=str(REPO / "scripts"), name=name, rows=args.rows,
                         threads=args.threads, work=args.work, clock=args.clock)
    try:
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, timeout=1200)
        t1, tt, ov = map(float, done.stdout.split("BASELINE", 1)[1].split())
    except (subprocess.TimeoutExpired, IndexError, ValueError):
        print(f"  {Path(name).stem:>20} {'baseline':>6}: failed")
        return
    print(f"  {Path(name).stem:>20} {'base':>6}: {src}: raw {t1:8.4f} s/1e6 (1 thr) {tt:8.4f} "
          f"s/1e6 ({args.threads} thr), overhead {ov:4.2f}x")
    BASE[Path(name).stem] = (t1, tt, ov)


BASE: dict[str, tuple] = {}


def print_summary(args, peaks):
    """One line per workload and backend: what the acceptance of issue 24 asks."""
    print(f"\nSummary (load average now {os.getloadavg()[0]:.1f}; FMA peak {peaks[0]:.1f} GFLOP/s "
          f"1 thread, {peaks[1]:.1f} {args.threads} threads; s/1e6 rows; set-up: wall, CPU of "
          "this thread and of the finished compilers in brackets; default = the checked call "
          "on random normal rows, good = on the rows none of whose entries is refined; ovh, "
          "ovhN = good / raw on 1 and N threads; * = big kernels still interpreted)")
    head = (f"{'workload':>22} {'backend':>7} {'cold s':>13} {'cached s':>12} {'+bg s':>6} "
            f"{'raw 1thr':>9} {'raw Nthr':>9} {'GFLOP/s':>7} {'%peak':>5} {'dflt 1thr':>9} "
            f"{'dflt Nthr':>9} {'good Nthr':>9} {'refined':>7} {'exact':>6} {'ovh':>5} {'ovhN':>5} "
            f"{'max rel err':>11} {'rows':>6}")
    if BASE:
        head += f" {'base 1thr':>9} {'base Nthr':>9} {'base ovh':>8}"
    print(head)
    for (name, backend, cold, cpu_cold, cached, cpu_cached, ready, t1, tt, g1, d1, td, tg,
         refined, exact, ov, ovn, err, rows, interp) in SUMMARY:
        line = (f"{name + ('*' if interp else ''):>22} {backend:>7} "
                f"{cold:6.2f} ({cpu_cold:4.2f}) {cached:5.2f} ({cpu_cached:4.2f}) {ready:6.1f} "
                f"{t1:9.4f} {tt:9.4f} {g1:7.1f} {g1 / peaks[0]:5.0%} {d1:9.4f} {td:9.4f} "
                f"{tg:9.4f} {refined:7.1%} {exact:6.2%} {ov:5.2f} {ovn:5.2f} {err:11.1e} {rows:6d}")
        if name in BASE and backend == "c":
            line += " {:9.4f} {:9.4f} {:8.2f}".format(*BASE[name])
        print(line)
    print("\nTiers (fractions of random normal rows; a priori: by max |x_i| alone, not used by "
          "the kernels, see docs/codegen.md)")
    print(f"{'workload':>22} {'a priori rows':>13} {'blocks':>7} {'running':>8} {'dd rows':>8} "
          f"{'a priori on good rows':>21} {'blocks':>7}")
    for name, ar, ab, run, dd, ag, agb in TIERS:
        print(f"{name:>22} {ar:13.1%} {ab:7.1%} {run:8.1%} {dd:8.1%} {ag:21.1%} {agb:7.1%}")
    print("\nPeers (1 thread)")
    for name, label, t, ratio in PEERS:
        print(f"{name:>22} {label:>22} {t:9.4f} s/1e6 ({ratio})")


PEERS: list[tuple] = []
TIERS: list[tuple] = []


def bench_peers(name, polys, names, X, max_terms, ours, few=False):
    import sympy

    terms = max(len(p.to_dict()) for p in polys.values())
    if terms > max_terms:
        print(f"  {name:>20} peers skipped: {terms} terms > --peer-max-terms {max_terms}")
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
    ref = ours.get("c") or min(ours.values(), default=None)

    def report(label, make, run):
        try:
            f, t_setup = timed(make)
            run(f)
            t = best(run, f) * 1e6 / len(X)
        except Exception as exc:  # a peer failing is a result, not an error of the bench
            print(f"  {name:>20} {label:>22}: failed ({type(exc).__name__}: {str(exc)[:60]})")
            return
        ratio = f"{t / ref:.1f}x our C raw, 1 thread" if ref else ""
        print(f"  {name:>20} {label:>22}: setup {t_setup:6.2f} s  {t:8.4f} s/1e6  ({ratio})",
              flush=True)
        PEERS.append((name, label, t, ratio))

    report("sympy.lambdify", lambda: sympy.lambdify(syms, exprs, "numpy"), lambda f: f(*cols))
    if not few:
        report("lambdify cse", lambda: sympy.lambdify(syms, exprs, "numpy", cse=True),
               lambda f: f(*cols))
    horner, t_h = timed(lambda: [sympy.horner(e) for e in exprs])
    if not few:
        report("lambdify horner+cse", lambda: sympy.lambdify(syms, horner, "numpy", cse=True),
               lambda f: f(*cols))
    try:
        import symengine

        report("symengine LLVM", lambda: symengine.Lambdify(
            [symengine.Symbol(n) for n in names], [symengine.sympify(e) for e in exprs],
            backend="llvm", cse=True), lambda f: f(X))
    except ImportError:
        print(f"  {name:>20} {'symengine LLVM':>22}: skipped (pip install symengine)")
    try:
        import numba  # noqa: F401

        report("numba horner+cse", lambda: _numba_peer(horner, syms), lambda f: f(X.T.copy()))
    except ImportError:
        print(f"  {name:>20} {'numba horner+cse':>22}: skipped (numba not installed)")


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
    ap.add_argument("--rows", type=int, default=10**6, help="random rows drawn per workload")
    ap.add_argument("--work", type=float, default=2e9,
                    help="flops per timing: large programs are timed on fewer rows")
    ap.add_argument("--catalog", action="append", help="catalog JSON (repeatable)")
    ap.add_argument("--backends", default="c,numba,numpy")
    ap.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    ap.add_argument("--check-rows", type=int, default=10**4)
    ap.add_argument("--exact-seconds", type=float, default=20.0,
                    help="time allowed for the exact values of one workload")
    ap.add_argument("--peers", action="store_true", help="also time the peers")
    ap.add_argument("--peer-rows", type=int, default=10**5)
    ap.add_argument("--peer-max-terms", type=int, default=1200)
    ap.add_argument("--catalogs-only", action="store_true", help="skip the discriminants")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clock", choices=("wall", "thread"), default="wall",
                    help="thread: one-thread timings by thread CPU time (for a loaded machine)")
    ap.add_argument("--compile-wait", type=float, default=600.0,
                    help="seconds to wait for a large kernel's background compile before timing "
                    "(past it, the interpreter that bridges the compile is timed, marked *)")
    ap.add_argument("--acceptance", action="store_true",
                    help="every acceptance figure of issue 24 in about 8 minutes on 2 cores: C "
                    "backend, peers (lambdify, symengine LLVM, numba Horner), --rows 200000 --work "
                    "3e8 --check-rows 10000 --exact-seconds 4 --peer-rows 20000 --clock thread "
                    "--compile-wait 20, and BRACKETALG_CODEGEN_BACKGROUND=0: kernels too large to "
                    "compile in seconds are timed interpreted, marked * (explicit options win)")
    ap.add_argument("--baseline", type=Path,
                    help="another source tree (e.g. /work/main/src): its C backend timed on the "
                    "same workloads in a subprocess, beside ours")
    args = ap.parse_args()
    start = time.perf_counter()
    if args.acceptance:
        preset = {"backends": "c", "peers": True, "rows": 200_000, "work": 3e8,
                  "check_rows": 10_000, "exact_seconds": 4.0, "peer_rows": 20_000,
                  "clock": "thread", "compile_wait": 20.0}
        for key, value in preset.items():  # the defaults only: explicit options win
            if getattr(args, key) == ap.get_default(key):
                setattr(args, key, value)
        # the kernels too large to compile in seconds stay interpreted (their -O1 builds take
        # minutes of both cores each, and would run on under the next workloads)
        os.environ.setdefault("BRACKETALG_CODEGEN_BACKGROUND", "0")
    CLOCK["name"] = args.clock
    tempfile.tempdir = tempfile.mkdtemp(prefix="bench-codegen-")  # set-up includes compiling
    atexit.register(shutil.rmtree, tempfile.tempdir, True)
    rng = np.random.default_rng(args.seed)
    peaks = (fma_peak(1), fma_peak(args.threads))
    print(f"rows {args.rows}, seed {args.seed}; backends {args.backends}; clock {args.clock}; "
          f"load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; FMA peak {peaks[0]:.1f} GFLOP/s "
          f"(1 thread), {peaks[1]:.1f} ({args.threads} threads)")
    path_of = {Path(p).stem: str(p) for p in args.catalog
               or sorted((REPO / "catalogs").glob("*.json"))}
    if "c" in args.backends.split(",") and shutil.which(os.environ.get("CC", "cc")):
        # the interpreters' library is the same for every module, built once per user: not
        # part of any workload's set-up
        x = flint.fmpq_mpoly_ctx.get(("x",), "lex").gens()[0]
        m = compile_polynomials([x - 1], ("x",), backend="c").module
        print(f"C runtime library (interpreters, once per user): "
              f"{timed(m._library, 'rt')[1]:.2f} s")
    for name, polys, names, catalog in workloads(args):
        X = rng.standard_normal((args.rows, len(names)))
        terms = sum(len(p.to_dict()) for p in polys.values())
        exact = exact_values(polys, X[: args.check_rows], args.exact_seconds)
        print(f"{name}: {len(polys)} polynomials, {terms} terms, {len(names)} coefficients; "
              f"load {os.getloadavg()[0]:.1f}")
        ours = bench_ours(name, polys, names, catalog, X, args, peaks, exact)
        if args.baseline:
            bench_baseline(name if catalog is None else path_of[name], args.baseline, args)
        if args.peers:
            bench_peers(name, polys, names, X[: args.peer_rows], args.peer_max_terms, ours,
                        few=args.acceptance)
    print_summary(args, peaks)
    print(f"total {time.perf_counter() - start:.0f} s wall")


if __name__ == "__main__":
    main()
