"""Waring-point evaluation against the polynomial umbral evaluator (an independent
implementation: symbol-variable polynomials contracted by derivatives) at the coefficients of
the same forms."""

from __future__ import annotations

import random

import pytest

from bracketalg.errors import InputError
from bracketalg.invariants.forms import Form, FormSystem
from bracketalg.invariants.groups import XI, Bracket
from bracketalg.invariants.tableaux import random_candidates
from bracketalg.invariants.umbral import LetterLayout, UmbralEvaluator
from bracketalg.invariants.waring import (
    generic_rank,
    random_waring_points,
    waring_primes,
    waring_value,
    waring_value_mod,
)


@pytest.mark.parametrize("kind,n,d", [("binary", 5, 8), ("binary", 6, 6), ("ternary", 3, 6),
                                      ("ternary", 4, 6), ("quaternary", 2, 4)])
def test_waring_values_match_the_umbral_evaluator(kind, n, d):
    system = FormSystem.of(kind, [n])
    form = system.forms[0]
    rng = random.Random(n * 100 + d)
    q = waring_primes(3)[2]
    cands = list(random_candidates(system, "projective", (d,), rng, 4))
    assert cands
    for cand in cands:
        ev = UmbralEvaluator(LetterLayout.for_degrees(system, cand.degrees))
        mod_pts = random_waring_points(form, 3, rng, q // 2)
        got = waring_value_mod(cand.monomial, d, form, mod_pts, q)
        want = ev.evaluate_modular(cand.monomial, [pt.coefficients(form, q) for pt in mod_pts], q)
        assert got == want
        (pt,) = random_waring_points(form, 1, rng, 3)
        assert waring_value(cand.monomial, d, form, pt) == ev.evaluate_integer(
            cand.monomial, [pt.coefficients(form)])[0]


def test_generic_ranks_and_refusals():
    assert [generic_rank(Form(2, n)) for n in (3, 4, 5, 7, 8)] == [2, 3, 3, 4, 5]
    assert generic_rank(Form(3, 3)) == 4 and generic_rank(Form(4, 4)) == 10
    pt = random_waring_points(Form(3, 2), 1, random.Random(0), 3)
    with pytest.raises(InputError):
        waring_value_mod((Bracket("det", (0, 1, XI)),), 2, Form(3, 2), pt, waring_primes(1)[0])
    with pytest.raises(InputError):
        waring_value_mod((Bracket("det", (0, 1, 2)),), 3, Form(3, 1), pt, 2**31 - 1)
