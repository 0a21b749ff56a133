"""Closed-form smallest eigenpairs against numpy's eigh; window normals of a plane."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.scan.model import RangeScan
from bracketalg.scan.normals import local_normals, smallest_eigen
from bracketalg.scan.smooth import _SYM, local_fit


def test_smallest_eigen_matches_eigh():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(500, 3, 3))
    a = a @ a.transpose(0, 2, 1)
    a[:100] *= np.array([1.0, 1.0, 1e-6])[None, :, None] * np.array([1.0, 1.0, 1e-6])[None, None, :]
    six = np.stack([a[:, i, j] for i, j in _SYM], axis=1)
    lam, vec = smallest_eigen(six)
    w, v = np.linalg.eigh(a)
    assert np.allclose(lam, w[:, 0], atol=1e-9 * w[:, 2].max())
    assert np.allclose(np.abs(np.einsum("nk,nk->n", vec, v[:, :, 0])), 1.0, atol=1e-6)


def test_window_normals_of_a_tilted_plane_face_the_sensor():
    g = np.stack(np.meshgrid(np.linspace(-1, 1, 30), np.linspace(-1, 1, 40), indexing="ij"), 2)
    n = np.array([-2.0, 0.5, 1.0]) / np.linalg.norm([-2.0, 0.5, 1.0])
    # points of n . x + 4 = 0 over a grid of (y, z)
    x = (-4 - n[1] * g[..., 0] - n[2] * g[..., 1]) / n[0]
    pts = np.stack([x, g[..., 0], g[..., 1]], axis=2)
    fit = local_fit(RangeScan(pts), half=2)
    normals, rms = local_normals(pts, fit)
    assert np.allclose(normals[5:-5, 5:-5], n, atol=1e-9)
    assert rms[5:-5, 5:-5].max() < 1e-6  # sqrt of a rounding-level eigenvalue


def test_numba_kernel_agrees_with_numpy():
    pytest.importorskip("numba")
    from bracketalg.scan import _kernels
    from bracketalg.scan.normals import smallest_eigen_numpy

    rng = np.random.default_rng(3)
    a = rng.normal(size=(300, 3, 3))
    a = a @ a.transpose(0, 2, 1)
    six = np.stack([a[:, i, j] for i, j in _SYM], axis=1)
    l1, v1 = _kernels.smallest_eigen(six)
    l2, v2 = smallest_eigen_numpy(six)
    assert np.allclose(l1, l2, atol=1e-12)
    assert np.allclose(np.abs(np.einsum("nk,nk->n", v1, v2)), 1.0, atol=1e-9)
