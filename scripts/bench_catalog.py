"""Benchmark the invariant generator (``--method symbolic``) against its peers, in one run.

Modes (each case in a fresh subprocess, so that its peak memory is its own):

* default (short) and ``--full`` (the issue's four targets): ``build_catalog`` with the
  symbolic method (generation + linear pruning + exact bases), and the generator table of
  the same degrees (:func:`build_generator_table`), against the same catalog by the
  weight-zero kernel method (``method="kernel"``) and the kernel method's mod-p dimensions
  alone (``kernel_dimensions``); CPU seconds, ratios to the kernel catalog, peak memory.
* ``--parallel``: wall seconds of the septic table through 18 and two catalogs in the
  calling process against a pool of ``--workers`` processes, and whether the results are
  identical (a digest of the table without its timings, of the catalog's records).
* ``--tables``: the published generator tables, each by :func:`build_generator_table` (the
  symbolic method on values, exact confirmation), against the kernel method's catalog through
  the same degree (given the same time limit).

Every row prints the generator degrees found against the published ones, READ from
``../shared/reference/invariant_generators.md`` (the row says so when that file is absent).
The short mode also times a plain sympy expansion of the same bracket monomials.

    python scripts/bench_catalog.py                 # short run
    python scripts/bench_catalog.py --full          # the four speed targets
    python scripts/bench_catalog.py --tables        # the published tables (long)
    python scripts/bench_catalog.py --tables --only septic --timeout 900
    python scripts/bench_catalog.py --parallel --workers 2   # serial against a pool
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import resource
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

from bracketalg.invariants.forms import FormSystem, multinomial
from bracketalg.invariants.generate import invariant_space
from bracketalg.invariants.lie import kernel_dimensions
from bracketalg.invariants.pipeline import build_catalog
from bracketalg.invariants.published import DEGREE_NAMES, read_published_generators
from bracketalg.invariants.tableaux import letter_names
from bracketalg.invariants.tables import build_generator_table
from bracketalg.parallel import make_executor

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / ".." / "shared" / "reference" / "invariant_generators.md"
SHORT = [("binary", 5, 12), ("binary", 6, 10), ("ternary", 3, 8), ("ternary", 4, 6)]
FULL = [("binary", 5, 18), ("binary", 6, 15), ("ternary", 3, 12), ("ternary", 4, 9)]
TABLES = [("binary", 5, 18), ("binary", 6, 15), ("binary", 8, 10), ("ternary", 4, 18),
          ("binary", 7, 30)]
NAMES = {v: k for k, v in DEGREE_NAMES.items()}
PARALLEL = [("table", "binary", 7, 18), ("symbolic", "ternary", 4, 9),
            ("symbolic", "binary", 5, 18)]


def worker(job: str, kind: str, n: int, top: int, workers: int = 0) -> dict:
    """One measurement, in this process: CPU/wall seconds, peak RSS, generator degrees, and a
    digest of the result (without its timings); ``workers`` > 0: on a process pool."""
    system = FormSystem.of(kind, [n])
    with make_executor("processes" if workers else "serial", workers or None) as executor:
        c0, w0 = time.process_time(), time.perf_counter()
        if job == "table":
            table = build_generator_table(system, top, executor=executor)
            degrees = table.generator_degrees
            data = table.to_json_dict()
            data.pop("provenance")
        elif job == "dims":
            kernel_dimensions(system, "projective", top)
            degrees, data = None, None
        else:
            cat = build_catalog(system, "projective", top, method=job, executor=executor)
            degrees = sorted(int(d) for d, c in cat.extra["generators_by_degree"].items()
                             for _ in range(c))
            data = [(i.symbol, i.polynomial, i.generator) for i in cat.invariants]
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]
    return {"cpu": cpu, "wall": wall,
            "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "degrees": degrees, "digest": digest}


def measure(job: str, kind: str, n: int, top: int, timeout: float,
            workers: int = 0) -> dict | None:
    """:func:`worker` in a subprocess; None when it passes ``timeout`` seconds."""
    cmd = [sys.executable, __file__, "--worker", job, kind, str(n), str(top), str(workers)]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True,
                             env=os.environ)
    except subprocess.TimeoutExpired:
        return None
    except subprocess.CalledProcessError as exc:
        return {"error": (exc.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def compact(degrees) -> str:
    """``[4, 8, 8, 8]`` -> ``4, 8×3``."""
    if degrees is None:
        return "?"
    c = Counter(degrees)
    return ", ".join(f"{d}×{c[d]}" if c[d] > 1 else f"{d}" for d in sorted(c)) or "none"


def published_through(published, kind: str, n: int, top: int):
    if published is None:
        return None
    degs = published.get((kind, n))
    return None if degs is None else [d for d in degs if d <= top]


def fmt_s(res) -> str:
    if res is None:
        return "timeout"
    if "error" in res:
        return "error"
    return f"{res['cpu']:.2f}"


def run_rows(cases, jobs, timeout, published, peer="kernel", peer_timeout=None) -> None:
    """One row per case: the first job's generator degrees against the published ones, every
    job's CPU seconds, each job's ratio to ``peer``, the first job's peak memory."""
    label = {"symbolic": "symbolic", "table": "table", "kernel": "kernel", "dims": "kdims"}
    others = [j for j in jobs if j != peer]
    head = (f"{'case':<22}{'generators (found)':<52}{'published?':<12}"
            + "".join(f"{label[j] + ' s':>12}" for j in jobs)
            + "".join(f"{label[j] + '/' + label[peer]:>16}" for j in others)
            + f"{'peak MiB':>10}")
    print(head)
    for kind, n, top in cases:
        res = {j: measure(j, kind, n, top, peer_timeout if j == peer and peer_timeout else
                          timeout) for j in jobs}
        main = res[jobs[0]]
        found = None if not main or "error" in main else main["degrees"]
        want = published_through(published, kind, n, top)
        if want is None:
            verdict = "no reference" if published is None else "not listed"
        else:
            verdict = "yes" if found == want else "NO"

        def ratio(j, res=res):
            a, b = res[j], res[peer]
            if not a or not b or "error" in a or "error" in b:
                return "-"
            return f"{a['cpu'] / b['cpu']:.2f}"

        peak = f"{main['peak_mib']:.0f}" if main and "error" not in main else "-"
        name = f"{kind} {NAMES.get(n, n)} ≤ {top}"
        print(f"{name:<22}{compact(found):<52}{verdict:<12}"
              + "".join(f"{fmt_s(res[j]):>12}" for j in jobs)
              + "".join(f"{ratio(j):>16}" for j in others) + f"{peak:>10}", flush=True)
        if want is not None and found != want:
            print(f"{'':<22}published: {compact(want)}")
        for j in jobs:
            if res[j] and "error" in res[j]:
                print(f"{'':<22}{j}: {res[j]['error']}")


def parallel_rows(workers: int, timeout: float) -> None:
    """Wall seconds of each :data:`PARALLEL` job in the calling process and on a pool of
    ``workers`` processes, the speed-up, and whether both results are identical."""
    print(f"{'job':<34}{'serial wall s':>15}{f'{workers} workers s':>14}{'speed-up':>10}"
          f"{'identical':>11}")
    for job, kind, n, top in PARALLEL:
        a = measure(job, kind, n, top, timeout)
        b = measure(job, kind, n, top, timeout, workers=workers)
        ok = a and b and "error" not in a and "error" not in b
        name = f"{'table' if job == 'table' else 'catalog'} {kind} {NAMES.get(n, n)} ≤ {top}"
        print(f"{name:<34}{a['wall'] if ok else float('nan'):>15.2f}"
              f"{b['wall'] if ok else float('nan'):>14.2f}"
              f"{a['wall'] / b['wall'] if ok else float('nan'):>10.2f}"
              f"{str(ok and a['digest'] == b['digest']):>11}", flush=True)


def sympy_expand(system: FormSystem, monomial, letter_form) -> float:
    """Seconds for sympy to expand one bracket monomial and apply the umbral rule."""
    import sympy

    start = time.perf_counter()
    k = system.nvars
    form = system.forms[0]
    names = letter_names(letter_form)
    letters = [sympy.symbols(f"{n}_0:{k}") for n in names]
    expr = sympy.Integer(1)
    for b in monomial:
        rows = [list(letters[x]) if x >= 0 else [0] * (k - 1) + [1] for x in b.letters]
        expr *= sympy.Matrix(rows).det()
    expr = sympy.expand(expr)
    coeffs = dict(zip(form.exponents, sympy.symbols(form.coefficient_names)))
    total = sympy.Integer(0)
    for term in sympy.Add.make_args(expr):
        c, rest = term.as_coeff_Mul()
        powers = rest.as_powers_dict()
        value = c
        for lt in letters:
            e = tuple(int(powers.get(lt[i], 0)) for i in range(k))
            value *= coeffs[e] / multinomial(e)
        total += value
    sympy.expand(total)
    return time.perf_counter() - start


def sympy_rows() -> None:
    print("\nsympy expansion of the same kept tableaux (one degree each):")
    for kind, n, d in [("binary", 4, 6), ("binary", 5, 8), ("ternary", 3, 6), ("ternary", 4, 3)]:
        system = FormSystem.of(kind, [n])
        start = time.perf_counter()
        space = invariant_space(system, "projective", d)
        wall = time.perf_counter() - start
        peer = sum(sympy_expand(system, inv.monomial, inv.letter_form)
                   for inv in space.invariants if inv.monomial is not None)
        print(f"  {kind} {n} degree {d}: bracketalg {wall:.3f} s (screening + expansion), "
              f"sympy {peer:.3f} s for the expansions alone ({peer / wall:.0f}x)", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--full", action="store_true", help="the four speed targets")
    mode.add_argument("--tables", action="store_true", help="the published generator tables")
    mode.add_argument("--parallel", action="store_true",
                      help="serial against a pool of --workers processes (wall seconds)")
    mode.add_argument("--worker", nargs=5, metavar=("JOB", "KIND", "N", "TOP", "WORKERS"),
                      help=argparse.SUPPRESS)
    parser.add_argument("--workers", type=int, default=2,
                        help="pool size of --parallel (default 2)")
    parser.add_argument("--only", nargs="*", help="form names to run, e.g. septic quartic")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds per measurement (default 600)")
    parser.add_argument("--kernel-timeout", type=float, default=None,
                        help="seconds for the kernel peer (default: --timeout)")
    args = parser.parse_args()
    if args.worker:
        job, kind, n, top, workers = args.worker
        print(json.dumps(worker(job, kind, int(n), int(top), int(workers))))
        return
    if REFERENCE.exists():
        published = read_published_generators(REFERENCE)
        print(f"published generators read from {REFERENCE.resolve()}")
    else:
        published = None
        print(f"{REFERENCE} is absent: the published degrees are not compared")
    out = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    print(f"load: {out}  (CPU seconds of each measurement, in its own subprocess)")
    if args.parallel:
        parallel_rows(args.workers, args.timeout)
        return
    cases = TABLES if args.tables else FULL if args.full else SHORT
    if args.only:
        cases = [c for c in cases if NAMES.get(c[1]) in args.only or c[0] in args.only]
    if args.tables:
        run_rows(cases, ["table", "kernel"], args.timeout, published,
                 peer_timeout=args.kernel_timeout)
    else:
        run_rows(cases, ["symbolic", "table", "kernel", "dims"], args.timeout, published,
                 peer_timeout=args.kernel_timeout)
    if not args.full and not args.tables:
        sympy_rows()


if __name__ == "__main__":
    main()
