"""Plane fits: TLS against an SVD, the range model against the truth, and both covariances
against Monte Carlo scatter."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.scan.planes import fit_planes


def _beams(rng, n_true, d_true, count, sigma):
    az = rng.uniform(-0.2, 0.2, count)
    el = rng.uniform(-0.1, 0.1, count)
    dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    t = -d_true / (dirs @ n_true)
    return dirs * (t + rng.normal(0, sigma, count))[:, None]


def test_tls_matches_svd():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(300, 3)) * [1.0, 2.0, 0.01] + [3, 1, 2]
    f = fit_planes(pts, np.zeros(300, int), 1)
    c = pts.mean(axis=0)
    n = np.linalg.svd(pts - c)[2][-1]
    assert np.isclose(abs(n @ f.normals[0]), 1.0, atol=1e-12)
    assert np.isclose(f.normals[0] @ c + f.offsets[0], 0.0, atol=1e-12)
    assert f.normals[0] @ c < 0  # faces the origin


def test_covariances_match_monte_carlo_scatter():
    rng = np.random.default_rng(1)
    # a face seen at grazing incidence: where orthogonal regression is biased
    n_true = np.array([-0.2, 0.0, 0.98])
    n_true /= np.linalg.norm(n_true)
    d_true = 1.0
    for rays in (True, False):
        est, covs = [], []
        for _ in range(300):
            pts = _beams(rng, n_true, d_true, 400, 0.002)
            f = fit_planes(pts, np.zeros(len(pts), int), 1, rays=rays)
            est.append(np.r_[f.normals[0], f.offsets[0]])
            covs.append(f.covariances[0])
        est = np.array(est)
        pred = np.mean(covs, axis=0)
        emp = np.cov(est.T)
        # the offset's spread agrees with its predicted variance within 25 %
        assert abs(emp[3, 3] / pred[3, 3] - 1) < 0.25, rays
        if rays:  # the range model is unbiased: mean error well within the spread
            err = est.mean(axis=0) - np.r_[n_true, d_true]
            assert np.all(np.abs(err) < 4 * np.sqrt(np.diag(emp) / len(est)) + 1e-12)
            ratio = np.trace(emp[:3, :3]) / np.trace(pred[:3, :3])
            assert abs(ratio - 1) < 0.25


def test_label_scatter_kernel_agrees_with_bincount_form():
    pytest.importorskip("numba")
    from bracketalg.scan import _kernels
    from bracketalg.scan.planes import _label_scatter

    rng = np.random.default_rng(4)
    pts = rng.normal(size=(5000, 3)) * [1.0, 2.0, 0.01] + [4.0, 0.0, 1.0]
    lab = rng.integers(-1, 6, 5000)  # label 5 is beyond k: ignored, as -1
    a = _kernels.label_scatter(pts, lab, 5)
    b = _label_scatter(pts, lab, 5)
    for x, y in zip(a, b):
        assert np.allclose(x, y, rtol=1e-12, atol=1e-12)
    m = lab == 2  # and against a direct scatter
    d = pts[m] - pts[m].mean(axis=0)
    assert a[0][2] == m.sum() and np.allclose(a[2][2], d.T @ d, rtol=1e-12)
