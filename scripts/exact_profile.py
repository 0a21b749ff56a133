"""Where the exact path spends its time on the problems that stay uncertified.

    python scripts/exact_profile.py [--seconds 10] [--only NAME ...]

For every proved problem of ``benchmarks/prover_results.md`` whose method is not certified
(or the ``--only`` ones), in this process (a SIGALRM stops flint's C code after
``--seconds`` per stage): the translation (free reading of the angles), the reductor's rules
(rational, or with implicit quadratic rules), the number of free parameters and of points
the gauge fixes (:mod:`bracketalg.geometry.gauge`), then

* the forward evaluation over ``Z`` of every coordinate (towers: gcd-cancelled fractions):
  seconds and the largest fraction (terms), or where it stopped (the size limit, the alarm);
* for rational rules, the multi-modular zero test of the first goal at one prime
  (:mod:`bracketalg.algebra.multimodular`): seconds per prime, the proved bound (bits) and
  the primes it needs, so the estimated seconds of the certificate;
* for rational rules, the deterministic grid test's size (:mod:`bracketalg.algebra.grid`):
  the proved degree bounds per free parameter of the first goal's uncancelled numerator, the
  points ``M = prod (d_j + 1)`` and the 31-bit primes its coefficient bound asks for.

The last lines count the problems by category (the reason the certificate is missing).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from collections import Counter
from pathlib import Path

from bracketalg.algebra.grid import degree_bounds
from bracketalg.algebra.multimodular import ModRing, UnluckyPrime, prime
from bracketalg.alphageometry import read_problems
from bracketalg.alphageometry.translate import translate
from bracketalg.errors import InfeasibleError, TooExpensiveError
from bracketalg.geometry.checker import _Coordinates, _Degenerate, _ModForward
from bracketalg.geometry.goals import goal_polynomials, is_inequality_goal
from bracketalg.geometry.reductor import I_UNIT
from bracketalg.geometry.strategy import choose_goals, make_prover
from bracketalg.geometry.verdicts import Method

ROOT = Path(__file__).resolve().parents[1]
DSL = ROOT.parent / "shared" / "benchmarks" / "alphageometry-dsl"
RESULTS = ROOT / "benchmarks" / "prover_results.md"


class _Alarm(Exception):
    pass


def _alarm(signum, frame):
    raise _Alarm


def uncertified(results: Path = RESULTS) -> list[tuple[str, str, str]]:
    """``(file, problem, note)`` for every proved, uncertified row of the results table."""
    out, current = [], None
    for line in results.read_text().splitlines():
        if line.startswith("### "):
            current = line[4:].strip()
        cells = [c.strip() for c in line.split("|")]
        if current and len(cells) > 5 and cells[2] == "proved":
            try:
                if not Method(cells[3]).certified:
                    out.append((current, cells[1], cells[5]))
            except ValueError:
                continue
    return out


def _timed(seconds: float, fn):
    signal.setitimer(signal.ITIMER_REAL, seconds)
    t0 = time.perf_counter()
    try:
        return fn(), time.perf_counter() - t0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def profile(problem, seconds: float) -> tuple[str, str]:
    """``(category, details)`` of one problem."""
    tr = translate(problem, "free")
    if tr.unsupported or not tr.goals:
        return "unsupported reading", ""
    try:
        pr = make_prover(tr)
    except InfeasibleError as exc:
        return "no order", str(exc)[:60]
    tr = choose_goals(tr, pr)
    red = pr.reductor
    implicit = [n for n, r in red.rules.items() if r.kind == "implicit"]
    head = (f"free={len(red.free_variables)} gauged={len(red.gauge.points)} "
            f"goals={len(tr.goals)} implicit={len(implicit)}")
    st = red._state(400_000)

    def coordinates():
        big = 0
        for n in red.coords:
            for v in red.coords[n]:
                x = st._value(red.index[v])
                big = max(big, len(x.num), len(x.den))
        return big

    try:
        big, t = _timed(seconds, coordinates)
        forward = f"Z forward {t:.2f}s, largest {big} terms"
        z_ok = True
    except TooExpensiveError:
        forward, z_ok = "Z forward over its size limit", False
    except _Alarm:
        forward, z_ok = f"Z forward over {seconds:g}s", False
    except _Degenerate:
        forward, z_ok = "Z forward degenerate (a denominator vanishes)", False
    if implicit:
        cat = "implicit rules, forward fine" if z_ok else "implicit rules, forward too large"
        return cat, f"{head}; {forward}"
    ring = ModRing(red.ctx, prime(0), red.index[I_UNIT])
    fwd = _ModForward(st, ring)
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    if not equalities:
        return "rational, sign goals only", f"{head}; {forward}"
    program, _, _ = red._program(st, pr.norm, equalities[0])
    free = tuple(red.index[v] for v in red.free_variables)
    degs, _, gbits = degree_bounds(program, red.ctx, free, red.index[I_UNIT])
    head += (f"; grid: degrees <= {max(degs, default=0)} (max over {len(degs)}), "
             f"{float(math.prod(d + 1 for d in degs)):.2g} points x {gbits // 30 + 1} primes")
    try:
        vals, t = _timed(seconds, lambda: goal_polynomials(
            pr.norm, equalities[0], _Coordinates(st.red, fwd.value), ring.imaginary_unit()))
    except _Alarm:
        return ("rational, one prime over the time", f"{head}; {forward}; mod p over {seconds:g}s")
    except (UnluckyPrime, _Degenerate) as exc:
        return "rational, unlucky/degenerate", f"{head}; {forward}; {exc}"
    bits = max(v.bn for v in vals if hasattr(v, "bn"))
    need = bits // 61 + 1
    modular = f"one prime {t:.2f}s, bound 2^{bits}: {need} primes, about {need * t:.0f}s"
    if z_ok:
        cat = "rational, Z forward fine (goal or elimination costs)"
    elif need * t <= 8:
        cat = "rational, multi-modular fits 8 s"
    else:
        cat = "rational, multi-modular over 8 s"
    return cat, f"{head}; {forward}; {modular}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--results", type=Path, default=RESULTS,
                    help="the results table whose uncertified rows are profiled")
    args = ap.parse_args(argv)
    if not DSL.is_dir():
        print(f"skipped: {DSL} is absent")
        return 0
    signal.signal(signal.SIGALRM, _alarm)
    todo = uncertified(args.results)
    if args.only:
        todo = [t for t in todo if t[1] in args.only]
    problems = {}
    for file in {f for f, _, _ in todo}:
        for p in read_problems(DSL / file, strict=False):
            problems[(file, p.name)] = p
    counts: Counter = Counter()
    for file, name, note in todo:
        try:
            cat, details = profile(problems[(file, name)], args.seconds)
        except _Alarm:
            cat, details = "setup over the time", ""
        if "branch" in note or "orientation" in note:
            cat = f"{cat} [verdict on a branch]"
        counts[cat] += 1
        print(f"{name[:36]:36} {cat:48} {details}", flush=True)
    print()
    for cat, k in counts.most_common():
        print(f"{k:3d}  {cat}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
