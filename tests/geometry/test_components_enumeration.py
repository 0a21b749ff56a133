"""Goals on *some* component of an open branch (every choice of the roots tried at each
instance, :func:`bracketalg.geometry.components.enumerate_roots`) and sign goals checked on
the diagram, against complex-number constructions done here directly."""

import cmath
import random

import pytest

from bracketalg.alphageometry import (
    branch_setting,
    goal_polys,
    make_prover,
    parse_problem,
    prove_problem,
    translate,
)
from bracketalg.geometry.components import (
    Branch,
    Evidence,
    branches,
    decide,
    enumerate_roots,
    instantiate,
    real_witness,
    vanishes_at_point,
)
from bracketalg.geometry.signs import DIAGRAM
from tests.geometry._oracles import eqangle

# q on the circle (a p b) with |qp| = |ab|: two points, q = p b / a (the rotation about the
# centre taking a to p) and the mirror of b in the perpendicular bisector of ap
CHORD = "p b = segment p b; a = free a; q = on_circum q a p b, eqdistance q p a b ? {}"
EQANGLE = "eqangle p a p b p b q b"
PARA = "para a p b q"


def _setting(text: str):
    tr = translate(parse_problem(text))
    prover = make_prover(tr, 0)
    setting = branch_setting(tr, prover)
    return prover.reductor, goal_polys(prover, tr.goals), setting["named"], setting["auxiliary"]


def _generic(red, named):
    """The reductor set as one open branch: its implicit rules left unsplit."""
    unsplit = tuple(n for n in red.plan.order if red.rules[n].kind == "implicit")
    assert unsplit == ("q",)
    return instantiate(red, [Branch(red.rules, (), unsplit, False)], named=named)[0]


def _both_roots(rng):
    """a, b, p on the unit circle and the two points q, numerically."""
    a, b, p = (cmath.exp(1j * rng.uniform(0, 2 * cmath.pi)) for _ in range(3))
    rotation = p * b / a
    u = (p - a) / abs(p - a)  # the mirror of b in the perpendicular bisector of ap:
    m = (a + p) / 2  # across the line through m with direction w = iu, z -> m + w^2 conj(z - m)
    mirror = m - u * u * (b - m).conjugate()
    return a, b, p, rotation, mirror


def _parallel(a, b, c, d) -> bool:
    return abs(((b - a) * (d - c).conjugate()).imag) < 1e-9


def test_the_two_roots_numerically():
    # the oracle: the angle goal holds at the rotation only, the parallel goal at the mirror only
    rng = random.Random(3)
    for _ in range(5):
        a, b, p, rot, mir = _both_roots(rng)
        assert abs(abs(rot) - 1) < 1e-12 and abs(abs(mir) - 1) < 1e-12
        assert abs(abs(rot - p) - abs(a - b)) < 1e-12 and abs(abs(mir - p) - abs(a - b)) < 1e-12
        assert eqangle(p, a, p, b, p, b, b, rot) and not eqangle(p, a, p, b, p, b, b, mir)
        assert _parallel(a, p, b, mir) and not _parallel(a, p, b, rot)


def test_goal_on_one_component_of_an_unsplit_rule():
    for goal in (EQANGLE, PARA):
        red, polys, named, _ = _setting(CHORD.format(goal))
        br = _generic(red, named)
        # at a random root the goal fails about half the time; some root always satisfies it
        found = enumerate_roots(red, br, polys, named=named, seed=0)
        assert found.status == "holds" and found.real, found.detail
        assert found.witnesses == 3 and found.failure_probability < 1e-20


def test_two_goals_on_different_components_do_not_hold_together():
    red, polys, named, _ = _setting(CHORD.format(f"{EQANGLE}; {PARA}"))
    found = enumerate_roots(red, _generic(red, named), polys, named=named, seed=0)
    assert found.status == "fails", found.detail


def test_a_false_goal_fails_at_every_choice():
    red, polys, named, _ = _setting(CHORD.format("perp a p b q"))  # at neither root
    found = enumerate_roots(red, _generic(red, named), polys, named=named, seed=1)
    assert found.status == "fails"


def test_deferred_alternatives_agree_with_explicit_branches():
    # the second intersections through auxiliary points, left to each instance when the
    # branches are too many, reach the verdict of the explicit branches
    text = ("a b c = triangle a b c; p q = segment p q; "
            "r = eqratio r b a b c q p q, eqratio6 r p q c a c b ? simtri a b c p q r")
    red, polys, named, aux = _setting(text)
    explicit = decide(red, polys, named=named, auxiliary=aux, seed=0, exact=False)
    deferred = branches(red, aux, max_branches=1)
    assert len(deferred) == 1 and deferred[0].alternatives
    assert not deferred[0].closed
    br = instantiate(red, deferred, named=named)[0]
    found = enumerate_roots(red, br, polys, named=named, seed=0)
    assert explicit.status == "holds"
    assert found.status == "holds" and found.real


def test_sign_goal_on_the_diagram():
    # on the rotation's component abp and bpq have the same orientation at every point (the
    # arcs ab and pq are equal and equally oriented), so a diagram with that orientation exists
    rng = random.Random(11)
    for _ in range(5):
        a, b, p, rot, _ = _both_roots(rng)

        def orient(x, y, z):
            return ((y - x) * (z - x).conjugate()).imag

        assert orient(a, b, p) * orient(b, p, rot) > 0
    res = prove_problem(parse_problem(CHORD.format(f"sameclock a b p b p q; {EQANGLE}")))
    assert res.status == "proved", res.note
    sign = [g for g in res.goals if g.goal.startswith("sameclock")][0]
    # by the identity [bpq] = [abp] on that component, not only on a diagram
    assert sign.status == "proved" and res.method != "diagram", sign.note


def test_sign_that_changes_on_the_component_holds_on_the_diagram_only():
    # the mirror's component: orient(b, q, p) = orient(a, b, q), whose sign against
    # orient(a, b, p) depends on the side of ab where p and q lie -- a diagram condition
    rng = random.Random(4)
    seen = set()
    for _ in range(40):
        a, b, p, _, mir = _both_roots(rng)

        def orient(x, y, z):
            return ((y - x) * (z - x).conjugate()).imag

        seen.add(orient(a, b, p) * orient(b, mir, p) > 0)
    assert seen == {True, False}
    res = prove_problem(parse_problem(CHORD.format(f"sameclock a b p b q p; {PARA}")))
    assert res.status == "proved" and res.method == "diagram", res.note
    sign = [g for g in res.goals if g.goal.startswith("sameclock")][0]
    assert sign.status == DIAGRAM


def test_sign_goal_false_on_the_component_is_not_proved():
    # ... and the opposite orientation never occurs there: no diagram, not proved
    res = prove_problem(parse_problem(CHORD.format(f"sameclock a b p b q p; {EQANGLE}")))
    assert res.status != "proved", res.note


SIMILAR = ("a b c = triangle a b c; p q = segment p q; "
           "r = eqratio r b a b c q p q, eqratio6 r p q c a c b ? {}")


def test_orientation_by_a_ratio_identity():
    # numerically: the direct similarity a b c -> p q r keeps the orientation and gives
    # [pqr] |ab|^2 = [abc] |pq|^2; the mirror image reverses it
    rng = random.Random(2)

    def area(x, y, z):
        return ((y - x) * (z - x).conjugate()).imag / -2

    for _ in range(5):
        a, b, c, p, q = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(5))
        r = p + (q - p) * (c - a) / (b - a)
        assert abs(area(p, q, r) * abs(a - b) ** 2 - area(a, b, c) * abs(p - q) ** 2) < 1e-9
        m = p + (q - p) * ((c - a) / (b - a)).conjugate()
        assert area(a, b, c) * area(p, q, m) < 0
    res = prove_problem(parse_problem(SIMILAR.format("sameclock a b c p q r; simtri a b c p q r")))
    assert res.status == "proved" and res.method != "diagram", res.note
    sign = [g for g in res.goals if g.goal.startswith("sameclock")][0]
    assert sign.status == "proved", sign.note


def test_reversed_orientation_on_the_similarity_component_is_not_proved():
    res = prove_problem(parse_problem(SIMILAR.format("sameclock a b c p r q; simtri a b c p q r")))
    assert res.status != "proved", res.note


def test_real_witness_in_floating_point():
    # the same facts numerically: a real configuration where the angle goal holds (at the
    # rotation), none where the false perpendicularity does
    for goal, expected in ((EQANGLE, True), (PARA, True), ("perp a p b q", False)):
        red, polys, named, _ = _setting(CHORD.format(goal))
        assert real_witness(red, _generic(red, named), polys, named=named) is expected


def test_deferred_alternatives_name_the_component_found():
    # the similarity's goals do not hold with every point the second intersection (the
    # generic branch fails at its instance mod p and at real instances); the enumeration
    # finds the choice x = Y where they do, and that choice is a branch of rational rules of
    # its own, screened there (confirm then reduces it exactly) and named in the verdict
    red, polys, named, aux = _setting(SIMILAR.format("simtri a b c p q r"))
    (br,) = instantiate(red, branches(red, aux, max_branches=1), named=named)
    assert br.alternatives
    generic = instantiate(red, [Branch(br.rules, (), (), True)], named=named)[0]
    assert not all(vanishes_at_point(red, generic, g) for g in polys)
    assert not real_witness(red, generic, polys, named=named)
    dec = decide(red, polys, named=named, auxiliary=aux, seed=0, exact=False, brs=[br])
    assert dec.status == "holds" and not dec.branch.alternatives
    (verdict,) = dec.verdicts
    assert verdict.evidence == Evidence.SCREENED and verdict.failure_probability < 1e-10
    chosen = [c for c in dec.branch.choices if " = " in c]
    assert chosen and all(c.split(" = ")[1] == red.known[c.split(" = ")[0]] for c in chosen)
    assert real_witness(red, dec.branch, polys, named=named)


def test_deferred_alternatives_of_a_false_goal_give_no_component():
    # a goal false on every component: no choice of the alternatives makes it vanish
    red, polys, named, aux = _setting(SIMILAR.format("cong p r a c"))
    (br,) = instantiate(red, branches(red, aux, max_branches=1), named=named)
    dec = decide(red, polys, named=named, auxiliary=aux, seed=0, exact=False, brs=[br])
    assert dec.status != "holds"


@pytest.mark.slow
def test_explicit_alternative_branch_is_reduced_exactly():
    # without a deadline the multi-modular test of the component r = Y (its exact forward
    # values as inputs) confirms it: the verdict is exact and names the component
    red, polys, named, aux = _setting(SIMILAR.format("simtri a b c p q r"))
    dec = decide(red, polys, named=named, auxiliary=aux, seed=0)
    assert dec.status == "holds" and dec.exact
    assert any(c.startswith("r = ") for c in dec.branch.choices)
