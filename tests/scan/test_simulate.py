"""The simulator against closed-form ray/plane intersections, occlusion and noise statistics."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.errors import SchemaError
from bracketalg.scan.simulate import parse_polyhedra, simulate

BOX = {"box": {"center": [5, 0.3, -0.2], "size": [1, 2, 1.5], "yaw": 30}}


def _scene(parts, noise=None, grid=None, extra=()):
    return parse_polyhedra({
        "schema": "bracketalg.polyhedra/1",
        "grid": grid or {"elevation": [-15, 15, 40], "azimuth": [-20, 20, 50]},
        "noise": noise or {"sigma": 0.0},
        "objects": [{"name": "a", "parts": parts}, *extra],
    })


def test_ranges_are_the_exact_intersections_with_the_front_face():
    s = _scene([BOX])
    r, lab, scan = simulate(s)
    # the box's front face for yaw 30: normal (-cos 30, -sin 30, 0) through centre - 0.5 n
    c = np.array([5, 0.3, -0.2])
    n = -np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    p0 = c + 0.5 * n
    hit = lab >= 0
    front = np.array([np.allclose(s.planes[k][0], n) for k in lab[hit]])
    d = scan.points[hit][front] / r[hit][front][:, None]
    t = (p0 @ n) / (d @ n)
    assert front.sum() > 100
    assert np.allclose(r[hit][front], t, rtol=0, atol=1e-12)
    # every hit lies on the boundary of the box (inside within 1e-9, outside within -1e-9)
    pts = scan.points[hit]
    assert s.inside(pts, margin=-1e-9).all() and not s.inside(pts, margin=1e-9).any()


def test_nearer_object_occludes():
    near = {"name": "b", "parts": [{"box": {"center": [3, 0.3, -0.2], "size": [0.2, 0.4, 0.4]}}]}
    s = _scene([BOX], extra=[near])
    r, lab, _ = simulate(s)
    owner = np.array([s.planes[k][2] for k in lab[lab >= 0]])
    assert (owner == 1).sum() > 10
    assert r[lab >= 0][owner == 1].max() < 3.0


def test_noise_and_dropout_statistics():
    wall = [{"box": {"center": [6, 0, 0], "size": [0.5, 20, 20]}}]
    clean, lab, _ = simulate(_scene(wall))
    noisy, lab2, _ = simulate(_scene(wall, {"sigma": 0.01, "dropout": 0.2, "seed": 3}))
    kept = np.isfinite(noisy)
    assert abs(kept.mean() - 0.8) < 0.05
    err = (noisy - clean)[kept]
    assert abs(err.std() - 0.01) < 0.001 and abs(err.mean()) < 0.001
    assert (lab2[~kept] == -1).all()


def test_l_block_parts_share_their_coplanar_faces():
    base = {"box": {"center": [5, 0, -0.8], "size": [0.8, 0.4, 0.4]}}
    top = {"box": {"center": [5.2, 0, -0.45], "size": [0.4, 0.4, 0.3]}}
    s = _scene([base, top])
    assert len(s.planes) == 6 + 6 - 3  # the two y-faces and the +x face are shared
    wedge = _scene([{"wedge": {"center": [4, 0, 0], "size": [1, 1, 1]}}])
    assert len(wedge.planes) == 5


@pytest.mark.parametrize("bad, message", [
    ({"schema": "x"}, "expected schema"),
    ({"schema": "bracketalg.polyhedra/1", "objects": []}, "non-empty"),
    ({"schema": "bracketalg.polyhedra/1", "objects": [{"parts": [{"cone": {}}]}]}, "unknown part"),
    ({"schema": "bracketalg.polyhedra/1",
      "objects": [{"parts": [{"box": {"center": [0, 0, 0], "size": [1, 1, 1]}}]}]}, "inside"),
    ({"schema": "bracketalg.polyhedra/1",
      "objects": [{"parts": [{"box": {"center": [3, 0, 0], "size": [1, -1, 1]}}]}]}, "positive"),
    ({"schema": "bracketalg.polyhedra/1", "noise": {"sigma": "big"},
      "objects": [{"parts": [BOX]}]}, "finite number"),
])
def test_schema_errors(bad, message):
    with pytest.raises(SchemaError, match=message):
        parse_polyhedra(bad)
