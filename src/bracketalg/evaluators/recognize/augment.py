"""Random images of contours for the shape index: affine and similarity maps (the thesis'
SVD parametrisation, section 3.3.3), occlusion by a missing arc, and closing an open contour
by its chord.

Examples
--------
>>> import numpy as np
>>> A, t = random_affine(3, seed=0)
>>> A.shape, t.shape, bool(np.all(np.linalg.det(A) > 0))
((3, 2, 2), (3, 2), True)
"""

from __future__ import annotations

import numpy as np


def _rotation(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def random_affine(
    n: int,
    seed: int | np.random.Generator = 0,
    stretch: tuple[float, float] = (0.5, 2.0),
    shift: float = 10.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random affine maps ``x -> R(θ) diag(λ1, λ2) R(φ) x + t`` (thesis section 3.3.3).

    θ, φ uniform in [0, 2π), λ1, λ2 uniform in ``stretch``, t uniform in [-shift, shift]^2.
    Returns ``A`` (n, 2, 2) and ``t`` (n, 2).
    """
    rng = np.random.default_rng(seed)
    theta, phi = rng.uniform(0, 2 * np.pi, (2, n))
    lam = rng.uniform(*stretch, (n, 2))
    A = _rotation(theta) @ (lam[:, :, None] * _rotation(phi))
    return A, rng.uniform(-shift, shift, (n, 2))


def random_similarity(
    n: int, seed: int | np.random.Generator = 0, scale: tuple[float, float] = (0.5, 2.0),
    shift: float = 10.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random maps ``x -> s R(θ) x + t``: θ in [0, 2π), s in ``scale``,
    t in [-shift, shift]^2."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0, 2 * np.pi, n)
    s = rng.uniform(*scale, n)
    return s[:, None, None] * _rotation(theta), rng.uniform(-shift, shift, (n, 2))


def drop_arc(points, fraction: float, seed: int | np.random.Generator = 0) -> np.ndarray:
    """The contour with a random contiguous ``fraction`` of its points removed, re-started at a
    random point (an open contour when ``fraction > 0``)."""
    pts = np.asarray(points, dtype=float)
    rng = np.random.default_rng(seed)
    start = int(rng.integers(len(pts)))
    rolled = np.roll(pts, -start, axis=0)
    keep = len(pts) - int(round(fraction * len(pts)))
    return rolled[:keep]


def close_gap(points) -> np.ndarray:
    """An open contour closed by its chord: points at the median spacing along the segment
    from the last point back to the first (nothing added to a closed contour).

    A missing arc of a boundary is replaced by the straight segment between its ends; segments
    map to segments under affine maps, so the closed contour of an affine image is the image
    of the closed contour (up to the number of points on the chord)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        return pts
    step = float(np.median(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    gap = float(np.linalg.norm(pts[0] - pts[-1]))
    k = int(round(gap / step)) - 1 if step > 0 else 0
    if k < 1:
        return pts
    s = np.arange(1, k + 1)[:, None] / (k + 1)
    return np.vstack([pts, pts[-1] + s * (pts[0] - pts[-1])])



def _spread(n: int, m: int) -> np.ndarray:
    return np.linspace(0, n, min(m, n), endpoint=False).astype(int)



__all__ = ["close_gap", "drop_arc", "random_affine", "random_similarity"]
