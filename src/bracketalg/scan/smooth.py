"""Smoothing: a moving-window least-squares plane at every reading.

The report smooths range and range slopes with a two-dimensional (recursive bicubic) smoothing
spline inside the regions free of edges.  Here the equivalent local method is used: at every
reading the first and second moments of the returns in a (2h+1) × (2h+1) window of the grid
(the k nearest neighbours for an unorganised cloud) give the local least-squares plane (a
degree-1 local regression, i.e. a 2D Savitzky–Golay smoother).  Its normal is the smoothed
surface slope, the projection of the reading onto it the smoothed point, and its residual
tells the windows that straddle an edge (which the report excluded before smoothing) from the
planar ones.  All sums are box filters (``scipy.ndimage.uniform_filter``): O(N), no per-point
loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter
from scipy.spatial import cKDTree

from bracketalg.scan.model import RangeScan

try:
    from bracketalg.scan import _kernels
except ImportError:  # pragma: no cover - numba is optional
    _kernels = None

__all__ = ["LocalFit", "local_fit", "smoothed_points", "choose_half"]

# index pairs of the 6 distinct entries of a symmetric 3 × 3 matrix
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


@dataclass
class LocalFit:
    """Per reading (H × W): window mean, window covariance (6 entries, ``_SYM`` order), count."""

    mean: np.ndarray  # H × W × 3
    cov: np.ndarray  # H × W × 6
    count: np.ndarray  # H × W
    full: int  # the count of a full window


def local_fit(scan: RangeScan, half: int = 3, neighbours: int = 24) -> LocalFit:
    """Window moments of every reading.

    Parameters
    ----------
    scan : RangeScan
    half : int
        Half-width of the grid window (organised scans).
    neighbours : int
        Neighbours (with the point itself) of a cloud point (unorganised scans).

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(5.0), np.arange(4.0), indexing="ij"), axis=2)
    >>> pts = np.concatenate([g, np.full((5, 4, 1), 2.0)], axis=2)
    >>> fit = local_fit(RangeScan(pts), half=1)
    >>> fit.mean[2, 2].tolist(), float(fit.cov[2, 2, 2])
    ([2.0, 2.0, 2.0], 0.0)
    """
    valid = scan.valid
    if scan.organised and _kernels is not None:
        origin, count, mean, cov = _kernels.window_moments(np.ascontiguousarray(scan.points),
                                                           valid, half)
        return LocalFit(mean + origin, cov, count.astype(np.int64), (2 * half + 1) ** 2)
    pts = np.where(valid[..., None], scan.points, 0.0)
    if scan.organised:  # the numpy form of the kernel
        size = 2 * half + 1
        full = size * size
        # centre on the scan's mean first: the moments then lose no digits to the offset
        origin = pts[valid].mean(axis=0) if valid.any() else np.zeros(3)
        x = np.where(valid[..., None], pts - origin, 0.0)

        def box(a: np.ndarray) -> np.ndarray:
            return uniform_filter(a, size=size, mode="constant") * full

        count = np.rint(box(valid.astype(np.float64)))
        safe = np.maximum(count, 1.0)
        mean = np.stack([box(x[..., k]) for k in range(3)], axis=2) / safe[..., None]
        cov = np.stack(
            [box(x[..., i] * x[..., j]) / safe - mean[..., i] * mean[..., j] for i, j in _SYM],
            axis=2,
        )
        mean = mean + origin
    else:
        flat = scan.points[:, 0, :]
        k = min(neighbours, len(flat))
        _, idx = cKDTree(flat).query(flat, k=k)
        nb = flat[idx]  # N × k × 3
        mean1 = nb.mean(axis=1)
        d = nb - mean1[:, None, :]
        cov1 = np.stack([(d[..., i] * d[..., j]).mean(axis=1) for i, j in _SYM], axis=1)
        mean, cov = mean1[:, None, :], cov1[:, None, :]
        count = np.full(scan.shape, float(k))
        full = k
    cov[~valid] = np.nan
    return LocalFit(mean, cov, count.astype(np.int64), full)


def smoothed_points(scan: RangeScan, fit: LocalFit, normals: np.ndarray) -> np.ndarray:
    """The readings projected onto their local planes (H × W × 3, NaN where no return)."""
    d = np.einsum("hwk,hwk->hw", scan.points - fit.mean, normals)
    return scan.points - d[..., None] * normals


def choose_half(scan: RangeScan, target_deg: float = 1.0, largest: int = 12) -> int:
    """Smallest window half-width whose normals have a standard deviation ≤ ``target_deg``.

    The range noise σ is estimated from second differences of range along the scan lines
    (robustly: their median absolute deviation / √6), the spacing s from neighbouring
    readings; a (2h+1)² window of a plane has a normal error of about
    σ / ((2h+1) s √(h(h+1)/3)).  Unorganised clouds get their neighbour count instead, so
    this returns 3 for them.

    Examples
    --------
    >>> el, az = np.radians(np.linspace(-5, 5, 101)), np.radians(np.linspace(-5, 5, 101))
    >>> from bracketalg.scan.io import spherical_points
    >>> rng = np.random.default_rng(0)
    >>> r = 5.0 / (np.cos(el)[:, None] * np.cos(az)[None, :]) + rng.normal(0, 0.002, (101, 101))
    >>> choose_half(RangeScan(spherical_points(r, el, az)))
    3
    """
    if not scan.organised:
        return 3
    if _kernels is not None:
        d2, *dists = _kernels.scan_steps(np.ascontiguousarray(scan.points))
    else:
        rng = np.linalg.norm(scan.points, axis=2)
        d2 = rng[:, 2:] - 2 * rng[:, 1:-1] + rng[:, :-2]
        d2 = d2[np.isfinite(d2)]
        dists = [np.linalg.norm(np.diff(scan.points, axis=axis), axis=2) for axis in (0, 1)]
        dists = [d[np.isfinite(d)] for d in dists]
    steps = [np.median(d) for d in dists if len(d)]
    if len(d2) < 10 or len(steps) < 2:
        return 3
    sigma = 1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0)
    s = float(np.sqrt(steps[0] * steps[1]))
    tan_t = np.tan(np.radians(target_deg))
    for h in range(2, largest + 1):
        if sigma / ((2 * h + 1) * s * np.sqrt(h * (h + 1) / 3.0)) <= tan_t:
            return h
    return largest
