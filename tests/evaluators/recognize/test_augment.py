"""Random affine and similarity images, missing arcs and closing chords."""

from __future__ import annotations

import numpy as np

from bracketalg.evaluators.fitting import contour_is_closed
from bracketalg.evaluators.recognize import (
    close_gap,
    drop_arc,
    random_affine,
)

SEED = 20261214


def test_random_affine_follows_the_svd_parametrisation():
    A, t = random_affine(500, seed=SEED, stretch=(0.5, 2.0), shift=10.0)
    sv = np.linalg.svd(A, compute_uv=False)
    assert sv.min() >= 0.5 - 1e-12 and sv.max() <= 2.0 + 1e-12
    assert sv.min() < 0.55 and sv.max() > 1.95  # the whole range is used
    assert np.all(np.abs(t) <= 10.0) and A.shape == (500, 2, 2)


def test_drop_arc_removes_a_contiguous_arc():
    pts = np.arange(100.0)[:, None] * np.ones((1, 2))
    out = drop_arc(pts, 0.1, seed=SEED)
    assert len(out) == 90
    steps = np.diff(out[:, 0]) % 100
    assert np.all(steps == 1)  # consecutive along the contour (cyclically)


def test_close_gap_bridges_a_missing_arc_by_its_chord():
    u = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = np.stack([np.cos(u), np.sin(u)], 1)
    open_arc = drop_arc(circle, 0.1, seed=SEED)
    closed = close_gap(open_arc)
    assert contour_is_closed(closed) and not contour_is_closed(open_arc)
    added = closed[len(open_arc):]
    a, b = open_arc[-1], open_arc[0]
    # the added points lie on the segment from the last point to the first, in order
    cross = (added[:, 0] - a[0]) * (b[1] - a[1]) - (added[:, 1] - a[1]) * (b[0] - a[0])
    assert np.allclose(cross, 0, atol=1e-12)
    s = (added - a) @ (b - a) / ((b - a) @ (b - a))
    assert np.all(np.diff(s) > 0) and 0 < s[0] and s[-1] < 1
    assert np.array_equal(close_gap(circle), circle)  # a closed contour is left alone
