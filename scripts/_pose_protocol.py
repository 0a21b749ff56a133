"""Shared by the pose benchmark and figure scripts (run as ``python scripts/NAME.py``, so
this directory is on ``sys.path``): shapes, rotations and angle errors."""

from __future__ import annotations

import numpy as np

from bracketalg.datasets import glyph_contours, horse_contour, resample_contour

__all__ = [
    "angle_error",
    "blob_mesh_vertices",
    "cut_cap",
    "principal_axis",
    "random_rotation",
    "rotation",
    "shape_contour",
    "superquadric",
    "torus",
]


def shape_contour(name: str, n: int) -> np.ndarray:
    """``horse`` or ``"<char> <font>"`` (e.g. ``"G DejaVu Sans"``), ``n`` points."""
    if name == "horse":
        return resample_contour(horse_contour(), n)
    ch, font = name.split(" ", 1)
    return glyph_contours(ch, fonts=(font,), n_points=n)[(font, ch)]


def rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def angle_error(est: float, true: float, period: float = 2 * np.pi) -> float:
    """Absolute difference in degrees, modulo ``period`` (radians)."""
    d = (est - true) % period
    return float(np.degrees(min(d, period - d)))


def principal_axis(pts: np.ndarray) -> float:
    """Angle of the scatter matrix's principal axis (defined modulo pi)."""
    c = pts - pts.mean(axis=0)
    _w, v = np.linalg.eigh(c.T @ c)
    return float(np.arctan2(v[1, -1], v[0, -1]))


# --- 3D shapes ------------------------------------------------------------------------------


def random_rotation(rng) -> np.ndarray:
    """Uniform random rotation (unit quaternion)."""
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def superquadric(n, rng, axes=(3.0, 2.0, 1.5), e=4.0) -> np.ndarray:
    """``n`` points of ``sum |x_i / axes_i|^e = 1`` (symmetric under the half turns about
    its axes)."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u / (np.sum(np.abs(u) ** e, axis=1) ** (1 / e))[:, None] * axes


def torus(n, rng, R=2.0, r=0.7) -> np.ndarray:
    """``n`` points of a torus about the z axis."""
    a, b = rng.uniform(0, 2 * np.pi, (2, n))
    return np.c_[(R + r * np.cos(b)) * np.cos(a), (R + r * np.cos(b)) * np.sin(a), r * np.sin(b)]


def blob_mesh_vertices() -> np.ndarray:
    """Vertices of the marching-cubes mesh of an asymmetric closed surface."""
    from skimage import measure

    g = np.linspace(-2, 2, 48)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    F = (X / 1.6) ** 2 + (Y / 1.1) ** 2 + (Z / 0.9) ** 2 + 0.4 * X * Y * Z + 0.3 * X**2 * Y \
        + 0.2 * Z**3 - 1
    verts, _faces, _n, _v = measure.marching_cubes(F, 0.0, spacing=(g[1] - g[0],) * 3)
    return verts - 2.0


def cut_cap(points, fraction, rng) -> np.ndarray:
    """Remove the ``fraction`` of the points farthest along a random direction."""
    d = rng.normal(size=3)
    proj = points @ (d / np.linalg.norm(d))
    return points[proj < np.quantile(proj, 1 - fraction)]
