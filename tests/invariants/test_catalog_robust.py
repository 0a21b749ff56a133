"""The catalog reader (``read_catalog``: codegen input, ``catalog --resume``, recognition
indexes) survives any bytes, and refuses the schema holes of issue 16."""

from __future__ import annotations

import copy
import json

import pytest
from hypothesis import given

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.codegen import plan_catalog, render
from bracketalg.invariants.catalog import Catalog, read_catalog, render_catalog
from tests._robust import CATALOGS, READER_SETTINGS, any_bytes, check_reader

SMALL = (CATALOGS / "ternary2_affine.json").read_bytes()
BINARY = (CATALOGS / "binary3_projective.json").read_bytes()


@READER_SETTINGS
@given(data=any_bytes(SMALL, BINARY))
def test_read_catalog_gives_a_catalog_or_a_located_error(tmp_path, data):
    cat = check_reader(read_catalog, tmp_path / "c.json", data)
    if cat is None:
        return
    assert isinstance(cat, Catalog)
    for inv in cat.invariants:  # oracle: the stated term counts are the parsed ones
        assert len(cat.polynomial(inv.id)) == inv.terms
    for fmt in ("json", "markdown", "latex"):
        render_catalog(cat, fmt)
    try:  # codegen's input is this catalog: it plans it or refuses it with an InputError
        render(plan_catalog(cat))
    except InputError:
        pass


def _holes():
    base = json.loads(SMALL)
    inv0 = base["invariants"][0]
    cases = {
        "absolute is a list of non-objects": {"absolute": [42]},
        "provenance is a string": {"provenance": "x"},
        "negative max_degree": {"max_degree": -1},
        "max_degree is true": {"max_degree": True},
        "term count disagrees": {"invariants": [dict(inv0, terms=inv0["terms"] + 1)]},
        "degree above max_degree": {"invariants": [dict(inv0, degree=99)]},
        "symbol is a number": {"invariants": [dict(inv0, symbol=7)]},
        "generator is a string": {"invariants": [dict(inv0, generator="yes")]},
        "negative dimension": {"dimensions": {"1": -2}},
        "form degrees": {"form": dict(base["form"], degrees=[0])},
        "huge exponent": {"invariants": [dict(inv0, polynomial="a00**99999999999")]},
    }
    for name, change in cases.items():
        data = copy.deepcopy(base)
        data.update(change)
        yield pytest.param(data, id=name)


@pytest.mark.parametrize("data", list(_holes()))
def test_schema_holes_are_schema_errors(tmp_path, data):
    f = tmp_path / "c.json"
    f.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        read_catalog(f)
    assert "c.json" in str(info.value)


def test_the_shipped_catalog_itself_reads(tmp_path):
    f = tmp_path / "c.json"
    f.write_bytes(SMALL)
    assert read_catalog(f).max_degree == json.loads(SMALL)["max_degree"]


def test_deep_json_nesting_is_a_schema_error(tmp_path):
    f = tmp_path / "deep.json"
    f.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(SchemaError, match="deep.json"):
        read_catalog(f)
