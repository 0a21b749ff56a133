"""``bracketalg codegen``: written modules evaluate textbook formulas; bad input writes nothing."""

from __future__ import annotations

import importlib.util
import json
import shutil

import numpy as np
import pytest

from bracketalg.cli import main

SEED = 7


def catalog_json(**changes):
    """Binary cubic: its discriminant b^2c^2 - 4ac^3 - 4b^3d - 27a^2d^2 + 18abcd (a = a3 ... d = a0)
    and the leading-coefficient square a3**2 (written from the textbook, raw coefficient names)."""
    data = {
        "schema": "bracketalg.catalog/1",
        "form": {"kind": "binary", "nvars": 2, "degrees": [3], "variables": ["x", "y"]},
        "group": "projective", "max_degree": 4,
        "coefficients": {"a0": [0, 3], "a1": [1, 2], "a2": [2, 1], "a3": [3, 0]},
        "dimensions": {"4": 1},
        "invariants": [
            {"id": "D", "degree": 4, "weight": 6, "symbol": "[ab]^2[ac][bd][cd]^2",
             "polynomial": "a2**2*a1**2 - 4*a3*a1**3 - 4*a2**3*a0 - 27*a3**2*a0**2 "
                           "+ 18*a3*a2*a1*a0", "terms": 5},
            {"id": "L", "degree": 2, "weight": 0, "symbol": None, "polynomial": "a3**2",
             "terms": 1},
        ],
        "absolute": [],
        "provenance": {"seed": SEED},
    }
    data.update(changes)
    return data


def textbook(X):
    d, c, b, a = X.T
    return b**2 * c**2 - 4 * a * c**3 - 4 * b**3 * d - 27 * a**2 * d**2 + 18 * a * b * c * d


def load(path):
    spec = importlib.util.spec_from_file_location("cli_generated", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_codegen_default_output_beside_catalog(tmp_path, capsys):
    cat = tmp_path / "cubic.json"
    cat.write_text(json.dumps(catalog_json()))
    assert main(["codegen", str(cat)]) == 0
    out = capsys.readouterr().out
    assert "wrote" in out and "flops per evaluation" in out
    module = load(tmp_path / "cubic_eval.py")
    X = np.random.default_rng(SEED).standard_normal((100, 4))
    np.testing.assert_allclose(module.evaluate(X)[:, 0], textbook(X), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(module.L(X), X[:, 3] ** 2, rtol=1e-15)
    assert "weight 6" in module.D.__doc__


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_codegen_c_backend_with_selection(tmp_path):
    cat = tmp_path / "cubic.json"
    cat.write_text(json.dumps(catalog_json()))
    out = tmp_path / "gen" / "cubic_c.py"
    out.parent.mkdir()  # an output's folder must exist (it is not created silently)
    assert main(["codegen", str(cat), "-o", str(out), "--backend", "c", "--ids", "D"]) == 0
    assert out.with_suffix(".c").exists()
    module = load(out)
    assert module.INVARIANTS == ("D",) and module.BACKEND == "c"
    X = np.random.default_rng(SEED + 1).standard_normal((21, 4))
    np.testing.assert_allclose(module.evaluate(X)[:, 0], textbook(X), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("changes, argv, message", [
    ({"schema": "bracketalg.catalog/0"}, [], "unknown catalog schema"),
    ({"coefficients": {"a-0": [0, 3]}}, [], "not an identifier"),
    ({}, ["--ids", ""], "expected comma-separated"),
    ({}, ["--ids", "D,,L"], "expected comma-separated"),
    ({}, ["--ids", "Q"], "unknown invariant ids"),
    ({}, ["--absolute"], "no absolute invariants"),
])
def test_codegen_bad_input_writes_nothing(tmp_path, capsys, changes, argv, message):
    cat = tmp_path / "bad.json"
    cat.write_text(json.dumps(catalog_json(**changes)))
    assert main(["codegen", str(cat), "-o", str(tmp_path / "x.py"), *argv]) == 2
    assert message in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["bad.json"]


def test_codegen_checked_by_default_and_unchecked_on_request(tmp_path):
    """A row near a double root of the cubic: the discriminant cancels ~10 digits.  The default
    module returns it within 1e-12 of the exact value (Fraction arithmetic on the textbook
    formula); ``--unchecked`` writes the raw kernel, whose error the exact value exposes."""
    from fractions import Fraction

    cat = tmp_path / "cubic.json"
    cat.write_text(json.dumps(catalog_json()))
    assert main(["codegen", str(cat), "-o", str(tmp_path / "safe.py")]) == 0
    assert main(["codegen", str(cat), "-o", str(tmp_path / "raw.py"), "--unchecked"]) == 0
    safe, raw = load(tmp_path / "safe.py"), load(tmp_path / "raw.py")
    assert safe.CHECKED and not raw.CHECKED
    e = 1e-5  # (t - 1)(t - 1 - e)(t + 2), coefficients a0 (constant) ... a3 (leading)
    r = [1.0, 1.0 + e, -2.0]
    row = [-r[0] * r[1] * r[2], r[0] * r[1] + r[0] * r[2] + r[1] * r[2], -sum(r), 1.0]
    row = [float(v) for v in row]
    d, c, b, a = (Fraction(v) for v in row)
    exact = float(b**2 * c**2 - 4 * a * c**3 - 4 * b**3 * d - 27 * a**2 * d**2 + 18 * a * b * c * d)
    X = np.array([row])
    assert abs(safe.evaluate(X)[0, 0] - exact) <= 1e-12 * abs(exact)
    assert abs(raw.evaluate(X)[0, 0] - exact) <= raw.error_bound(X)[0, 0]
    values, reason = safe.evaluate(X, refine=False)
    assert (np.isnan(values[0, 0]) and reason[0, 0] == safe.CANCELLATION) or (
        reason[0, 0] == safe.OK and abs(values[0, 0] - exact) <= 1e-12 * abs(exact))
