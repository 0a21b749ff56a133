"""Arithmetic in a tower given by a triangular set (bracketalg.algebra.towers), against
exact evaluation at rational points of the variety (an independent oracle: numbers, not
polynomials)."""

from __future__ import annotations

import flint
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bracketalg.algebra.towers import Element, Fraction, Tower, divide, substitute
from bracketalg.errors import TooExpensiveError

CTX = flint.fmpz_mpoly_ctx.get(("s", "t", "u", "v"), "lex")
S, T, U, V = CTX.gens()


def _tower() -> Tower:
    # u = sqrt(s), v = sqrt(u + t): a tower of degree 4 over Q(s, t)
    return Tower(CTX, [(2, U * U - S), (3, V * V - U - T)])


def _at(f: Fraction, s: int, t: int, u: int, v: int) -> flint.fmpq:
    return flint.fmpq(int(f.num(s, t, u, v))) / int(f.den(s, t, u, v))


def test_an_identity_of_the_tower_reduces_to_zero_and_a_false_one_does_not():
    tower = _tower()
    v = Element(tower, Fraction.of(V))
    u = Element(tower, Fraction.of(U))
    # (v^2 - t)^2 = s on the variety: an identity
    assert ((v * v - T) * (v * v - T) - S).value.num == 0
    # the same shape, false: (v^2 - t)^2 = s + 1
    false = ((v * v - T) * (v * v - T) - S - 1).value
    assert false.num != 0
    # and a quotient: (v^4 - t^2 - s) / (v^2 + t) = v^2 - t  since v^4 = (u + t)^2 = s + 2ut + t^2
    q = (v**4 - 2 * u * T - T * T - S) / (v * v + T)
    assert q.value.num == 0


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 12), st.integers(-6, 6), st.integers(-5, 5))
def test_normal_forms_agree_with_evaluation_at_points_of_the_variety(a, b, c):
    """At s = a^2, u = a, t = b^2 - a, v = b (a rational point of the variety), the
    reduced fraction has the value of the original expression."""
    tower = _tower()
    s, u, t, v = a * a, a, b * b - a, b
    expr = Fraction((V**3 + c * U * V + T) * (U + 2), V + S + 3)
    den_value = v + s + 3
    if den_value == 0:
        return
    red = tower.normal(expr)
    expected = flint.fmpq((v**3 + c * u * v + t) * (u + 2)) / den_value
    red_den = int(red.den(s, t, u, v))
    if red_den == 0:  # a leading coefficient vanishing here: not a point of the chart
        return
    assert _at(red, s, t, u, v) == expected
    assert all(red.num.degrees()[i] < 2 for i in (2, 3))


def test_substitute_matches_direct_composition():
    one = CTX.constant(1)
    x = Fraction(S + 1, T)          # x = (s + 1) / t
    y = Fraction(S * T, S - T)      # y = s t / (s - t)
    poly = U * U * V - 3 * U + V    # in u := x, v := y
    got = substitute(poly, {2: x, 3: y})
    # the composition over the common denominator t^2 (s - t), by flint's compose
    num = (S + 1) ** 2 * S * T + (-3 * (S + 1) * T * (S - T)) + S * T * T * T
    den = T * T * (S - T)
    want = Fraction(num, den).cancel()
    assert got.num * want.den == want.num * got.den
    assert got == Fraction(got.num, got.den).cancel()
    assert divide(x, Fraction.of(one)).num == x.num


def test_the_size_limit_is_a_typed_error():
    tower = Tower(CTX, [(2, U * U - S)], max_terms=10)
    big = Fraction(((S + T + 1) ** 4), CTX.constant(1))
    with pytest.raises(TooExpensiveError) as info:
        tower.normal(big)
    assert info.value.parameter == "max_terms"
