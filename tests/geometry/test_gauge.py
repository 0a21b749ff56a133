"""The gauge: the invariance table against random group elements, gauges that must not be
taken, and the same verdicts with and without the gauge."""

from __future__ import annotations

import random
from pathlib import Path

import flint
import pytest

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.alphageometry.syntax import parse_problem
from bracketalg.alphageometry.translate import translate
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.checker import Prover
from bracketalg.geometry.config import Goal, read_configuration
from bracketalg.geometry.dof import Field
from bracketalg.geometry.formats.geo import parse_geo
from bracketalg.geometry.gauge import (
    Gauge,
    GaugeFix,
    Group,
    bracket_group,
    choose_gauge,
    goal_group,
    invariance_group,
)
from bracketalg.geometry.goals import goal_polynomials, sign_polynomial
from bracketalg.geometry.realize import sample_instances
from bracketalg.geometry.reductor import I_UNIT, reductor_set
from bracketalg.geometry.strategy import make_prover

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
Q = flint.fmpq


# -- random group elements mod p, as maps of affine points (x, y) --------------------------

P = PRIME_1_MOD_4  # -1 is a square: the circular points exist
F = Field(P)
I_MOD_P = flint.nmod(P - 1, P).sqrt()


def _rational(rng: random.Random):
    return F(rng.randrange(P))


def _nonzero(rng: random.Random):
    return F(rng.randrange(1, P))


def _element(group: Group, rng: random.Random):
    """A random element of ``group`` (a map of affine points)."""
    t = (_rational(rng), _rational(rng))
    if group == Group.RIGID:  # a rotation ((1 - u^2), 2u) / (1 + u^2)
        u = _nonzero(rng)
        c, s = (1 - u * u) / (1 + u * u), 2 * u / (1 + u * u)
        return lambda p: (c * p[0] - s * p[1] + t[0], s * p[0] + c * p[1] + t[1])
    if group == Group.SIMILARITY:
        a, b = _nonzero(rng), _rational(rng)
        return lambda p: (a * p[0] - b * p[1] + t[0], b * p[0] + a * p[1] + t[1])
    if group == Group.AFFINE:
        m = [[_nonzero(rng) for _ in range(2)] for _ in range(2)]
        return lambda p: (m[0][0] * p[0] + m[0][1] * p[1] + t[0],
                          m[1][0] * p[0] + m[1][1] * p[1] + t[1])
    h = [[_nonzero(rng) for _ in range(3)] for _ in range(3)]

    def projective(p):
        v = [h[i][0] * p[0] + h[i][1] * p[1] + h[i][2] for i in range(3)]
        return (v[0] / v[2], v[1] / v[2])

    return projective


def _moved(g, inst: dict) -> dict:
    return {n: g(v) for n, v in inst.items()}


def _vanishes(cfg, goal: Goal, inst: dict) -> bool:
    return all(v == 0 for v in goal_polynomials(cfg, goal, inst, I_MOD_P))


#: (points, hypotheses making the goal hold, the goal) per kind; the goal's group is read
#: from the table and checked against random group elements of it and of the next group
CASES = [
    ("A B C", "collinear A B C", "collinear A B C"),
    ("A B C D", "parallel A B C D", "parallel A B C D"),
    ("A B M", "midpoint M A B", "midpoint M A B"),
    ("A B C D", "perpendicular A B C D", "perpendicular A B C D"),
    ("A B C D", "equal_distance A B C D", "equal_distance A B C D"),
    ("A B C D", "concyclic A B C D", "concyclic A B C D"),
    ("A B C D E F", "collinear A B C\ncollinear D E F", "bracket |A B C| |D E F|"),
    # inscribed angles, angle(CA, CB) = angle(DA, DB), as brackets with I, J (Laguerre)
    ("A B C D", "concyclic A B C D",
     "bracket |C B I| |C A J| |D A I| |D B J| - |C B J| |C A I| |D A J| |D B I|"),
    ("A B C D", "equal_distance A B C D", "bracket |A B I| |A B J| - |C D I| |C D J|"),
]


@pytest.mark.parametrize(("points", "hyp", "goal"), CASES)
def test_invariance_table_against_random_group_elements(points, hyp, goal):
    cfg = parse_geo(f"dimension 2\npoint {points}\n{hyp}\nprove {goal}\n")
    g = cfg.goals[0]
    group = goal_group(cfg, g)
    assert group > Group.NONE
    holding = sample_instances(cfg, 2, seed=5, p=P)
    rng = random.Random(11)
    generic = [{n: (_rational(rng), _rational(rng)) for n in points.split()} for _ in range(2)]
    inst = [{n: (F(v[0]), F(v[1])) for n, v in h.items()} for h in holding]
    assert all(_vanishes(cfg, g, x) for x in inst)
    assert not any(_vanishes(cfg, g, x) for x in generic)
    for _ in range(4):  # every element of the group keeps the truth value
        move = _element(group, rng)
        assert all(_vanishes(cfg, g, _moved(move, x)) for x in inst)
        assert not any(_vanishes(cfg, g, _moved(move, x)) for x in generic)
    if group < Group.PROJECTIVE:  # the table's group is the largest: the next one breaks it
        bigger = Group(group + 1)
        broken = any(not _vanishes(cfg, g, _moved(_element(bigger, rng), x))
                     for _ in range(6) for x in inst)
        assert broken, f"{goal} is invariant under {bigger} as well"


@pytest.mark.parametrize("kind", ["acute", "obtuse", "same_orientation"])
def test_sign_goals_keep_their_sign_under_similarities(kind):
    cfg = parse_geo("dimension 2\npoint A B C D E F\n")
    n = 3 if kind in ("acute", "obtuse") else 6
    goal = Goal(kind, tuple("ABCDEF"[:n]))
    assert goal_group(cfg, goal) == Group.SIMILARITY
    rng = random.Random(3)
    small = lambda: Q(rng.randrange(-30, 31), rng.randrange(1, 9))  # noqa: E731
    for _ in range(20):
        x = {p: (small(), small()) for p in "ABCDEF"}
        a, b, t = small(), small(), (small(), small())
        if a == b == 0:
            continue
        def move(p, a=a, b=b, t=t):
            return (a * p[0] - b * p[1] + t[0], b * p[0] + a * p[1] + t[1])

        value = sign_polynomial(goal, x)[0]
        moved = sign_polynomial(goal, _moved(move, x))[0]
        assert (value > 0) == (moved > 0) and (value == 0) == (moved == 0)


def test_bracket_groups_by_shape():
    b = lambda t: bracket_group(parse_bracket_expression(t))  # noqa: E731
    assert b("|A B C| |D E F| - |A B D| |C E F|") == Group.PROJECTIVE
    assert b("|A B C| - |A B D|") == Group.AFFINE  # not homogeneous in C, D: affine only
    assert b("|A B I| |C D J| - |A B J| |C D I|") == Group.SIMILARITY
    assert b("|A B I| |A B J| - 1") == Group.RIGID  # a squared length: a unit
    assert b("|A B I| - |A B J|") == Group.NONE  # a^1 against conj(a)^1: not even rigid
    assert b("Q(A, B) - Q(A, C)") == Group.NONE  # the origin matters


def test_a_numeric_length_gets_no_similarity_gauge_and_stays_refuted():
    # |AB|^2 = 1 is false for free A, B; the similarity gauge B = A + (1, 0) would make it an
    # identity.  The table says rigid; the gauge keeps |AB| a parameter (or none at all).
    cfg = parse_geo("dimension 2\npoint A B C M\nmidpoint M A C\n"
                    "prove bracket |A B I| |A B J| - 1\n")
    assert invariance_group(cfg) == Group.RIGID
    for seed in range(3):
        prover = Prover(cfg, seed=seed)
        gauge = prover.reductor.gauge
        assert gauge.group in (Group.RIGID, Group.NONE)
        if len(gauge.fixes) > 1:
            assert None in gauge.fixes[1].values  # B = (u, 0)
        # else a translation only (|b - a| has no square root mod p at the instance)
        for exact in (True, False):
            res = prover.check(cfg.goals[0], exact=exact)
            assert not res.holds
    # the wrong gauge does make it "true": the reason the table matters
    wrong = Gauge(Group.SIMILARITY, (GaugeFix("A", (0, 0)), GaugeFix("B", (1, 0))))
    inst = wrong.normalize({"A": (Q(1), Q(2)), "B": (Q(4), Q(-1)), "C": (Q(0), Q(0)),
                            "M": (Q(1, 2), Q(1))}, dict.fromkeys("ABCM", "point"), Field(None))
    inst = {n: (F(int(v[0].p) * pow(int(v[0].q), -1, P)), F(int(v[1].p) * pow(int(v[1].q), -1, P)))
            for n, v in inst.items()}
    assert _vanishes(cfg, cfg.goals[0], inst)


def test_rigid_gauge_fixes_a_free_length():
    cfg = parse_geo("dimension 2\npoint A B C\nprove bracket |A B C| - 1\n")
    g = choose_gauge(cfg, ["A", "B", "C"])
    assert g.group == Group.RIGID and [str(f) for f in g.fixes] == ["A = (0, 0)", "B = (*, 0)"]
    # a rational rotation: |b - a| = 5
    inst = {"A": (Q(1), Q(1)), "B": (Q(4), Q(5)), "C": (Q(2), Q(7))}
    out = g.normalize(inst, dict.fromkeys("ABC", "point"), Field(None))
    assert out["A"] == (0, 0) and out["B"] == (5, 0)
    area = lambda x: (x["B"][0] - x["A"][0]) * (x["C"][1] - x["A"][1]) - (  # noqa: E731
        x["B"][1] - x["A"][1]) * (x["C"][0] - x["A"][0])
    assert area(out) == area(inst)


@pytest.mark.parametrize("name", ["orthocentre.geo", "simson.geo", "euler_line.geo",
                                  "pappus.geo", "circle_diameter.geo", "parallelogram.geo"])
def test_the_gauge_keeps_the_verdicts_of_classical_theorems(name):
    cfg = read_configuration(EXAMPLES / name)
    reds = {on: reductor_set(cfg, seed=1, gauge=on) for on in (False, True)}
    assert reds[True].gauge.fixes, reds[True].gauge.describe()
    assert len(reds[True].free_variables) < len(reds[False].free_variables)
    # the slice's instance satisfies every rule (lines and circles moved by the element)
    red = reds[True]
    for _, poly in red.polynomials():
        assert int(poly(*red.point)) % red.p == 0
    # every goal, and a false one of the same kind, decided alike
    goals = list(cfg.goals)
    pts = [o.name for o in cfg.objects if o.kind == "point"]
    goals.append(Goal("collinear", tuple(pts[:3])))  # false: the first three points
    for goal in goals:
        verdicts = set()
        for red in reds.values():
            polys = goal_polynomials(red.config, goal, red.symbols, red.gens[I_UNIT])
            verdicts.add(all(red.reduce(red.as_poly(q)).remainder == 0 for q in polys))
        assert len(verdicts) == 1, goal


def test_alphageometry_gauge_takes_the_triangle_not_the_unit():
    problem = parse_problem("a b c = triangle a b c; d = lconst d a 3, on_line d a b; "
                            "h = on_tline h b a c, on_tline h c a b ? perp a h b c", "t")
    tr = translate(problem)
    pr = make_prover(tr)
    gauge = pr.reductor.gauge
    assert gauge.group == Group.SIMILARITY
    assert set(gauge.points) <= {"a", "b", "c"}
    assert len(gauge.points) == 2
    assert all(pr.check(g).holds for g in tr.goals)


def test_gauge_is_recorded_in_the_reductor_json():
    cfg = parse_geo("dimension 2\npoint A B C M\nmidpoint M A B\n"
                    "prove equal_distance M A M B\n")
    red = reductor_set(cfg)
    data = red.to_json()["gauge"]
    assert data["group"] == "direct similarity" and len(data["fixed"]) == 2
    assert data["conditions"] and "!=" in data["conditions"][0]
    off = reductor_set(cfg, gauge=False)
    assert off.to_json()["gauge"]["fixed"] == {}


def test_values_move_off_a_line_through_the_origin():
    # lines n.x + 1 = 0 cannot pass through the origin, and the perpendicular bisector of
    # A = (1, 0), B = (0, 1) does: the next values of the gauge are taken, the proof stands
    problem = parse_problem("a b c = triangle a b c; m = midpoint m a b; p = on_tline p m a b"
                            " ? cong p a p b", "bisector")
    tr = translate(problem)
    pr = make_prover(tr)
    gauge = pr.reductor.gauge
    assert set(gauge.points) == {"a", "b"}
    assert [f.values for f in gauge.fixes] not in ([(0, 0), (1, 0)], [(1, 0), (0, 1)])
    assert all(pr.check(g, exact=True).holds for g in tr.goals)
    false = translate(parse_problem("a b c = triangle a b c; m = midpoint m a b; "
                                    "p = on_tline p m a b ? cong p a p c", "false"))
    assert not any(make_prover(false).check(g).holds for g in false.goals)


def test_a_goal_given_apart_gets_an_ungauged_reductor():
    # the configuration's own goals allow the affine gauge (A, B, C at (0,0), (1,0), (0,1));
    # |AB|^2 = 1 given apart does not: for_goal answers a reductor set without the gauge, on
    # which it stays false
    cfg = parse_geo("dimension 2\npoint A B C M\nmidpoint M A C\nprove collinear A M C\n")
    red = reductor_set(cfg, seed=1)
    assert red.gauge.group == Group.AFFINE and len(red.gauge.points) == 3
    own = cfg.goals[0]
    assert red.for_goal(own) is red
    length = Goal("bracket", (), "|A B I| |A B J| - 1")
    other = red.for_goal(length)
    assert other is not red and not other.gauge.fixes and other is red.for_goal(length)
    for r, holds in ((red, True), (other, False)):  # the gauged set would "prove" it
        polys = goal_polynomials(r.config, length, r.symbols, r.gens[I_UNIT])
        assert all(r.reduce(r.as_poly(q)).remainder == 0 for q in polys) is holds


def test_the_prover_decides_a_goal_given_apart_without_the_gauge():
    # the prover's check uses for_goal: with exact=True there is no screen before the
    # reduction, so on the gauged set |AB|^2 = 1 would come back "exact"
    cfg = parse_geo("dimension 2\npoint A B C M\nmidpoint M A C\nprove collinear A M C\n")
    prover = Prover(cfg, seed=1)
    assert prover.reductor.gauge.group == Group.AFFINE
    length = Goal("bracket", (), "|A B I| |A B J| - 1")
    for exact in (True, False, "auto"):
        assert not prover.check(length, exact=exact).holds
    own = prover.check(cfg.goals[0])
    assert own.holds and any(c.startswith("gauge:") for c in own.nondegeneracy)
    # the screen's failure bound is the degree in the planner's (ungauged) parameters
    screened = prover.check(cfg.goals[0], exact=False)
    assert screened.holds and screened.failure_probability > 0
