"""Bracket expressions: parser, printer, evaluation -- against classical formulas."""

from __future__ import annotations

import random

import flint
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.brackets import (
    Bracket,
    BracketExpression,
    HForm,
    Monomial,
    QForm,
    determinant,
    parse_bracket_expression,
    sqrt_minus_one,
)

P = PRIME_1_MOD_4


def _random_points(names, dim, rng, p=None):
    if p:
        return {n: tuple(rng.randrange(p) for _ in range(dim)) + (1,) for n in names}
    return {n: tuple(rng.randint(-20, 20) for _ in range(dim)) + (1,) for n in names}


@pytest.mark.parametrize("n", [3, 4])
def test_determinant_matches_sympy(n):
    rng = random.Random(n)
    for _ in range(20):
        rows = [[rng.randint(-30, 30) for _ in range(n)] for _ in range(n)]
        assert determinant(rows) == sympy.Matrix(rows).det()


def test_evaluation_of_factors_is_classical():
    rng = random.Random(1)
    pts = _random_points("ABC", 2, rng)
    e = parse_bracket_expression("|A B C|")
    assert e.evaluate(pts, 2) == sympy.Matrix([pts["A"], pts["B"], pts["C"]]).det()
    # H(P) is the last coordinate, Q(P, R) the dot product of the finite parts
    pts3 = {"P": (2, 3, 5, 7), "R": (1, -1, 4, 2)}
    assert parse_bracket_expression("H(P)").evaluate(pts3, 3) == 7
    assert parse_bracket_expression("Q(P, R)").evaluate(pts3, 3) == 2 - 3 + 20


def test_line_at_infinity_through_circular_points():
    # |P I J| = -2i H(P): the line IJ is the line at infinity
    i = sqrt_minus_one(P)
    assert i * i % P == P - 1
    rng = random.Random(2)
    for _ in range(5):
        pt = {"X": tuple(rng.randrange(P) for _ in range(3))}
        lhs = parse_bracket_expression("|X I J|").evaluate(pt, 2, i) % P
        assert lhs == (-2 * i * pt["X"][2]) % P


def test_laguerre_perpendicularity_identity():
    # |A B I||A D J| + |A B J||A D I| = 2 (B - A).(D - A) for affine points (w = 1)
    i = sqrt_minus_one(P)
    rng = random.Random(3)
    for _ in range(5):
        pts = _random_points("ABD", 2, rng, P)
        e = parse_bracket_expression("|A B I| |A D J| + |A B J| |A D I|")
        (ax, ay, _), (bx, by, _), (dx, dy, _) = pts["A"], pts["B"], pts["D"]
        assert e.evaluate(pts, 2, i) % P == 2 * ((bx - ax) * (dx - ax) + (by - ay) * (dy - ay)) % P


def test_grassmann_pluecker_vanishes_symbolically():
    # |A B C||A D E| - |A B D||A C E| + |A B E||A C D| = 0 identically (fmpz_mpoly points)
    names = [f"{p}{k}" for p in "ABCDE" for k in range(3)]
    ctx = flint.fmpz_mpoly_ctx.get(tuple(names), "degrevlex")
    g = ctx.gens()
    pts = {p: tuple(g[3 * j + k] for k in range(3)) for j, p in enumerate("ABCDE")}
    e = parse_bracket_expression("|A B C| |A D E| - |A B D| |A C E| + |A B E| |A C D|")
    assert e.evaluate(pts, 2) == 0
    assert parse_bracket_expression("|A B C| |A D E|").evaluate(pts, 2) != 0


def test_spatial_bracket_and_symmetries():
    rng = random.Random(4)
    pts = _random_points("ABCD", 3, rng)
    abcd = parse_bracket_expression("|A B C D|").evaluate(pts, 3)
    assert abcd == sympy.Matrix([pts[x] for x in "ABCD"]).det()
    assert parse_bracket_expression("|B A C D|").evaluate(pts, 3) == -abcd
    canon = parse_bracket_expression("|B A C D| + 3 |D C B A|").canonical()
    assert str(canon) == "2 |A B C D|"


def test_printer_round_trip_and_support():
    text = "2 |A C A1| |B B1 C1| - |A A1 C1| |B C B1|"
    e = parse_bracket_expression(text)
    assert str(e) == text
    assert e.support == {"A": 1, "A1": 1, "B": 1, "B1": 1, "C": 1, "C1": 1}
    f = parse_bracket_expression("H(P)^2 Q(R, T) - H(P) * H(P) * Q(T, R)")
    assert f.support == {"H": 2, "P": 2, "Q": 1, "R": 1, "T": 1}
    assert f.canonical().terms == ()
    assert parse_bracket_expression(str(f)) == f


_names = st.sampled_from(["A", "B", "C", "D", "P1", "x_2"])
_factor = st.one_of(
    st.lists(_names, min_size=3, max_size=3).map(lambda xs: Bracket(tuple(xs))),
    _names.map(HForm),
    st.tuples(_names, _names).map(lambda ab: QForm(*ab)),
)
_expr = st.lists(st.tuples(st.integers(-50, 50).filter(bool),
                           st.lists(_factor, min_size=1, max_size=3)), min_size=1, max_size=4)


@settings(max_examples=60, deadline=None)
@given(_expr)
def test_round_trip_random_expressions(terms):
    e = BracketExpression(tuple((c, Monomial(tuple(fs))) for c, fs in terms))
    assert parse_bracket_expression(str(e)) == e


@pytest.mark.parametrize("text, column, what", [
    ("|A B|", 1, "3 (plane) or 4 (space)"),
    ("|A B C| |A B C D|", 9, "mixed"),
    ("|A B H|", 6, "reserved"),
    ("|A B C| +", 10, "expected an integer"),
    ("H(I)", 3, "circular points"),
    ("Q(A B)", 5, "expected ','"),
    ("|A B C| $", 9, "unexpected character"),
    ("|A B C D I|", 1, "3 (plane) or 4 (space)"),
    ("|A B C I|", 1, "planar brackets only"),
])
def test_located_errors(text, column, what):
    with pytest.raises(InputError) as info:
        parse_bracket_expression(text, SourceLocation("goal.geo", 7, 15))
    err = info.value
    assert err.location.file == "goal.geo" and err.location.line == 7
    assert err.location.column == 15 + column - 1
    assert what in err.message


def test_evaluation_errors():
    e = parse_bracket_expression("|A B I|")
    with pytest.raises(ValueError, match="i_unit"):
        e.evaluate({"A": (1, 2, 1), "B": (3, 4, 1)}, 2)
    with pytest.raises(KeyError, match="no coordinates"):
        e.evaluate({"A": (1, 2, 1)}, 2, 5)
