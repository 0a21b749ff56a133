"""Truncated homogeneous Gröbner bases against sympy, python-flint and Hilbert functions."""

from __future__ import annotations

import itertools
import random
from math import comb

import flint
import pytest
import sympy

from bracketalg.algebra.groebner import GB_PRIME, TruncatedGroebner, groebner_basis
from bracketalg.errors import InputError

NAMES = ("x0", "x1", "x2", "x3")
QQ = flint.fmpq_mpoly_ctx.get(NAMES, "degrevlex")
ZZ = flint.fmpz_mpoly_ctx.get(NAMES, "degrevlex")
SYMS = sympy.symbols(NAMES)


def random_form(rng: random.Random, degree: int, nterms: int, ctx=QQ, nvars: int = 4):
    monos = [e for e in itertools.product(range(degree + 1), repeat=nvars) if sum(e) == degree]
    return ctx.from_dict({rng.choice(monos): rng.randint(-5, 5) for _ in range(nterms)})


def random_ideal(seed: int):
    rng = random.Random(seed)
    return [random_form(rng, 2, 4), random_form(rng, 2, 4), random_form(rng, 3, 3)]


def as_sympy(f):
    return sympy.sympify(str(f).replace("^", "**"))


def sympy_truncated(polys, max_degree: int) -> set:
    """sympy's reduced Gröbner basis (grevlex, x0 > x1 > ...): elements of degree ≤ D, monic."""
    out = set()
    for g in sympy.groebner([as_sympy(f) for f in polys], *SYMS, order="grevlex").exprs:
        poly = sympy.Poly(g, *SYMS)
        if poly.total_degree() <= max_degree:
            lc = poly.LC(order="grevlex")
            out.add(frozenset((m, sympy.Rational(c) / lc) for m, c in poly.terms()))
    return out


def ours_qq(gb: TruncatedGroebner) -> set:
    return {
        frozenset((e, sympy.Rational(int(c.p), int(c.q))) for e, c in gb.terms(i))
        for i in range(len(gb.elements))
    }


def to_mod_p(basis: set, p: int = GB_PRIME) -> set:
    return {frozenset((e, int(c.p) * pow(int(c.q), -1, p) % p) for e, c in g) for g in basis}


@pytest.mark.parametrize("seed", range(5))
def test_reduced_basis_matches_sympy_over_qq_and_mod_p(seed):
    polys, D = random_ideal(seed), 7
    expected = sympy_truncated(polys, D)
    assert ours_qq(groebner_basis(polys, D, field="qq")) == expected
    gb = groebner_basis(polys, D)
    ours = {frozenset(gb.terms(i)) for i in range(len(gb.elements))}
    assert ours == to_mod_p(expected)


@pytest.mark.parametrize("seed", range(3))
def test_matches_flint_buchberger_naive(seed):
    polys = random_ideal(100 + seed)
    vec = flint.fmpz_mpoly_vec(
        [ZZ.from_dict({e: int(c) for e, c in f.to_dict().items()}) for f in polys], ZZ
    )
    reference = set()
    for g in vec.buchberger_naive().autoreduction():
        if g.total_degree() <= 8:
            lc = flint.fmpq(g.leading_coefficient())
            reference.add(
                frozenset(
                    (e, sympy.Rational(int((flint.fmpq(c) / lc).p), int((flint.fmpq(c) / lc).q)))
                    for e, c in g.to_dict().items()
                )
            )
    assert ours_qq(groebner_basis(polys, 8, field="qq")) == reference


def test_membership_and_normal_forms_against_sympy():
    rng = random.Random(7)
    polys = random_ideal(3)
    gb = groebner_basis(polys, 6, field="qq")
    sym_gb = sympy.groebner([as_sympy(f) for f in polys], *SYMS, order="grevlex")
    for _ in range(4):
        # an element of the ideal by construction: Σ h_i f_i with random homogeneous h_i
        combo = sum(
            (random_form(rng, 5 - f.total_degree(), 3) * f for f in polys), QQ.from_dict({})
        )
        assert gb.contains(combo)
        f = random_form(rng, 5, 6)
        _, remainder = sym_gb.reduce(as_sympy(f))
        assert sympy.expand(as_sympy(gb.normal_form(f, NAMES)) - remainder) == 0
        assert gb.contains(f) == (remainder == 0)


def test_insert_reports_redundancy_in_order():
    x0, x1, x2, x3 = QQ.gens()
    gb = TruncatedGroebner(4, 6, field="qq")
    assert gb.insert([x0 * x1 - x2**2, x0**2 - x1 * x3]) == [True, True]
    f = (x0 + x3) * (x0 * x1 - x2**2) - x2 * (x0**2 - x1 * x3)
    assert gb.insert([f, x3**3, x3**3 + f, x1**3]) == [False, True, False, True]
    with pytest.raises(InputError):
        gb.insert([x0**2])  # below the completed degree


def test_complete_intersection_hilbert_function():
    # three generic quadrics in 4 variables: Hilbert series (1 - t^2)^3 / (1 - t)^4
    rng = random.Random(11)
    polys = [random_form(rng, 2, 10, ZZ) for _ in range(3)]
    gb = groebner_basis(polys, 6)
    expected = [sum(comb(3, i) for i in range(min(d, 3) + 1)) for d in range(7)]
    assert [gb.hilbert_function(d) for d in range(7)] == expected


def test_wide_packing_uses_python_integers():
    # 12 variables, degree bound 40: beyond 63 bits; the object-array path must agree with sympy
    names = tuple(f"y{i}" for i in range(12))
    ctx = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    y = ctx.gens()
    polys = [y[0] * y[1] - y[11] ** 2, y[0] ** 2 - y[5] * y[11], y[1] ** 2 - y[0] * y[5]]
    gb = groebner_basis(polys, 40, field="qq")
    assert gb.packing.dtype is object
    syms = sympy.symbols(names)
    expected = set()
    for g in sympy.groebner([as_sympy(f) for f in polys], *syms, order="grevlex").exprs:
        poly = sympy.Poly(g, *syms)
        lc = poly.LC(order="grevlex")
        expected.add(frozenset((m, sympy.Rational(c) / lc) for m, c in poly.terms()))
    assert ours_qq(gb) == expected


def test_rejects_inhomogeneous_input():
    x0, x1, _, _ = QQ.gens()
    with pytest.raises(InputError, match="homogeneous"):
        groebner_basis([x0**2 - x1], 4)
