"""Generator tables: their degrees against the published tables (reference file, independent
of the code), their generators' invariance under random group elements (exact, on the
symbols) and, where expanded, by the Lie algebra; the file format."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.invariants.dimensions import invariant_dimension
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.lie import verify_invariant
from bracketalg.invariants.published import read_published_generators
from bracketalg.invariants.tables import (
    GeneratorTable,
    build_generator_table,
    read_generator_table,
    verify_generator_by_group_elements,
    write_generator_table,
)

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / ".." / "shared" / "reference" / "invariant_generators.md"
TABLES = sorted((ROOT / "catalogs").glob("*_generators.json.gz"))
needs_reference = pytest.mark.skipif(not REFERENCE.exists(),
                                     reason="../shared/reference is not present")


def published(kind: str, n: int, top: int) -> list[int]:
    return [d for d in read_published_generators(REFERENCE)[(kind, n)] if d <= top]


def check_polynomials(table: GeneratorTable) -> None:
    """Expanded generators: exact Lie-algebra invariance, and the stored scale relates the
    polynomial's values to the symbol's at the table's integer points."""
    system = table.system
    points = [[int(x) for x in pt] for pt in table.evaluation["points"]]
    for g in table.generators:
        if g.polynomial is None:
            continue
        poly = system.ring.parse(g.polynomial)
        assert len(poly) == g.terms
        assert verify_invariant(poly, system, "projective", g.weight).ok, g.id
        values = [int(v) for v in table.evaluation["values"][g.id]]
        assert values == [g.scale * int(poly(*pt)) for pt in points], g.id


@needs_reference
@pytest.mark.parametrize("kind,n,top", [("binary", 4, 8), ("binary", 5, 12), ("ternary", 3, 8),
                                        ("binary", 8, 6)])
def test_small_tables_match_the_published_degrees(kind, n, top):
    table = build_generator_table(FormSystem.of(kind, [n]), top)
    assert table.generator_degrees == published(kind, n, top)
    assert table.confirmed
    for d in range(1, top + 1):
        assert table.dimensions[d] == invariant_dimension(table.system, d)
        # the subalgebra and the new generators fill the space
        assert table.subalgebra_dimensions[d] + sum(
            g.degree == d for g in table.generators) == table.dimensions[d]
    for g in table.generators:
        assert verify_generator_by_group_elements(table, g, samples=2, seed=g.degree)
    check_polynomials(table)


def test_a_non_invariant_symbol_fails_the_group_check():
    """The check can fail: the same symbol claimed with the wrong weight does not transform
    by det^w."""
    table = build_generator_table(FormSystem.of("binary", [4]), 3)
    g = table.generators[0]  # [ab]^4, degree 2
    bad = type(g)(g.id, g.degree, g.weight + 1, g.symbol, g.monomial)  # wrong weight
    assert verify_generator_by_group_elements(table, g)
    assert not verify_generator_by_group_elements(table, bad)


def test_round_trip_and_errors(tmp_path):
    table = build_generator_table(FormSystem.of("binary", [6]), 6)
    path = write_generator_table(table, tmp_path / "t.json.gz")
    again = read_generator_table(path)
    assert again == table
    plain = write_generator_table(table, tmp_path / "t.json")
    assert read_generator_table(plain) == table
    (tmp_path / "bad.json.gz").write_bytes(b"not gzip")
    with pytest.raises(SchemaError):
        read_generator_table(tmp_path / "bad.json.gz")
    (tmp_path / "other.json").write_text(json.dumps({"schema": "x"}))
    with pytest.raises(SchemaError):
        read_generator_table(tmp_path / "other.json")
    data = json.loads(gzip.decompress(path.read_bytes()))
    del data["generators"][0]["degree"]
    (tmp_path / "broken.json").write_text(json.dumps(data))
    with pytest.raises(SchemaError):
        read_generator_table(tmp_path / "broken.json")
    with pytest.raises(SchemaError):
        read_generator_table(tmp_path / "missing.json")
    with pytest.raises(InputError):
        build_generator_table(FormSystem.of("binary", [2, 2]), 4)


@needs_reference
@pytest.mark.parametrize("path", TABLES, ids=[p.name.split(".")[0] for p in TABLES])
def test_committed_tables_match_the_published_degrees(path):
    table = read_generator_table(path)
    kind, n = table.form["kind"], table.form["degrees"][0]
    assert table.generator_degrees == published(kind, n, table.max_degree)
    assert table.confirmed
    assert table.dimensions == {d: invariant_dimension(table.system, d)
                                for d in range(1, table.max_degree + 1)}


@pytest.mark.parametrize("path", TABLES, ids=[p.name.split(".")[0] for p in TABLES])
def test_committed_tables_expanded_generators_are_invariants(path):
    check_polynomials(read_generator_table(path))


@pytest.mark.slow
@pytest.mark.parametrize("path", TABLES, ids=[p.name.split(".")[0] for p in TABLES])
def test_committed_tables_symbols_are_invariants(path):
    """Every generator's symbol transforms by det^w under a random group element, and its
    stored evaluation data are its exact values."""
    table = read_generator_table(path)
    points = table.waring_points()[:2]
    for g in table.generators:
        assert verify_generator_by_group_elements(table, g, samples=1, seed=g.degree), g.id
        stored = [int(v) for v in table.evaluation["values"][g.id][:2]]
        assert table.evaluate(g, points) == stored, g.id


def test_catalog_command_writes_a_table(tmp_path, capsys):
    from bracketalg.cli import main

    out = tmp_path / "quintic.json.gz"
    assert main(["catalog", "--form", "binary", "--degree", "5", "--max-degree", "8",
                 "--generators-only", "-q", "-o", str(out)]) == 0
    assert read_generator_table(out).generator_degrees == [4, 8]
    assert main(["catalog", "--form", "ternary", "--degree", "3", "--group", "affine",
                 "--max-degree", "4", "--generators-only"]) == 2
    assert "projective" in capsys.readouterr().err


def test_a_process_pool_gives_the_same_table_and_catalog():
    """Screening batches, exact values and expansions on two worker processes: the table and
    the catalog are the same as in the calling process (every part is a pure function of the
    seed; results are put back in order)."""
    from bracketalg.invariants.pipeline import build_catalog
    from bracketalg.parallel import make_executor

    system = FormSystem.of("binary", [5])
    serial = build_generator_table(system, 12).to_json_dict()
    serial_cat = build_catalog(system, "projective", 12)
    with make_executor("processes", 2) as pool:
        pooled = build_generator_table(system, 12, executor=pool).to_json_dict()
        pooled_cat = build_catalog(system, "projective", 12, executor=pool)
    serial.pop("provenance")
    pooled.pop("provenance")
    assert pooled == serial
    assert [(i.symbol, i.polynomial, i.generator) for i in pooled_cat.invariants] == [
        (i.symbol, i.polynomial, i.generator) for i in serial_cat.invariants]
