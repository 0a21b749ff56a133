"""Catalog files: schema validation, round trips, resume, absolute invariants."""

from __future__ import annotations

import json

import flint
import pytest

from bracketalg.errors import SchemaError
from bracketalg.invariants.catalog import read_catalog, render_catalog
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.pipeline import absolute_invariants, build_catalog


def test_json_round_trip(tmp_path):
    system = FormSystem.of("binary", [4])
    cat = build_catalog(system, "projective", 4, output=tmp_path / "q.json")
    back = read_catalog(tmp_path / "q.json")
    assert back.to_json_dict() == json.loads(render_catalog(cat))
    assert back.dimensions == {1: 0, 2: 1, 3: 1, 4: 1}
    for inv in back.invariants:
        assert back.polynomial(inv.id) == system.ring.qq.from_dict(
            cat.polynomials()[inv.id].to_dict()
        )
    assert back.digest() == cat.digest()


@pytest.mark.parametrize(
    "mutate,message",
    [
        (lambda d: d.update(schema="bracketalg.catalog/9"), "unknown catalog schema"),
        (lambda d: d["invariants"][0].update(polynomial="a0 + os.system"), "expected"),
        (lambda d: d["coefficients"].update({"not a name": [1, 2]}), "not an identifier"),
        (lambda d: d.pop("dimensions"), "missing field"),
        (lambda d: d.update(group="conformal"), "unknown group"),
    ],
)
def test_corrupt_catalogs_are_rejected(tmp_path, mutate, message):
    cat = build_catalog(FormSystem.of("binary", [2]), "projective", 2)
    data = cat.to_json_dict()
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(Exception) as err:
        read_catalog(path)
    assert message in str(err.value)


def test_not_json_is_located(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"schema": ')
    with pytest.raises(SchemaError, match=r"broken.json:1:"):
        read_catalog(path)


def test_resume_extends_without_recomputing(tmp_path):
    system = FormSystem.of("binary", [6])
    out = tmp_path / "s.json"
    first = build_catalog(system, "projective", 4, output=out)
    resumed = build_catalog(system, "projective", 6, output=out, resume=read_catalog(out))
    full = build_catalog(system, "projective", 6)
    assert resumed.dimensions == full.dimensions
    assert [i.polynomial for i in resumed.invariants[: len(first.invariants)]] == [
        i.polynomial for i in first.invariants
    ]
    assert read_catalog(out).max_degree == 6


def test_absolute_invariant_of_the_binary_quartic_is_I3_over_J2():
    """I (degree 2) and J (degree 3): the only degree-0 ratio is I³/J² (thesis 3.3.2)."""
    absolute = absolute_invariants(["I", "J"], [2, 3], [4, 6], "projective")
    assert len(absolute) == 1
    assert absolute[0].factors in ({"I": 3, "J": -2}, {"I": -3, "J": 2})


def test_absolute_invariants_are_numerically_invariant():
    """A ratio of relative invariants of equal degree and weight is unchanged by the group."""
    import random

    from bracketalg.invariants.lie import random_group_element, transform_coefficients

    system = FormSystem.of("binary", [4])
    cat = build_catalog(system, "projective", 3)
    polys = cat.polynomials()
    I, J = polys["I2_1"], polys["I3_1"]
    rng = random.Random(2)
    values = [flint.fmpq(rng.randint(-9, 9)) for _ in system.coefficient_names]
    g, _ = random_group_element("projective", 2, rng)
    moved = transform_coefficients(system, values, g)
    ratio = lambda v: I(*v) ** 3 / J(*v) ** 2  # noqa: E731
    assert ratio(values) == ratio(moved)


def test_markdown_and_latex_render(tmp_path):
    cat = build_catalog(FormSystem.of("binary", [4]), "projective", 3)
    md = render_catalog(cat, "markdown")
    assert "[ab]^4" in md and "| I2_1 |" in md
    tex = render_catalog(cat, "latex")
    assert "\\begin{align*}" in tex and "a_{2}^{2}" in tex


def _without_seconds(catalog):
    data = json.loads(json.dumps(catalog.to_json_dict()))  # a copy: the provenance is shared
    data["provenance"].pop("seconds")
    return data


def test_catalog_on_workers_equals_the_serial_one(tmp_path, monkeypatch):
    """With 2 workers the pruning and checkpoints run in a background thread and the kernel
    tableaux in another (started at once on degree 8, after degree 4 needed it): the catalog
    and its checkpoint file are the serial ones (by expansion: another algorithm)."""
    from concurrent.futures import ThreadPoolExecutor

    from bracketalg.invariants import generate, umbral

    system = FormSystem.of("binary", [5])
    serial = build_catalog(system, "projective", 8, output=tmp_path / "serial.json")
    monkeypatch.setattr(umbral, "DEFAULT_MAX_TERMS", 40)  # degrees 4 and 8 by the kernel
    generate.clear_kernel_cache()
    prefetched = []
    prepare = generate._prepare_kernel

    def recorded(system, group, degree, *args):
        prefetched.append(degree)
        return prepare(system, group, degree, *args)

    monkeypatch.setattr(generate, "_prepare_kernel", recorded)
    with ThreadPoolExecutor(2) as pool:
        pooled = build_catalog(system, "projective", 8, executor=pool,
                               output=tmp_path / "pooled.json")
    assert prefetched == [8]  # after degree 4 needed the kernel route (6 has no invariant)
    assert _without_seconds(pooled) == _without_seconds(serial)
    assert _without_seconds(read_catalog(tmp_path / "pooled.json")) == _without_seconds(serial)


def test_an_error_of_the_background_pruning_is_raised(monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    from bracketalg.errors import BracketalgError
    from bracketalg.invariants import pipeline

    def failing(spaces, *args, **kwargs):
        if spaces[-1].degree == 4:
            raise BracketalgError("degree 4: pruning failed")
        return real(spaces, *args, **kwargs)

    real = pipeline.run_pruner
    monkeypatch.setattr(pipeline, "run_pruner", failing)
    with ThreadPoolExecutor(2) as pool, pytest.raises(BracketalgError, match="degree 4"):
        build_catalog(FormSystem.of("binary", [4]), "projective", 6, executor=pool)
