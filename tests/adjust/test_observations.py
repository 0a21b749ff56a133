"""``bracketalg.observations/1``: round trip, and errors located at file:line:column."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bracketalg.adjust.observations import (
    observations_to_json,
    read_observations,
    write_observations,
)
from bracketalg.adjust.simulate import simulate
from bracketalg.errors import InputError, SchemaError
from tests.adjust._oracles import CORNER

GOOD = {
    "schema": "bracketalg.observations/1",
    "cameras": [{"name": "c0", "K": [[800, 0, 320], [0, 800, 240], [0, 0, 1]],
                 "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [0, 0, 5]}],
    "images": [{"camera": "c0", "points": {"p0": [10.5, 20.0]}}],
    "points3d": {"p1": [1, 2, 3]},
    "sigma": 0.5,
}


def _write(tmp_path, data, name="obs.json"):
    path = tmp_path / name
    path.write_text(json.dumps(data, indent=1))
    return path


def test_round_trip_of_simulated_observations(tmp_path):
    obs, _ = simulate(CORNER, cameras=3, noise=1.0, seed=0, points3d_noise=0.01)
    path = tmp_path / "o.json"
    write_observations(path, obs)
    back = read_observations(path, points=CORNER.normalized.kinds)
    a, b = observations_to_json(back), observations_to_json(obs)
    assert a["images"] == b["images"] and a["points3d"] == b["points3d"]
    for c, d in zip(back.cameras, obs.cameras, strict=True):
        assert c.name == d.name and np.allclose(c.R, d.R, atol=1e-15)
        assert np.array_equal(c.t, d.t) and np.array_equal(c.K, d.K)


def test_a_good_file_reads(tmp_path):
    obs = read_observations(_write(tmp_path, GOOD))
    assert obs.sigma == 0.5 and obs.cameras[0].name == "c0"
    assert np.allclose(obs.cameras[0].centre, [0, 0, -5])
    assert obs.observed_points == ["p0", "p1"] and obs.views("p0") == 1


def _error(tmp_path, data, **kw) -> str:
    with pytest.raises(InputError) as info:
        read_observations(_write(tmp_path, data), **kw)
    return str(info.value)


def test_errors_carry_the_line_and_column_of_the_value(tmp_path):
    bad = json.loads(json.dumps(GOOD))
    bad["cameras"][0]["R"] = [[1, 0, 0], [0, 2, 0], [0, 0, 1]]
    msg = _error(tmp_path, bad)
    text = (tmp_path / "obs.json").read_text().splitlines()
    line = next(i for i, t in enumerate(text, 1) if '"R"' in t)
    assert f"obs.json:{line}:" in msg and "not a rotation" in msg
    bad = json.loads(json.dumps(GOOD))
    bad["images"][0]["points"]["p0"] = [1, "x"]
    assert "images[0].points.p0[1]: expected a finite number" in _error(tmp_path, bad)
    bad = json.loads(json.dumps(GOOD))
    bad["images"][0]["camera"] = "c9"
    assert "unknown camera 'c9'" in _error(tmp_path, bad)
    assert "not an object of the scene" in _error(tmp_path, GOOD, points={"p0": "point"})
    assert "is a plane, not a point" in _error(tmp_path, GOOD,
                                              points={"p0": "point", "p1": "plane"})


def test_syntax_errors_and_wrong_schema(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"schema": "bracketalg.observations/1",\n "cameras": [,]}')
    with pytest.raises(InputError, match=r"broken.json:2:\d+: not valid JSON"):
        read_observations(path)
    with pytest.raises(SchemaError):
        read_observations(_write(tmp_path, dict(GOOD, schema="other/1")))
    empty = {"schema": "bracketalg.observations/1"}
    assert "no measurements" in _error(tmp_path, empty)


def test_measured_planes_read_with_a_unit_normal_and_round_trip(tmp_path):
    data = dict(GOOD, planes3d={"H": [0, 0, 2, -4]}, sigma_plane=0.002)
    obs = read_observations(_write(tmp_path, data))
    assert np.allclose(obs.planes3d["H"], [0, 0, 1, -2]) and obs.sigma_plane == 0.002
    back = observations_to_json(obs)
    assert back["planes3d"] == {"H": [0.0, 0.0, 1.0, -2.0]} and back["sigma_plane"] == 0.002


def test_measured_plane_errors_are_located(tmp_path):
    msg = _error(tmp_path, dict(GOOD, planes3d={"H": [0, 0, 0, 1]}))
    assert "planes3d.H" in msg and "normal" in msg
    msg = _error(tmp_path, dict(GOOD, planes3d={"H": [0, 0, 1]}))
    assert "planes3d.H" in msg
    assert "sigma_plane" in _error(tmp_path, dict(GOOD, sigma_plane=0))
    kinds = {"p0": "point", "p1": "point", "H": "plane"}
    assert "not a plane" in _error(tmp_path, dict(GOOD, planes3d={"p1": [0, 0, 1, 0]}),
                                   points=kinds)
