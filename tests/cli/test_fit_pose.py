"""``bracketalg fit`` and ``bracketalg pose`` end to end."""

from __future__ import annotations

import json

import numpy as np

from bracketalg.cli import main
from bracketalg.datasets import shipped_shape, write_points


def test_fit_json_png_and_output(tmp_path, capsys):
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    csv = write_points(tmp_path / "circle.csv", np.c_[3 * np.cos(t) + 1, 3 * np.sin(t) - 2])
    png, out = tmp_path / "fit.png", tmp_path / "fit.json"
    assert main(["fit", str(csv), "--degree", "2", "--json", "--png", str(png),
                 "--output", str(out)]) == 0
    result = json.loads(capsys.readouterr().out)
    c = result["coefficients"]
    # centre of the circle a20 (x^2 + y^2) + a10 x + a01 y + a00 = 0
    assert np.allclose([-c["a10"] / (2 * c["a20"]), -c["a01"] / (2 * c["a02"])], [1, -2], atol=1e-6)
    assert json.loads(out.read_text()) == result
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_pose_of_a_rotated_glyph(tmp_path, capsys):
    pts = shipped_shape("glyph_K")
    th = np.radians(35.0)
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    model = write_points(tmp_path / "model.csv", pts)
    data = write_points(tmp_path / "data.csv", pts @ R.T + [10.0, 4.0])
    assert main(["pose", str(model), str(data), "--json"]) == 0
    pose = json.loads(capsys.readouterr().out)
    assert abs(pose["angle_deg"] - 35.0) < 0.5 and pose["reliable"]
    assert main(["pose", str(model), str(data)]) == 0
    assert "angle" in capsys.readouterr().out


def test_bad_files_give_located_errors(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n3,x\n")
    assert main(["fit", str(bad)]) == 2
    assert "bad.csv:2:3: expected a number" in capsys.readouterr().err
    few = write_points(tmp_path / "few.csv", np.random.default_rng(0).normal(size=(5, 2)))
    assert main(["fit", str(few), "--degree", "4"]) == 2
    assert "at least 15 distinct points" in capsys.readouterr().err


def test_pose_verdict_affine_and_3d(tmp_path, capsys):
    """The verdict lines, the affine group, and 3D point clouds (an ellipsoid turned a
    quarter about z: the known rotation or one of its three equivalents)."""
    pts = shipped_shape("glyph_R")
    A = np.array([[1.3, 0.4], [-0.2, 0.8]])
    model = write_points(tmp_path / "model.csv", pts)
    data = write_points(tmp_path / "data.csv", pts @ A.T + [3.0, 1.0])
    assert main(["pose", str(model), str(data), "--group", "affine", "--refine"]) == 0
    out = capsys.readouterr().out
    assert "matrix" in out and "verdict     reliable" in out
    assert main(["pose", str(model), str(data), "--group", "affine", "--refine",
                 "--json"]) == 0
    assert np.allclose(json.loads(capsys.readouterr().out)["matrix"], A, atol=1e-3)
    u = np.random.default_rng(0).normal(size=(600, 3))
    cloud = u / np.linalg.norm(u, axis=1, keepdims=True) * [3.0, 2.0, 1.0]
    Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    m3 = write_points(tmp_path / "m3.csv", cloud)
    d3 = write_points(tmp_path / "d3.csv", cloud @ Rz.T + [1.0, 2.0, 3.0])
    assert main(["pose", str(m3), str(d3), "--degree", "2", "--json"]) == 0
    pose = json.loads(capsys.readouterr().out)
    found = [np.array(pose["rotation"])] + [np.array(r) for r in pose["equivalent"]]
    assert len(found) == 4 and pose["reliable"] and pose["refined"]
    assert min(np.linalg.norm(R - Rz) for R in found) < 1e-3
    assert main(["pose", str(m3), str(data)]) == 2
    assert "both must be 2D or both 3D" in capsys.readouterr().err
