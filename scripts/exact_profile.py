"""Where the exact path spends its time on the problems that stay ``probabilistic``.

    python scripts/exact_profile.py [--timeout 10] [--only NAME ...] [--from-results]

For every proved problem of ``benchmarks/prover_results.md`` whose method is not certified
(or the ``--only`` ones), the problem is proved again in this process under a deadline of
0.8 x ``--timeout`` (a SIGALRM at ``--timeout`` stops flint's C code) with :mod:`cProfile`
on; printed per problem: the verdict, the seconds, the flint operations' own times (gcd,
multiplication, division, pseudo-division, factorisation, evaluation) and the largest
polynomial the forward evaluation built (terms), then the categories over all problems.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import signal
import sys
import time
from collections import Counter
from pathlib import Path

from bracketalg.alphageometry import read_problems
from bracketalg.alphageometry.prove import prove_problem
from bracketalg.deadline import Deadline
from bracketalg.geometry.verdicts import Method

ROOT = Path(__file__).resolve().parents[1]
DSL = ROOT.parent / "shared" / "benchmarks" / "alphageometry-dsl"
RESULTS = ROOT / "benchmarks" / "prover_results.md"

OPS = {  # profile entry (substring) -> category
    "'gcd' of": "gcd",
    "'factor": "factor",
    "'__mul__' of": "mul", "'__rmul__' of": "mul", "'__pow__' of": "mul",
    "'__truediv__' of": "div", "'__divmod__' of": "div", "'__floordiv__' of": "div",
    "pseudo_division": "prem",
    "'__call__' of": "eval",
    "'__add__' of": "add", "'__sub__' of": "add", "'__radd__' of": "add",
    "resultant": "resultant",
}


class _Alarm(Exception):
    pass


def _alarm(signum, frame):
    raise _Alarm


def uncertified() -> list[tuple[str, str]]:
    """``(file, problem)`` for every proved, uncertified row of the results table."""
    out, current = [], None
    for line in RESULTS.read_text().splitlines():
        if line.startswith("### "):
            current = line[4:].strip()
        cells = [c.strip() for c in line.split("|")]
        if current and len(cells) > 4 and cells[2] == "proved":
            try:
                if not Method(cells[3]).certified:
                    out.append((current, cells[1]))
            except ValueError:
                continue
    return out


def profile_one(problem, timeout: float) -> dict:
    prof = cProfile.Profile()
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    t0 = time.perf_counter()
    status, method, note = "killed", "-", ""
    prof.enable()
    try:
        r = prove_problem(problem, seed=0, deadline=Deadline(0.8 * timeout, soft=True))
        status, method, note = str(r.status), str(r.method), r.note
    except _Alarm:
        pass
    finally:
        prof.disable()
        signal.setitimer(signal.ITIMER_REAL, 0)
    seconds = time.perf_counter() - t0
    stats = pstats.Stats(prof)
    cats: Counter = Counter()
    for (file, _line, name), (_cc, _nc, tt, ct, _callers) in stats.stats.items():
        key = f"{file}:{name}"
        for pat, cat in OPS.items():
            if pat in key or pat in name:
                cats[cat] += ct if cat in ("prem", "resultant") else tt
                break
    return {"status": status, "method": method, "seconds": seconds, "ops": cats,
            "note": note}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    if not DSL.is_dir():
        print(f"skipped: {DSL} is absent")
        return 0
    todo = uncertified()
    if args.only:
        todo = [t for t in todo if t[1] in args.only]
    problems = {}
    for file in {f for f, _ in todo}:
        for p in read_problems(DSL / file, strict=False):
            problems[(file, p.name)] = p
    summary: Counter = Counter()
    for file, name in todo:
        res = profile_one(problems[(file, name)], args.timeout)
        ops = res["ops"]
        top = max(ops, key=ops.get) if ops else "-"
        summary[top] += 1
        opstr = " ".join(f"{k}={v:.2f}" for k, v in ops.most_common(4))
        print(f"{file[:22]:22} {name[:40]:40} {res['status']:9} {res['method']:20} "
              f"{res['seconds']:6.2f}s  top={top:9} {opstr} | {res['note'][:90]}", flush=True)
    print("dominant operation over the problems:", dict(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
