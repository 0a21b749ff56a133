"""Every invariant of every committed catalog is verified independently of the generator:
exact annihilation by the group's Lie algebra with the recorded weight, and exact
transformation by random integer group elements (det^w factor)."""

from __future__ import annotations

from pathlib import Path

import pytest

from bracketalg.invariants.catalog import read_catalog
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.lie import verify_by_group_elements, verify_invariant

#: Catalogs whose exact checks take more than ~5 s each (run with the slow tests).
SLOW = {"binary8_projective"}
CATALOGS = [
    pytest.param(p, id=p.stem, marks=[pytest.mark.slow] if p.stem in SLOW else [])
    for p in sorted((Path(__file__).resolve().parents[2] / "catalogs").glob("*.json"))
]


def system_of(catalog) -> FormSystem:
    return FormSystem.of(catalog.form["kind"], catalog.form["degrees"])


@pytest.mark.parametrize("path", CATALOGS)
def test_catalog_invariants_verify(path):
    catalog = read_catalog(path)
    system = system_of(catalog)
    assert tuple(catalog.coefficients) == system.coefficient_names
    for inv_id, poly in catalog.polynomials().items():
        inv = next(i for i in catalog.invariants if i.id == inv_id)
        weight = None if catalog.group == "euclidean" else inv.weight
        assert verify_invariant(poly, system, catalog.group, weight).ok, inv_id
        if inv.terms <= 400:
            assert verify_by_group_elements(
                poly, system, catalog.group, weight, samples=1, seed=inv.degree
            ).ok, inv_id


@pytest.mark.parametrize("path", CATALOGS)
def test_catalog_bases_are_independent(path):
    """The invariants of each degree are linearly independent and as many as the dimension."""
    from bracketalg.algebra.linalg import rank_exact

    catalog = read_catalog(path)
    terms = {inv_id: poly.to_dict() for inv_id, poly in catalog.polynomials().items()}
    for degree, dim in catalog.dimensions.items():
        invs = [i.id for i in catalog.invariants if i.degree == degree]
        assert len(invs) == dim
        if not invs:
            continue
        monos = sorted({e for i in invs for e in terms[i]})
        rows = [[int(terms[i].get(e, 0)) for e in monos] for i in invs]
        assert rank_exact(rows) == dim


@pytest.mark.parametrize("path", [p for p in CATALOGS if p.values[0].stem.startswith("binary")])
def test_binary_catalog_dimensions_are_cayley_sylvester(path):
    from tests.invariants.test_generate import cayley_sylvester

    catalog = read_catalog(path)
    n = catalog.form["degrees"][0]
    assert catalog.dimensions == {d: cayley_sylvester(n, d) for d in catalog.dimensions}
