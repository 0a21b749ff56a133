"""Coupled blocks (geometry.blocks, geometry.triangular) against independent oracles.

For every scene of examples/coupled: the plan's degrees of freedom equal the nullity of the
whole system's Jacobian at a floating-point solution found here by scipy's least squares from
random starts (numpy SVD rank, no planner); each goal holds at that solution; a false goal is
refuted with a counterexample that satisfies the scene's constraints, checked with the
classical formulas written out here.
"""

from __future__ import annotations

import functools
import random
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from bracketalg.geometry.blocks import InconsistentBlockError, block_plan, plan_with_blocks
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.formats.geo import parse_geo
from bracketalg.geometry.planner import plan
from bracketalg.geometry.strategy import Task, decide
from bracketalg.geometry.triangular import BlockProver
from bracketalg.geometry.verdicts import Status

COUPLED = Path(__file__).resolve().parents[2] / "examples" / "coupled"
#: the space scenes with the largest blocks (7 objects, 2 roots) take several seconds each
HEAVY = {"rhombus_space.geo", "square_space.geo"}
SCENES = [pytest.param(p.name, marks=pytest.mark.slow) if p.name in HEAVY else p.name
          for p in sorted(COUPLED.glob("*.geo"))]

#: a false goal per scene (each holds on some special instances only)
FALSE_GOALS = {
    "diagonals.geo": "equal_distance A B A D",
    "diagonals_space.geo": "equal_distance A B B C",
    "rectangle_example5.geo": "perpendicular A C B D",
    "rectangle_space.geo": "equal_distance A B A D",
    "rhombus.geo": "perpendicular A B A D",
    "rhombus_space.geo": "equal_distance A C B D",
    "square.geo": "parallel A C B D",
    "square_space.geo": "equal_distance A B A C",
}


# -- the oracle: the whole system in floating point, written from the classical formulas ----


def _sub(a, b):
    return [x - y for x, y in zip(a, b, strict=True)]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b, strict=True))


def _cross(u, v):
    if len(u) == 2:
        return [u[0] * v[1] - u[1] * v[0]]
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _residuals(kind: str, pts: list) -> list:
    """The constraint or goal on points (``.geo`` statements over points only)."""
    if kind == "parallel":
        a, b, c, d = pts
        return _cross(_sub(b, a), _sub(d, c))
    if kind == "perpendicular":
        a, b, c, d = pts
        return [_dot(_sub(b, a), _sub(d, c))]
    if kind == "equal_distance":
        a, b, c, d = pts
        return [_dot(_sub(a, b), _sub(a, b)) - _dot(_sub(c, d), _sub(c, d))]
    if kind == "midpoint":
        m, a, b = pts
        return [2 * x - y - z for x, y, z in zip(m, a, b, strict=True)]
    if kind == "concyclic":  # the 4x4 determinant |x^2+y^2, x, y, 1|
        return [np.linalg.det(np.array([[_dot(p, p), *p, 1] for p in pts], dtype=float))]
    if kind == "coplanar":
        a, b, c, d = pts
        return [np.linalg.det(np.array([_sub(b, a), _sub(c, a), _sub(d, a)], dtype=float))]
    raise AssertionError(kind)


def _statements(path: Path) -> tuple[int, list[str], list[tuple[str, list[str]]], list]:
    """(dimension, points, constraints, goals) read from the file's lines."""
    dim, points, cons, goals = 2, [], [], []
    for line in path.read_text().splitlines():
        words = line.split("#")[0].split()
        if not words:
            continue
        if words[0] == "dimension":
            dim = int(words[1])
        elif words[0] == "point":
            points += words[1:]
        elif words[0] == "prove":
            goals.append((words[1], words[2:]))
        else:
            cons.append((words[0], words[1:]))
    return dim, points, cons, goals


def _float_solutions(path: Path, seed: int = 0, want: int = 1):
    """Non-degenerate real solutions of the scene's constraints (points far apart)."""
    dim, points, cons, _ = _statements(path)
    rng = np.random.default_rng(seed)

    def unpack(x):
        return {p: list(x[dim * i:dim * (i + 1)]) for i, p in enumerate(points)}

    def fun(x):
        v = unpack(x)
        out = []
        for kind, args in cons:
            out += _residuals(kind, [v[a] for a in args])
        return np.array(out, dtype=float)

    found = []
    for _ in range(40):
        res = least_squares(fun, rng.uniform(-2, 2, dim * len(points)), xtol=1e-15,
                            ftol=1e-15, gtol=1e-15)
        v = unpack(res.x)
        corners = [p for p in "ABCD" if p in v]  # the quadrilateral: no three collinear
        flat = min(np.linalg.norm(_cross(_sub(v[b], v[a]), _sub(v[c], v[a])))
                   for i, a in enumerate(corners) for j, b in enumerate(corners[i + 1:], i + 1)
                   for c in corners[j + 1:])
        spread = min(np.linalg.norm(np.subtract(v[a], v[b]))
                     for i, a in enumerate(points) for b in points[i + 1:])
        if np.max(np.abs(res.fun)) < 1e-11 and spread > 0.05 and flat > 0.05:
            found.append((res.x, fun))
            if len(found) == want:
                return found, dim, points
    raise AssertionError("no non-degenerate float solution")


def _nullity(fun, x) -> int:
    """The corank of the numerical Jacobian of ``fun`` at ``x`` (central differences)."""
    h = 1e-6
    cols = []
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = h
        cols.append((fun(x + e) - fun(x - e)) / (2 * h))
    sv = np.linalg.svd(np.array(cols).T, compute_uv=False)
    rank = int(np.sum(sv > 1e-6 * max(sv[0], 1.0)))
    return len(x) - rank


@functools.cache
def _planned(name: str):
    """The scene and its plan with blocks (computed once per scene for all the tests)."""
    config = read_configuration(COUPLED / name)
    return config, plan_with_blocks(config)


# -- tests -----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", SCENES)
def test_scene_needs_a_block_and_its_dof_is_the_nullity_of_the_whole_system(name):
    config, pl = _planned(name)
    assert pl.blocks, "a coupled scene has no constructive order"
    (x, fun), = _float_solutions(COUPLED / name)[0]
    # the points alone: the auxiliary lines of the plan are determined by their points
    assert pl.free_parameters == _nullity(fun, x)
    assert pl.free_parameters == sum(
        o.dof for o in pl.objects.values() if o.block is None) + sum(b.dof for b in pl.blocks)


@pytest.mark.parametrize("name", SCENES)
def test_goals_hold_at_a_float_solution_and_are_proved(name):
    path = COUPLED / name
    found, dim, points = _float_solutions(path, seed=1, want=2)
    _, _, _, goals = _statements(path)
    for x, _ in found:
        v = {p: list(x[dim * i:dim * (i + 1)]) for i, p in enumerate(points)}
        for kind, args in goals:
            assert np.max(np.abs(_residuals(kind, [v[a] for a in args]))) < 1e-8
    config, pl = _planned(name)
    prover = BlockProver(config, pl)
    for goal in config.goals:
        r = prover.check(goal)
        assert r.holds and r.method == "probabilistic+exact", (goal, r.note)


def test_the_strategy_proves_example_5_through_its_block():
    result = decide(Task.of(read_configuration(COUPLED / "rectangle_example5.geo")))
    assert result.status == Status.PROVED and "coupled blocks" in result.note
    assert all(r.holds and r.failure_probability == 0.0 for r in result.goals)


@pytest.mark.parametrize("name", SCENES)
def test_a_false_goal_is_refuted_with_a_counterexample(name):
    path = COUPLED / name
    config, pl = _planned(name)
    prover = BlockProver(config, pl)
    goal = FALSE_GOALS[name]
    result = prover.check(goal)
    assert not result.holds
    ce = result.counterexample
    if ce["field"] == "QQ":  # exact rational points
        pts = {n: [Fraction(t) for t in v] for n, v in ce["exact"].items()}
        ok = lambda r: r == 0  # noqa: E731
    else:  # no rational instance found (a square root): the instance mod p
        p = int(ce["field"][3:-1])
        pts = ce["points"]
        ok = lambda r: r % p == 0  # noqa: E731
    _, _, cons, _ = _statements(path)
    for kind, args in cons:  # the counterexample is an instance of the scene, exactly
        assert all(ok(r) for r in _residuals(kind, [pts[a] for a in args])), (kind, args)
    kind, *args = goal.split()
    assert not all(ok(r) for r in _residuals(kind, [pts[a] for a in args]))


def test_constructive_configurations_keep_the_planners_plan():
    for text in ["dimension 2\npoint A B M\nmidpoint M A B",
                 "dimension 2\npoint A B C D M\nparallel A B C D\nparallel A D B C\n"
                 "midpoint M A C"]:
        cfg = parse_geo(text)
        ours, theirs = plan_with_blocks(cfg, seed=3), plan(cfg, seed=3)
        assert ours.blocks == () and ours.order == theirs.order
        assert ours.realization == theirs.realization and ours.to_json() == theirs.to_json()


def test_discover_finds_the_right_angle_in_component_a2_b_d_i_j():
    from bracketalg.geometry.discover import discover

    cfg = read_configuration(COUPLED / "rectangle_example5.geo")
    found = discover(cfg, 2, group="euclidean")
    support = {"A": 2, "B": 1, "D": 1, "I": 1, "J": 1}
    comp = [c for c in found.components if dict(c.support) == support]
    assert comp, "component A^2 B D I J searched"
    readings = [r for rel in comp[0].relations for r in rel.readings()]
    assert "perpendicular(A B, A D)" in readings
    assert all(rel.verified for rel in comp[0].relations)


def test_redundant_constraint_of_a_block_is_listed():
    # the square with its sides equal stated too: implied by the diagonals, so redundant
    text = ("dimension 2\npoint A B C D\nparallel A B C D\nparallel A D B C\n"
            "equal_distance A C B D\nperpendicular A C B D\nequal_distance A B B C")
    pl = plan_with_blocks(parse_geo(text))
    assert pl.blocks
    red = [str(c) for c in pl.redundant_constraints]
    assert len(red) == 1 and red[0].startswith("equal_distance")
    # consistent: still 4 parameters (a square on a given side has none, A B give 4)
    assert pl.free_parameters == 4


def test_inconsistent_configuration_names_its_smallest_block():
    # a parallelogram with equal diagonals that are parallel: no solution in general position
    text = ("dimension 2\npoint A B C D\nparallel A B C D\nparallel A D B C\n"
            "equal_distance A C B D\nparallel A C B D")
    with pytest.raises(InconsistentBlockError) as info:
        block_plan(parse_geo(text), max_backtracks=20)
    exc = info.value
    assert {"C", "D"} <= set(exc.objects) and "A" not in exc.objects
    assert "have no solution" in str(exc) and "parallel line_A_C line_B_D" in str(exc)
    assert set(exc.built) <= {"A", "B", "line_A_B"}


def test_search_budget_gives_up_without_a_deadline_error():
    text = ("dimension 2\npoint A B C D\nparallel A B C D\nparallel A D B C\n"
            "equal_distance A C B D\nparallel A C B D")
    with pytest.raises(InconsistentBlockError, match="within 0.01 s"):
        block_plan(parse_geo(text), seconds=0.01)


@pytest.mark.parametrize("name", ["rectangle_example5.geo", "square.geo", "diagonals_space.geo"])
def test_real_witness_satisfies_the_scene_and_its_goals(name):
    from bracketalg.geometry.witness import real_witness

    _, pl = _planned(name)
    w = real_witness(pl, random.Random(3))
    _, _, cons, goals = _statements(COUPLED / name)
    for kind, args in cons + goals:  # the classical formulas, at the real coordinates
        assert np.max(np.abs(_residuals(kind, [w[a] for a in args]))) < 1e-7, (kind, args)
