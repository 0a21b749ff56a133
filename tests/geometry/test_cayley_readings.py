"""Readings of Cayley factorizations: words, goals, and the round trip through the prover."""

from __future__ import annotations

from pathlib import Path

import pytest

from bracketalg.geometry.brackets import parse_bracket_expression as parse
from bracketalg.geometry.cayley import Factorization, cayley_factor, read_factorization
from bracketalg.geometry.config import Configuration, read_configuration
from bracketalg.geometry.prove import Prover

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _read(text: str, dim: int, holds=None):
    fact = cayley_factor(parse(text), dim)
    assert isinstance(fact, Factorization), str(fact)
    return read_factorization(fact, dim, holds)


@pytest.mark.parametrize("text, dim, goal", [
    ("|A B C|", 2, "collinear A B C"),
    ("|A B C D|", 3, "coplanar A B C D"),
    ("|A B D| H(C) - |A B C| H(D)", 2, "parallel A B C D"),
    ("|A B I| |C D J| + |A B J| |C D I|", 2, "perpendicular A B C D"),
    ("H(A) H(C) Q(B, D) - H(A) H(D) Q(B, C) - H(B) H(C) Q(A, D) + H(B) H(D) Q(A, C)", 3,
     "perpendicular A B C D"),
    ("|A M J| |B I J| + |A I J| |B M J|", 2, "midpoint M A B"),
])
def test_named_goals(text, dim, goal):
    assert _read(text, dim).goal == goal


def test_translation_invariance_is_reported():
    perp = _read("H(A) H(C) Q(B, D) - H(A) H(D) Q(B, C) - H(B) H(C) Q(A, D) "
                 "+ H(B) H(D) Q(A, C)", 3)
    assert perp.translation_invariant
    assert not _read("Q(A, B)", 3).translation_invariant


def test_concurrency_reads_the_three_lines():
    r = _read("|A D E| |B C F| - |A D B| |E C F|", 2)
    kind, *args = r.goal.split()
    assert kind == "concurrent"
    lines = {frozenset(args[k:k + 2]) for k in (0, 2, 4)}
    assert lines == {frozenset("AD"), frozenset("BE"), frozenset("CF")}


def test_issue_example_reading_says_it_depends_on_the_origin():
    r = _read("H(p4) Q(p6, p8) Q(p8, p9) - H(p4) Q(p6, p9) Q(p8, p8) - H(p6) Q(p4, p8) "
              "Q(p8, p9) + H(p6) Q(p4, p9) Q(p8, p8) + H(p8) Q(p4, p8) Q(p6, p9) - H(p8) "
              "Q(p4, p9) Q(p6, p8)", 3)
    assert r.words.startswith("the plane p4 p6 p8 contains the direction orthogonal to O p8 "
                              "and O p9")
    assert not r.translation_invariant and r.goal.startswith("bracket ")


def test_a_product_is_read_by_the_factor_that_holds():
    # [A B C] times the concurrence of D E, F G, K L: with a check saying that only the
    # binomial factor vanishes, the reading is the concurrence
    fact = cayley_factor(parse("|A B C| |D E G| |F K L| - |A B C| |D E F| |G K L|"), 2)
    assert isinstance(fact, Factorization) and len(fact.expression.factors) == 2
    r = read_factorization(fact, 2, holds=lambda e: len(e.terms) == 2)
    assert r.goal.startswith("concurrent") and "[A B C], does not vanish" in r.words
    both = read_factorization(fact, 2)
    assert " or " in both.words and both.goal.startswith("bracket ")


def _round_trip(config: Configuration, relation: str, dim: int) -> str:
    reading = _read(relation, dim)
    prover = Prover(config, seed=3)
    result = prover.check(reading.goal, trials=3, exact=False)
    assert result.holds, (reading.goal, reading.words)
    return reading.goal


def test_round_trip_on_the_configurations():
    medians = read_configuration(EXAMPLES / "triangle_medians.geo")
    assert _round_trip(medians, "|A A1 B1| |B C C1| - |A A1 B| |B1 C C1|", 2).startswith(
        "concurrent")
    rect = read_configuration(EXAMPLES / "rectangle.geo")
    assert _round_trip(rect, "|A B I| |A D J| + |A B J| |A D I|", 2) == "perpendicular A B A D"
    assert _round_trip(rect, "|A O J| |C I J| + |A I J| |C O J|", 2) == "midpoint O A C"
    para = read_configuration(EXAMPLES / "parallelogram.geo")
    _round_trip(para, "|A B M| |C D I| + |A B I| |C D M|", 2)  # a bracket goal


def test_desargues_product_reads_as_perspective_from_a_point():
    # [a b c][a1 b1 c1] are common to both terms (the triangles); the rest is the concurrence
    text = "|a b c| |a1 b1 c1| |a b b1| |a1 c c1| - |a b c| |a1 b1 c1| |a1 b b1| |a c c1|"
    fact = cayley_factor(parse(text), 2)
    assert isinstance(fact, Factorization) and len(fact.expression.factors) == 3
    r = read_factorization(fact, 2, holds=lambda e: len(e.terms) == 2)
    kind, *args = r.goal.split()
    assert kind == "concurrent"
    assert {frozenset(args[k:k + 2]) for k in (0, 2, 4)} == {
        frozenset(("a", "a1")), frozenset(("b", "b1")), frozenset(("c", "c1"))}


@pytest.mark.parametrize("text", [
    "|A B C D| H(E) - |A B C E| H(D)",  # the table's form of parallel(A B C, D E)
])
def test_plane_parallel_to_a_line_in_space(text):
    r = _read(text, 3)
    assert "parallel" in r.words and "D E" in r.words and "A B C" in r.words, r.words
