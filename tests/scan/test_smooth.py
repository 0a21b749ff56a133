"""Window moments and the window size: the numba kernels against the numpy forms
(``uniform_filter`` box sums, ``np.diff`` steps) and against direct sums over windows."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.scan import smooth
from bracketalg.scan.model import RangeScan
from bracketalg.scan.smooth import choose_half, local_fit


def _scan(seed=0, h=37, w=53):
    rng = np.random.default_rng(seed)
    yy, zz = np.meshgrid(np.linspace(-1, 1, w), np.linspace(-0.7, 0.7, h))
    x = 4.0 + 0.3 * yy - 0.2 * zz + rng.normal(0, 0.002, (h, w))
    pts = np.stack([x, yy, zz], axis=2)
    pts[rng.random((h, w)) < 0.1] = np.nan  # dropouts
    pts[10:14, 20:30] = np.nan  # a hole
    return RangeScan(pts)


def test_window_moments_kernel_agrees_with_uniform_filter_and_direct_sums(monkeypatch):
    pytest.importorskip("numba")
    scan = _scan()
    fast = local_fit(scan, half=3)
    monkeypatch.setattr(smooth, "_kernels", None)
    slow = local_fit(scan, half=3)
    assert np.array_equal(fast.count, slow.count) and fast.full == slow.full == 49
    assert np.allclose(fast.mean, slow.mean, atol=1e-12)
    ok = np.isfinite(slow.cov)
    assert np.array_equal(ok, np.isfinite(fast.cov))
    assert np.allclose(fast.cov[ok], slow.cov[ok], atol=1e-12)
    # direct: the returns of the window around a reading at the border and one inside
    for r, c in ((0, 0), (20, 30), (36, 52)):
        win = scan.points[max(r - 3, 0):r + 4, max(c - 3, 0):c + 4].reshape(-1, 3)
        win = win[np.isfinite(win[:, 0])]
        assert fast.count[r, c] == len(win)
        assert np.allclose(fast.mean[r, c], win.mean(axis=0), atol=1e-12)
        if scan.valid[r, c]:
            d = win - win.mean(axis=0)
            assert np.allclose(fast.cov[r, c], [d[:, 0] @ d[:, 0] / len(win),
                                                d[:, 1] @ d[:, 1] / len(win),
                                                d[:, 2] @ d[:, 2] / len(win),
                                                d[:, 0] @ d[:, 1] / len(win),
                                                d[:, 0] @ d[:, 2] / len(win),
                                                d[:, 1] @ d[:, 2] / len(win)], atol=1e-12)


def test_scan_steps_kernel_agrees_with_numpy(monkeypatch):
    pytest.importorskip("numba")
    from bracketalg.scan import _kernels

    scan = _scan(1)
    d2, down, across = _kernels.scan_steps(scan.points)
    rng = np.linalg.norm(scan.points, axis=2)
    e2 = (rng[:, 2:] - 2 * rng[:, 1:-1] + rng[:, :-2]).ravel()
    assert np.allclose(d2, e2[np.isfinite(e2)], rtol=0, atol=1e-12)
    for got, axis in ((down, 0), (across, 1)):
        e = np.linalg.norm(np.diff(scan.points, axis=axis), axis=2).ravel()
        assert np.allclose(got, e[np.isfinite(e)], rtol=0, atol=1e-12)
    h = choose_half(scan, target_deg=0.5)
    monkeypatch.setattr(smooth, "_kernels", None)
    assert choose_half(scan, target_deg=0.5) == h
