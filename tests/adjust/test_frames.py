"""Charts and the solver's frame: round trips against the charts' defining equations."""

from __future__ import annotations

import numpy as np

from bracketalg.adjust.frames import (
    choose_frame,
    line_from_chart,
    line_to_chart,
    plane_from_chart,
    plane_to_chart,
)


def test_charts_satisfy_their_equations():
    rng = np.random.default_rng(0)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    X = rng.normal(size=3)
    d = -n @ X
    h = plane_to_chart(n, d)
    assert np.isclose(h @ X + 1, 0)  # h . x + 1 = 0
    n2, d2 = plane_from_chart(h)
    assert np.allclose(n2 * np.sign(d2 / d), n) and np.isclose(abs(d2), abs(d))
    p, u = rng.normal(size=3), rng.normal(size=3)
    l1, l2, l3, l4 = line_to_chart(p, u)
    for t in (-1.0, 2.0):  # points of the line satisfy x = l1 + l3 z, y = l2 + l4 z
        x, y, z = p + t * u
        assert np.isclose(x, l1 + l3 * z) and np.isclose(y, l2 + l4 * z)
    q, v = line_from_chart(np.array([l1, l2, l3, l4]))
    assert np.isclose(abs(v @ u) / np.linalg.norm(u), 1) and np.isclose(q @ v, 0)


def test_frame_keeps_planes_off_the_origin_and_lines_off_horizontal():
    X = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    planes = {"z0": (np.array([0, 0, 1.0]), 0.0), "x0": (np.array([1.0, 0, 0]), 0.0)}
    lines = {"x": (np.zeros(3), np.array([1.0, 0, 0]))}
    frame = choose_frame(X, planes, lines, seed=1)
    for n, d in planes.values():
        assert abs(frame.plane_to_frame(n, d)[1]) > 0.3
    assert abs((frame.Q @ lines["x"][1])[2]) > 0.2
    Y = frame.to_frame(X)
    assert np.allclose(frame.from_frame(Y), X)
    n, d = frame.plane_to_frame(*planes["z0"])
    assert np.allclose(Y[:3] @ n + d, 0)  # the points of z = 0 stay on the moved plane
