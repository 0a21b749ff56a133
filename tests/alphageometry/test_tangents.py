"""Common tangents with fixed radii (``cc_tangent``, ``cc_itangent``) and ``2l1c`` on an
inscribed triangle (the mixtilinear incircle).

When the radii are fixed by given points, the tangent direction needs a square root
(``r_o r_w``); the translation goes through the homothety centre with quadratic rules.
Oracles: the eight predicates the definition asserts (newclid_definitions.rst), evaluated
exactly mod p at random instances of the translation; classical facts proved by the prover:
the two tangents of a pair meet on the line of centres (a centre of similitude) and have
equal lengths; the tangent lengths from ``c`` to a circle tangent to ``ca``, ``cb`` are equal
and ``xy`` is perpendicular to ``ci``; false variants are not proved.  Seeds are fixed
(prover seed 0 / 3).
"""

from __future__ import annotations

import pytest

from bracketalg.alphageometry import (
    make_prover,
    parse_problem,
    prove_problem,
    translate,
)
from bracketalg.geometry.goals import goal_polynomials

PREDICATES = (
    "cong o x o a; cong w y w b; perp x o x y; perp y w y x; "
    "cong o z o a; cong w i w b; perp z o z i; perp i w i z"
)
# radii fixed by the given points: b is not a free point (two separate circles, and a
# generic pair whose radius |wb| is half the distance of the centres)
SETUPS = (
    "o = free o; w = lconst w o 5; a = lconst a o 2; b = lconst b w 1",
    "o a w = triangle o a w; b = midpoint b o w",
)


def _text(setup: str, name: str, goal: str) -> str:
    return f"{setup}; x y z i = {name} x y z i o a w b ? {goal}"


@pytest.mark.parametrize("setup", SETUPS)
@pytest.mark.parametrize("name", ["cc_tangent", "cc_itangent"])
def test_fixed_radii_tangents_assert_their_predicates(setup, name):
    tr = translate(parse_problem(_text(setup, name, PREDICATES)))
    assert tr.unsupported == (), tr.unsupported
    prover = make_prover(tr, seed=3)
    assert any(r.kind == "implicit" for r in prover.reductor.rules.values())  # square roots
    for inst in prover.instances(3):  # exact values mod p at 3 random instances
        for g in tr.goals:
            values = goal_polynomials(prover.norm, g, inst, prover.i_unit)
            assert all(v == 0 for v in values), str(g)


@pytest.mark.parametrize("name", ["cc_tangent", "cc_itangent"])
def test_tangents_meet_on_the_line_of_centres(name):
    text = _text(SETUPS[0], name, "coll p o w; cong x y z i")
    text = text.replace(" ?", "; p = on_line p x y, on_line p z i ?")
    assert prove_problem(parse_problem(text, "similitude")).status == "proved"


@pytest.mark.parametrize("goal", ["perp x y y o", "cong x y o w", "coll x y w"])
def test_false_tangent_facts_are_not_proved(goal):
    res = prove_problem(parse_problem(_text(SETUPS[0], "cc_tangent", goal), "false"))
    assert res.status != "proved", res


INSCRIBED = "a b c = triangle a b c; o = circle o a b c; x y z i = 2l1c x y z i a b c o ? "
PREDICATES_2L1C = (
    "coll x a c; coll y b c; cong o a o z; coll i o z; "
    "cong i x i y; cong i y i z; perp i x a c; perp i y b c"
)


def test_2l1c_on_an_inscribed_triangle_asserts_its_predicates():
    tr = translate(parse_problem(INSCRIBED + PREDICATES_2L1C))
    assert tr.unsupported == (), tr.unsupported
    prover = make_prover(tr, seed=3)
    for inst in prover.instances(3):
        for g in tr.goals:
            values = goal_polynomials(prover.norm, g, inst, prover.i_unit)
            assert all(v == 0 for v in values), str(g)


@pytest.mark.parametrize(
    "goal, holds",
    [
        ("cong c x c y", True),
        ("perp x y c i", True),
        ("cong c x c i", False),
        ("cong c x x y", False),
    ],
)
def test_2l1c_tangent_lengths(goal, holds):
    res = prove_problem(parse_problem(INSCRIBED + goal, "2l1c"))
    assert (res.status == "proved") == holds, res
