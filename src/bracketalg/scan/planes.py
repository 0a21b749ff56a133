"""Planes of labelled readings with the covariance of (normal, offset): fitted in the range
model for a scan seen from the origin, by total least squares for a bare cloud.

**Range model** (default; organised scans from a sensor at the origin).  A reading is
x = t D with a known unit beam direction D and a noisy range t.  A plane h · x = 1 (any
plane not through the sensor) gives 1/t = h · D exactly, so h is a *linear* regression of
y = 1/t on D with noise only in y: Var(y) = σ² / t⁴, weights t⁴, Cov(h) = σ̂² (Σ t⁴ D Dᵀ)⁻¹.
This is the maximum-likelihood plane for Gaussian range noise; orthogonal regression is
biased on faces seen at grazing incidence, where the noise along the beam lies almost in the
plane.  Then n = −h / |h|, d = 1 / |h| and Cov(n, d) = J Cov(h) Jᵀ with
J = [−d (I − n nᵀ); d² nᵀ].

**Total least squares** (``rays=False``).
For the n points of a region with centroid c and scatter S = Σ (x − c)(x − c)ᵀ (eigenvalues
λ1 ≥ λ2 ≥ λ3, eigenvectors e1, e2, e3 = normal), the orthogonal regression plane is
n · x + d = 0 with d = −n · c, the noise variance along the normal σ² = λ3 / (n − 3), and to
first order Cov(n) = σ² (e1 e1ᵀ / (λ1 − λ3) + e2 e2ᵀ / (λ2 − λ3)), Var(n · c) = σ² / n, so
Var(d) = cᵀ Cov(n) c + σ² / n and Cov(n, d) = −Cov(n) c.  (The report's regression
z = a + b x + c y is the same plane with z singled out; the orthogonal form has no singular
orientation.)  Per-region sums are ``np.bincount``: one pass over the points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

try:
    from bracketalg.scan import _kernels
except ImportError:  # pragma: no cover - numba is optional
    _kernels = None

__all__ = ["PlaneFits", "fit_planes", "plane_covariance"]


@dataclass
class PlaneFits:
    """Fits of labels 0..K-1: arrays of normals (K × 3, facing the origin), offsets, counts,
    rms residuals, centroids and 4 × 4 covariances."""

    normals: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray
    rms: np.ndarray
    centroids: np.ndarray
    covariances: np.ndarray


def plane_covariance(evals: np.ndarray, evecs: np.ndarray, centroid: np.ndarray,
                     n: int) -> np.ndarray:
    """4 × 4 covariance of (normal, offset) from the scatter's eigen-decomposition (ascending)."""
    l3, l2, l1 = evals
    e2, e1 = evecs[:, 1], evecs[:, 2]
    sigma2 = max(l3, 0.0) / max(n - 3, 1)
    cn = sigma2 * (np.outer(e1, e1) / max(l1 - l3, 1e-300)
                   + np.outer(e2, e2) / max(l2 - l3, 1e-300))
    cov = np.zeros((4, 4))
    cov[:3, :3] = cn
    cov[:3, 3] = cov[3, :3] = -cn @ centroid
    cov[3, 3] = centroid @ cn @ centroid + sigma2 / n
    return cov


def fit_planes(points: np.ndarray, labels: np.ndarray, k: int, rays: bool = False) -> PlaneFits:
    """Fit a plane to every label 0..k-1 of ``labels`` (same leading shape as ``points``).

    ``rays=True`` fits in the range model (readings are ranges along beams from the origin);
    otherwise by total least squares.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> xy = rng.uniform(-1, 1, (500, 2))
    >>> pts = np.c_[xy, 3.0 + 0.0 * xy[:, 0]]
    >>> f = fit_planes(pts, np.zeros(500, int), 1)
    >>> (f.normals[0] + 0.0).round(9).tolist(), float(f.offsets[0].round(9))
    ([0.0, 0.0, -1.0], 3.0)
    """
    pts = points.reshape(-1, 3)
    lab = labels.reshape(-1)
    if rays:  # the range model reads the labelled readings again
        sel = (lab >= 0) & (lab < k)
        pts, lab = pts[sel], lab[sel]
    if _kernels is not None:
        counts, cent, scat = _kernels.label_scatter(np.ascontiguousarray(pts),
                                                    np.ascontiguousarray(lab, dtype=np.int64), k)
    else:
        counts, cent, scat = _label_scatter(pts, lab, k)
    safe = np.maximum(counts, 1.0)
    evals, evecs = np.linalg.eigh(scat)  # k small: one batched call
    normals = evecs[:, :, 0].copy()
    flip = np.einsum("kj,kj->k", normals, cent) > 0
    normals[flip] *= -1
    offsets = -np.einsum("kj,kj->k", normals, cent)
    rms = np.sqrt(np.maximum(evals[:, 0], 0.0) / safe)
    if rays and k:
        normals, offsets, covs = _range_model(pts, lab, k, normals, counts)
        dist = np.einsum("nk,nk->n", pts, normals[lab]) + offsets[lab]
        rms = np.sqrt(np.bincount(lab, dist * dist, k) / safe)
    else:
        covs = np.stack(
            [plane_covariance(evals[i], evecs[i], cent[i], int(counts[i])) for i in range(k)]
        ) if k else np.zeros((0, 4, 4))
    return PlaneFits(normals, offsets, counts.astype(np.int64), rms, cent, covs)


def _label_scatter(pts, lab, k):
    """Counts, centroids and scatters of labels 0..k-1 (others ignored) by ``np.bincount``
    (the numpy form of ``_kernels.label_scatter``)."""
    sel = (lab >= 0) & (lab < k)
    pts, lab = pts[sel], lab[sel]
    counts = np.bincount(lab, minlength=k).astype(np.float64)
    safe = np.maximum(counts, 1.0)
    cent = np.stack([np.bincount(lab, pts[:, i], k) for i in range(3)], axis=1) / safe[:, None]
    d = pts - cent[lab]
    scat = np.empty((k, 3, 3))
    for i in range(3):
        for j in range(i, 3):
            scat[:, i, j] = scat[:, j, i] = np.bincount(lab, d[:, i] * d[:, j], k)
    return counts, cent, scat


def _range_model(pts, lab, k, start_normals, counts):
    """Weighted linear regression 1/t = h · D per label (see the module docstring)."""
    t = np.linalg.norm(pts, axis=1)
    dirs = pts / t[:, None]
    w = t**4
    y = 1.0 / t
    a = np.empty((k, 3, 3))
    for i in range(3):
        for j in range(i, 3):
            a[:, i, j] = a[:, j, i] = np.bincount(lab, w * dirs[:, i] * dirs[:, j], k)
    b = np.stack([np.bincount(lab, w * dirs[:, i] * y, k) for i in range(3)], axis=1)
    normals = start_normals.copy()
    offsets = np.zeros(k)
    covs = np.zeros((k, 4, 4))
    ok = counts > 3
    h = np.zeros((k, 3))
    h[ok] = np.linalg.solve(a[ok], b[ok][..., None])[..., 0]
    res = np.einsum("nk,nk->n", dirs, h[lab]) - y
    s2 = np.bincount(lab, w * res * res, k) / np.maximum(counts - 3, 1)
    for i in np.flatnonzero(ok):
        hn = np.linalg.norm(h[i])
        n, d = -h[i] / hn, 1.0 / hn
        jac = np.vstack([-d * (np.eye(3) - np.outer(n, n)), d * d * n])
        covs[i] = jac @ (s2[i] * np.linalg.inv(a[i])) @ jac.T
        normals[i], offsets[i] = n, d
    return normals, offsets, covs
