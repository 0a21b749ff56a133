"""The Weyl-character dimensions against independent oracles: the Cayley–Sylvester table of
the reference file (binary forms), a partition count written here, and the kernel method's
dimensions (ternary and quaternary forms, joint forms)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from bracketalg.invariants.dimensions import invariant_dimension, weight_multiplicities
from bracketalg.invariants.forms import Form, FormSystem
from bracketalg.invariants.lie import kernel_dimensions
from tests.invariants.test_generate import cayley_sylvester

REFERENCE = Path(__file__).resolve().parents[2] / ".." / "shared" / "reference" / (
    "invariant_generators.md")


def reference_dimension_table() -> dict[int, list[int]]:
    """Rows n -> dimensions in degrees 1..20 from the reference file's table."""
    text = REFERENCE.read_text()
    block = text.split("```")[1]
    rows = {}
    for line in block.strip().splitlines()[1:]:
        nums = [int(x) for x in re.findall(r"-?\d+", line)]
        rows[nums[0]] = nums[1:]
    return rows


@pytest.mark.skipif(not REFERENCE.exists(), reason="../shared/reference is not present")
def test_binary_dimensions_match_the_reference_table():
    table = reference_dimension_table()
    assert set(table) >= {5, 6, 7, 8}
    for n, dims in table.items():
        system = FormSystem.of("binary", [n])
        assert [invariant_dimension(system, d) for d in range(1, len(dims) + 1)] == dims, n


@pytest.mark.parametrize("n", [3, 5, 7, 8])
def test_binary_dimensions_match_a_partition_count(n):
    system = FormSystem.of("binary", [n])
    for d in range(1, 25):
        assert invariant_dimension(system, d) == cayley_sylvester(n, d), (n, d)


@pytest.mark.parametrize("kind,degrees,top", [
    ("ternary", [3], 12), ("ternary", [4], 9), ("ternary", [2, 1], 6), ("quaternary", [2], 8),
    ("ternary", [5], 6),
])
def test_dimensions_match_the_kernel_method(kind, degrees, top):
    system = FormSystem.of(kind, degrees)
    kernel = kernel_dimensions(system, "projective", top)
    assert {d: invariant_dimension(system, d) for d in range(1, top + 1)} == kernel


def test_weight_multiplicities_count_every_monomial():
    form = Form(3, 4)
    counts = weight_multiplicities(form, 5)
    assert counts.sum() == FormSystem((form,)).monomial_count(5)
    # the torus weights are symmetric under x <-> y
    assert (counts == counts.T).all()
