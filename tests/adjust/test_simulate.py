"""Simulation: the truth satisfies the scene (the tests' own residuals), the pixels are the
true projections plus the requested noise, wrong matches are recorded."""

from __future__ import annotations

import numpy as np

from bracketalg.adjust.simulate import simulate
from tests.adjust._oracles import CORNER, own_residuals


def test_truth_satisfies_the_scene_and_pixels_are_projections():
    obs, truth = simulate(CORNER, cameras=5, noise=0.0, seed=4)
    planes = {n: [*nv, d] for n, (nv, d) in truth.planes.items()}
    assert max(own_residuals(CORNER, truth.points, planes, truth.lines).values()) < 1e-9
    X = np.array([truth.points[n] for n in sorted(truth.points)])
    assert np.isclose(np.sqrt((((X - X.mean(0)) ** 2).sum(1)).mean()), 10.0)
    for im in obs.images:
        cam = truth.cameras[im.camera]
        for name, uv in im.points.items():
            p = cam.K @ (cam.R @ truth.points[name] + cam.t)
            assert np.allclose(p[:2] / p[2], uv, atol=1e-9)
    assert all(obs.views(n) >= 2 for n in truth.points)
    # initial poses: perturbed by about 0.5 degrees
    for c, t in zip(obs.cameras, truth.cameras, strict=True):
        angle = np.degrees(np.arccos((np.trace(c.R @ t.R.T) - 1) / 2))
        assert 0.4 < angle < 0.6


def test_noise_and_wrong_matches():
    obs, truth = simulate(CORNER, cameras=8, noise=1.0, seed=5, outliers=0.2, visibility=1.0)
    wrong = set(truth.outliers)
    errors = []
    for im in obs.images:
        cam = truth.cameras[im.camera]
        for name, uv in im.points.items():
            p = cam.K @ (cam.R @ truth.points[name] + cam.t)
            e = np.linalg.norm(p[:2] / p[2] - uv)
            if (cam.name, name) in wrong:
                assert e > 5.0
            else:
                errors.append(e)
    assert 5 <= len(wrong) <= 25  # 20 % of 72
    assert 1.0 < np.sqrt(np.mean(np.square(errors))) < 1.8  # 2D noise of 1 px: sqrt(2)
