"""The executor options of every parallel command (``--executor``, ``--workers``,
``--scheduler``, ``$DASK_SCHEDULER_ADDRESS``): one parent parser, contradictions refused
before the work, and the same output on serial, processes and a Dask cluster (a
``distributed.LocalCluster`` of 2 workers started here: no external service)."""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

from bracketalg.cli import build_parser, main
from bracketalg.cli._options import ExecutorChoice, executor_choice
from bracketalg.errors import InputError
from bracketalg.geometry.verdicts import Method

distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PARALLEL = (["catalog"], ["discover"], ["bench-prove"], ["recognize", "build"], ["adjust"],
            ["scan"])


@pytest.fixture(scope="module")
def scheduler():
    """The address of a 2-worker cluster (threads of this process, reached over TCP as a
    remote scheduler would be)."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def _subparser(path: list[str]) -> argparse.ArgumentParser:
    parser = build_parser()
    for name in path:
        action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parser = action.choices[name]
    return parser


@pytest.mark.parametrize("path", PARALLEL, ids=" ".join)
def test_every_parallel_command_has_the_one_option_set(path):
    options = {s for a in _subparser(path)._actions for s in a.option_strings}
    assert {"--executor", "--workers", "--scheduler"} <= options


def _ns(executor=None, workers=None, scheduler=None):
    return argparse.Namespace(executor=executor, workers=workers, scheduler=scheduler)


@pytest.mark.parametrize(("ns", "env", "expected"), [
    (_ns(), {}, ExecutorChoice("serial", None, None)),
    (_ns(workers=1), {}, ExecutorChoice("serial", 1, None)),
    (_ns(workers=4), {}, ExecutorChoice("processes", 4, None)),
    (_ns("processes"), {}, ExecutorChoice("processes", None, None)),
    (_ns(scheduler="h:1"), {}, ExecutorChoice("dask", None, "h:1")),
    (_ns("dask", 3), {}, ExecutorChoice("dask", 3, None)),
    (_ns("dask"), {"DASK_SCHEDULER_ADDRESS": "tcp://h:8786"},
     ExecutorChoice("dask", None, "tcp://h:8786")),
    (_ns(), {"DASK_SCHEDULER_ADDRESS": "tcp://h:8786"}, ExecutorChoice("serial", None, None)),
    (_ns("dask", scheduler="a:2"), {"DASK_SCHEDULER_ADDRESS": "b:3"},
     ExecutorChoice("dask", None, "a:2")),
])
def test_executor_choice(ns, env, expected):
    assert executor_choice(ns, env) == expected


@pytest.mark.parametrize(("ns", "env"), [
    (_ns("serial", 4), {}),
    (_ns("processes", scheduler="h:1"), {}),
    (_ns(workers=2, scheduler="h:1"), {}),
    (_ns("dask"), {"DASK_SCHEDULER_ADDRESS": "nowhere"}),
    (_ns("dask", 2), {"DASK_SCHEDULER_ADDRESS": "h:1"}),
])
def test_contradictory_executor_options_are_refused(ns, env):
    with pytest.raises(InputError):
        executor_choice(ns, env)


def test_a_contradiction_is_one_line_before_the_work(tmp_path, capsys):
    out = tmp_path / "c.json"
    rc = main(["catalog", "--form", "binary", "--degree", "4", "--max-degree", "4", "-o",
               str(out), "--executor", "serial", "--workers", "3"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--workers 3" in err[0] and not out.exists()
    rc = main(["scan", str(tmp_path / "a.npz"), str(tmp_path / "b.npz"), "-o",
               str(tmp_path / "same.json")])
    assert rc == 2 and "{stem}" in capsys.readouterr().err


def _runs(make_args, scheduler):
    """The command's output on serial, processes (2) and the Dask cluster."""
    return [make_args(tag, extra) for tag, extra in (
        ("serial", ["--executor", "serial"]),
        ("processes", ["--executor", "processes", "--workers", "2"]),
        ("dask", ["--scheduler", scheduler]))]


def _drop(data, keys=("seconds",)):
    """``data`` without its timings (the only part that may differ between runs)."""
    if isinstance(data, dict):
        return {k: _drop(v, keys) for k, v in data.items() if k not in keys}
    if isinstance(data, list):
        return [_drop(v, keys) for v in data]
    return data


def test_catalog_is_the_same_on_every_executor(tmp_path, scheduler):
    def run(tag, extra):
        out = tmp_path / f"{tag}.json"
        assert main(["catalog", "--form", "binary", "--degree", "4", "--max-degree", "6",
                     "-q", "--seed", "3", "-o", str(out), *extra]) == 0
        return _drop(json.loads(out.read_text()))

    serial, *others = _runs(run, scheduler)
    assert serial["dimensions"] and all(o == serial for o in others)


def test_discover_is_the_same_on_every_executor(tmp_path, scheduler, capsys):
    def run(tag, extra):
        capsys.readouterr()
        assert main(["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "2",
                     "--json", "--seed", "4", "--quiet", *extra]) == 0
        return _drop(json.loads(capsys.readouterr().out))

    serial, *others = _runs(run, scheduler)
    assert serial["components"] and all(o == serial for o in others)


def test_bench_prove_is_the_same_on_every_executor(tmp_path, scheduler):
    f = tmp_path / "p.txt"
    f.write_text(
        "median\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c "
        "? para m n a b\nwrong\na b c = triangle a b c; m = midpoint m b c ? perp a m b c\n"
        "mid\na b = segment a b; m = midpoint m a b ? coll a m b\n")

    def run(tag, extra):
        out = tmp_path / f"{tag}.json"
        assert main(["bench-prove", str(f), "--timeout", "0", "-o", str(out), "--quiet",
                     *extra]) == 0
        return _drop(json.loads(out.read_text()),
                     ("seconds", "median_seconds", "max_seconds"))

    serial, *others = _runs(run, scheduler)
    statuses = [p["status"] for p in serial["files"][str(f)]["problems"]]
    assert statuses == ["proved", "refuted", "proved"] and all(o == serial for o in others)


def test_recognize_build_is_the_same_on_every_executor(tmp_path, scheduler, capsys):
    from bracketalg.evaluators.recognize import ShapeIndex

    u = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    root = tmp_path / "shapes"
    root.mkdir()
    for k, (a, b) in enumerate([(2, 1), (1, 0.4), (1.5, 0.7)]):
        pts = np.stack([a * np.cos(u) + b * np.cos(2 * u), np.sin(u)], 1)
        np.savetxt(root / f"s{k}.csv", pts, delimiter=",")

    def run(tag, extra):
        out = tmp_path / f"{tag}.npz"
        assert main(["recognize", "build", str(root), "-o", str(out), "--augment", "3",
                     "--seed", "2", "-q", *extra]) == 0
        return ShapeIndex.load(out)

    serial, *others = _runs(run, scheduler)
    for o in others:
        assert np.array_equal(o.features, serial.features)
        assert np.array_equal(o.sample_shape, serial.sample_shape)


def test_adjust_multistart_is_the_same_on_every_executor(tmp_path, scheduler, capsys):
    scene = tmp_path / "corner.geo"
    scene.write_text("dimension 3\npoint a b c d e\nplane F\nline l\n"
                     "on a F\non b F\non c F\non d F\non e F\non a l\non b l\n")
    obs = tmp_path / "obs.json"
    assert main(["adjust", "--simulate", str(scene), "-o", str(obs), "--cameras", "4",
                 "--seed", "1", "--noise", "0.5"]) == 0

    def run(tag, extra):
        out = tmp_path / f"{tag}.json"
        assert main(["adjust", str(scene), str(obs), "-o", str(out), "--starts", "4",
                     *extra]) == 0
        assert "best of 4 starts" in capsys.readouterr().err
        return _drop(json.loads(out.read_text()))

    serial, *others = _runs(run, scheduler)
    assert serial["max_constraint_residual"] < 1e-9 and all(o == serial for o in others)


def test_scan_of_several_files_is_the_same_on_every_executor(tmp_path, scheduler, capsys):
    box = tmp_path / "box.json"  # a small scene: two faces of a box, one edge
    box.write_text(json.dumps({
        "schema": "bracketalg.polyhedra/1",
        "grid": {"elevation": [-12, 12, 60], "azimuth": [-12, 12, 60]},
        "objects": [{"parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1], "yaw": 30}}]}]}))
    assert main(["scan", "simulate", str(box), "-o", str(tmp_path / "a.npz")]) == 0
    shutil.copy(tmp_path / "a.npz", tmp_path / "b.npz")
    scans = [str(tmp_path / "a.npz"), str(tmp_path / "b.npz")]

    def run(tag, extra):
        capsys.readouterr()
        (tmp_path / tag).mkdir()
        assert main(["scan", *scans, "--json", "-o", str(tmp_path / tag / "{stem}.json"),
                     *extra]) == 0
        data = json.loads(capsys.readouterr().out)
        for scene, name in zip(data, ("a", "b"), strict=True):  # each file written
            assert json.loads((tmp_path / tag / f"{name}.json").read_text()) == scene
        return _drop(data, ("seconds", "times"))

    serial, *others = _runs(run, scheduler)
    assert len(serial) == 2 and serial[0]["planes"] and all(o == serial for o in others)
    # the scans are the same simulation: the same scene, but for its source
    assert _drop(serial[0], ("source",)) == _drop(serial[1], ("source",))


# 1995_p1 of Newclid's large examples: several seconds, the first verdict after a second
SLOW_PROBLEM = ("slow\na b = segment a b; c = s_angle b a c 30o; h = orthocenter h a b c; "
                "m = midpoint m b c; t = eqdistance t m m h, on_line t h m "
                "? rconst a t b c 2/1; perp h a b c\n")


@pytest.mark.slow
def test_bench_prove_keeps_its_time_limit_on_daemonic_dask_workers(tmp_path):
    """``dask worker``'s default workers are daemonic (``multiprocessing`` forbids them
    children): the problem's process is forked all the same and stopped at the limit."""
    f = tmp_path / "p.txt"
    f.write_text(SLOW_PROBLEM + "mid\na b = segment a b; m = midpoint m a b ? coll a m b\n")
    out = tmp_path / "r.json"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            assert all(client.run(lambda: __import__("multiprocessing").current_process()
                                  .daemon).values())
        t = time.perf_counter()
        assert main(["bench-prove", str(f), "--scheduler", cluster.scheduler_address,
                     "--timeout", "0.5", "--quiet", "-o", str(out)]) == 0
        wall = time.perf_counter() - t
    slow, mid = json.loads(out.read_text())["files"][str(f)]["problems"]
    assert mid["status"] == "proved"
    # no certified proof within the limit (it takes seconds): a timeout, or the
    # probabilistic verdict with the exact reduction cut off
    assert slow["status"] == "timeout" or not Method(slow["method"]).certified
    assert wall < 10  # the slow problem alone takes longer unlimited
