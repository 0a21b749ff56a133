"""Absolute features: invariance under random affine maps and scalings, the catalog's absolute
invariants as products of the features, agreement of the generated backends."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.evaluators.fitting import ImplicitPolynomial, monomial_exponents
from bracketalg.evaluators.recognize import (
    InvariantFeatures,
    random_affine,
)
from bracketalg.evaluators.recognize.index import _as_catalog

SEED = 20261214


@pytest.mark.parametrize("name", ["ternary4_affine.json", "ternary3_affine.json"])
def test_features_are_absolute_invariants(name):
    """Features of λ·(f∘g⁻¹) equal those of f for random affine g and scalars λ > 0."""
    feats = InvariantFeatures(_as_catalog(name))
    rng = np.random.default_rng(SEED)
    exps = monomial_exponents(2, feats.degree)
    f = ImplicitPolynomial(2, feats.degree, rng.normal(size=len(exps)))
    base = feats(feats.coefficients([f]))[0]
    A, t = random_affine(8, rng)
    images = [f.transformed(A[i], t[i]) * float(rng.uniform(0.1, 10)) for i in range(8)]
    moved = feats(feats.coefficients(images))
    # float evaluation of high-degree invariants: agreement to ~1e-8 relative
    assert np.allclose(moved, base[None], rtol=1e-7, atol=1e-9 * np.abs(base).max())
    # and they are not trivially constant: another polynomial gives other values
    g = ImplicitPolynomial(2, feats.degree, rng.normal(size=len(exps)))
    assert not np.allclose(feats(feats.coefficients([g]))[0], base, rtol=1e-3)


@pytest.mark.parametrize("name", ["ternary4_affine.json", "ternary3_affine.json"])
def test_catalog_absolute_invariants_are_products_of_the_features(name):
    """log|A| = Σ_j e_j log|I_j| for each catalog absolute invariant A = Π I_j^e_j; since
    e ⊥ (degrees, weights), this equals Σ_j e_j log|r_j| / γ for the features r."""
    cat = _as_catalog(name)
    feats = InvariantFeatures(cat, gamma=0.5)
    rng = np.random.default_rng(SEED)
    C = rng.normal(size=(6, len(cat.coefficients)))
    ids = feats.evaluator.INVARIANTS
    E = np.array([[a.factors.get(k, 0) for k in ids] for a in cat.absolute], dtype=float)
    assert len(E), "the catalog lists absolute invariants"
    catalog_values = feats.evaluator.absolute(C)
    ours = np.log(np.abs(feats(C))) @ E.T / feats.gamma
    assert np.allclose(np.log(np.abs(catalog_values)), ours, rtol=1e-8, atol=1e-8)


def test_generated_backends_agree():
    """The C (or auto) and numpy evaluators give the same features."""
    cat = _as_catalog("ternary4_affine.json")
    rng = np.random.default_rng(SEED)
    C = rng.normal(size=(5, len(cat.coefficients)))
    a = InvariantFeatures(cat, backend="numpy")(C)
    b = InvariantFeatures(cat, backend="auto")(C)
    assert np.allclose(a, b, rtol=1e-9, atol=0)
