"""Benchmark of the executors (issue 25): every parallel command on serial, a local pool of 2
processes and a Dask LocalCluster of 2 worker processes.

For each command: seconds, speed-up over serial, the tasks it made, the share of the workers'
time that was overhead (the tasks times the per-task overhead measured on no-op tasks of the
same executor, over workers x seconds), the parallel share of the serial run (the seconds
computed in the process pool's tasks over the serial run's wall seconds, and the speed-up on the
workers that it allows, Amdahl's bound), the CPU seconds of the pool's tasks over those of the
serial run's (``cpu``: above 1 when the same jobs cost more two at a time) and whether the
three outputs are identical (timings left out; the script exits 1 when one is not).  The
Dask workers are separate processes reached
over TCP, as on a real cluster (started once, warmed on a small job first, as are the other
executors); the cluster's start-up is reported apart.  An ideally parallel peer (equal CPU-bound
jobs) is measured at the start and at the end: the speed-up the machine allowed during the run.

    python scripts/bench_parallel.py              # full: catalog septic through 18, discover
                                                  # arcades degree 2 on 10 of its points,
                                                  # bench-prove on two public problem files
                                                  # (each 30-60 s serial), sized for ~7 minutes on a
                                                  # quiet 2-core machine
    python scripts/bench_parallel.py --quick      # short jobs, ~3 minutes
    python scripts/bench_parallel.py --only catalog,scan [--workers 2]

Target (issue 25): >= 1.7x on 2 workers for the jobs over 30 s.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bracketalg.cli import main
from bracketalg.invariants.exact_kernel import exact_nullspace
from bracketalg.invariants.generate import clear_kernel_cache
from bracketalg.parallel import MapStats, make_executor, map_unordered, recording

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PROBLEMS = ROOT.parent / "shared" / "benchmarks" / "alphageometry-dsl"
TIMINGS = ("seconds", "median_seconds", "max_seconds", "times", "note")
# the notes of bench-prove's results that say the clock decided (the hard and the soft limit)
LIMITED = ("stopped at", "cut off by the time limit")


def _noop(x: int) -> int:
    return x


def _warm_kernel(_x: int) -> int:
    """The exact kernel's numba code compiled (or loaded from its cache) in this process."""
    return exact_nullspace(1, 2, np.array([0, 0]), np.array([0, 1]), np.array([1, 1])).ncols()


def _spin(n: int) -> int:
    """Pure-Python work with no input or output to speak of: an ideally parallel job."""
    total = 0
    for k in range(n):
        total += k * k % 7
    return total


def ceiling(executors: dict) -> dict[str, float]:
    """Seconds of 32 equal CPU-bound jobs (~0.1 s each) on each executor: the speed-up the
    machine allows now (the peer of the commands' speed-ups, measured in the same run)."""
    out = {}
    for kind, ex in executors.items():
        t = time.perf_counter()
        for _ in map_unordered(_spin, [1_000_000] * 32, ex):
            pass
        out[kind] = time.perf_counter() - t
    return out


@dataclass
class Job:
    """A command: its arguments (``{out}``: a file or folder in the run's own folder), a
    small warm-up version, and how to read its output for the comparison."""

    name: str
    argv: list[str]
    warm: list[str]
    read: Callable[[Path], object]
    same: Callable[[list], tuple[bool, str]] | None = None


def _all_equal(outputs: list) -> tuple[bool, str]:
    return all(o == outputs[0] for o in outputs), ""


def _same_reports(outputs: list) -> tuple[bool, str]:
    """bench-prove reports: equal on every problem that no run stopped at its time limit
    (a problem near the limit may finish in one run and not in another, or have its exact
    reduction cut off by the soft limit at 80 %: that is the clock, not the executor)."""
    def problems(report):
        return {(f, p["name"]): p for f, e in report["files"].items() for p in e["problems"]}

    runs = [problems(o) for o in outputs]
    limited = {k for run in runs for k, p in run.items()
               if p["status"] == "timeout" or any(m in json.dumps(p) for m in LIMITED)}
    differ = sorted(k[1] for k in runs[0] if k not in limited and any(
        k not in r or drop(r[k]) != drop(runs[0][k]) for r in runs))
    same = all(set(r) == set(runs[0]) for r in runs) and not differ
    note = f" ({len(limited)} of {len(runs[0])} problems at the time limit left out)"
    return same, note + (f"; differ: {', '.join(differ)}" if differ else "")


def drop(data):
    """``data`` without its timings (and the notes that quote them)."""
    if isinstance(data, dict):
        return {k: drop(v) for k, v in data.items() if k not in TIMINGS}
    if isinstance(data, list):
        return [drop(v) for v in data]
    return data


def _json_without_timings(path: Path):
    if path.is_dir():
        return {p.name: drop(json.loads(p.read_text())) for p in sorted(path.glob("*.json"))}
    return drop(json.loads(path.read_text()))


def _index_arrays(path: Path):
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k].tobytes() for k in ("features", "sample_shape") if k in data}


def _problems(tmp: Path, quick: bool) -> list[str]:
    files = [PROBLEMS / "ag_examples.txt", PROBLEMS / "newclid_examples.txt"]  # 78 problems
    if not all(p.exists() for p in files):
        sys.exit(f"the public problem files are not in {PROBLEMS}")
    if not quick:
        return [str(p) for p in files]
    lines = (PROBLEMS / "newclid_examples.txt").read_text().splitlines()[:24]  # 12 problems
    subset = tmp / "problems12.txt"
    subset.write_text("\n".join(lines) + "\n")
    return [str(subset)]


def _scans(tmp: Path, quick: bool) -> list[str]:
    first = tmp / "scan0.npz"
    with contextlib.redirect_stdout(io.StringIO()):
        main(["scan", "simulate", str(EXAMPLES / "scans" / "blocks.json"), "-o", str(first)])
    paths = [str(first)]
    for k in range(1, 4 if quick else 6):  # a survey of identical scans: equal jobs
        shutil.copy(first, tmp / f"scan{k}.npz")
        paths.append(str(tmp / f"scan{k}.npz"))
    return paths


def _warm_inputs(tmp: Path) -> None:
    """Small inputs of the warm-up runs: a problem, a corner scene's observations, a box."""
    (tmp / "warm.txt").write_text("mid\na b = segment a b; m = midpoint m a b ? coll a m b\n")
    (tmp / "corner.geo").write_text("dimension 3\npoint a b c d e\nplane F\non a F\non b F\n"
                                    "on c F\non d F\non e F\n")
    (tmp / "box.json").write_text(json.dumps({
        "schema": "bracketalg.polyhedra/1",
        "grid": {"elevation": [-12, 12, 60], "azimuth": [-12, 12, 60]},
        "objects": [{"parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1], "yaw": 30}}]}]}))
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        main(["adjust", "--simulate", str(tmp / "corner.geo"), "-o", str(tmp / "corner.json"),
              "--cameras", "4"])
        main(["scan", "simulate", str(tmp / "box.json"), "-o", str(tmp / "box0.npz")])
    shutil.copy(tmp / "box0.npz", tmp / "box1.npz")


def jobs(tmp: Path, quick: bool) -> list[Job]:
    _warm_inputs(tmp)
    arcades = str(EXAMPLES / "place_des_arcades.mpl")
    septic = ["--form", "binary", "--degree", "7", "--max-degree", "14" if quick else "18"]
    # degree 2 on the points p1..p10 (planes H1, H2, parts of H3, H4, H5): 6,975 components
    points = ",".join(f"p{k}" for k in range(1, 11))
    return [
        Job("catalog", ["catalog", *septic, "-q", "-o", "{out}"],
            ["catalog", "--form", "binary", "--degree", "4", "--max-degree", "6", "-q"],
            _json_without_timings),
        Job("discover", ["discover", arcades, "--quiet", "--output", "{out}",
                         *(["--degree", "1"] if quick else ["--degree", "2", "--points",
                                                             points])],
            ["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "1", "--quiet"],
            _json_without_timings),
        Job("bench-prove", ["bench-prove", *_problems(tmp, quick), "--timeout",
                            "60" if quick else "4", "--quiet", "-o", "{out}"],
            ["bench-prove", str(tmp / "warm.txt"), "--timeout", "0", "--quiet"],
            lambda p: json.loads(p.read_text()), _same_reports),
        Job("recognize build", ["recognize", "build", str(EXAMPLES / "shapes"), "-o",
                                "{out}.npz", "--augment", "60" if quick else "120", "-q"],
            ["recognize", "build", str(EXAMPLES / "shapes"), "-o", str(tmp / "warm.npz"),
             "--augment", "0", "-q"],
            lambda p: _index_arrays(Path(f"{p}.npz"))),
        Job("adjust", ["adjust", arcades, str(EXAMPLES / "place_des_arcades.obs.json"),
                       "--starts", "2" if quick else "4", "-o", "{out}"],
            ["adjust", str(tmp / "corner.geo"), str(tmp / "corner.json"), "--starts", "2"],
            _json_without_timings),
        Job("scan", ["scan", *_scans(tmp, quick), "-o", "{out}/{stem}.json"],
            ["scan", str(tmp / "box0.npz"), str(tmp / "box1.npz")],
            _json_without_timings),
    ]


def run(job: Job, extra: list[str], folder: Path) -> tuple[float, list[MapStats], object]:
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "out"
    if job.name == "scan":
        out.mkdir(exist_ok=True)
    argv = [a.replace("{out}", str(out)) for a in job.argv] + extra
    clear_kernel_cache()  # each run computes its own exact kernels (no cache across runs)
    with recording() as runs, contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        t = time.perf_counter()
        rc = main(argv)
        seconds = time.perf_counter() - t
    if rc != 0:
        raise SystemExit(f"{job.name}: exit status {rc} with {' '.join(argv)}")
    return seconds, runs, job.read(out)


def _peer_row(name: str, peer: dict[str, float]) -> None:
    print(f"{name:16} {peer['serial']:9.2f} {peer['processes']:8.2f} "
          f"{peer['serial'] / peer['processes']:5.2f} {peer['dask']:8.2f} "
          f"{peer['serial'] / peer['dask']:5.2f}", flush=True)


def task_overhead(executor) -> float:
    """Seconds per task of no-op tasks, one item each (round trip, scheduling, pickling)."""
    n = 400
    stats = MapStats()
    for _ in map_unordered(_noop, range(n), executor, batch_size=1, stats=stats):
        pass
    return stats.wall * stats.workers / n


def dask_submit_all(client) -> float:
    """Seconds per task of the same no-op tasks submitted all at once (no window, no
    client round trip between them): the scheduler's and the workers' own cost per task."""
    from distributed import as_completed

    n = 400
    t = time.perf_counter()
    for _ in as_completed([client.submit(_noop, i, pure=False) for i in range(n)]):
        pass
    return (time.perf_counter() - t) * len(client.nthreads()) / n


def main_(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short jobs (a loaded machine)")
    ap.add_argument("--only", help="comma-separated commands (e.g. catalog,scan)")
    ap.add_argument("--workers", type=int, default=2, help="processes / Dask workers (2)")
    args = ap.parse_args(argv)
    only = None if not args.only else {s.strip() for s in args.only.split(",")}
    print(f"load average at the start: {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"({os.cpu_count()} CPUs); mode: {'quick' if args.quick else 'full'}")
    failed = False
    with tempfile.TemporaryDirectory(prefix="bench-parallel-") as tmpdir:
        tmp = Path(tmpdir)
        todo = [j for j in jobs(tmp, args.quick) if only is None or j.name in only]
        t = time.perf_counter()
        n = args.workers
        with make_executor("dask", n) as client, make_executor("processes", n) as pool:
            start = time.perf_counter() - t
            address = client.scheduler.address
            for ex in (None, pool, client):  # JIT everywhere before any timing
                for _ in map_unordered(_warm_kernel, range(2 * n), ex, batch_size=1):
                    pass
            overhead = {"processes": task_overhead(pool), "dask": task_overhead(client)}
            print(f"Dask LocalCluster of {n} worker processes at {address}: started in "
                  f"{start:.1f} s; per-task overhead (no-op tasks): processes "
                  f"{overhead['processes'] * 1e3:.2f} ms, dask {overhead['dask'] * 1e3:.2f} ms "
                  f"({dask_submit_all(client) * 1e3:.2f} ms with all submitted at once)")
            kinds = {"serial": ["--executor", "serial"],
                     "processes": ["--executor", "processes", "--workers", str(n)],
                     "dask": ["--scheduler", address]}
            head = (f"{'command':16} {'serial s':>9} {'proc s':>8} {'x':>5} {'dask s':>8} "
                    f"{'x':>5} {'tasks':>6} {'ovh proc':>8} {'ovh dask':>8} {'par.':>5} "
                    f"{'bound':>5} {'cpu':>5}  identical")
            print(head)
            print("-" * len(head))
            executors = {"serial": None, "processes": pool, "dask": client}
            _peer_row("(ideal peer)", ceiling(executors))
            for job in todo:
                with contextlib.redirect_stdout(io.StringIO()), \
                        contextlib.redirect_stderr(io.StringIO()):
                    for kind in ("serial", "dask"):  # imports, JIT, caches: warm everywhere
                        main(job.warm + kinds[kind])
                res = {kind: run(job, extra, tmp / job.name.replace(" ", "-") / kind)
                       for kind, extra in kinds.items()}
                same, note = (job.same or _all_equal)([r[2] for r in res.values()])
                failed |= not same
                base = res["serial"][0]
                tasks = sum(s.batches for s in res["dask"][1])
                share = {k: tasks * overhead[k] / (n * res[k][0]) for k in overhead}
                # the compute of the pool's tasks (a serial run may bypass the maps)
                par = min(1.0, sum(s.compute for s in res["processes"][1]) / base)
                bound = 1 / (1 - par + par / n)  # Amdahl: the serial rest stays serial
                # the CPU seconds of the pool's tasks over the serial run's (same jobs): above
                # 1 when the tasks cost more two at a time (memory, caches), not the load
                cpu = (sum(s.cpu for s in res["processes"][1])
                       / max(1e-9, sum(s.cpu for s in res["serial"][1])))
                print(f"{job.name:16} {base:9.2f} {res['processes'][0]:8.2f} "
                      f"{base / res['processes'][0]:5.2f} {res['dask'][0]:8.2f} "
                      f"{base / res['dask'][0]:5.2f} {tasks:6d} {share['processes']:8.2%} "
                      f"{share['dask']:8.2%} {par:5.0%} {bound:5.2f} {cpu:5.2f}  "
                      f"{'yes' if same else 'NO'}{note}", flush=True)
            _peer_row("(ideal, at end)", ceiling(executors))
    print(f"load average at the end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main_())
