"""The decision strategy on native configurations: the circumcentre, the sign goals of the
``.geo`` language against a numeric oracle, refusals and deadlines."""

from __future__ import annotations

import random
from fractions import Fraction
from pathlib import Path

import pytest

from bracketalg.alphageometry import parse_problem, prove_problem
from bracketalg.deadline import Deadline
from bracketalg.errors import InputError
from bracketalg.geometry.checker import Prover
from bracketalg.geometry.formats.geo import parse_geo, read_configuration
from bracketalg.geometry.prove import prove, prove_configuration
from bracketalg.geometry.strategy import Task, decide
from bracketalg.geometry.verdicts import Method, Status

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _q(rng: random.Random) -> tuple[Fraction, Fraction]:
    return Fraction(rng.randint(-40, 40), rng.randint(1, 9)), Fraction(rng.randint(-40, 40), 7)


def _sub(u, v):
    return (u[0] - v[0], u[1] - v[1])


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def _orient(a, b, c):  # twice the signed area of abc
    u, v = _sub(b, a), _sub(c, a)
    return u[0] * v[1] - u[1] * v[0]


def _rot(u):
    return (-u[1], u[0])


def _mid(a, b):
    return ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)


def test_circumcentre_is_proved():
    cfg = read_configuration(EXAMPLES / "circumcentre.geo")
    res = decide(Task.of(cfg), seed=0)
    assert res.status == Status.PROVED and res.method == Method.PROBABILISTIC_EXACT
    assert all(g.holds for g in res.goals) and len(res.goals) == 2
    # oracle: the meet of the two perpendicular bisectors, solved here by Cramer's rule
    rng = random.Random(5)
    for _ in range(5):
        a, b, c = _q(rng), _q(rng), _q(rng)
        if _orient(a, b, c) == 0:
            continue
        m, n = _mid(a, b), _mid(a, c)
        u, v = _sub(b, a), _sub(c, a)  # (o - m).u = 0, (o - n).v = 0
        det = u[0] * v[1] - u[1] * v[0]
        r1, r2 = _dot(m, u), _dot(n, v)
        o = ((r1 * v[1] - u[1] * r2) / det, (u[0] * r2 - r1 * v[0]) / det)
        d = [_dot(_sub(o, p), _sub(o, p)) for p in (a, b, c)]
        assert d[0] == d[1] == d[2]


def _sameside_mid(a, b, c):  # M the midpoint of AC: M and C on one side of AB
    return _orient(a, b, _mid(a, c)) * _orient(a, b, c) > 0


def _reflect_pts(a, b, c):  # D with A the midpoint of CD
    return (2 * a[0] - c[0], 2 * a[1] - c[1])


def _obtuse_at(a, b, c):  # angle abc obtuse
    return _dot(_sub(a, b), _sub(c, b)) < 0


def _acute_at(a, b, c):
    return _dot(_sub(a, b), _sub(c, b)) > 0


def _far(a, b, t):  # E = 2B - A, C = E + t rot(B - A): C on the perpendicular to AB at E
    e = (2 * b[0] - a[0], 2 * b[1] - a[1])
    r = _rot(_sub(b, a))
    return (e[0] + t * r[0], e[1] + t * r[1])


def _bisector(a, b, t):  # C on the perpendicular bisector of AB
    m, r = _mid(a, b), _rot(_sub(b, a))
    return (m[0] + t * r[0], m[1] + t * r[1])


def _between(x, a, b):
    return _orient(x, a, b) == 0 and _dot(_sub(a, x), _sub(b, x)) < 0


_MID = "point A B C M\nmidpoint M A C"
_REFLECT = "point A B C D\nmidpoint A C D"
_FAR = "point A B E C\nmidpoint B A E\nperpendicular C E A B"
_BISECTOR = "point A B M C\nmidpoint M A B\nperpendicular C M A B"
_SEGMENT = "point A B M\nmidpoint M A B"

# (configuration, goal, oracle on random free points a, b, c and a parameter t)
CASES = {
    "sameside true": (_MID, "sameside M C A B", lambda a, b, c, t: _sameside_mid(a, b, c)),
    "sameside false": (_REFLECT, "sameside D C A B",
                       lambda a, b, c, t: _orient(a, b, _reflect_pts(a, b, c))
                       * _orient(a, b, c) > 0),
    "oppositeside true": (_REFLECT, "oppositeside D C A B",
                          lambda a, b, c, t: _orient(a, b, _reflect_pts(a, b, c))
                          * _orient(a, b, c) < 0),
    "oppositeside false": (_MID, "oppositeside M C A B",
                           lambda a, b, c, t: _orient(a, b, _mid(a, c)) * _orient(a, b, c) < 0),
    "sameclock true": ("point A B C", "sameclock A B C B C A",
                       lambda a, b, c, t: _orient(a, b, c) * _orient(b, c, a) > 0),
    "sameclock false": ("point A B C", "sameclock A B C A C B",
                        lambda a, b, c, t: _orient(a, b, c) * _orient(a, c, b) > 0),
    "obtuse true": (_FAR, "obtuse A B C", lambda a, b, c, t: _obtuse_at(a, b, _far(a, b, t))),
    "obtuse false": (_BISECTOR, "obtuse B A C",
                     lambda a, b, c, t: _obtuse_at(b, a, _bisector(a, b, t))),
    "acute true": (_BISECTOR, "acute B A C",
                   lambda a, b, c, t: _acute_at(b, a, _bisector(a, b, t))),
    "acute false": (_FAR, "acute A B C", lambda a, b, c, t: _acute_at(a, b, _far(a, b, t))),
    "between true": (_SEGMENT, "between M A B", lambda a, b, c, t: _between(_mid(a, b), a, b)),
    "between false": (_SEGMENT, "between A M B", lambda a, b, c, t: _between(a, _mid(a, b), b)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_sign_goals_against_a_numeric_oracle(case):
    body, goal, oracle = CASES[case]
    rng = random.Random(hash(case) % 1000)
    truths = set()
    for _ in range(12):
        a, b, c, t = _q(rng), _q(rng), _q(rng), Fraction(rng.randint(1, 30), rng.randint(1, 7))
        if _orient(a, b, c) == 0 or a == b:
            continue
        truths.add(oracle(a, b, c, t * rng.choice((1, -1))))
    assert len(truths) == 1, "the configuration does not decide the goal"
    truth = truths.pop()
    assert truth == case.endswith("true")
    cfg = parse_geo(f"dimension 2\n{body}\nprove {goal}\n", f"{case}.geo")
    res = decide(Task.of(cfg), seed=1)
    if truth:
        assert res.status == Status.PROVED, res.note
        assert all(g.holds for g in res.goals)
    else:
        assert res.status == Status.REFUTED, res.note
    # the Python front door agrees
    assert prove(cfg, goal, seed=1).holds is truth


def test_sign_goal_text_is_the_users():
    cfg = parse_geo("dimension 2\n" + _MID + "\nprove sameside M C A B\n")
    res = prove_configuration(cfg)
    assert [g.goal for g in res.goals] == ["sameside M C A B"]


def test_sign_goals_are_planar_and_sized():
    with pytest.raises(InputError, match="sameside expects 4 points in 2D"):
        parse_geo("dimension 2\npoint A B C\nprove sameside A B C\n")
    with pytest.raises(InputError, match="obtuse expects 3 points in 2D"):
        parse_geo("dimension 3\npoint A B C\nprove obtuse A B C\n")


@pytest.mark.parametrize("trials", [0, -1, True, 1.5])
def test_a_verdict_needs_a_checked_instance(trials):
    cfg = parse_geo("dimension 2\n" + _SEGMENT + "\n")
    for call in (
        lambda: prove(cfg, "collinear A B M", trials=trials),
        lambda: decide(Task.of(cfg, list(parse_geo("dimension 2\n" + _SEGMENT
                                                   + "\nprove collinear A B M\n").goals)),
                       trials=trials),
        lambda: Prover(cfg).check("collinear A B M", trials=trials),
        lambda: prove_problem(parse_problem("a b = segment a b; m = midpoint m a b "
                                            "? coll a m b"), trials=trials),
    ):
        with pytest.raises(InputError, match="trials"):
            call()


def test_a_deadline_cut_leaves_the_probabilistic_verdict():
    cfg = read_configuration(EXAMPLES / "circumcentre.geo")
    cut = decide(Task.of(cfg), Deadline(0))  # over before the first exact step
    assert cut.status == Status.PROVED and cut.method == Method.PROBABILISTIC and cut.cut
    assert all(0 < g.failure_probability < 1 for g in cut.goals)
    whole = decide(Task.of(cfg))
    assert whole.method == Method.PROBABILISTIC_EXACT and not whole.cut


def test_deadlines_refuse_negative_seconds():
    with pytest.raises(ValueError):
        Deadline(-1)


# r63 of newclid's minimal rules: r fixed by |br|/|bc|-type ratio and an angle (a quadratic
# rule that splits into two rational roots over the free parameters, geometry.splitting)
MIRROR = ("a b c = triangle a b c; p q = segment p q; "
          "r = eqratio r b a b c q p q, on_aline0 r b c b a q p q ? {}; simtrir a b c p q r")


def test_orientation_identity_on_a_split_branch_is_exact():
    # numerically: the mirror similarity a b c -> p q r reverses the orientation, so
    # [p r q] |ab|^2 = [a b c] |pq|^2 (the identity behind "sameclock a b c p r q")
    rng = random.Random(8)

    def area(x, y, z):
        return ((y - x) * (z - x).conjugate()).imag

    for _ in range(5):
        a, b, c, p, q = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(5))
        r = p + (q - p) * ((c - a) / (b - a)).conjugate()
        assert abs(area(p, r, q) * abs(a - b) ** 2 - area(a, b, c) * abs(p - q) ** 2) < 1e-9
    res = prove_problem(parse_problem(MIRROR.format("sameclock a b c p r q")))
    assert res.status == Status.PROVED and res.method == Method.EXACT, res.note
    sign = [g for g in res.goals if g.goal.startswith("sameclock")][0]
    assert sign.method == Method.EXACT and "linear factor" in sign.note


def test_reversed_orientation_on_a_split_branch_is_not_proved():
    res = prove_problem(parse_problem(MIRROR.format("sameclock a b c p q r")))
    assert res.status != Status.PROVED, res.note
