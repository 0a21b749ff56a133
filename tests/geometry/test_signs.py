"""Sign and non-degeneracy goals (``bracketalg.geometry.signs``).

Oracles: exact evaluation at random rational points (the sign of a substituted polynomial,
of the odd part), classical facts (a midpoint halves a triangle's area with its orientation;
the midpoint of a segment sees it under a straight angle; the midline is parallel to the
base; the parallelogram law and Apollonius' median formula), and, for every proved sign
goal, exact signs at random rational instances of the configuration.
"""

from __future__ import annotations

import random
from fractions import Fraction

import flint
import pytest

from bracketalg.alphageometry import (
    make_prover,
    parse_problem,
    prove_problem,
    translate,
)
from bracketalg.geometry.goals import is_inequality_goal
from bracketalg.geometry.signs import (
    definite_sign,
    odd_part,
    rational_sign_survey,
    substitute_keeping_sign,
)

CTX = flint.fmpz_mpoly_ctx.get(("x", "y", "z"), "degrevlex")
X, Y, Z = CTX.gens()


def _sign(v) -> int:
    return (v > 0) - (v < 0)


def _random_points(rng, count=40):
    for _ in range(count):
        yield [Fraction(rng.randrange(-50, 51), rng.randrange(1, 9)) for _ in range(3)]


def _eval(poly, pt) -> Fraction:
    """``poly`` at a rational point, term by term in exact fractions."""
    total = Fraction(0)
    for exps, c in poly.to_dict().items():
        term = Fraction(int(c))
        for v, e in zip(pt, exps, strict=True):
            term *= v ** int(e)
        total += term
    return total


def test_substitution_keeps_the_sign():
    rng = random.Random(5)
    poly = X**3 * Y - 2 * X * Z + Y**2 - 7
    num, den = Y - 3 * Z, Y * Z + 1
    out = substitute_keeping_sign(poly, 0, num, den)
    assert out.degrees()[0] == 0
    for pt in _random_points(rng):
        d = _eval(den, pt)
        if d == 0:
            continue
        exact = _eval(poly, [_eval(num, pt) / d, pt[1], pt[2]])  # poly at x = num/den
        assert _sign(_eval(out, pt)) == _sign(exact)


def test_odd_part_and_definite_quadratics():
    rng = random.Random(6)
    poly = -3 * (X - Y) ** 2 * (X + Z) * (Y**2 + 1) ** 3
    part = odd_part(poly)
    for pt in _random_points(rng):
        v = _eval(poly, pt)
        if v != 0:
            assert _sign(_eval(part, pt)) == _sign(v)
    assert definite_sign(5 * (X**2 + Y**2) * ((X - Z) ** 2 + (Y + 1) ** 2)) == 1
    assert definite_sign(-(X**2 - 2 * X * Y + 2 * Y**2 + 1) * (Z - 1) ** 2) == -1
    assert definite_sign(X**2 - Y**2 + 1) is None  # indefinite
    # (xz + 1)^2 + (yz)^2: quartic, shown by 4AC - B^2 = 4 y^2 in the variable z
    quartic = (X * Z + 1) ** 2 + (Y * Z) ** 2
    assert definite_sign(-quartic) == -1
    assert all(_eval(quartic, pt) >= 0 for pt in _random_points(rng))
    assert definite_sign((X**2 + Y**2) * Z) is None  # a linear factor of odd multiplicity


@pytest.mark.parametrize(
    "text, status",
    [
        # [a m c] = [a b c] / 2 for the midpoint m of b c: the same orientation
        ("a b c = triangle a b c; m = midpoint m b c ? sameclock a b c a m c", "proved"),
        ("a b c = triangle a b c ? sameclock a b c a c b", "refuted"),
        # (a - m).(b - m) = -|ab|^2 / 4 < 0: the midpoint sees the segment under 180 degrees
        ("a b = segment a b; m = midpoint m a b ? obtuse_angle a m b", "proved"),
        ("a b = segment a b; m = midpoint m a b; c = mirror c m b ? obtuse_angle a c b", "refuted"),
        # a1 and b lie outside the segments o c and o d1: both see them under angle 0
        (
            "o c = segment o c; d = free d; a x = trisegment a x o c; b y = trisegment b y o d;"
            " a1 = mirror a1 a o; d1 = mirror d1 d o ? sameside a1 o c b o d1",
            "proved",
        ),
        (
            "o c = segment o c; d = free d; a x = trisegment a x o c; b y = trisegment b y o d;"
            " a1 = mirror a1 a o; d1 = mirror d1 d o ? nsameside a1 o c b o d1",
            "refuted",
        ),
        ("a b c d = quadrangle a b c d ? sameclock a b c a b d", "undecided"),
        ("a b = segment a b; c d = segment c d ? npara a b c d", "proved"),
        ("a b c = triangle a b c; m = midpoint m a b; n = midpoint n a c ? npara m n b c",
         "refuted"),
        ("a b c = triangle a b c; m = midpoint m a b ? ncoll m b c", "proved"),
        ("a b c = triangle a b c; m = midpoint m a b ? ncoll m a b", "refuted"),
        # parallelogram law, Apollonius' median formula (true), and a false variant
        (
            "a b = segment a b; c = free c; d = on_pline d c a b, on_pline d a b c ? "
            "lequation 2/1 a b * a b 2/1 b c * b c -1/1 a c * a c -1/1 b d * b d 0",
            "proved",
        ),
        (
            "a b c = triangle a b c; m = midpoint m a b ? "
            "lequation 4/1 c m * c m -2/1 b c * b c -2/1 a c * a c 1/1 a b * a b 0/1",
            "proved",
        ),
        (
            "a b c = triangle a b c; m = midpoint m a b ? "
            "lequation 4/1 c m * c m -2/1 b c * b c -2/1 a c * a c 0",
            "refuted",
        ),
        # plain lengths: |ac| + |cb| = |ab| exactly when c is inside the segment
        ("c a b = between c a b ? lequation 1/1 a c 1/1 c b -1/1 a b 0/1", "proved"),
        ("a b c = triangle a b c ? lequation 1/1 a c 1/1 c b -1/1 a b 0/1", "refuted"),
        ("a b = segment a b; m = midpoint m a b ? lequation 2/1 a m -1/1 a b 0", "proved"),
        ("a b = segment a b; m = midpoint m a b ? lequation 1/1 a m -1/1 a b 0", "refuted"),
        ("a b c d = quadrangle a b c d ? lequation 1/1 a b 1/1 b c 1/1 c d -1/1 a d 0",
         "unsupported"),
    ],
)
def test_inequality_verdicts(text, status):
    res = prove_problem(parse_problem(text))
    assert res.status == status, res


@pytest.mark.parametrize(
    "text",
    [
        "a b c = triangle a b c; m = midpoint m b c ? sameclock a b c a m c",
        "a b = segment a b; m = midpoint m a b ? obtuse_angle a m b",
        "o c = segment o c; d = free d; a x = trisegment a x o c; b y = trisegment b y o d;"
        " a1 = mirror a1 a o; d1 = mirror d1 d o ? sameside a1 o c b o d1",
    ],
)
def test_proved_signs_hold_at_rational_instances(text):
    tr = translate(parse_problem(text))
    prover = make_prover(tr, seed=1)
    for goal in (g for g in tr.goals if is_inequality_goal(g)):
        found = rational_sign_survey(prover, goal, count=15, seed=11)
        assert found["instances"] >= 10 and found["positive"] == found["instances"], found


def test_undecided_sign_is_labelled_a_survey():
    res = prove_problem(parse_problem("a b c d = quadrangle a b c d ? sameclock a b c a b d"))
    (goal,) = res.goals
    assert goal.status == "undecided" and not goal.holds
    assert "survey, not a proof" in goal.note
    assert goal.survey["positive"] > 0 and goal.survey["negative"] > 0


def test_sign_goals_on_the_branch_where_the_equalities_hold():
    """r is one of the two intersections of the circles (q, |bc|) and (p, |ac|): on one root
    pqr is directly congruent to abc (same orientation), on the other it is reflected.  The
    orientation goal is proved on the branch of the congruence, and never with the reflected
    orientation."""
    from bracketalg.alphageometry import parse_problem, prove_problem

    head = (
        "a b c = triangle a b c; p = free p; q = eqdistance q p a b; "
        "r = eqdistance r q b c, eqdistance r p a c ? "
    )
    direct = prove_problem(parse_problem(head + "sameclock a b c p q r; contri a b c p q r"))
    assert direct.status == "proved" and direct.method == "exact"
    mirror = prove_problem(parse_problem(head + "sameclock a b c p r q; contrir a b c p q r"))
    assert mirror.status == "proved"
    for wrong in ("sameclock a b c p r q; contri a b c p q r",
                  "sameclock a b c p q r; contrir a b c p q r"):
        assert prove_problem(parse_problem(head + wrong)).status != "proved"
