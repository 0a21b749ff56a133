"""The forward exact reduction in the tower of the quadratic rules
(:class:`bracketalg.geometry.checker.TowerReductorSet`): theorems it must certify and false
goals of the same shape it must refute, against the elimination by resultants of
:class:`~bracketalg.geometry.reductor.ReductorSet` and the planner's instance mod p (two
independent oracles); the ``certified`` methods; ``--exact`` exiting 3."""

from __future__ import annotations

import pytest

from bracketalg.alphageometry.syntax import parse_problem
from bracketalg.alphageometry.translate import translate
from bracketalg.geometry import checker
from bracketalg.geometry.checker import Prover, TowerReductorSet, _Forward
from bracketalg.geometry.formats.geo import parse_geo
from bracketalg.geometry.goals import goal_polynomials, parse_goal
from bracketalg.geometry.reductor import I_UNIT, ReductorSet
from bracketalg.geometry.strategy import ProblemResult, make_prover
from bracketalg.geometry.verdicts import Method, Status

SIMSON = """dimension 2
point A B C P D E F
circle c
on A c
on B c
on C c
on P c
collinear B C D
perpendicular P D B C
collinear A C E
perpendicular P E A C
collinear A B F
perpendicular P F A B
"""

# X on two circles given by centre and a point: a general circle-circle intersection, an
# implicit (quadratic) rule
TWO_CIRCLES = """dimension 2
point O1 A O2 B X M
equal_distance O1 X O1 A
equal_distance O2 X O2 B
midpoint M O1 O2
"""


def _prover(text: str) -> Prover:
    return Prover(parse_geo(text), seed=3)


def _forward_remainders(prover: Prover, goal: str):
    red = prover.reductor
    assert isinstance(red, TowerReductorSet)
    g = parse_goal(goal, prover.config)
    state = _Forward(red, 400_000)
    polys = goal_polynomials(prover.norm, g, red.symbols, red.gens[I_UNIT])
    # the structured forward evaluation (no time for the elimination first)
    saved, checker.ELIMINATION_SECONDS = checker.ELIMINATION_SECONDS, 0.0
    try:
        structured = red.reduce_goal(prover.norm, g)
    finally:
        checker.ELIMINATION_SECONDS = saved
    return [state.reduce(red.as_poly(q)) for q in polys], structured


def _eliminated(prover: Prover, goal: str):
    red = prover.reductor
    g = parse_goal(goal, prover.config)
    polys = goal_polynomials(prover.norm, g, red.symbols, red.gens[I_UNIT])
    return [ReductorSet.reduce(red, red.as_poly(q)) for q in polys]


@pytest.mark.parametrize("goal, holds", [
    ("collinear D E F", True),     # Simson's theorem
    ("collinear D E A", False),    # the same shape, false
    ("perpendicular P D B C", True),
    ("perpendicular P D A C", False),
])
def test_simson_forward_agrees_with_the_elimination(goal, holds):
    prover = _prover(SIMSON)
    forward, structured = _forward_remainders(prover, goal)
    eliminated = _eliminated(prover, goal)
    assert all(r.remainder == 0 for r in forward) is holds
    assert all(r.remainder == 0 for r in structured) is holds
    assert all(r.remainder == 0 for r in eliminated) is holds
    assert not any(r.implicit_used for r in forward)
    if holds:  # non-degeneracy conditions in words, as the elimination records them
        assert structured[0].conditions and eliminated[0].conditions


def test_forward_values_are_the_coordinates_of_the_planners_instance():
    """Each coordinate's fraction, evaluated at the instance mod p (which satisfies every
    rule), is that instance's coordinate: rational, second-intersection and implicit rules."""
    for text in (SIMSON, TWO_CIRCLES):
        red = _prover(text).reductor
        state = _Forward(red, 400_000)
        p, point = red.p, red.point
        kinds = set()
        for n in red.plan.order:
            r = red.rules[n]
            kinds.add(r.kind)
            for v in (*r.free, *r.second, *r.dependent):
                i = red.index[v]
                f = state._value(i)
                assert int(f.num(*point)) % p == point[i] * int(f.den(*point)) % p, v
        assert "free" in kinds and ("second_intersection" in kinds or "implicit" in kinds)


def _equilateral() -> Prover:
    """c and d on the two circles of radius |ab| about a and b: c by an implicit (quadratic)
    rule, whose roots are the apices of the two equilateral triangles on a b."""
    problem = parse_problem("a b = segment a b; c = eqdistance c a a b, eqdistance c b a b; "
                            "d = eqdistance d a a b, eqdistance d b a b ? perp c d a b", "eq")
    return make_prover(translate(problem))


@pytest.mark.parametrize("goal, holds", [
    ("equal_distance c a c b", True),      # on both roots
    ("perpendicular c d a b", True),
    ("equal_distance c d a b", False),     # |cd| = sqrt(3) |ab|: false on both roots
    ("perpendicular c a a b", False),
])
def test_implicit_rule_goals_reduce_in_the_tower(goal, holds):
    prover = _equilateral()
    red = prover.reductor
    assert [r.kind for r in red.rules.values()].count("implicit") == 1
    forward, structured = _forward_remainders(prover, goal)
    assert all(r.remainder == 0 for r in forward) is holds
    assert all(r.remainder == 0 for r in structured) is holds
    assert any(r.implicit_used for r in forward)  # the values rest on the implicit rule
    result = prover.check(goal)
    assert result.holds is holds
    assert (result.method == "probabilistic+exact") is holds
    if not holds:  # the random instances (on either root) refute it: a counterexample
        assert result.counterexample is not None


def test_certified_methods_and_the_exit_status_of_exact():
    from bracketalg.cli.prove import exit_status

    assert [m for m in Method if m.certified] == [
        Method.EXACT, Method.PROBABILISTIC_EXACT, Method.DETERMINISTIC]
    weak = ProblemResult("p", Status.PROVED, 0.1, Method.PROBABILISTIC)
    strong = ProblemResult("p", Status.PROVED, 0.1, Method.PROBABILISTIC_EXACT)
    assert exit_status(weak) == 0 and exit_status(weak, True) == 3
    assert exit_status(strong, True) == 0


def test_prove_exact_on_the_command_line(tmp_path, capsys):
    """``prove --exact``: a theorem reduced to zero exits 0 with a certified method; a false
    goal of the same shape is still refuted (exit 1)."""
    from bracketalg.cli import main

    path = tmp_path / "simson.geo"
    path.write_text(SIMSON + "prove collinear D E F\n")
    assert main(["prove", str(path), "--exact", "--json"]) == 0
    out = capsys.readouterr().out
    assert '"method": "probabilistic+exact"' in out
    assert main(["prove", str(path), "collinear D E A", "--exact"]) == 1
