"""Issue 16 through the CLI, shapes family (fit, pose, recognize): readers of any bytes,
bounded work, honest output, pictures."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bracketalg.cli import main
from bracketalg.datasets import shipped_shape, write_points
from bracketalg.evaluators import plots
from bracketalg.evaluators.fitting import fit_implicit
from bracketalg.evaluators.recognize import ShapeIndex
from tests._robust import EXAMPLES, PNG, first_line, run_cli

HORSE = str(EXAMPLES / "shapes" / "horse.csv")
GLYPH = str(EXAMPLES / "shapes" / "glyph_A.csv")


@pytest.fixture(scope="module")
def index(tmp_path_factory):
    shapes = [("A", shipped_shape("glyph_A")), ("B", shipped_shape("glyph_B"))]
    return ShapeIndex.build(shapes, augment=2, seed=0).save(
        tmp_path_factory.mktemp("ix") / "ix.npz")


@pytest.fixture
def cube(tmp_path):
    f = tmp_path / "cube.csv"
    write_points(f, np.random.default_rng(0).standard_normal((40, 3)))
    return f


def test_a_png_renamed_csv_is_a_located_error_subprocess(tmp_path):
    f = tmp_path / "shape.csv"
    f.write_bytes(PNG)
    rc, out, err = run_cli("fit", str(f))
    assert rc == 2 and out == ""
    assert first_line(err) == (f"bracketalg fit: error: {f}:1:1: not UTF-8 text (byte 0x89); "
                               "save the file as UTF-8")


def test_bad_bytes_in_every_shape_command(tmp_path, index, capsys):
    bad = tmp_path / "latin.csv"
    bad.write_bytes(b"x,y\n0,0\n1,0 # \xe9\n")
    for argv in (["fit", str(bad)], ["pose", str(bad), GLYPH], ["pose", GLYPH, str(bad)],
                 ["recognize", "query", str(index), str(bad)]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"{bad}:3:7: not UTF-8 text" in first_line(err), argv


def test_absurd_degrees_are_refused_by_a_count_not_an_enumeration(capsys):
    assert main(["fit", HORSE, "--degree", "1000"]) == 2
    # oracle: C(1000 + 2, 2) coefficients of a degree-1000 curve
    assert first_line(capsys.readouterr().err) == (
        f"bracketalg fit: error: {HORSE}: a degree-1000 curve has 501501 coefficients and "
        "needs at least 501501 distinct points; got 400")
    with pytest.raises(Exception, match="500000001500000001 coefficients"):
        fit_implicit(shipped_shape("horse"), 10**9)
    assert main(["pose", HORSE, GLYPH, "--degree", "1000"]) == 2
    assert first_line(capsys.readouterr().err).startswith("bracketalg pose: error: model: ")


def test_pose_says_model_or_data(tmp_path, cube, capsys):
    # pose takes 2D contours or 3D point sets, but both of one dimension
    assert main(["pose", str(cube), GLYPH]) == 2
    assert first_line(capsys.readouterr().err).startswith(
        f"bracketalg pose: error: model {cube} has 3 coordinates per point and data {GLYPH} 2")
    assert main(["pose", GLYPH, str(cube)]) == 2
    assert first_line(capsys.readouterr().err).startswith(
        f"bracketalg pose: error: model {GLYPH} has 2 coordinates per point and data {cube} 3")
    repeated = tmp_path / "rep.csv"
    pts = shipped_shape("glyph_A")
    write_points(repeated, np.vstack([pts[:5], pts[4:5], pts[5:]]))
    assert main(["pose", GLYPH, str(repeated)]) == 2
    # 1-based point numbers in file order: points 5 and 6 of the file are equal
    assert "data: points 5 and 6 (counting from 1, in file order) coincide" in \
        capsys.readouterr().err


def test_recognize_takes_2d_contours_only(tmp_path, index, cube, capsys):
    assert main(["recognize", "query", str(index), str(cube)]) == 2
    assert f"{cube}: 2D contours only" in first_line(capsys.readouterr().err)
    folder = tmp_path / "shapes"
    folder.mkdir()
    write_points(folder / "A.csv", shipped_shape("glyph_A"))
    crossing = folder / "X.csv"
    crossing.write_text("x,y\n0,0\n1,1\n1,0\n0,1\n0.5,-1\n-1,0.3\n2,2\n")
    assert main(["recognize", "build", str(folder), "-o", str(tmp_path / "i.npz"), "-q"]) == 2
    assert f"{crossing}: " in first_line(capsys.readouterr().err)  # names the CSV of the folder


def test_an_index_that_is_not_npz_is_refused_without_pickle_advice(tmp_path, capsys):
    f = tmp_path / "index.npz"
    f.write_text("hello\n")
    assert main(["recognize", "query", str(f), GLYPH]) == 2
    err = capsys.readouterr().err
    assert first_line(err).startswith(f"bracketalg recognize: error: {f}: not a shape index")
    assert "allow_pickle" not in err


def test_fit_json_stays_json_with_a_png_note(cube, tmp_path, capsys):
    assert main(["fit", str(cube), "--degree", "2", "--json", "--png",
                 str(tmp_path / "f.png")]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["degree"] == 2  # stdout is pure JSON
    assert "--png plots 2D curves only" in captured.err
    assert not (tmp_path / "f.png").exists()


def test_output_paths_are_checked_first(tmp_path, index, capsys):
    for argv in (["fit", GLYPH, "--png", str(tmp_path / "no" / "f.png")],
                 ["fit", GLYPH, "--output", str(tmp_path)],
                 ["recognize", "build", str(tmp_path), "-o", str(tmp_path / "no" / "i.npz")],
                 ["recognize", "plot", str(index), "-o", str(tmp_path)]):
        assert main(argv) == 2
        assert "error: argument" in first_line(capsys.readouterr().err)


def _capture(monkeypatch):
    figures = []
    monkeypatch.setattr(plots, "save_png", lambda plt, fig, path, **kw: figures.append(fig))
    return figures


def test_fit_plot_has_a_title_and_axis_labels(monkeypatch):
    figures = _capture(monkeypatch)
    pts = shipped_shape("glyph_A")
    plots.plot_fit(fit_implicit(pts, 4), pts, "unused.png")
    ax = figures[0].axes[0]
    assert ax.get_title() == f"degree-4 implicit fit of {len(pts)} points"
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x", "y")


def test_registration_title_does_not_overlap_the_panel_titles(monkeypatch, index):
    figures = _capture(monkeypatch)
    idx = ShapeIndex.load(index)
    pts = shipped_shape("glyph_B")
    decision = idx.classify(pts, shortlist=2)
    plots.plot_registration(idx, pts, decision, "unused.png")
    fig = figures[0]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    top = fig._suptitle.get_window_extent(renderer)
    for ax in fig.axes:
        panel = ax.title.get_window_extent(renderer)
        assert panel.y1 <= top.y0, "a panel title runs into the figure title"


def test_a_fit_system_beyond_the_entry_limit_is_refused_with_its_size(capsys):
    assert main(["fit", HORSE, "--degree", "20", "--max-entries", "100000"]) == 2
    n = 3 * 400 * 231  # oracle: 3 level sets x 400 points x C(22, 2) coefficients
    assert first_line(capsys.readouterr().err) == (
        f"bracketalg fit: error: a degree-20 fit of 400 points solves a system of {n:,} entries "
        f"(2 MB), beyond the limit of 100,000; to force it: --max-entries {n}")
    assert main(["fit", HORSE, "--degree", "20", "--max-entries", str(n), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["degree"] == 20


def test_extreme_coordinates_are_refused_or_fitted_never_misreported(tmp_path, capsys):
    pts = shipped_shape("glyph_A")
    huge = tmp_path / "huge.csv"
    write_points(huge, pts * 1e299)
    assert main(["fit", str(huge)]) == 2
    assert "is too large to fit" in first_line(capsys.readouterr().err)
    # a contour scaled down by s = 1e-100 has no coinciding points, and its fit is the
    # original's up to scaling (oracle: the coefficient of x^e scales as s^-|e|)
    s = 1e-100
    small = fit_implicit(pts * s, 2, method="3l-whitened")
    plain = fit_implicit(pts, 2, method="3l-whitened")
    back = np.array([c * s ** sum(e) for e, c in zip(small.exponents, small.values)])
    back *= np.linalg.norm(plain.values) / np.linalg.norm(back) * np.sign(back[0] * plain.values[0])
    np.testing.assert_allclose(back, plain.values, rtol=1e-6, atol=1e-9)
    assert main(["fit", GLYPH, "--c", "1e300"]) == 2  # out of (0, 1): refused by its range
