"""``bracketalg recognize``: build from a directory (serial and with worker processes), query
affine images (both stages), plot, bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bracketalg.cli import main
from bracketalg.datasets import write_points
from bracketalg.evaluators.recognize import glyph_shapes, random_affine

SEED = 7


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("shapes")
    shapes = glyph_shapes(fonts=("DejaVu Serif",), chars="BLTX", n_points=200)
    for name, pts in shapes.items():
        write_points(root / f"{name.split('/')[1]}.csv", pts)
    index = root / "index.npz"
    assert main(["recognize", "build", str(root), "-o", str(index), "--augment", "10",
                 "--drop", "0", "--seed", str(SEED)]) == 0
    return root, index, shapes


def test_query_finds_the_class_of_an_affine_image(built, capsys, tmp_path):
    root, index, shapes = built
    A, t = random_affine(4, seed=SEED)
    for i, ch in enumerate("BLTX"):
        pts = shapes[f"DejaVu Serif/{ch}"]
        query = write_points(tmp_path / f"q{ch}.csv", np.roll(pts @ A[i].T + t[i], 17, axis=0))
        capsys.readouterr()
        assert main(["recognize", "query", str(index), str(query), "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["label"] == ch  # classes are the file names
        # the classes of the shapes registered to the end (VERIFY_FINAL of them) are compared
        assert out["margin"] > 0 and len(out["scores"]) >= 2 and set(out["scores"]) <= set("BLTX")
        # the registration maps the query back onto the shape: its linear part is A^-1 (to
        # the 6 significant digits of the CSV files)
        assert out["stage"] == "registration" and out["score"] < 1e-4
        assert np.allclose(np.array(out["registration"]["linear"]) @ A[i], np.eye(2),
                           atol=1e-4)
        capsys.readouterr()
        assert main(["recognize", "query", str(index), str(query), "--json",
                     "--shortlist", "0"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["stage"] == "invariants" and out["label"] == ch
        assert "registration" not in out


def test_build_with_worker_processes_equals_the_serial_build(built, tmp_path):
    from bracketalg.evaluators.recognize import ShapeIndex

    root, index, _ = built
    parallel = tmp_path / "parallel.npz"
    assert main(["recognize", "build", str(root), "-o", str(parallel), "--augment", "10",
                 "--drop", "0", "--seed", str(SEED), "--workers", "2"]) == 0
    a, b = ShapeIndex.load(index), ShapeIndex.load(parallel)
    assert np.array_equal(a.features, b.features) and np.array_equal(a.sample_shape,
                                                                     b.sample_shape)
    assert main(["recognize", "build", str(root), "-o", str(parallel), "--workers", "0"]) == 2


def test_plots_are_png_files(built, tmp_path, capsys):
    root, index, _ = built
    for kind in ("scatter", "zero-sets", "confusion", "registration"):
        png = tmp_path / f"{kind}.png"
        assert main(["recognize", "plot", str(index), "-o", str(png), "--kind", kind,
                     "--queries", "2", "--points", str(root / "B.csv")]) == 0
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
    assert main(["recognize", "plot", str(index), "-o", str(tmp_path / "r.png"),
                 "--kind", "registration"]) == 2
    assert "needs --points" in capsys.readouterr().err


def test_bad_index_and_bad_points_are_reported(built, tmp_path, capsys):
    root, index, _ = built
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an index")
    assert main(["recognize", "query", str(bad), str(root / "B.csv")]) == 2
    assert "not a shape index" in capsys.readouterr().err
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n1,2\n3,oops\n")
    assert main(["recognize", "query", str(index), str(pts)]) == 2
    err = capsys.readouterr().err
    assert "p.csv:3:" in err and "expected a number" in err
