"""Region growth: the numba kernel against the numpy form; erosion of thin strips."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.scan.segment import _erode, grow_numpy


def test_grow_kernel_agrees_with_numpy():
    pytest.importorskip("numba")
    from bracketalg.scan import _kernels

    rng = np.random.default_rng(0)
    h, w = 40, 50
    pts = np.zeros((h, w, 3))
    pts[..., 0] = 5.0 + rng.normal(0, 0.01, (h, w))
    pts[..., 1], pts[..., 2] = np.meshgrid(np.arange(w) * 0.01, np.arange(h) * 0.01)
    labels = -np.ones((h, w), dtype=np.int64)
    labels[5:10, 5:10] = 0
    labels[30:35, 30:45] = 1
    normals = np.array([[-1.0, 0, 0], [-1.0, 0, 0]])
    offsets = np.array([5.0, 5.01])
    tol = np.array([0.015, 0.02])
    valid = rng.random((h, w)) > 0.05
    a = grow_numpy(pts, valid, labels, normals, offsets, tol, 6)
    b = _kernels.grow(pts, valid, labels, normals, offsets, tol, 6)
    assert (a == b).all() and (a >= 0).sum() > (labels >= 0).sum()


def test_erosion_removes_strips_and_keeps_cores():
    lab = -np.ones((30, 30), dtype=np.int64)
    lab[2:28, 3:5] = 0  # a 2-wide strip
    lab[5:25, 10:25] = 1
    out = _erode(lab, 1, 10)
    assert set(np.unique(out)) == {-1, 0}  # the strip is gone, the face renumbered 0
    assert (out == 0).sum() == 18 * 13


def test_grid_components_kernel_agrees_with_connected_components():
    """Union–find on the grid against scipy's connected_components on the pair list, on
    random normals, clusters and holes (labels in the same order)."""
    pytest.importorskip("numba")
    from bracketalg.scan import _kernels
    from bracketalg.scan.model import RangeScan
    from bracketalg.scan.segment import _pair_components

    rng = np.random.default_rng(5)
    h, w = 60, 70
    pts = rng.normal(0, 0.003, (h, w, 3)) + np.array([5.0, 0, 0])
    nrm = np.array([-1.0, 0, 0]) + rng.normal(0, 0.08, (h, w, 3))
    nrm /= np.linalg.norm(nrm, axis=2, keepdims=True)
    planar = rng.random((h, w)) > 0.15
    cl = rng.integers(-1, 2, h * w) * (rng.random(h * w) < 0.5)
    cos_t, jump = np.cos(np.radians(8.0)), 0.006
    scan = RangeScan(pts)
    a = _pair_components(scan, nrm, planar, cl, cos_t, jump, 5)
    b = _kernels.grid_components(pts, nrm, planar & (cl >= 0).reshape(h, w), cl.reshape(h, w),
                                 cos_t, jump, 5)
    assert a.max() >= 3 and np.array_equal(a, b)


def test_erosion_kernel_agrees_with_numpy(monkeypatch):
    pytest.importorskip("numba")
    from bracketalg.scan import segment

    rng = np.random.default_rng(2)
    lab = rng.integers(-1, 3, (40, 40))
    lab[5:30, 5:30] = 1
    fast = segment._eroded(lab, 2)
    monkeypatch.setattr(segment, "_kernels", None)
    slow = segment._eroded(lab, 2)
    assert (fast[7:28, 7:28] == 1).all() and (fast[:2] == -1).all() and (fast[:, -2:] == -1).all()
    assert np.array_equal(fast, slow)
