"""The forward exact reduction in the tower of the quadratic rules
(:class:`bracketalg.geometry.checker.TowerReductorSet`): theorems it must certify and false
goals of the same shape it must refute, against the elimination by resultants of
:class:`~bracketalg.geometry.reductor.ReductorSet` and the planner's instance mod p (two
independent oracles); the ``certified`` methods; ``--exact`` exiting 3."""

from __future__ import annotations

import flint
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
        # the free points are gauged ones (constants) here: rational rules
        assert ("free" in kinds or red.gauge.fixes) and (
            "second_intersection" in kinds or "implicit" in kinds)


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


def _numeric(red, params: dict[int, int]) -> list[int]:
    """The coordinates mod p at the free parameters ``params``, rule after rule (an evaluator
    of the rules independent of the forward fractions and of the degree bounds)."""
    p, vec = red.p, [0] * len(red.ring.names)
    inv = lambda x: pow(int(x) % p, -1, p)  # noqa: E731
    ev = lambda poly: int(red.as_poly(poly)(*vec)) % p  # noqa: E731
    for n in red.plan.order:
        r = red.rules[n]
        for v in r.free:
            vec[red.index[v]] = params[red.index[v]]
        if r.second:
            d = inv(ev(r.second_denominator))
            vals = [ev(q) * d % p for q in r.second_numerators]
            for v, x in zip(r.second, vals, strict=True):
                vec[red.index[v]] = x
        if r.dependent:
            d = inv(ev(r.denominator))
            vals = [ev(q) * d % p for q in r.numerators]
            for v, x in zip(r.dependent, vals, strict=True):
                vec[red.index[v]] = x
    return vec


def _fits(values: list[int], ts: list[int], n: int, d: int, p: int) -> bool:
    """Whether a rational function N/D of degrees (n, d), D not zero, takes ``values`` at
    ``ts``: a non-zero kernel vector of N(t) - x D(t) = 0 with D's part non-zero."""
    rows = [[pow(t, k, p) for k in range(n + 1)] + [(-x * pow(t, k, p)) % p for k in range(d + 1)]
            for t, x in zip(ts, values, strict=True)]
    kernel, nullity = flint.nmod_mat(len(rows), n + d + 2, [e for r in rows for e in r],
                                     p).nullspace()
    return any(int(kernel[n + 1 + k, j]) for j in range(nullity) for k in range(d + 1))


def test_degree_bounds_hold_against_interpolation_along_a_random_line():
    """For every coordinate (rational and second-intersection rules), its values along a
    random line of the free parameters, computed rule after rule mod p, fit a rational
    function of the bounded degrees (where those are small enough to interpolate); the
    forward fraction's degrees are within the bounds and are the true ones: that type fits
    the values and no smaller one does."""
    import random

    red = _prover(SIMSON).reductor
    state = _Forward(red, 400_000)
    p, rng = red.p, random.Random(5)
    free = [red.index[v] for v in red.free_variables]
    a = {i: rng.randrange(p) for i in free}
    b = {i: rng.randrange(p) for i in free}
    bounds = red.degree_bounds
    small = 120  # bounds beyond this (thousands, further down the order) are not interpolated
    top = max(n + d for n, d in bounds.values() if n + d <= small) + 8
    ts = list(range(1, top + 1))
    lines = [_numeric(red, {i: (a[i] + t * b[i]) % p for i in free}) for t in ts]
    checked = 0
    for name in red.dependent_variables:
        i = red.index[name]
        n, d = bounds[name]
        values = [vec[i] for vec in lines]
        if n + d <= small:
            k = n + d + 8
            assert _fits(values[:k], ts[:k], n, d, p), name
        f = state._value(i)
        tn, td = f.num.total_degree(), f.den.total_degree()
        assert tn <= n and td <= d, name
        # the degrees read off the interpolation: the type (tn, td) fits, no smaller one
        k = tn + td + 8
        assert _fits(values[:k], ts[:k], tn, td, p), name
        if tn > 0:  # (a gauged coordinate is a constant; the zero polynomial has degree -1)
            assert not _fits(values[:k], ts[:k], tn - 1, td, p), name
        if td:
            assert not _fits(values[:k], ts[:k], tn, td - 1, p), name
        checked += tn + td > 0
    assert checked >= 5


ORTHOCENTRE = """dimension 2
point A B C H O
perpendicular A H B C
perpendicular B H A C
equal_distance O A O B
equal_distance O B O C
"""


def _multimodular_agrees(text: str, goal: str, holds: bool) -> None:
    prover = _prover(text)
    red = prover.reductor
    assert red.rational
    g = parse_goal(goal, prover.config)
    found = red._multimodular(prover.norm, g, 400_000)
    # the elimination by resultants: an independent oracle
    assert all(r.remainder == 0 for r in _eliminated(prover, goal)) is holds
    if not holds:
        assert found is None
        return
    assert found and all(r.remainder == 0 for r in found)
    cert = red.certificate
    assert cert.zero and sum(p.bit_length() - 1 for p in cert.primes) > cert.bits
    assert found[0].conditions


@pytest.mark.parametrize("goal, holds", [
    ("perpendicular C H A B", True),   # the third altitude
    ("perpendicular C H A C", False),  # the same shape, false
    ("equal_distance O A O C", True),  # the circumcentre
    ("equal_distance O A H C", False),
])
def test_multimodular_certificate(goal, holds):
    """The multi-modular zero test certifies the theorem with primes whose product exceeds
    its proved bound, and gives no certificate for the false goal of the same shape."""
    _multimodular_agrees(ORTHOCENTRE, goal, holds)


@pytest.mark.slow
@pytest.mark.parametrize("goal, holds", [
    ("collinear D E F", True),     # Simson's theorem (10 primes, about 1 s each)
    ("collinear D E A", False),
])
def test_multimodular_certificate_on_simson(goal, holds):
    _multimodular_agrees(SIMSON, goal, holds)
