"""geometry.witness: real branches of plans with blocks, and sign goals decided on them.

Oracles: each branch satisfies the scene's constraints written out here from the classical
formulas (numpy), its angle at B is computed here; the strategy's verdicts name the branch
on which they hold, and a false orientation is refuted at a real instance checked here.
"""

from __future__ import annotations

import random
import re
from pathlib import Path

import numpy as np

from bracketalg.geometry.blocks import block_plan
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.goals import parse_goal
from bracketalg.geometry.strategy import Task, decide
from bracketalg.geometry.verdicts import GoalStatus, Status
from bracketalg.geometry.witness import block_signs, real_branches

RHOMBUS = Path(__file__).resolve().parents[2] / "examples" / "coupled" / "rhombus.geo"


def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def _rhombus_residuals(a, b, c, d):
    """AB // CD, AD // BC, AC perpendicular to BD."""
    return [_cross(b - a, d - c), _cross(d - a, c - b), np.dot(c - a, d - b)]


def test_the_two_real_branches_of_the_rhombus_differ_by_the_angle_at_b():
    pl = block_plan(read_configuration(RHOMBUS))
    brs = real_branches(pl, random.Random(0))
    assert len(brs) == 2 and all(len(b.choices) == 1 for b in brs)
    angles = []
    for b in brs:
        a, bb, c, d = (np.array(b.values[n]) for n in "ABCD")
        assert max(abs(r) for r in _rhombus_residuals(a, bb, c, d)) < 1e-8
        angles.append(np.dot(a - bb, c - bb))
    assert angles[0] * angles[1] < 0  # one branch obtuse at B, the other acute
    goals = [parse_goal("obtuse A B C", pl.config), parse_goal("acute A B C", pl.config)]
    obtuse, acute = block_signs(pl, goals, [], seed=0)
    assert obtuse.status == acute.status == GoalStatus.DIAGRAM
    k = 1 + int(angles[1] < 0)  # the branch where the angle is obtuse
    assert re.search(f"holds on .*real root {k} of 2; it fails on .*real root {3 - k} of 2",
                     obtuse.note)
    assert re.search(f"holds on .*real root {3 - k} of 2", acute.note)


def test_sign_goals_through_blocks_in_the_strategy_true_and_false():
    config = read_configuration(RHOMBUS)
    goals = tuple(parse_goal(t, config) for t in
                  ("equal_distance A B A D", "sameclock A B C A C D", "sameclock A B C A C B"))
    res = decide(Task.of(config, goals), seed=0, exact=False)
    assert res.status == Status.REFUTED
    eq, true_sign, false_sign = res.goals
    assert eq.holds and true_sign.status == GoalStatus.DIAGRAM
    assert false_sign.status == GoalStatus.REFUTED
    # the counterexample: a real rhombus on which A B C and A C B turn the same way fails
    pts = eval_points(false_sign.note)
    a, b, c, d = (np.array(pts[n]) for n in "ABCD")
    assert max(abs(r) for r in _rhombus_residuals(a, b, c, d)) < 1e-4
    assert _cross(b - a, c - a) * _cross(c - a, b - a) < 0


def eval_points(note: str) -> dict:
    """The points of a refutation's note (``{'A': [x, y], ...}``), parsed here."""
    out = {}
    for name, x, y in re.findall(r"'(\w+)': \[(-?[\d.e-]+), (-?[\d.e-]+)\]", note):
        out[name] = [float(x), float(y)]
    return out
