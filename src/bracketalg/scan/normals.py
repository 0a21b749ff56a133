"""Surface normals (the report's surface slopes) and local planarity from the window moments.

The report turns smoothed range slopes into surface slopes w.r.t. one of six reference
directions, because a single pair of slopes becomes singular on some faces.  The unit normal
of the local plane is the same information without a chart, so it is the feature clustered
here; it is the eigenvector of the smallest eigenvalue of the window covariance, computed in
closed form for all readings at once (Smith's trigonometric formula; no ``eigh`` loop).
"""

from __future__ import annotations

import numpy as np

from bracketalg.scan.smooth import LocalFit

try:
    from bracketalg.scan import _kernels
except ImportError:  # pragma: no cover - numba is optional
    _kernels = None

__all__ = ["smallest_eigen", "smallest_eigen_numpy", "local_normals"]


def smallest_eigen(cov6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest eigenvalue and its unit eigenvector of symmetric 3 × 3 matrices (the numba
    kernel where numba is installed, else :func:`smallest_eigen_numpy`).

    Parameters
    ----------
    cov6 : (..., 6) array
        Entries ``a00, a11, a22, a01, a02, a12``.

    Returns
    -------
    (values, vectors) : (...,), (..., 3)

    Examples
    --------
    >>> lam, v = smallest_eigen(np.array([2.0, 3.0, 0.5, 0.0, 0.0, 0.0]))
    >>> float(lam), np.abs(v).round(12).tolist()
    (0.5, [0.0, 0.0, 1.0])
    """
    a = np.asarray(cov6, dtype=np.float64)
    if _kernels is None:
        return smallest_eigen_numpy(a)
    lam, vec = _kernels.smallest_eigen(np.ascontiguousarray(a.reshape(-1, 6)))
    return lam.reshape(a.shape[:-1]), vec.reshape(a.shape[:-1] + (3,))


def smallest_eigen_numpy(cov6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The numpy form of :func:`smallest_eigen` (Smith's formula, whole arrays at once)."""
    a00, a11, a22, a01, a02, a12 = np.moveaxis(np.asarray(cov6, dtype=np.float64), -1, 0)
    q = (a00 + a11 + a22) / 3.0
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1) / 6.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ps = np.where(p > 0, p, 1.0)
        det = (
            b00 * (b11 * b22 - a12 * a12)
            - a01 * (a01 * b22 - a12 * a02)
            + a02 * (a01 * a12 - b11 * a02)
        ) / ps**3
        phi = np.arccos(np.clip(det / 2.0, -1.0, 1.0)) / 3.0
    lam = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    m00, m11, m22 = a00 - lam, a11 - lam, a22 - lam
    r0 = np.stack([m00, a01, a02], axis=-1)
    r1 = np.stack([a01, m11, a12], axis=-1)
    r2 = np.stack([a02, a12, m22], axis=-1)
    cands = np.stack([np.cross(r0, r1), np.cross(r0, r2), np.cross(r1, r2)], axis=-2)
    norms = np.linalg.norm(cands, axis=-1)
    best = np.argmax(np.nan_to_num(norms, nan=-1.0), axis=-1)
    vec = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    nrm = np.take_along_axis(norms, best[..., None], axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        vec = vec / nrm
    # an isotropic or zero matrix: any unit vector is an eigenvector
    vec = np.where((p == 0)[..., None], np.array([0.0, 0.0, 1.0]), vec)
    return lam, vec


def local_normals(points: np.ndarray, fit: LocalFit) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals facing the sensor and the rms residual of every local plane (H × W)."""
    lam, n = smallest_eigen(fit.cov)
    if _kernels is not None:
        shape = lam.shape
        n = n.reshape(-1, 3)
        rms = _kernels.face_sensor(n, np.ascontiguousarray(fit.mean.reshape(-1, 3)),
                                   lam.reshape(-1))
        return n.reshape(shape + (3,)), rms.reshape(shape)
    flip = np.einsum("hwk,hwk->hw", n, fit.mean) > 0
    n = np.where(flip[..., None], -n, n)
    rms = np.sqrt(np.maximum(lam, 0.0))
    return n, rms
