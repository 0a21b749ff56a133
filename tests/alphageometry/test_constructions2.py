"""AlphaGeometry / Newclid constructions: eqratio6, cc_tangent, cc_itangent, 2l1c, between.

Oracles: the predicates the definitions assert (newclid_definitions.rst, ag_defs.txt),
evaluated exactly mod p at random instances of our translation and exactly over QQ at random
rational instances; classical facts checked over QQ: the two common tangents of two circles
meet on the line of centres (a centre of similitude), a point strictly inside a segment sees
it under a straight angle.  ``cc_tangent`` and ``2l1c`` are also in ag_defs.txt: their
predicates are checked with the others in ``test_alphageometry.py``.
"""

from __future__ import annotations

import random

import pytest

from bracketalg.alphageometry import (
    make_prover,
    parse_problem,
    translate,
)
from bracketalg.errors import InfeasibleError
from bracketalg.geometry.dof import Field
from bracketalg.geometry.goals import goal_polynomials
from bracketalg.geometry.realize import realize_order

FREE6 = "; ".join(f"{x} = free {x}" for x in "acefgh")


def _mod_p_predicates_hold(text: str, seed: int = 3) -> None:
    tr = translate(parse_problem(text))
    assert tr.unsupported == (), tr.unsupported
    prover = make_prover(tr, seed=seed)
    for inst in prover.instances(3):
        for g in tr.goals:
            assert all(v == 0 for v in goal_polynomials(prover.norm, g, inst, prover.i_unit)), g


def _rational_instances(text: str, count: int = 4, seed: int = 5):
    """Exact rational instances along the prover's order (fmpq coordinates)."""
    tr = translate(parse_problem(text))
    prover = make_prover(tr, seed=seed)
    rng, out = random.Random(seed), []
    for _ in range(4 * count):
        try:
            out.append(realize_order(prover.norm, prover.plan.order, Field(None), rng, tries=2))
        except InfeasibleError:
            continue
        if len(out) == count:
            break
    assert len(out) == count
    return out


def _sq(u, v):
    return (u[0] - v[0]) ** 2 + (u[1] - v[1]) ** 2


def _dot(u, v, w):  # (v - u).(w - u)
    return (v[0] - u[0]) * (w[0] - u[0]) + (v[1] - u[1]) * (w[1] - u[1])


def _cross(u, v, w):  # [u v w]
    return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])


@pytest.mark.parametrize(
    "text",
    [
        f"{FREE6}; x = eqratio6 x a c e f g h ? eqratio a x c x e f g h",
        "a = free a; c = free c; e = free e; f = free f; x = eqratio6 x a c e f e f "
        "? cong x a x c",
        # E - G = -C by the names: a itself is on the circle (the bisector-foot circle)
        "a = free a; b = free b; c = free c; d = eqratio6 d b c a b a c ? eqratio b d c d a b a c",
        # e f g h on one stated line: the division points of a d by the intercept theorem
        "a = free a; b = free b; c = free c; d = free d; n = on_line n b c; "
        "m = eqratio6 m a d n b n c ? eqratio a m d m n b n c",
        "o a = segment o a; w b = segment w b; x y z i = cc_tangent x y z i o a w b ? "
        "cong o x o a; cong w y w b; perp x o x y; perp y w y x; "
        "cong o z o a; cong w i w b; perp z o z i; perp i w i z",
        "o a = segment o a; w b = segment w b; x y z i = cc_itangent x y z i o a w b ? "
        "cong o x o a; cong w y w b; perp x o x y; perp y w y x; "
        "cong o z o a; cong w i w b; perp z o z i; perp i w i z",
        "a b = segment a b; x = between_bound x a b ? coll x a b",
        "c a b = between c a b ? coll a b c",
    ],
)
def test_constructions_assert_their_predicates(text):
    _mod_p_predicates_hold(text)


@pytest.mark.parametrize(
    "text, names",
    [
        (f"{FREE6}; x = eqratio6 x a c e f g h ? cong a x a x", "acefghx"),
        ("a = free a; b = free b; c = free c; x = eqratio6 x b c a b a c ? cong a x a x",
         "bcabacx"),
        ("a = free a; b = free b; c = free c; d = free d; n = on_line n b c; "
         "x = eqratio6 x a d n b n c ? cong a x a x", "adnbncx"),
    ],
)
def test_eqratio6_ratio_at_rational_instances(text, names):
    for inst in _rational_instances(text):
        a, c, e, f, g, h, x = (inst[n] for n in names)
        assert _sq(a, x) * _sq(g, h) == _sq(c, x) * _sq(e, f)


def test_common_tangents_meet_on_the_line_of_centres():
    text = (
        "o a = segment o a; w b = segment w b; x y z i = cc_tangent x y z i o a w b ? "
        "cong o x o a"
    )
    for inst in _rational_instances(text):
        o, a, w, b, x, y, z, i = (inst[n] for n in "oawbxyzi")
        assert _sq(o, x) == _sq(o, a) and _sq(w, y) == _sq(w, b)
        assert _dot(x, o, y) == 0 and _dot(y, w, x) == 0  # both tangent at x, y
        assert _sq(o, z) == _sq(o, a) and _dot(z, o, i) == 0 and _dot(i, w, z) == 0
        # p = xy meet zi: [x y p] = 0 = [z i p]; p on line o w iff [o w p] = 0
        d1 = [y[1] - x[1], x[0] - y[0]]
        d2 = [i[1] - z[1], z[0] - i[0]]
        k1 = d1[0] * x[0] + d1[1] * x[1]
        k2 = d2[0] * z[0] + d2[1] * z[1]
        det = d1[0] * d2[1] - d1[1] * d2[0]
        p = [(k1 * d2[1] - k2 * d1[1]) / det, (d1[0] * k2 - d2[0] * k1) / det]
        assert _cross(o, w, p) == 0


def test_between_is_strictly_inside_the_segment():
    for inst in _rational_instances("a b = segment a b; x = between_bound x a b ? coll x a b"):
        a, b, x = inst["a"], inst["b"], inst["x"]
        assert _cross(a, b, x) == 0 and _dot(x, a, b) < 0
