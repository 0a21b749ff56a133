"""Constraint and bracket residuals: values against direct formulas, Jacobians against
central finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.adjust.relations import BracketRelations, constraint_jacobian
from bracketalg.errors import InputError
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.config import Configuration


def test_bracket_relations_values_and_jacobian():
    exprs = [parse_bracket_expression(t) for t in
             ("|a b c d|", "|a b c d| |a b c e| - 2 |a b d e| Q(c, e)", "H(a) Q(a, b)")]
    names = ["a", "b", "c", "d", "e"]
    rel = BracketRelations(exprs, names)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(5, 3))

    def bracket(*idx):
        return np.linalg.det(np.hstack([X[list(idx)], np.ones((4, 1))]))

    values, (rows, cols, vals) = rel.evaluate(X)
    assert values[0] == pytest.approx(bracket(0, 1, 2, 3))
    assert values[1] == pytest.approx(bracket(0, 1, 2, 3) * bracket(0, 1, 2, 4)
                                      - 2 * bracket(0, 1, 3, 4) * X[2] @ X[4])
    assert values[2] == pytest.approx(X[0] @ X[1])
    J = np.zeros((3, 15))
    np.add.at(J, (rows, cols), vals)
    h = 1e-6
    for k in range(15):
        d = np.zeros(15)
        d[k] = h
        fd = (rel.evaluate(X + d.reshape(5, 3))[0] - rel.evaluate(X - d.reshape(5, 3))[0]) / (2 * h)
        assert np.allclose(J[:, k], fd, atol=1e-6)


def test_constraint_jacobian_against_finite_differences():
    cfg = Configuration.build(3, [("P", "point"), ("l", "line"), ("m", "line"), ("H", "plane")],
                              [("on", "P", "l"), ("parallel", "l", "m"), ("on", "l", "H"),
                               ("perpendicular", "m", "H")])
    rng = np.random.default_rng(1)
    values = {"P": rng.normal(size=3), "l": rng.normal(size=4), "m": rng.normal(size=4),
              "H": rng.normal(size=3)}
    for c in cfg.constraints:
        g, J = constraint_jacobian(cfg, c, values)
        col = 0
        for a in dict.fromkeys(c.args):
            for i in range(len(values[a])):
                plus = {**values, a: values[a] + np.eye(len(values[a]))[i] * 1e-6}
                minus = {**values, a: values[a] - np.eye(len(values[a]))[i] * 1e-6}
                fd = (constraint_jacobian(cfg, c, plus)[0]
                      - constraint_jacobian(cfg, c, minus)[0]) / 2e-6
                assert np.allclose(J[:, col], fd, atol=1e-7), (c, a, i)
                col += 1


def test_distance_constraints_are_refused():
    cfg = Configuration.build(3, [(x, "point") for x in "abcd"],
                              [("equal_distance", "a", "b", "c", "d")])
    values = {x: np.zeros(3) for x in "abcd"}
    with pytest.raises(InputError, match="not affine"):
        constraint_jacobian(cfg, cfg.constraints[0], values)
