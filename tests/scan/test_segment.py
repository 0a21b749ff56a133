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
