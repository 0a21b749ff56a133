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

__all__ = ["LocalFit", "local_fit", "smoothed_points"]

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
    pts = np.where(valid[..., None], scan.points, 0.0)
    if scan.organised:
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
