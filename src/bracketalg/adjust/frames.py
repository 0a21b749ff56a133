"""The solver's frame and the geometry's charts in it.

The geometry's charts (:mod:`bracketalg.geometry.dof`) are affine: a plane is
``h . x + 1 = 0`` (no plane through the origin), a space line is ``x = l1 + l3 z,
y = l2 + l4 z`` (no line orthogonal to z).  Scenes measured in a natural frame break both
(vertical frontages, horizontal edges), so the adjustment works in a *generic* similar frame
``x_f = a Q (x - o)``: scale ``a`` makes the scene of unit size, and of a few hundred random
rotations and origins the one keeping every plane far from the origin and every line far
from horizontal is chosen.  Planes are given outside as ``(n, d)`` with ``n . x + d = 0``,
``|n| = 1``; lines as a point and a unit direction.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from bracketalg.rotations import rotation_exp

__all__ = [
    "Frame",
    "choose_frame",
    "fit_line",
    "fit_plane",
    "line_from_chart",
    "line_to_chart",
    "plane_from_chart",
    "plane_to_chart",
]


@dataclass(frozen=True)
class Frame:
    """``x_f = scale * Q (x - origin)``."""

    scale: float
    Q: np.ndarray
    origin: np.ndarray

    def to_frame(self, X: np.ndarray) -> np.ndarray:
        return self.scale * (np.asarray(X) - self.origin) @ self.Q.T

    def from_frame(self, Y: np.ndarray) -> np.ndarray:
        return np.asarray(Y) @ self.Q / self.scale + self.origin

    def plane_to_frame(self, n: np.ndarray, d: float) -> tuple[np.ndarray, float]:
        """``n . x + d = 0`` in frame coordinates (normal kept of unit length)."""
        return self.Q @ n, float(d + n @ self.origin) * self.scale

    def plane_from_frame(self, n: np.ndarray, d: float) -> tuple[np.ndarray, float]:
        nw = self.Q.T @ n
        return nw, float(d / self.scale - nw @ self.origin)

    def line_to_frame(self, p: np.ndarray, u: np.ndarray):
        return self.to_frame(p), self.Q @ u

    def line_from_frame(self, p: np.ndarray, u: np.ndarray):
        return self.from_frame(p), self.Q.T @ u


def fit_plane(X: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane ``(n, d)`` through >= 3 points."""
    c = X.mean(axis=0)
    n = np.linalg.svd(X - c)[2][-1]
    return n, float(-n @ c)


def fit_line(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares line (point, unit direction) through >= 2 points."""
    c = X.mean(axis=0)
    return c, np.linalg.svd(X - c)[2][0]


def plane_to_chart(n: np.ndarray, d: float) -> np.ndarray:
    """``h`` with ``h . x + 1 = 0``."""
    return np.asarray(n, dtype=float) / d


def plane_from_chart(h: np.ndarray) -> tuple[np.ndarray, float]:
    """``(n, d)``, ``|n| = 1``, of the chart ``h``.

    Examples
    --------
    >>> n, d = plane_from_chart(plane_to_chart(np.array([0.6, 0.0, 0.8]), 2.0))
    >>> n.tolist(), d
    ([0.6, 0.0, 0.8], 2.0)
    """
    s = float(np.linalg.norm(h))
    return np.asarray(h) / s, 1.0 / s


def line_to_chart(p: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``(l1, l2, l3, l4)``: ``x = l1 + l3 z``, ``y = l2 + l4 z``."""
    v = np.asarray(u, dtype=float) / u[2]
    q = np.asarray(p, dtype=float) - p[2] * v
    return np.array([q[0], q[1], v[0], v[1]])


def line_from_chart(l: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(point, unit direction) of the chart ``l``, the point nearest the origin.

    Examples
    --------
    >>> p, u = line_from_chart(line_to_chart(np.array([1.0, 2, 3]), np.array([0.0, 0.6, 0.8])))
    >>> np.round(p, 12).tolist(), np.round(u, 12).tolist()
    ([1.0, -0.16, 0.12], [0.0, 0.6, 0.8])
    """
    u = np.array([l[2], l[3], 1.0])
    u /= np.linalg.norm(u)
    p = np.array([l[0], l[1], 0.0])
    return p - (p @ u) * u, u


def choose_frame(points: np.ndarray, planes: Mapping[str, tuple], lines: Mapping[str, tuple],
                 seed: int = 0, tries: int = 64) -> Frame:
    """A generic frame for the charts: unit scene size, the origin about two radii from the
    scene, every fitted plane as far from the origin and every fitted line as far from
    horizontal as the best of ``tries`` random frames allows (deterministic in ``seed``).

    Examples
    --------
    >>> X = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    >>> f = choose_frame(X, {"H": (np.array([0.0, 0, 1]), 0.0)}, {})
    >>> n, d = f.plane_to_frame(np.array([0.0, 0, 1]), 0.0)
    >>> bool(abs(d) > 0.5)
    True
    """
    centre = points.mean(axis=0)
    radius = float(np.sqrt(((points - centre) ** 2).sum(axis=1).mean())) or 1.0
    scale = 1.0 / radius
    rng = np.random.default_rng(seed)
    best, best_score = None, -np.inf
    for _ in range(tries):
        w = rng.normal(size=3)
        Q = rotation_exp(w / np.linalg.norm(w) * rng.uniform(0, np.pi))
        off = rng.normal(size=3)
        origin = centre + 2.0 * radius * off / np.linalg.norm(off)
        frame = Frame(scale, Q, origin)
        score = np.inf
        for n, d in planes.values():
            score = min(score, abs(frame.plane_to_frame(n, d)[1]))
        for _, u in lines.values():
            score = min(score, 2.0 * abs((Q @ u)[2]))
        if score > best_score:
            best, best_score = frame, score
    return best
