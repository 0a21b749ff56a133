"""The algebra core: polynomial text round trips, the parser's errors, linear algebra,
standard tableaux against a brute-force enumeration."""

from __future__ import annotations

import random
from itertools import combinations

import flint
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bracketalg.algebra.linalg import (
    IncrementalEchelon,
    nullspace_exact,
    nullspace_mod_p,
    rank_exact,
    rank_mod_p,
    saturated_kernel_basis,
)
from bracketalg.algebra.polynomials import PolynomialRing, parse_polynomial
from bracketalg.algebra.tableaux import count_standard_tableaux, standard_tableaux
from bracketalg.errors import InputError

R = PolynomialRing(("a0", "a1", "a2"))


@settings(max_examples=40, deadline=None)
@given(
    st.dictionaries(
        st.tuples(*[st.integers(0, 3)] * 3),
        st.fractions(max_denominator=7).filter(lambda x: x != 0),
        max_size=8,
    )
)
def test_text_round_trip(terms):
    poly = R.qq.from_dict({e: flint.fmpq(c.numerator, c.denominator) for e, c in terms.items()})
    assert R.parse(R.to_string(poly)) == poly


def test_parser_precedence_and_powers():
    a0, a1, a2 = R.gens()
    assert R.parse("-a0**2*a1 + (a1 - 2)^2/4") == -(a0**2) * a1 + (a1 - 2) ** 2 / 4


@pytest.mark.parametrize(
    "text,column",
    [
        ("a0 + b", 6),
        ("a0 +* a1", 5),
        ("(a0 + a1", 9),
        ("a0 $ a1", 4),
        ("a0 / a1", 6),
        ("a0 ** a1", 7),
    ],
)
def test_parser_errors_are_located(text, column):
    with pytest.raises(InputError) as err:
        parse_polynomial(text, R.names, source="cat.json")
    assert err.value.location.file == "cat.json"
    assert err.value.location.column == column


def test_parser_never_evaluates_python():
    with pytest.raises(InputError):
        parse_polynomial("__import__('os')", R.names)


def test_rank_and_kernels():
    rng = random.Random(3)
    for _ in range(20):
        rows = [[rng.randint(-3, 3) for _ in range(6)] for _ in range(rng.randint(1, 5))]
        r = rank_exact(rows)
        assert rank_mod_p(rows) == r  # 62-bit prime: equal unless it divides a minor
        kernel = nullspace_exact(rows)
        assert len(kernel) == 6 - r
        for v in kernel:
            assert all(sum(a * b for a, b in zip(row, v)) == 0 for row in rows)
        assert len(nullspace_mod_p(rows)) == 6 - r


def test_saturated_kernel_is_the_integer_lattice():
    # kernel of [2, 4]: spanned over Z by (2, -1); the rational basis may be (−2, 1)
    basis = saturated_kernel_basis([[2, 4, 0]])
    assert len(basis) == 2
    lattice = flint.fmpz_mat(basis)
    # every integer kernel vector is an integer combination: the Smith form has unit factors
    snf = lattice.snf()
    assert all(abs(snf[i, i]) == 1 for i in range(2))


def test_incremental_echelon_agrees_with_rank():
    rng = random.Random(1)
    rows = [[rng.randint(0, 2) for _ in range(5)] for _ in range(9)]
    e = IncrementalEchelon(ncols=5, p=101)
    for r in rows:
        e.add(r)
    assert e.rank == rank_mod_p(rows, 101)


def brute_force_tableaux(content, k):
    w = sum(content) // k
    out = set()

    def rec(rows, rem):
        if len(rows) == w:
            if not any(rem):
                out.add(tuple(rows))
            return
        for r in combinations(range(len(content)), k):
            if rows and any(a < b for a, b in zip(r, rows[-1])):
                continue
            if all(rem[i] > 0 for i in r):
                for i in r:
                    rem[i] -= 1
                rec(rows + [r], rem)
                for i in r:
                    rem[i] += 1

    rec([], list(content))
    return out


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 4), st.lists(st.integers(0, 3), min_size=1, max_size=6))
def test_standard_tableaux_match_brute_force(k, content):
    if sum(content) % k:
        assert list(standard_tableaux(content, k)) == []
        return
    assert set(standard_tableaux(content, k)) == brute_force_tableaux(content, k)


def test_standard_tableaux_counts_are_hook_lengths():
    # all letters distinct: the number of standard Young tableaux of the w x k rectangle
    from math import factorial

    def hook(w, k):
        prod = 1
        for i in range(w):
            for j in range(k):
                prod *= (w - i - 1) + (k - j - 1) + 1
        return factorial(w * k) // prod

    for w, k in [(2, 3), (3, 3), (4, 2), (2, 4)]:
        assert count_standard_tableaux([1] * (w * k), k) == hook(w, k)
