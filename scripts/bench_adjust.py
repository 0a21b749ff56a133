"""Benchmark of ``bracketalg adjust`` on the arcades scene (issue 18).

For each seed: a random realization of examples/place_des_arcades.mpl (RMS radius 10), 8
cameras around it, and three data sets: (a) images with 1 px noise and initial poses
perturbed by 0.5 degrees / 1 %; (b) 3D points only, noise 1 % of the radius; (c) as (a) with
10 % wrong matches, adjusted with the Huber loss.  Methods: free, penalty, penalty with the
discovered consequences (degree 1, discovered once), parameterization.  Figures: RMS 3D error
of the points after the best similarity to the truth (per method: mean, median, the ratio
free / method of the means), the largest constraint residual, wall time (mean, max), CPU
time of the process (mean: less sensitive than the wall time to a loaded machine),
iterations, and runs that did not converge.  BLAS runs on one thread (set before numpy is
imported), so the times are one core's.

    python scripts/bench_adjust.py [--seeds 20] [-o results.json]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from bracketalg.adjust.cameras import align_similarity  # noqa: E402
from bracketalg.adjust.output import max_constraint_residual  # noqa: E402
from bracketalg.adjust.simulate import simulate  # noqa: E402
from bracketalg.adjust.solve import (  # noqa: E402
    Loss,
    Method,
    Status,
    adjust,
    consequence_relations,
)
from bracketalg.fileio import atomic_write_json  # noqa: E402
from bracketalg.geometry.config import read_configuration  # noqa: E402
from bracketalg.geometry.planner import plan  # noqa: E402

SCENE = Path(__file__).resolve().parents[1] / "examples" / "place_des_arcades.mpl"
METHODS = [("free", Method.FREE, False), ("penalty", Method.PENALTY, False),
           ("penalty+consequences", Method.PENALTY, True),
           ("parameterization", Method.PARAMETERIZATION, False)]


def error_3d(result, truth) -> float:
    names = sorted(truth.points)
    A = np.array([result.points[n] for n in names])
    B = np.array([truth.points[n] for n in names])
    s, Q, b = align_similarity(A, B)
    return float(np.sqrt(((s * A @ Q.T + b - B) ** 2).sum(axis=1).mean()))


def run_case(config, the_plan, rels, seeds, data: dict, loss: Loss, extra=()) -> dict:
    methods = [(name, method, cons, loss) for name, method, cons in METHODS] + list(extra)
    rows = {name: [] for name, _, _, _ in methods}
    for seed in seeds:
        obs, truth = simulate(config, seed=seed, scene_plan=the_plan, **data)
        for name, method, cons, how in methods:
            t0, c0 = time.perf_counter(), time.process_time()
            res = adjust(config, obs, method, how, consequences=rels if cons else False,
                         scene_plan=the_plan, seed=seed)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            rows[name].append({
                "seed": seed, "error": error_3d(res, truth), "seconds": dt, "cpu": cpu,
                "iterations": res.iterations, "converged": res.status is Status.CONVERGED,
                "constraint": max_constraint_residual(config, res),
            })
        print(f"  seed {seed}: " + "  ".join(f"{n} {rows[n][-1]['error']:.4f}"
                                            for n in rows), file=sys.stderr)
    return rows


def table(title: str, rows: dict) -> str:
    free = np.mean([r["error"] for r in rows["free"]])
    out = [f"\n{title}",
           f"{'method':<22}{'mean err':>10}{'median':>10}{'free/x':>8}{'max constr':>12}"
           f"{'mean s':>8}{'max s':>8}{'cpu s':>7}{'iters':>7}{'iters max':>10}{'unconv':>7}"]
    for name, rs in rows.items():
        e = np.array([r["error"] for r in rs])
        t = np.array([r["seconds"] for r in rs])
        cpu = np.array([r["cpu"] for r in rs])
        it = np.array([r["iterations"] for r in rs])
        out.append(f"{name:<22}{e.mean():>10.4f}{np.median(e):>10.4f}{free / e.mean():>8.2f}"
                   f"{max(r['constraint'] for r in rs):>12.2e}{t.mean():>8.3f}{t.max():>8.3f}"
                   f"{cpu.mean():>7.3f}"
                   f"{it.mean():>7.1f}{it.max():>10d}"
                   f"{sum(not r['converged'] for r in rs):>7d}")
    return "\n".join(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("-o", "--output", help="write every run as JSON")
    args = ap.parse_args()
    config = read_configuration(SCENE)
    the_plan = plan(config, seed=0)
    t0 = time.perf_counter()
    rels = consequence_relations(config, 1)
    t_disc = time.perf_counter() - t0
    print(f"arcades: {len(the_plan.order)} objects, {the_plan.free_parameters} parameters; "
          f"{len(rels)} consequences of degree 1 discovered once in {t_disc:.1f} s")
    seeds = range(args.seeds)
    cases = {
        "images: 8 cameras, 1 px, poses 0.5 deg / 1 %":
            (dict(cameras=8, noise=1.0), Loss.LINEAR, ()),
        "3D points only, noise 1 % of the radius":
            (dict(images=False, points3d_noise=0.01), Loss.LINEAR, ()),
        "images with 10 % wrong matches, Huber loss":
            (dict(cameras=8, noise=1.0, outliers=0.1), Loss.HUBER,
             [("parameterization, no loss", Method.PARAMETERIZATION, False, Loss.LINEAR)]),
    }
    results = {}
    for title, (data, loss, extra) in cases.items():
        print(f"{title} ...", file=sys.stderr)
        results[title] = run_case(config, the_plan, rels, seeds, data, loss, extra)
        print(table(f"{title} ({args.seeds} seeds; errors in scene units, radius 10)",
                    results[title]), flush=True)
    if args.output:
        atomic_write_json(args.output, results)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
