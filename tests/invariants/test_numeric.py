"""Numeric evaluation of stored symbols at arbitrary forms, against two independent oracles:
the expanded polynomials of the committed tables (exact rational evaluation), and the
invariance ``I(f∘g) = det(g)^w I(f)`` under random integer group elements (exact
transformation of the coefficients)."""

from __future__ import annotations

import random
from pathlib import Path

import flint
import numpy as np
import pytest

from bracketalg.errors import InputError
from bracketalg.invariants.forms import Form, multinomial
from bracketalg.invariants.lie import random_group_element, transform_coefficients
from bracketalg.invariants.numeric import DecompositionError, waring_decomposition
from bracketalg.invariants.tables import read_generator_table

ROOT = Path(__file__).resolve().parents[2]


def table(name: str):
    return read_generator_table(ROOT / "catalogs" / f"{name}_projective_generators.json.gz")


def random_form(system, rng: random.Random) -> list[flint.fmpq]:
    return [flint.fmpq(rng.randint(-40, 40), rng.randint(1, 9))
            for _ in system.coefficient_names]


@pytest.mark.parametrize("name,gid", [("binary5", "G12_1"), ("binary5", "G18_1"),
                                      ("binary7", "G12_3"), ("ternary4", "G6_1")])
def test_symbol_values_are_scale_times_the_expanded_polynomial(name, gid):
    t = table(name)
    gen = next(g for g in t.generators if g.id == gid)
    system = t.system
    poly = system.ring.parse(gen.polynomial)
    rng = random.Random(sum(map(ord, name + gid)))
    for _ in range(2):
        f = random_form(system, rng)
        want = gen.scale * float(poly(*f))
        got = t.evaluate_numeric(gen, [float(x) for x in f])
        assert abs(got.imag) <= 1e-7 * abs(want)
        assert got.real == pytest.approx(want, rel=1e-7)


@pytest.mark.parametrize("name,gid", [
    ("binary7", "G30_1"), ("binary7", "G22_2"), ("ternary4", "G12_2"),
    ("ternary4", "G18_1")])
def test_unexpanded_symbols_are_numerically_invariant(name, gid):
    t = table(name)
    gen = next(g for g in t.generators if g.id == gid)
    system = t.system
    rng = random.Random(7)
    g, det = random_group_element("projective", system.nvars, rng, bound=2)
    f = random_form(system, rng)
    fg = transform_coefficients(system, f, g)
    before = t.evaluate_numeric(gen, [float(x) for x in f])
    after = t.evaluate_numeric(gen, [float(x) for x in fg])
    assert abs(before) > 0
    assert after == pytest.approx(float(det) ** gen.weight * before, rel=1e-6)
    # and a form that is not a transform: a different value (the check can fail)
    other = t.evaluate_numeric(gen, [float(x) for x in random_form(system, rng)])
    assert other != pytest.approx(before, rel=1e-3)


def test_decomposition_reproduces_the_form_and_refuses_bad_input():
    form = Form(3, 4)
    rng = np.random.default_rng(3)
    a = rng.standard_normal(15)
    v = waring_decomposition(form, a)
    assert v.shape == (6, 3)
    back = [multinomial(e) * sum(np.prod(vj ** np.array(e)) for vj in v) for e in form.exponents]
    assert np.allclose(back, a, atol=1e-9)
    with pytest.raises(InputError):
        waring_decomposition(form, [0.0] * 15)
    with pytest.raises(InputError):
        waring_decomposition(form, [1.0] * 14)
    with pytest.raises(DecompositionError):  # x^3 + y^3 is not one cube
        waring_decomposition(Form(2, 3), [1, 0, 0, 1], rank=1)
