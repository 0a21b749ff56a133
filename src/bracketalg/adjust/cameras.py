"""Pinhole cameras: projection with analytic Jacobians, triangulation, alignment (rotations
in :mod:`bracketalg.rotations`).

A camera maps a world point ``X`` to ``x_cam = R (X - C)`` (so ``t = -R C`` in the
observations' ``x_cam = R X + t``) and to the pixel ``K x_cam`` dehomogenised.  During an
adjustment the rotation is ``R = Exp(w) R0`` (``w`` a rotation vector, 0 at the start), and
the derivative of ``Exp(w) p`` in ``w`` is ``-Exp(w) [p]x J_r(w)`` with the right Jacobian
``J_r`` of SO(3) -- analytic, no finite differences.
"""

from __future__ import annotations

import numpy as np

from bracketalg.rotations import hat

__all__ = [
    "align_similarity",
    "project",
    "triangulate",
]


def project(
    K: np.ndarray, R: np.ndarray, C: np.ndarray, X: np.ndarray, jacobians: bool = False
):
    """Pixels of points ``X`` (``(n, 3)``) in the camera ``(K, R, C)``.

    With ``jacobians`` also returns the derivatives of the pixels (``(n, 2, 3)`` each) in the
    points, in the rotation vector ``w`` of ``Exp(w) R`` at ``w = 0`` and in the centre ``C``.

    Examples
    --------
    >>> K = np.array([[100.0, 0, 50], [0, 100.0, 40], [0, 0, 1]])
    >>> project(K, np.eye(3), np.zeros(3), np.array([[0.1, 0.2, 1.0]]))
    array([[60., 60.]])
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    p = (X - C) @ R.T  # camera coordinates
    z = p[:, 2]
    uv = np.stack([p[:, 0] / z, p[:, 1] / z], axis=1)
    pix = uv @ K[:2, :2].T + K[:2, 2]
    if not jacobians:
        return pix
    n = len(X)
    dproj = np.zeros((n, 2, 3))  # d(uv)/d(p)
    dproj[:, 0, 0] = 1 / z
    dproj[:, 1, 1] = 1 / z
    dproj[:, 0, 2] = -p[:, 0] / z**2
    dproj[:, 1, 2] = -p[:, 1] / z**2
    dpix_dp = np.einsum("ij,njk->nik", K[:2, :2], dproj)
    d_point = dpix_dp @ R
    d_rot = -dpix_dp @ hat(p)  # d(Exp(w) p)/dw at w = 0 is -[p]x
    return pix, d_point, d_rot, -d_point


def triangulate(
    Ks: list[np.ndarray], Rs: list[np.ndarray], Cs: list[np.ndarray], pixels: np.ndarray,
    refine: bool = True,
) -> np.ndarray:
    """The point seen at ``pixels`` (``(m, 2)``) by m >= 2 cameras: linear (DLT) estimate,
    then (``refine``) a few Gauss-Newton steps on the reprojection error.

    Examples
    --------
    >>> K = np.array([[500.0, 0, 0], [0, 500.0, 0], [0, 0, 1]])
    >>> X = np.array([0.3, -0.2, 5.0])
    >>> Cs = [np.zeros(3), np.array([1.0, 0, 0])]
    >>> pix = np.vstack([project(K, np.eye(3), c, X) for c in Cs])
    >>> bool(np.allclose(triangulate([K, K], [np.eye(3)] * 2, Cs, pix), X))
    True
    """
    rows = []
    for K, R, C, (u, v) in zip(Ks, Rs, Cs, pixels, strict=True):
        P = K @ np.hstack([R, -(R @ C)[:, None]])
        rows.append(u * P[2] - P[0])
        rows.append(v * P[2] - P[1])
    A = np.array(rows)
    A /= np.linalg.norm(A, axis=1, keepdims=True)
    h = np.linalg.svd(A)[2][-1]
    X = h[:3] / h[3]
    for _ in range(5 if refine else 0):
        res, jac = [], []
        for K, R, C, uv in zip(Ks, Rs, Cs, pixels, strict=True):
            pix, dX, _, _ = project(K, R, C, X, jacobians=True)
            res.append(pix[0] - uv)
            jac.append(dX[0])
        step = np.linalg.lstsq(np.vstack(jac), -np.concatenate(res), rcond=None)[0]
        X = X + step
        if np.linalg.norm(step) <= 1e-12 * (1 + np.linalg.norm(X)):
            break
    return X


def align_similarity(source: np.ndarray, target: np.ndarray):
    """The similarity ``x -> s Q x + b`` that best maps ``source`` onto ``target`` (both
    ``(n, 3)``) in least squares (Umeyama 1991); returns ``(s, Q, b)``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> A = rng.normal(size=(6, 3))
    >>> from bracketalg.rotations import rotation_exp
    >>> Q = rotation_exp(np.array([0.1, -0.4, 0.3]))
    >>> s, Q2, b = align_similarity(A, 2.0 * A @ Q.T + 1.0)
    >>> bool(np.isclose(s, 2.0) and np.allclose(Q2, Q) and np.allclose(b, 1.0))
    True
    """
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    a, b = source - mu_s, target - mu_t
    u, d, vt = np.linalg.svd(b.T @ a)
    e = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        e[2, 2] = -1
    Q = u @ e @ vt
    s = float(np.trace(np.diag(d) @ e) / (a * a).sum())
    return s, Q, mu_t - s * Q @ mu_s
