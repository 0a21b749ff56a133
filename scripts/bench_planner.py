"""Benchmark of the constructive-order planner (issue 4) and of coupled blocks (issue 17).

The arcades scene, then synthetic "city blocks": copies of the arcades scene, each copy's
facade H2 parallel to the previous one's and its point p5 on the previous copy's H1, so the
copies are linked (three free parameters less per link); sizes of about 100, 1,000 and
5,000 objects.  Each size runs in a fresh process so that the peak memory (ru_maxrss) is
its own.

Then the coupled scenes of ``examples/coupled`` (no constructive order: planning with blocks,
then proving their goals; each should take under 2 s) and a chain of 20 rectangles given by
their diagonals (bisecting each other, equal), each sharing two vertices with the previous
one, with midpoints hung on each: 200 objects and 20 blocks of 3 (under 10 s).

    python scripts/bench_planner.py [--sizes 100 1000 5000] [--seed 0] [--coupled-only]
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


def city(blocks: int):
    """``blocks`` linked copies of the arcades scene (48 objects each)."""
    from bracketalg.geometry.config import Configuration, Constraint, GeoObject, read_configuration

    base = read_configuration(ROOT / "examples" / "place_des_arcades.mpl")
    objects, cons = [], []
    for b in range(blocks):
        ren = {o.name: f"b{b}_{o.name}" for o in base.objects}
        objects += [GeoObject(ren[o.name], o.kind) for o in base.objects]
        cons += [Constraint(c.kind, tuple(ren[a] for a in c.args)) for c in base.constraints]
        if b:
            cons.append(Constraint("parallel", (f"b{b}_H2", f"b{b - 1}_H2")))
            cons.append(Constraint("on", (f"b{b}_p5", f"b{b - 1}_H1")))
    return Configuration(3, tuple(objects), tuple(cons), (), f"city({blocks})")


def rectangle_chain(rectangles: int = 20):
    """``rectangles`` rectangles P Q R S by their diagonals (midpoint M of PR and of QS,
    |PR| = |QS|), each one's R, S the next one's P, Q, with a chain of midpoints on each: 10
    objects per rectangle, one block of three (R, S, M) per rectangle."""
    from bracketalg.geometry.config import Configuration, Constraint, GeoObject

    objects = [GeoObject("P0", "point"), GeoObject("Q0", "point")]
    cons = []
    extras = 5
    for k in range(rectangles):
        p, q, r, s, m = f"P{k}", f"Q{k}", f"P{k + 1}", f"Q{k + 1}", f"M{k}"
        objects += [GeoObject(r, "point"), GeoObject(s, "point"), GeoObject(m, "point")]
        cons += [Constraint("midpoint", (m, p, r)), Constraint("midpoint", (m, q, s)),
                 Constraint("equal_distance", (p, r, q, s))]
        chain = [p, s]
        for j in range(extras + (2 if k else 0)):  # 7 (5 in the first) hung midpoints
            e = f"E{k}_{j}"
            objects.append(GeoObject(e, "point"))
            cons.append(Constraint("midpoint", (e, chain[-1], chain[-2])))
            chain.append(e)
    return Configuration(2, tuple(objects), tuple(cons), (), f"rectangle chain({rectangles})")


def run_coupled(seed: int) -> list[dict]:
    """Each coupled example planned with blocks and proved; the rectangle chain planned."""
    from bracketalg.geometry.blocks import block_plan, plan_with_blocks
    from bracketalg.geometry.config import read_configuration
    from bracketalg.geometry.strategy import Task, decide
    from bracketalg.geometry.triangular import BlockProver

    rows = []
    for path in sorted((ROOT / "examples" / "coupled").glob("*.geo")):
        cfg = read_configuration(path)
        t0 = time.perf_counter()
        pl = plan_with_blocks(cfg, seed=seed)
        t1 = time.perf_counter()
        verdict = decide(Task.of(cfg), seed=seed)
        t2 = time.perf_counter()
        block_plan(cfg, seed=seed)  # the search with blocks alone, without the planner's
        t3 = time.perf_counter()
        prover = BlockProver(cfg, pl, seed=seed)
        assert all(prover.check(g).holds for g in cfg.goals)
        t4 = time.perf_counter()
        rows.append({"scene": path.stem, "objects": len(pl.order), "blocks": len(pl.blocks),
                     "plan_seconds": round(t1 - t0, 3), "prove_seconds": round(t2 - t1, 3),
                     "blocks_seconds": round(t3 - t2, 3), "check_seconds": round(t4 - t3, 3),
                     "status": str(verdict.status), "method": str(verdict.method)})
    cfg = rectangle_chain(20)
    t0 = time.perf_counter()
    pl = plan_with_blocks(cfg, seed=seed)
    t1 = time.perf_counter()
    block_plan(cfg, seed=seed)
    rows.append({"scene": cfg.source, "objects": len(pl.order), "blocks": len(pl.blocks),
                 "plan_seconds": round(t1 - t0, 3), "prove_seconds": None,
                 "blocks_seconds": round(time.perf_counter() - t1, 3), "check_seconds": None,
                 "status": f"{pl.free_parameters} free parameters", "method": ""})
    return rows


def run_one(blocks: int, seed: int) -> dict:
    from bracketalg.geometry.config import read_configuration
    from bracketalg.geometry.planner import plan

    if blocks == 0:
        cfg = read_configuration(ROOT / "examples" / "place_des_arcades.mpl")
    else:
        cfg = city(blocks)
    t0 = time.perf_counter()
    result = plan(cfg, seed=seed)
    seconds = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "scene": cfg.source if blocks else "place_des_arcades",
        "objects": len(cfg.objects),
        "constraints": len(cfg.constraints),
        "seconds": round(seconds, 3),
        "free_parameters": result.free_parameters,
        "backtracks": result.backtracks,
        "peak_rss_mib": round(peak, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 5000])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--coupled-only", action="store_true",
                    help="only the coupled scenes and the rectangle chain")
    args = ap.parse_args()
    if args.coupled_only:
        coupled(args.seed)
        return
    if args.one is not None:
        print(json.dumps(run_one(args.one, args.seed)))
        return
    rows = []
    for blocks in [0] + [max(1, round(n / 48)) for n in args.sizes]:
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(blocks), "--seed", str(args.seed)],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(out.stdout))
        r = rows[-1]
        print(
            f"{r['scene']:>20}: {r['objects']:>5} objects {r['constraints']:>6} constraints "
            f"{r['seconds']:>8.3f} s  free {r['free_parameters']:>5}  "
            f"backtracks {r['backtracks']:>3}  "
            f"peak {r['peak_rss_mib']:.0f} MiB",
            flush=True,
        )
    big = rows[1:]
    if len(big) >= 2:
        import math

        (a, b) = big[0], big[-1]
        slope = math.log(b["seconds"] / a["seconds"]) / math.log(b["objects"] / a["objects"])
        print(
            f"growth exponent between {a['objects']} and {b['objects']} objects: {slope:.2f} "
            "(1 = linear; n log n reads about 1.1)"
        )
    coupled(args.seed)


def coupled(seed: int) -> None:
    """Print the coupled scenes' figures (planning with blocks, proving)."""
    print("plan: plan_with_blocks (the planner's failing search, then blocks); prove: "
          "decide (its planner attempts, then the block prover); blocks: the search with "
          "blocks alone; check: the goals through the block prover on the plan")

    def sec(x):
        return f"{x:>6.3f} s" if x is not None else "   -    "

    for r in run_coupled(seed):
        print(f"{r['scene']:>22}: {r['objects']:>3} objects {r['blocks']:>2} blocks  plan "
              f"{sec(r['plan_seconds'])}  prove {sec(r['prove_seconds'])}  blocks "
              f"{sec(r['blocks_seconds'])}  check {sec(r['check_seconds'])}  {r['status']} "
              f"{r['method']}", flush=True)


if __name__ == "__main__":
    main()
