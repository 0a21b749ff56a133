"""Shared by the pose benchmark and figure scripts (run as ``python scripts/NAME.py``, so
this directory is on ``sys.path``): shapes, rotations and angle errors."""

from __future__ import annotations

import numpy as np

from bracketalg.datasets import glyph_contours, horse_contour, resample_contour

__all__ = ["angle_error", "principal_axis", "rotation", "shape_contour"]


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
