"""Cayley factorization: classical bracket forms are factored, and the factorization's
expansion equals the input exactly (flint) and in coordinates (an independent oracle);
random non-factorable polynomials get an honest negative answer."""

from __future__ import annotations

import itertools
import random

import pytest

from bracketalg.geometry.brackets import BracketExpression, Monomial
from bracketalg.geometry.brackets import parse_bracket_expression as parse
from bracketalg.geometry.cayley import (
    Factorization,
    NoFactorization,
    NotFoundReason,
    SearchBound,
    cayley_factor,
    exact_ratio,
    expand,
)
from bracketalg.geometry.discover import enumerate_components
from tests.geometry._cayley_oracle import assert_matches
from tests.geometry.test_cayley_expressions import DESARGUES, PAPPUS

# Hand-written bracket forms (from the literature, expanded by hand -- not by the code):
CLASSICAL = {
    # AD, BE, CF concurrent (Ceva's configuration, concurrency form [(A D ∧ B E) C F])
    "ceva concurrency": ("|A D E| |B C F| - |A D B| |E C F|", 2),
    # D = BC ∧ UV, E = CA ∧ WX and F collinear (Menelaus's configuration)
    "menelaus collinearity": ("|B U V| |C W X| |C A F| - |C U V| |C W X| |B A F| "
                              "+ |C U V| |A W X| |B C F|", 2),
    # complete quadrilateral: (P, R; XY ∩ PR, ZW ∩ PR) harmonic
    "complete quadrilateral": ("|X Y P| |Z W R| + |X Y R| |Z W P|", 2),
    # Desargues: [a b c][a1 b1 c1] times the concurrence of a a1, b b1, c c1
    "desargues product": ("|a b c| |a1 b1 c1| |a b b1| |a1 c c1| "
                          "- |a b c| |a1 b1 c1| |a1 b b1| |a c c1|", 2),
    "parallel with H": ("|A B D| H(C) - |A B C| H(D)", 2),
    "perpendicular with I, J": ("|A B I| |C D J| + |A B J| |C D I|", 2),
    "midpoint with I, J": ("|A M J| |B I J| + |A I J| |B M J|", 2),
    "perpendicular with H, Q": ("H(A) H(C) Q(B, D) - H(A) H(D) Q(B, C) - H(B) H(C) Q(A, D) "
                                "+ H(B) H(D) Q(A, C)", 3),
    "line meets plane on a plane": ("|A C D E| |B F G K| - |B C D E| |A F G K|", 3),
}


def _check(fact, relation, dimension):
    assert isinstance(fact, Factorization), str(fact)
    assert exact_ratio(fact.expansion, relation, dimension) == fact.ratio
    assert fact.ratio != 0
    assert_matches(fact.expression, relation, dimension, fact.ratio)


@pytest.mark.parametrize("name", sorted(CLASSICAL))
def test_classical_forms_are_factored(name):
    text, dim = CLASSICAL[name]
    relation = parse(text)
    _check(cayley_factor(relation, dim), relation, dim)


@pytest.mark.parametrize("expr", [PAPPUS, DESARGUES], ids=["pappus", "desargues"])
def test_pappus_and_desargues_collinearities(expr):
    # the input is the canonical bracket form of the collinearity of the three meets
    relation = expand(expr, 2)
    _check(cayley_factor(relation, 2), relation, 2)


def test_issue_example_is_factored():
    relation = parse("H(p4) Q(p6, p8) Q(p8, p9) - H(p4) Q(p6, p9) Q(p8, p8) - H(p6) Q(p4, p8) "
                     "Q(p8, p9) + H(p6) Q(p4, p9) Q(p8, p8) + H(p8) Q(p4, p8) Q(p6, p9) - H(p8) "
                     "Q(p4, p9) Q(p6, p8)")
    fact = cayley_factor(relation, 3)
    _check(fact, relation, 3)
    assert str(fact) == "[p4 p6 p8 ∧ (H ∧ Q(p8) ∧ Q(p9))]"


def _random_polynomial(rng: random.Random, support, terms: int) -> BracketExpression:
    comp = next(c for c in enumerate_components(["A", "B", "C", "D", "E", "F"], 2, 2)
                if c.support == support)
    monos = rng.sample(list(comp.monomials[:comp.candidates]), terms)
    return BracketExpression(tuple((rng.choice([-1, 1]) * rng.randint(1, 40), m)
                                   for m in monos))


@pytest.mark.parametrize("seed", range(6))
def test_random_polynomials_are_not_claimed(seed):
    rng = random.Random(seed)
    support = tuple((x, 1) for x in "ABCDEF")
    relation = _random_polynomial(rng, support, 3 + seed % 3)
    fact = cayley_factor(relation, 2)
    assert isinstance(fact, NoFactorization)
    assert fact.reason is NotFoundReason.NO_MATCH


def test_a_claim_is_always_exact():
    # every binomial of the component A B C D H: the parallelisms are factored, exactly;
    # the others (ratios of areas) are not claimed
    comp = next(c for c in enumerate_components(["A", "B", "C", "D"], 2, 2, ("H",))
                if dict(c.support) == {"A": 1, "B": 1, "C": 1, "D": 1, "H": 1})
    claimed = refused = 0
    for m1, m2 in itertools.combinations(comp.monomials[:comp.candidates], 2):
        for c in (1, -1, 2):
            relation = BracketExpression(((1, m1), (c, m2)))
            fact = cayley_factor(relation, 2)
            if isinstance(fact, Factorization):
                claimed += 1
                _check(fact, relation, 2)
            else:
                refused += 1
    assert claimed >= 3 and refused >= 3


def test_search_bound_is_reported():
    relation = expand(PAPPUS, 2)
    fact = cayley_factor(relation, 2, SearchBound(max_tests=1))
    assert isinstance(fact, NoFactorization)
    assert fact.reason is NotFoundReason.BOUND_REACHED and fact.tested == 1


def test_not_homogeneous_is_refused():
    relation = BracketExpression(((1, Monomial(parse("|A B C|").monomials[0].factors)),
                                  (1, Monomial(parse("|A B D|").monomials[0].factors))))
    assert cayley_factor(relation, 2).reason is NotFoundReason.NOT_HOMOGENEOUS
