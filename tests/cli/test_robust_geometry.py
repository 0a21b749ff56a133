"""Issue 16 through the CLI, geometry family (prove, order, reductor, discover, bench-prove):
exit codes and the first line of stderr, in a subprocess where the process matters."""

from __future__ import annotations

import json
import time

import pytest

from bracketalg.cli import main
from bracketalg.errors import ServiceError
from bracketalg.parallel import make_executor
from tests._robust import EXAMPLES, PNG, first_line, run_cli

MEDIANS = str(EXAMPLES / "triangle_medians.geo")
# two parallel planes through one point coincide: no non-degenerate realization exists
UNREALIZABLE = "dimension 3\npoint P Q R\nplane H K\nparallel H K\non P H\non P K\n"
AG = ("median\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c ? para m n a b\n"
      "wrong\na b c = triangle a b c; m = midpoint m b c ? perp a m b c\n")


def test_no_verdict_without_evidence_subprocess(capsys):
    rc, out, err = run_cli("prove", MEDIANS, "collinear A B A1", "--trials", "0",
                           "--probabilistic")
    assert rc == 2 and out == ""
    assert first_line(err) == ("bracketalg prove: error: argument --trials: must be at least 1, "
                               "got 0")
    assert main(["prove", MEDIANS, "collinear A B A1", "--trials", "-1", "--probabilistic"]) == 2
    assert "must be at least 1, got -1" in capsys.readouterr().err


def test_an_unrealizable_configuration_is_exit_3_not_a_refutation(tmp_path):
    f = tmp_path / "planes.geo"
    f.write_text(UNREALIZABLE + "prove collinear P Q R\n")
    rc, out, err = run_cli("prove", str(f))
    assert rc == 3 and out == ""
    assert first_line(err).startswith(f"bracketalg prove: no answer: {f}: no constructive "
                                      "order: K cannot be built one at a time")
    assert "Traceback" not in err


def test_a_false_goal_is_still_exit_1(capsys):
    assert main(["prove", MEDIANS, "collinear A B A1"]) == 1
    assert "FALSE" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["order", MEDIANS, "--dot", "{tmp}"],
    ["order", MEDIANS, "--png", "{tmp}/missing/g.png"],
    ["discover", MEDIANS, "--degree", "1", "--output", "{tmp}"],
    ["bench-prove", "{tmp}/p.txt", "-o", "{tmp}/new/report.json"],
], ids=["dot-folder", "png-missing-parent", "discover-folder", "bench-missing-parent"])
def test_output_paths_are_refused_before_the_work(tmp_path, capsys, argv):
    (tmp_path / "p.txt").write_text(AG)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    start = time.perf_counter()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "error: argument" in first_line(err) and time.perf_counter() - start < 1.0
    assert not (tmp_path / "new").exists()  # bench-prove -o does not create folders silently


def test_non_utf8_configurations_are_located_errors_in_every_command(tmp_path, capsys):
    geo = tmp_path / "accent.geo"
    geo.write_bytes(b"dimension 2\npoint A B C # caf\xe9\nprove collinear A B C\n")
    png = tmp_path / "image.mpl"
    png.write_bytes(PNG)
    rc, _, err = run_cli("order", str(geo))
    assert rc == 2 and "Traceback" not in err
    assert first_line(err) == (f"bracketalg order: error: {geo}:2:18: not UTF-8 text (byte "
                               "0xe9); save the file as UTF-8")
    for command in (["order"], ["reductor"], ["prove"], ["discover", "--degree", "1"]):
        for f, where in ((geo, ":2:18:"), (png, ":1:1:")):
            assert main([command[0], str(f), *command[1:]]) == 2
            assert first_line(capsys.readouterr().err).startswith(
                f"bracketalg {command[0]}: error: {f}{where}")


def test_non_utf8_and_empty_problem_files(tmp_path):
    bad = tmp_path / "p.txt"
    bad.write_bytes(AG.replace("median", "m\xe9diane").encode("latin-1"))
    empty = tmp_path / "e.txt"
    empty.write_text("# no problems\n")
    for argv in (["bench-prove", str(bad)], ["prove", "--format", "alphageometry", str(bad)]):
        rc, _, err = run_cli(*argv)
        assert rc == 2 and f"{bad}:1:2: not UTF-8 text" in first_line(err)
    assert main(["bench-prove", str(empty)]) == 2


def test_discover_resume_reuses_a_finished_result(tmp_path, capsys):
    out = tmp_path / "d.json"
    argv = ["discover", MEDIANS, "--degree", "2", "--output", str(out), "--quiet"]
    assert main(argv + ["--resume"]) == 0
    first = capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["complete"] is True and data["request"]["degree"] == 2
    assert main(argv + ["--resume"]) == 0
    again = capsys.readouterr()
    assert "not recomputed" in again.err
    # the reused report is the computed one, line for line (the header holds the seconds)
    assert again.out.splitlines()[1:] == first.splitlines()[1:]
    assert sum(len(c["relations"]) for c in data["components"]) > 0
    assert main(argv + ["--resume", "--seed", "5"]) == 2
    assert "another request" in capsys.readouterr().err
    assert main(["discover", MEDIANS, "--degree", "1", "--resume"]) == 2


def test_bench_prove_resume_keeps_the_finished_problems(tmp_path, capsys, monkeypatch):
    import bracketalg.cli.bench_prove as bench

    f = tmp_path / "p.txt"
    f.write_text(AG)
    out = tmp_path / "r.json"
    assert main(["bench-prove", str(f), "--timeout", "0", "-o", str(out), "--quiet"]) == 0
    full = json.loads(out.read_text())
    partial = json.loads(out.read_text())
    entry = partial["files"][str(f)]
    entry["problems"], entry["complete"] = entry["problems"][:1], False
    out.write_text(json.dumps(partial))
    proved = []
    real = bench.bench_problems
    monkeypatch.setattr(bench, "bench_problems",
                        lambda problems, **kw: proved.extend(p.name for p in problems)
                        or real(problems, **kw))
    assert main(["bench-prove", str(f), "--timeout", "0", "-o", str(out), "--resume"]) == 0
    assert proved == ["wrong"]  # only the unfinished problem is proved again
    assert "1 problems kept" in capsys.readouterr().err
    resumed = json.loads(out.read_text())["files"][str(f)]
    assert [p["status"] for p in resumed["problems"]] == [
        p["status"] for p in full["files"][str(f)]["problems"]]
    assert resumed["complete"] is True and resumed["summary"]["problems"] == 2
    assert main(["bench-prove", str(f), "-o", str(out), "--resume", "--seed", "1"]) == 2


def test_an_unreachable_scheduler_is_a_service_error_within_the_timeout():
    pytest.importorskip("distributed")
    start = time.perf_counter()
    with pytest.raises(ServiceError, match="tcp://127.0.0.1:9 within 1 s"):
        with make_executor("dask", scheduler="tcp://127.0.0.1:9", connect_timeout=1.0):
            pass
    assert time.perf_counter() - start < 10


@pytest.mark.slow
def test_an_unreachable_scheduler_through_the_cli():
    pytest.importorskip("distributed")
    rc, _, err = run_cli("discover", MEDIANS, "--degree", "1", "--scheduler",
                         "tcp://127.0.0.1:9")
    assert rc == 2 and first_line(err).startswith(
        "bracketalg discover: error: cannot reach the Dask scheduler at tcp://127.0.0.1:9")


def test_progress_lines_are_whole_lines_off_a_terminal(capsys):
    assert main(["discover", MEDIANS, "--degree", "2"]) == 0
    err = capsys.readouterr().err  # capsys' stderr is not a terminal
    assert "\r" not in err
    assert err.splitlines()[-1].startswith("discover: 161/161 components")
    assert main(["discover", MEDIANS, "--degree", "2", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_order_png_lays_the_arcades_out_by_rank_with_a_legend(monkeypatch):
    import numpy as np
    from matplotlib.collections import PathCollection

    from bracketalg.geometry import plots
    from bracketalg.geometry.config import read_configuration
    from bracketalg.geometry.planner import plan

    figures = []
    monkeypatch.setattr(plots, "save_png", lambda plt, fig, path, **kw: figures.append(fig))
    result = plan(read_configuration(EXAMPLES / "place_des_arcades.mpl"))
    plots.plot_dependence_graph(result, "unused.png")
    fig = figures[0]
    ax = fig.axes[0]
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    kinds = {o.kind for o in result.objects.values()}
    assert kinds <= set(legend) and any("degrees of freedom" in t for t in legend)
    assert ax.get_xlabel() == "construction rank"
    fig.canvas.draw()
    centres = np.vstack([ax.transData.transform(c.get_offsets()) for c in ax.collections
                         if isinstance(c, PathCollection)])
    assert len(centres) == len(result.objects)
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) + np.eye(len(centres)) * 1e9
    diameter = np.sqrt(520) * fig.dpi / 72  # node_size is an area in points^2
    assert gaps.min() >= diameter  # no two nodes overlap
    ranks = plots.construction_ranks(result)
    assert all(ranks[a] < ranks[b] for a, b in result.graph().edges)  # edges go rightwards


def test_alphageometry_exit_1_only_for_a_refutation(tmp_path, capsys):
    unsupported = tmp_path / "u.txt"
    unsupported.write_text("u\na b c = triangle a b c; d = frobnicate d a b ? para a b c d\n")
    refuted = tmp_path / "w.txt"
    refuted.write_text(AG.split("\n", 2)[2])  # the second problem: the median is no altitude
    assert main(["prove", "--format", "alphageometry", str(unsupported)]) == 3
    assert "unsupported: frobnicate" in capsys.readouterr().out
    assert main(["prove", "--format", "alphageometry", str(refuted)]) == 1
