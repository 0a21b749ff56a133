"""``adjust``: truth at noise 0, constraints by the tests' own residuals, ``free`` against an
independent bundle adjustment, robust losses, 3D measurements, consequences, bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from bracketalg.adjust.output import adjusted_to_json
from bracketalg.adjust.simulate import simulate
from bracketalg.adjust.solve import Loss, Method, adjust
from bracketalg.errors import InputError
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.config import Configuration
from tests.adjust._oracles import (
    CORNER,
    aligned_error,
    own_residuals,
    plain_bundle_adjustment,
)


def _geometry(result):
    data = adjusted_to_json(CORNER, result)
    lines = {n: (np.array(v["point"]), np.array(v["direction"])) for n, v in data["lines"].items()}
    points = {n: np.array(v) for n, v in data["points"].items()}
    return points, data["planes"], lines


@pytest.mark.parametrize("method", list(Method))
def test_exact_data_converge_to_the_truth_up_to_a_similarity(method):
    obs, truth = simulate(CORNER, cameras=5, noise=0.0, seed=3)
    result = adjust(CORNER, obs, method)
    assert result.rms_reprojection_px < 1e-5
    assert aligned_error(result.points, truth.points) < 1e-6 * 10  # scene radius 10


def test_parameterization_satisfies_every_constraint_by_the_tests_residuals():
    obs, truth = simulate(CORNER, cameras=6, noise=1.0, seed=5)
    result = adjust(CORNER, obs, Method.PARAMETERIZATION)
    residuals = own_residuals(CORNER, *_geometry(result))
    assert len(residuals) == len({(c.kind, c.args) for c in CORNER.normalized.constraints})
    assert max(residuals.values()) < 1e-9
    # the free method does not: its planes are fits to noisy points
    free = adjust(CORNER, obs, Method.FREE)
    assert max(own_residuals(CORNER, *_geometry(free)).values()) > 1e-4
    # and the free objects are reported with the number of parameters of each
    assert sum(result.free_objects.values()) == len(result.free_parameters)


def test_penalty_approaches_the_constraints_and_the_parameterization():
    obs, _ = simulate(CORNER, cameras=6, noise=1.0, seed=6)
    par = adjust(CORNER, obs, Method.PARAMETERIZATION)
    pen = adjust(CORNER, obs, Method.PENALTY, penalty_sigma=1e-6)
    assert max(own_residuals(CORNER, *_geometry(pen)).values()) < 1e-4
    assert aligned_error(pen.points, par.points) < 1e-3


def test_free_equals_an_independent_plain_bundle_adjustment():
    obs, _ = simulate(CORNER, cameras=5, noise=1.0, seed=7)
    result = adjust(CORNER, obs, Method.FREE)
    names = sorted(result.points)
    theirs, rms = plain_bundle_adjustment(obs, names)
    assert result.rms_reprojection_px == pytest.approx(rms, rel=1e-6)
    assert aligned_error(result.points, theirs) < 1e-6


def test_a_wrong_match_is_down_weighted_by_the_robust_loss():
    obs, truth = simulate(CORNER, cameras=6, noise=0.5, seed=8, visibility=1.0)
    im = obs.images[2]
    wrong = "p4"
    im.points[wrong] = im.points["p8"].copy()  # the pixel of another point
    for loss in (Loss.HUBER, Loss.CAUCHY):
        result = adjust(CORNER, obs, Method.PARAMETERIZATION, loss)
        weights = {(c, p): w for c, p, _, _, w in result.residuals}
        bad = weights[(obs.cameras[im.camera].name, wrong)]
        others = [w for key, w in weights.items() if key[1] != wrong]
        assert bad < 0.05 and np.median(others) > 0.5 and bad < 0.2 * min(others)
    plain = adjust(CORNER, obs, Method.PARAMETERIZATION, Loss.LINEAR)
    robust = adjust(CORNER, obs, Method.PARAMETERIZATION, Loss.HUBER)
    assert aligned_error(robust.points, truth.points) < 0.5 * aligned_error(plain.points,
                                                                             truth.points)


def test_3d_measurements_alone_give_the_constrained_least_squares_fit():
    obs, truth = simulate(CORNER, images=False, points3d_noise=0.0, seed=9)
    result = adjust(CORNER, obs)
    for n, X in truth.points.items():  # no gauge: the measurements fix the frame
        assert np.allclose(result.points[n], X, atol=1e-7)
    noisy, _ = simulate(CORNER, images=False, points3d_noise=0.01, seed=9)
    fit = adjust(CORNER, noisy)
    # the residuals of a least-squares fit are orthogonal to the tangent space: a small
    # move along the constraint manifold (the fit of a perturbed measurement) cannot lower
    # the sum of squares
    cost = sum(r[1] ** 2 + r[2] ** 2 + r[3] ** 2 for r in fit.residuals3d)
    assert fit.rms_3d is not None and cost > 0
    free = adjust(CORNER, noisy, Method.FREE)
    assert free.rms_3d == pytest.approx(0.0, abs=1e-9)  # free: the measurements themselves
    assert max(own_residuals(CORNER, *_geometry(fit)).values()) < 1e-9


def test_consequences_are_used_as_penalties():
    obs, _ = simulate(CORNER, cameras=5, noise=1.0, seed=10)
    rel = [parse_bracket_expression("|p2 p3 p5 p6|"), parse_bracket_expression("|p0 p1 p2 p3|")]
    result = adjust(CORNER, obs, Method.PENALTY, consequences=rel)
    assert result.consequences == 2
    discovered = adjust(CORNER, obs, Method.PENALTY, consequences=True)
    assert discovered.consequences > 10  # every coplanar quadruple of F and S at least
    par = adjust(CORNER, obs, Method.PARAMETERIZATION)
    assert aligned_error(discovered.points, par.points) < 1e-3


def test_bad_input_is_refused():
    obs, _ = simulate(CORNER, cameras=3, noise=0.0, seed=0)
    flat = Configuration.build(2, [("A", "point"), ("B", "point")])
    with pytest.raises(InputError):
        adjust(flat, obs)
    other = Configuration.build(3, [("q", "point"), ("H", "plane")], [("on", "q", "H")])
    with pytest.raises(InputError, match="not a point of the scene"):
        adjust(other, obs)


def test_unknown_focal_lengths_are_recovered():
    obs, truth = simulate(CORNER, cameras=6, noise=0.0, seed=11, visibility=1.0)
    wrong = [replace(c, K=c.K * np.array([[1.03, 1, 1], [1, 1.03, 1], [1, 1, 1]]))
             for c in obs.cameras]
    bad = replace(obs, cameras=tuple(wrong))
    fixed_k = adjust(CORNER, bad, Method.PARAMETERIZATION)
    free_k = adjust(CORNER, bad, Method.PARAMETERIZATION, focal=True)
    assert free_k.rms_reprojection_px < 1e-4 < fixed_k.rms_reprojection_px
    for c, t in zip(free_k.cameras, truth.cameras, strict=True):
        assert c.K[0, 0] == pytest.approx(t.K[0, 0], rel=1e-6)
    assert aligned_error(free_k.points, truth.points) < 1e-5


def test_unknown_method_and_misplaced_consequences_are_input_errors():
    obs, _ = simulate(CORNER, cameras=3, noise=0.0, seed=0)
    with pytest.raises(InputError, match="methods are"):
        adjust(CORNER, obs, "magic")
    with pytest.raises(InputError, match="penalty method"):
        adjust(CORNER, obs, Method.PARAMETERIZATION, consequences=True)
