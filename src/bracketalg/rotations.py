"""Rotations of 3-space as numpy arrays: cross-product matrices, the exponential map
(Rodrigues' formula) and its right Jacobian.

Shared by the numeric wings that move rigid objects: 3D pose
(:mod:`bracketalg.evaluators.pose3d`) and constrained model adjustment
(:mod:`bracketalg.adjust`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["hat", "right_jacobian", "rotation_exp"]


def hat(v: np.ndarray) -> np.ndarray:
    """The cross-product matrices ``[v]x`` of vectors ``v`` (shape ``(..., 3)``).

    Examples
    --------
    >>> hat(np.array([1.0, 2.0, 3.0])) @ np.array([0.0, 0.0, 1.0])
    array([ 2., -1.,  0.])
    """
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def rotation_exp(w: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: the rotation by ``|w|`` about ``w``, for ``w`` of shape ``(..., 3)``
    (a second-order series below ``|w| = 1e-8``).

    Examples
    --------
    >>> np.round(rotation_exp(np.array([0.0, 0.0, np.pi / 2])) @ [1.0, 0.0, 0.0], 12)
    array([0., 1., 0.])
    >>> rotation_exp(np.zeros((4, 3))).shape
    (4, 3, 3)
    """
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    k = hat(w)
    small = th < 1e-8
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1.0, np.sin(safe) / safe)
    b = np.where(small, 0.5, (1 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * k + b * (k @ k)


def right_jacobian(w: np.ndarray) -> np.ndarray:
    """``J_r(w)``: ``Exp(w + d) = Exp(w) Exp(J_r(w) d) + O(d^2)``."""
    w = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(w))
    k = hat(w)
    if th < 1e-6:
        return np.eye(3) - 0.5 * k + k @ k / 6.0
    return np.eye(3) - (1 - np.cos(th)) / th**2 * k + (th - np.sin(th)) / th**3 * k @ k
