"""AlphaGeometry configurations the planner used to call degenerate (issue 10).

Each problem states a classical fact (the oracle): the perpendiculars at a point to one line
are one line; the diagonals of a square meet at its centre, |ab|^2 = 2 |ao|^2; the bisector
from the apex of an isosceles triangle is perpendicular to the base; the inscribed angle is
half the central angle; Thales; Menelaus.  The fixes under test: sugar lines and auxiliary
points that every order puts on another object are that object (``Plan.identified``), an
isosceles bisector is the median, ``on_dia`` is the circle on the diameter.
"""

from __future__ import annotations

import pytest

from bracketalg.alphageometry import make_prover, parse_problem, prove_problem
from bracketalg.alphageometry import translate as ag_translate


def _status(text: str) -> str:
    return prove_problem(parse_problem(text)).status


@pytest.mark.parametrize(
    "text",
    [
        # two perpendiculars at a to ab: one line (sugar lines identified)
        "o a = segment o a; b = on_tline b a a o; o1 = on_tline o1 a a b ? coll o1 a o",
        # the intersection of the diagonals is the midpoint of ac (an auxiliary point)
        "a b c d = isquare a b c d; o = intersection_ll o a c b d ? r2const a b a o 2/1",
        # |ob| = |oa|: the internal bisector at o goes through the midpoint of ab
        "a o = segment a o; b = eqdistance b o o a; x = angle_bisector x a o b ? perp o x a b",
        # the point c seeing ab under half the central angle is on the circle
        "a o = segment a o; b = eqdistance b o o a; x = angle_bisector x a o b; "
        "c = eqangle3 c a b o a x ? cong o c o a",
        # Thales: x on the circle with diameter ab (and on a circle through a)
        "a b = segment a b; o = free o; x = on_dia x a b, on_circle x o a ? perp x a x b",
        # the tangent point from a to the circle (o, |ob|)
        "a = free a; o b = segment o b; x = on_dia x a o, on_circle x o b ? perp a x o x",
    ],
)
def test_configurations_once_degenerate_are_proved(text):
    assert _status(text) == "proved"


def test_identified_objects_are_reported_on_the_plan():
    tr = ag_translate(
        parse_problem("a b c d = isquare a b c d; o = intersection_ll o a c b d ? midp o a c")
    )
    plan = make_prover(tr).plan
    assert plan.identified == (("o", "_a1"),)  # _a1: the midpoint of ac, built first
    assert plan.realization["o"] == plan.realization["_a1"]


def test_a_false_goal_is_never_proved_where_objects_are_identified():
    # o1 a is perpendicular to a b, not parallel
    text = "o a = segment o a; b = on_tline b a a o; o1 = on_tline o1 a a b ? para o1 a a b"
    assert _status(text) in ("refuted", "undecided")


@pytest.mark.slow
def test_menelaus_with_apollonius_points():
    # |af| / |fb| = |bd| / |dc| = 1/2 on the lines: |ce| / |ea| = 4 (Menelaus, unsigned),
    # whichever of the two points of each Apollonius circle the planner takes
    text = (
        "a b c = triangle a b c; f = on_line f a b, rconst2 f a b 1/2; "
        "d = on_line d b c, rconst2 d b c 1/2; e = on_line e d f, on_line e c a "
        "? rconst c e a e 4/1"
    )
    assert _status(text) == "proved"


KISS = ("o = free o; w = lconst w o 5; a = lconst a o 3; b = lconst b w 2; "
        "x y z i = cc_tangent x y z i o a w b ? perp x y y o")


def test_named_points_are_never_made_equal_through_an_auxiliary_one():
    # circles (o, 3) and (w, 2) with |ow| = 5 touch; their external tangents touch them at
    # distinct points x != y (numerically below), where xy is perpendicular to wy, not to yo
    import math

    r1, r2, d = 3.0, 2.0, 5.0
    e = d * r1 / (r1 - r2)  # the external homothety centre on the axis ow, o = (0, 0)
    ang = math.acos(r1 / e)  # the tangent point x = r1 (cos, sin) seen from the centre
    x = (r1 * math.cos(ang), r1 * math.sin(ang))
    y = (d + r2 * math.cos(ang), r2 * math.sin(ang))
    assert math.dist(x, y) > 1
    xy, yo = (y[0] - x[0], y[1] - x[1]), (-y[0], -y[1])
    assert abs(xy[0] * yo[0] + xy[1] * yo[1]) > 1  # the goal is false
    # the plan identified the four tangent points with the homothety centre (the kiss point):
    # a degenerate configuration that made the false goal hold; now it is not proved
    assert _status(KISS) != "proved"
    tr = ag_translate(parse_problem(KISS))
    try:
        pl = make_prover(tr, 0).plan
    except Exception:  # no non-degenerate order at all: fine
        return
    aux = {o.name for o in pl.config.objects if o.auxiliary}
    targets = [m for n, m in pl.identified if n not in aux]
    assert len(targets) == len(set(targets)) and not set(targets) - aux
