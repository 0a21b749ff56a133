"""Quadratic rules split by factoring their forward relation (geometry.splitting), against
numeric constructions done here directly (complex numbers) and the rules' own quadratics."""

import cmath
import random

from bracketalg.alphageometry import (
    branch_setting,
    goal_polys,
    make_prover,
    parse_problem,
    prove_problem,
    translate,
)
from bracketalg.geometry.components import Evidence, decide, real_witness
from bracketalg.geometry.verdicts import Method

# r33 of newclid's minimal rules: |qp| = |ab|, |qr| = |bc|, angle (rq, qp) = angle (cb, ba):
# r is on a circle about q and on a line through q, two points, one on each side of q
R33 = ("a = free a; b = free b; c = free c; q = free q; p = eqdistance p q b a; "
       "r = eqdistance r q b c, on_aline r q p c b a ? {}")

# 2014 ISL G3: two angle bisectors meet circles at p and q, each an irreducible quadratic
# over the free parameters whose discriminants differ by a square factor
SL2014G3 = ("a b c = triangle a b c; o = circle o a b c; m = angle_bisector m a b c, "
            "on_circle m o a; f = midpoint f b m; p = angle_bisector p a o b, on_circle p f b; "
            "q = angle_bisector q b o c, on_circle q f b; r = on_line r p q, on_bline r b m "
            "? para a c b r")


def _decide(text: str, exact: bool = True):
    tr = translate(parse_problem(text))
    prover = make_prover(tr, 0)
    red = prover.reductor
    polys = goal_polys(prover, tr.goals)
    setting = branch_setting(tr, prover)
    return red, polys, setting, decide(red, polys, **setting, seed=0, exact=exact)


def test_congruent_triangle_on_one_side_of_q():
    # numerically: of the two points r = q +- |bc| e^{i angle}, the triangle pqr is congruent
    # to abc (|pr| = |ac|) at exactly one
    rng = random.Random(2)
    a, b, c, q = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(4))
    p = q + abs(a - b) * cmath.exp(1j * rng.uniform(0, 6))
    turn = (a - b) / (c - b)  # the angle (cb, ba) as a rotation
    unit = (p - q) / abs(p - q) / (turn / abs(turn))
    congruent = sorted(abs(abs(p - r) - abs(a - c)) < 1e-9
                       for r in (q + s * abs(b - c) * unit for s in (1, -1)))
    assert congruent == [False, True]
    # exactly: the rule of r splits into two rational roots (two linear factors over Q(t)),
    # the goal reduces to zero on one and fails on the other at every point
    red, polys, setting, dec = _decide(R33.format("contri a b c p q r"))
    assert dec.status == "holds" and dec.exact
    assert not dec.branch.unsplit and "linear factor" in dec.branch.describe()
    held = [v for v in dec.verdicts if v.status == "holds"]
    assert len(held) == 1 and held[0].evidence == Evidence.REDUCED
    other = [v for v in dec.verdicts if "linear factor" in v.branch.describe()
             and v.branch is not dec.branch]
    assert [v.status for v in other] == ["fails"]
    # the same at real instances in floating point: the goals vanish on the component that
    # holds, not on the other root's
    named = setting["named"]
    assert real_witness(red, dec.branch, polys, named=named)
    assert not real_witness(red, other[0].branch, polys, named=named)
    res = prove_problem(parse_problem(R33.format("contri a b c p q r")))
    assert res.method == Method.PROBABILISTIC_EXACT and "linear factor" in res.note


def test_a_goal_false_on_both_roots_is_refuted_there():
    # |pr| = |ab| holds at neither of the two points r of a general configuration
    red, _, _, dec = _decide(R33.format("cong p r a b"))
    assert dec.status == "fails"
    res = prove_problem(parse_problem(R33.format("cong p r a b")))
    assert res.status != "proved"


def test_multiquadratic_rule_splits_by_the_other_root():
    # the rule of q is irreducible over the free parameters but splits over Q(t, p): its
    # discriminant times p's is a square, sqrt(D_q) = T (2 a_p p + b_p) / D_p
    red, _, _, dec = _decide(SL2014G3)
    assert dec.status == "holds" and dec.exact
    assert "sqrt(D_p)" in dec.branch.describe() and dec.branch.unsplit == ("p",)
    # the split root is a root of q's own quadratic at the branch's instance mod p (the
    # rule substituted as built by the planner, not the relation it was split from)
    pt = dec.branch.point
    implicit = red.rules["q"].implicit
    assert implicit is not None and int(implicit(*pt)) % red.p == 0
    # the other sign is a root too, and the goal fails there
    other = [v for v in dec.verdicts if v.branch is not dec.branch]
    assert other and all(v.status == "fails" for v in other)
    assert int(implicit(*other[0].branch.point)) % red.p == 0
