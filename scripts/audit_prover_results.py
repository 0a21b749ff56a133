"""Numeric audit of the proved AlphaGeometry-language problems: for each problem that
``benchmarks/prover_results.md`` lists as proved, a seeded real instance of its configuration
(some choice of the quadratic roots and of the second intersections through auxiliary points,
:func:`bracketalg.geometry.components.real_witness`) where every equality goal vanishes in
floating point and the named points are distinct.  An independent check of the exact and
modular verdicts: a proved problem without such an instance is printed.

    python scripts/audit_prover_results.py [--workers 2] [--seconds 60]

Both readings of fixed angles (the exact frame first) and both orders (the planner's, the
problem's) are tried; a problem whose audit runs over ``--seconds`` is reported as such (not
as a failure).
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
from pathlib import Path

import bracketalg.alphageometry as ag
from bracketalg.errors import BracketalgError
from bracketalg.geometry.components import Branch, branches, real_witness
from bracketalg.geometry.goals import is_inequality_goal
from bracketalg.geometry.planner import plan
from bracketalg.geometry.prove import Prover
from bracketalg.parallel import make_executor, map_unordered

ROOT = Path(__file__).resolve().parents[1]
DSL = ROOT.parent / "shared" / "benchmarks" / "alphageometry-dsl"
RESULTS = ROOT / "benchmarks" / "prover_results.md"


class _Late(Exception):
    pass


def _late(signum, frame):
    raise _Late


def _provers(tr):
    try:
        yield ag.make_prover(tr, 0)
    except BracketalgError:
        pass
    try:
        given = ag.construction_order(tr.config, tr.sequence)
        yield Prover(tr.config, seed=0, plan=plan(tr.config, seed=0, order=given))
    except BracketalgError:
        pass


def audit(job: tuple) -> tuple[str, str]:
    """``(name, verdict)``: "witnessed", "no real instance" or "over N s"."""
    problem, seconds = job
    signal.signal(signal.SIGALRM, _late)
    signal.alarm(seconds)
    try:
        for mode in ("frame", "free"):  # the frame first: exact angles, fewer roots
            tr = ag.translate(problem, mode)
            if tr.unsupported or tr.config is None:
                continue
            for prover in _provers(tr):
                tr2 = ag.choose_goals(tr, prover)
                goals = [g for g in tr2.goals if not is_inequality_goal(g)]
                red, setting = prover.reductor, ag.branch_setting(tr2, prover)
                try:
                    brs = branches(red, setting["auxiliary"])
                except BracketalgError:
                    brs = [Branch(red.rules, (), (), False)]
                polys = ag.goal_polys(prover, goals)
                for br in brs:
                    if real_witness(red, br, polys, named=setting["named"],
                                    rays=setting["rays"], seed=1):
                        return problem.name, "witnessed"
        return problem.name, "no real instance"
    except _Late:
        return problem.name, f"over {seconds} s"
    finally:
        signal.alarm(0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seconds", type=int, default=60)
    args = ap.parse_args(argv)
    if not DSL.is_dir():
        print(f"skipped: {DSL} is absent (the problem files are not in the repository)")
        return 0
    proved = {m.group(1) for line in RESULTS.read_text().splitlines()
              if (m := re.match(r"\| (\S+) \| proved \|", line))}
    problems, seen = [], set()
    for path in [DSL / "ag_examples.txt", *sorted(DSL.glob("newclid_*.txt"))]:
        for p in ag.read_problems(path, strict=False):
            if p.name in proved and p.name not in seen:
                seen.add(p.name)
                problems.append(p)
    counts: dict[str, int] = {}
    with make_executor("processes", args.workers) as ex:
        for _, (name, verdict) in map_unordered(audit, [(p, args.seconds) for p in problems], ex):
            key = "over the time limit" if verdict.startswith("over") else verdict
            counts[key] = counts.get(key, 0) + 1
            if verdict != "witnessed":
                print(f"{name}: {verdict}", flush=True)
    print(f"audited {len(problems)} proved problems: "
          + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
