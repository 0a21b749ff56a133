"""Outputs: ``bracketalg.adjusted/1`` keys, PLY and OBJ contents, the wireframe PNG."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.adjust.output import (
    adjusted_to_json,
    plot_wireframes,
    write_obj,
    write_ply,
)
from bracketalg.adjust.simulate import simulate
from bracketalg.adjust.solve import adjust
from tests.adjust._oracles import CORNER


@pytest.fixture(scope="module")
def adjusted():
    obs, truth = simulate(CORNER, cameras=5, noise=1.0, seed=2)
    return obs, truth, adjust(CORNER, obs)


def test_adjusted_json_has_the_documented_keys(adjusted):
    obs, _, result = adjusted
    data = adjusted_to_json(CORNER, result)
    assert {"points", "planes", "lines", "cameras", "free_parameters", "rms_reprojection_px",
            "max_constraint_residual", "method", "iterations", "seconds",
            "residuals"} <= set(data)
    assert data["schema"] == "bracketalg.adjusted/1" and data["method"] == "parameterization"
    assert len(data["residuals"]) == sum(len(im.points) for im in obs.images)
    a, b, c, d = data["planes"]["F"]
    assert np.isclose(np.linalg.norm([a, b, c]), 1.0)
    assert data["max_constraint_residual"] < 1e-9


def test_ply_obj_and_png(adjusted, tmp_path):
    _, _, result = adjusted
    write_ply(tmp_path / "a.ply", result)
    lines = (tmp_path / "a.ply").read_text().splitlines()
    assert lines[0] == "ply" and f"element vertex {len(result.points)}" in lines
    body = lines[lines.index("end_header") + 1:]
    first = np.array(body[0].split(), dtype=float)
    assert np.allclose(first, result.points[next(iter(result.points))])
    write_obj(tmp_path / "a.obj", CORNER, result)
    faces = [t for t in (tmp_path / "a.obj").read_text().splitlines() if t.startswith("f ")]
    assert sorted(len(f.split()) - 1 for f in faces) == [5, 6]  # F has 5 points, S 6
    plot_wireframes(tmp_path / "w.png", CORNER, result)
    assert (tmp_path / "w.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
