"""Classifiers of the invariant stage: minimum-volume enclosing ellipsoids (Khachiyan's
algorithm, Civi's thesis section 3.4) and the typed decision of a classification."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bracketalg.errors import InputError
from bracketalg.evaluators.recognize.register import Registration


def khachiyan_ellipsoid(points, tol: float = 1e-4, max_iter: int = 20000
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-volume enclosing ellipsoid ``{x : (x - c)^T A (x - c) <= 1}`` of points (N, d).

    Khachiyan's barycentric coordinate ascent on the lifted points ``q = (x, 1)``, with the
    away steps of Todd and Yildirim: the weights ``u`` converge to the optimal design; it stops
    when every ``q^T X(u)^{-1} q`` lies within a factor ``1 + tol`` of ``d + 1`` (above, for all
    points; below, for the points of positive weight), which makes the ellipsoid optimal to
    within that factor.  The points must affinely span R^d.
    """
    P = np.asarray(points, dtype=float)
    n, d = P.shape
    if n <= d or np.linalg.matrix_rank(P - P.mean(axis=0)) < d:
        raise InputError(f"an enclosing ellipsoid in R^{d} needs points spanning it (got {n})")
    Q = np.hstack([P, np.ones((n, 1))])
    u = np.full(n, 1.0 / n)
    for _ in range(max_iter):
        m = np.einsum("ij,jk,ik->i", Q, np.linalg.inv(Q.T @ (u[:, None] * Q)), Q)
        up = int(np.argmax(m))
        support = np.flatnonzero(u > 0)
        down = int(support[np.argmin(m[support])])
        grow, shrink = m[up] / (d + 1) - 1, 1 - m[down] / (d + 1)
        if max(grow, shrink) <= tol:
            break
        j = up if grow >= shrink else down
        step = (m[j] - d - 1.0) / ((d + 1.0) * (m[j] - 1.0))
        if j == down:  # an away step may remove the point's weight, no more
            step = max(step, -u[j] / (1.0 - u[j]))
        u *= 1.0 - step
        u[j] += step
        u[j] = max(u[j], 0.0)
    c = u @ P
    S = P.T @ (u[:, None] * P) - np.outer(c, c)
    A = np.linalg.inv(S) / d
    # stopped within tol of the optimum: scale so that every point is enclosed
    A /= max(1.0, float(np.max(np.einsum("ij,jk,ik->i", P - c, A, P - c))))
    return c, A


def class_ellipsoid(points, floor: float, tol: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """An enclosing ellipsoid ``(c, A)`` of a possibly flat cloud: Khachiyan's ellipsoid in the
    cloud's affine hull (its significant principal axes), with semi-axes widened by ``floor``
    in every direction so that it has full dimension."""
    P = np.asarray(points, dtype=float)
    d = P.shape[1]
    mean = P.mean(axis=0)
    _, sv, Vt = np.linalg.svd(P - mean, full_matrices=False)
    r = int(np.sum(sv > max(floor, 1e-12) * np.sqrt(len(P)) * 1e-3)) if len(P) > 1 else 0
    r = min(r, len(P) - 1)
    S = floor**2 * np.eye(d)  # the shape matrix A^{-1}
    c = mean
    if r > 0:
        B = Vt[:r]
        cr, Ar = khachiyan_ellipsoid((P - mean) @ B.T, tol)
        c = mean + cr @ B
        # widen the semi-axes a_i to a_i + floor: (a + f)^2 <= 2 a^2 + 2 f^2 bounds it simply
        S = S + 2 * B.T @ np.linalg.inv(Ar) @ B + floor**2 * np.eye(d)
    return c, np.linalg.inv(S)


@dataclass(frozen=True)
class Decision:
    """A classification: the best class, its score (smaller is closer), the margin (second best
    score minus best) and the scores of the classes compared.

    ``stage`` is ``"invariants"`` (every class, scored in invariant space) or
    ``"registration"`` (the shortlisted classes, scored by the registration distance); then
    ``registration`` is the best one (query -> that shape) and ``shape`` its index."""

    label: str
    score: float
    margin: float
    scores: dict[str, float] = field(repr=False)
    stage: str = "invariants"
    registration: Registration | None = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        out = {"label": self.label, "score": self.score,  # no second class: margin None
               "margin": self.margin if np.isfinite(self.margin) else None,
               "stage": self.stage, "scores": self.scores}
        if self.registration is not None:
            r = self.registration
            out["registration"] = {"shape": r.model, "linear": r.linear.tolist(),
                                   "translation": r.translation.tolist(),
                                   "distance": r.distance}
        return out


def _decision(classes: Sequence[str], scores: np.ndarray, **extra) -> Decision:
    order = np.argsort(scores, kind="stable")
    best = float(scores[order[0]])
    second = float(scores[order[1]]) if len(order) > 1 else float("inf")
    return Decision(classes[order[0]], best, second - best,
                    {c: float(s) for c, s in zip(classes, scores, strict=True)}, **extra)



__all__ = ["Decision", "class_ellipsoid", "khachiyan_ellipsoid"]
