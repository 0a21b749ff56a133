"""The text parser's fast path (a sum of monomial terms, one regex match per term) against
the recursive-descent parser (a different algorithm) and against polynomials built by flint
arithmetic; texts outside the fast path still get located errors."""

from __future__ import annotations

import random

import flint
import pytest

from bracketalg.algebra.polynomials import (
    MAX_PARSED_EXPONENT,
    PolynomialRing,
    _expanded,
    _Parser,
    parse_polynomial,
)
from bracketalg.errors import InputError

R = PolynomialRing(("a0", "a1", "a2", "b_1"))


def _random_text(rng: random.Random) -> tuple[str, object]:
    """A sum of random terms written in varied spacing and spelling (``**``/``^``, repeated
    factors, coefficient after nothing, denominators, repeated monomials), and the flint
    polynomial of the same terms."""
    parts, poly = [], R.qq.from_dict({})
    gens = R.gens()
    for k in range(rng.randint(1, 12)):
        num, den = rng.randint(0, 10**rng.randint(1, 25)), rng.choice([1, 1, 2, 3, 7, 10**20])
        sign = rng.choice(["+", "-"])
        factors, mono = [], R.qq.from_dict({(0, 0, 0, 0): 1})
        for _ in range(rng.randint(0, 4)):
            j, e = rng.randrange(4), rng.randint(1, 5)
            sp = rng.choice(["", " "])
            factors.append(R.names[j] + (f"{sp}{rng.choice(['**', '^'])}{sp}{e}" if e > 1 or
                                         rng.random() < 0.2 else ""))
            mono *= gens[j] ** e
        body = "*".join(factors)
        if not factors:
            term = str(num)
        elif num == 1 and rng.random() < 0.5:
            term = body
        else:
            term = f"{num} * {body}" if rng.random() < 0.3 else f"{num}*{body}"
        if den != 1:
            term += rng.choice(["/", " / "]) + str(den)
        if k == 0:
            text = ("-" if sign == "-" else rng.choice(["", "+"])) + term
        else:
            text = f" {sign} {term}" if rng.random() < 0.7 else f"{sign}{term}"
        parts.append(text)
        value = mono * flint.fmpq(num, den)
        poly = poly - value if sign == "-" else poly + value
    return "".join(parts), poly


def test_fast_path_agrees_with_the_parser_and_with_flint():
    rng = random.Random(20261218)
    for _ in range(300):
        text, poly = _random_text(rng)
        fast = _expanded(text, R.names, R.qq)
        assert fast is not None, text
        assert fast == poly == _Parser(text, R.names, R.qq, "t").parse(), text


def test_canonical_text_round_trips_through_the_fast_path():
    rng = random.Random(1)
    for _ in range(50):
        _, poly = _random_text(rng)
        text = R.to_string(poly)
        assert _expanded(text, R.names, R.qq) == poly


@pytest.mark.parametrize("text", [
    "(a0 + a1)**2", "a0*(a1 - 2)", "- -a0", "2**3*a0", "a0 a1", "a0 + a1/a2", "3*a0/2/5",
    "", "   ", "a0 +", "a0 + c", "a0/0", f"a0**{MAX_PARSED_EXPONENT + 1}", "a0**1234567",
])
def test_other_texts_go_to_the_parser(text):
    assert _expanded(text, R.names, R.qq) is None
    try:
        expected = _Parser(text, R.names, R.qq, "t").parse()
    except InputError as exc:
        with pytest.raises(InputError) as err:
            parse_polynomial(text, R.names, ctx=R.qq, source="t")
        assert err.value.location == exc.location
    else:
        assert parse_polynomial(text, R.names, ctx=R.qq) == expected


def test_errors_keep_line_and_column():
    with pytest.raises(InputError) as err:
        parse_polynomial("a0 + 2*a1\n - 3*c", R.names, source="cat.json")
    loc = err.value.location
    assert (loc.file, loc.line, loc.column) == ("cat.json", 2, 6)
    with pytest.raises(InputError) as err:
        parse_polynomial("a0 + a1/0", R.names, source="cat.json")
    assert err.value.location.column == 9  # at the divisor


def test_integer_context_refuses_denominators_like_the_parser():
    zz = R.zz
    assert parse_polynomial("3*a0**2 - a1", R.names, ctx=zz) == 3 * zz.gens()[0] ** 2 - zz.gens()[1]
    assert _expanded("a0/2", R.names, zz) is None
