"""Expansion of Grassmann–Cayley expressions: against a coordinate oracle (cross products,
cofactor covectors) and exact comparison modulo the ring identities."""

from __future__ import annotations

from fractions import Fraction

import pytest

from bracketalg.geometry.brackets import parse_bracket_expression as parse
from bracketalg.geometry.cayley.expressions import (
    Bracketed,
    CayleyProduct,
    Harmonic,
    Infinity,
    Join,
    LineMetric,
    Meet,
    Metric,
    Midpoint,
    Point,
    Polar,
    UnsupportedExpression,
    exact_ratio,
    expand,
    leaf_letters,
    line,
)
from tests.geometry._cayley_oracle import assert_matches


def _pts(*names):
    return Join(tuple(Point(x) for x in names))


def _meet(*parts):
    return Meet(tuple(parts))


PAPPUS = Bracketed(Join((_meet(line("a", "b1"), line("a1", "b")),
                         _meet(line("a", "c1"), line("a1", "c")),
                         _meet(line("b", "c1"), line("b1", "c")))))
DESARGUES = Bracketed(Join((_meet(line("a", "b"), line("a1", "b1")),
                            _meet(line("a", "c"), line("a1", "c1")),
                            _meet(line("b", "c"), line("b1", "c1")))))

PLANE = [
    Bracketed(_pts("A", "B", "C")),
    Bracketed(Join((_meet(line("A", "B"), line("C", "D")), Point("E"), Point("F")))),
    PAPPUS,
    DESARGUES,
    Bracketed(_meet(_meet(line("A", "B"), line("C", "D")), Infinity())),  # parallel, with H
    Bracketed(Join((_meet(line("A", "B"), Infinity()), Point("C"), Point("D")))),
    Bracketed(Join((Midpoint("A", "B"), Point("M"), Point("N")))),
    Bracketed(Join((Midpoint("A", "B", True), Point("M"), Point("J")))),
    Bracketed(Join((Harmonic("P", "R", line("X", "Y")), Point("Z"), Point("W")))),
    Bracketed(Join((Harmonic("M", "I", line("C", "D")), Point("A"), Point("B")))),
    LineMetric(line("A", "B"), line("C", "D")),
    CayleyProduct((Bracketed(_pts("A", "B", "C")),
                   Bracketed(Join((_meet(line("A", "D"), line("B", "E")), Point("C"),
                                   Point("F")))))),
]
SPACE = [
    Bracketed(_pts("A", "B", "C", "D")),
    Bracketed(Join((_meet(line("A", "B"), _pts("C", "D", "E")), Point("F"), Point("G"),
                    Point("K")))),
    Metric(_meet(line("A", "B"), Infinity()), _meet(line("C", "D"), Infinity())),
    Bracketed(_meet(_pts("p4", "p6", "p8"), _meet(Infinity(), Polar("p8"), Polar("p9")))),
    Bracketed(_meet(_pts("p10", "p11", "p12"), _meet(Polar("p9"), Polar("p11"), Polar("p12")))),
    Bracketed(_meet(line("A", "B"), line("C", "D"))),
    Bracketed(_meet(_meet(line("A", "B"), _pts("C", "D", "E")), Infinity())),
]


@pytest.mark.parametrize("expr", PLANE, ids=str)
def test_plane_expansion_matches_coordinates(expr):
    expansion = expand(expr, 2)
    assert expansion.is_homogeneous
    assert sorted(expansion.support.items()) == sorted(
        {x: leaf_letters(expr).count(x) for x in set(leaf_letters(expr))}.items())
    assert_matches(expr, expansion, 2)


@pytest.mark.parametrize("expr", SPACE, ids=str)
def test_space_expansion_matches_coordinates(expr):
    assert_matches(expr, expand(expr, 3), 3)


def test_issue_example_expansion_is_the_discovered_relation():
    # issue 23: discover's unread relation on the arcades (p4 p6 p8 p9, Euclidean, degree 3)
    found = parse("H(p4) Q(p6, p8) Q(p8, p9) - H(p4) Q(p6, p9) Q(p8, p8) - H(p6) Q(p4, p8) "
                  "Q(p8, p9) + H(p6) Q(p4, p9) Q(p8, p8) + H(p8) Q(p4, p8) Q(p6, p9) - H(p8) "
                  "Q(p4, p9) Q(p6, p8)")
    assert exact_ratio(expand(SPACE[3], 3), found, 3) in (1, -1)


def test_desargues_identity():
    # Sturmfels–Whiteley: the Desargues collinearity is [a b c][a1 b1 c1] times the
    # concurrence of a a1, b b1, c c1 -- checked exactly on the hand-written product form
    product = parse("|a b c| |a1 b1 c1| |a b b1| |a1 c c1| - |a b c| |a1 b1 c1| |a1 b b1| |a c c1|")
    assert exact_ratio(expand(DESARGUES, 2), product, 2) in (1, -1)


def test_exact_ratio_is_modulo_plucker_identities_only():
    # the three-term Grassmann–Plücker relation: [abc][ade] - [abd][ace] + [abe][acd] = 0
    assert exact_ratio(parse("|A B C| |A D E| - |A B D| |A C E|"),
                       parse("|A B E| |A C D|"), 2) == Fraction(-1)
    assert exact_ratio(parse("2 |A B C| |A D E|"), parse("|A B C| |A D E|"), 2) == 2
    assert exact_ratio(parse("|A B C| |A D E|"), parse("|A B D| |A C E|"), 2) is None
    assert exact_ratio(parse("|A B I| |C D J| + |A B J| |C D I|"),
                       parse("|A B J| |C D I| + |A B I| |C D J|"), 2) == 1
    # the imaginary part alone is not the real part
    assert exact_ratio(parse("|A B I| |C D J|"), parse("|A B J| |C D I|"), 2) is None


def test_unsupported_shapes_are_refused():
    with pytest.raises(UnsupportedExpression):
        expand(Bracketed(_meet(Point("A"), Point("B"))), 2)  # steps 1 + 1 < 3
    with pytest.raises(UnsupportedExpression):
        expand(Bracketed(Join((Infinity(), Point("A"), Point("B")))), 3)
    with pytest.raises(UnsupportedExpression):
        expand(Metric(line("A", "B"), Point("C")), 3)
