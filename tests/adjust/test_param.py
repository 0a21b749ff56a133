"""The constructive order as a parameterization: its Jacobian against finite differences,
and every constraint holding at random parameters (the tests' own residuals)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bracketalg.adjust.param import Parameterization
from bracketalg.errors import InputError
from bracketalg.geometry.config import Configuration, read_configuration
from bracketalg.geometry.dof import ncoords
from bracketalg.geometry.planner import plan
from tests.adjust._oracles import own_residuals

ARCADES = Path(__file__).resolve().parents[2] / "examples" / "place_des_arcades.mpl"


@pytest.fixture(scope="module")
def arcades():
    config = read_configuration(ARCADES)
    the_plan = plan(config, seed=0)
    rng = np.random.default_rng(1)
    guess = {o.name: rng.normal(size=ncoords(o.kind, 3)) for o in the_plan.config.objects}
    return config, Parameterization(the_plan, guess)


def _geometry(config, values):
    """Charts (``h . x + 1 = 0``; ``x = l1 + l3 z, y = l2 + l4 z``) to plain geometry."""
    points, planes, lines = {}, {}, {}
    for o in config.normalized.objects:
        v = values[o.name]
        if o.kind == "point":
            points[o.name] = v
        elif o.kind == "plane":
            planes[o.name] = [v[0], v[1], v[2], 1.0]
        else:
            lines[o.name] = (np.array([v[0], v[1], 0.0]), np.array([v[2], v[3], 1.0]))
    return points, planes, lines


def test_the_arcades_have_30_parameters_and_every_constraint_holds(arcades):
    config, param = arcades
    assert param.nparams == param.plan.free_parameters == 30
    rng = np.random.default_rng(2)
    for _ in range(3):
        theta = param.initial + 0.05 * rng.normal(size=param.nparams)
        res = own_residuals(config, *_geometry(config, param.evaluate(theta)))
        distinct = {(c.kind, c.args) for c in config.normalized.constraints}
        assert len(res) == len(distinct)  # redundant ones included
        assert max(res.values()) < 1e-9


def test_the_jacobian_equals_central_finite_differences(arcades):
    _, param = arcades
    theta = param.initial
    _, J = param.jacobian(theta)
    h = 1e-6
    for k in range(param.nparams):
        d = np.zeros(param.nparams)
        d[k] = h
        plus, minus = param.evaluate(theta + d), param.evaluate(theta - d)
        fd = np.concatenate([(plus[n] - minus[n]) / (2 * h) for n in param.order])
        scale = 1 + np.abs(fd).max()
        assert np.abs(fd - J[:, k]).max() < 1e-6 * scale, param.free_parameters[k]


def test_free_coordinates_are_named_and_counted(arcades):
    _, param = arcades
    names = param.free_parameters
    assert len(names) == 30 and len(set(names)) == 30
    assert sum(param.free_objects.values()) == 30
    assert param.free_objects[param.order[0]] == 3  # the first point is free


def test_spheres_and_plane_scenes_are_refused():
    cfg = Configuration.build(3, [("A", "point"), ("s", "sphere")], [("on", "A", "s")])
    with pytest.raises(InputError, match="not spheres"):
        Parameterization(plan(cfg), {})
    flat = Configuration.build(2, [("A", "point"), ("l", "line")], [("on", "A", "l")])
    with pytest.raises(InputError, match="3D scene"):
        Parameterization(plan(flat), {})
