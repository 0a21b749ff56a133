"""Issue 16 through the CLI, invariants family (catalog, codegen): bounded work, readers of
any bytes, honest output."""

from __future__ import annotations

import json
import math
import time

from bracketalg.cli import main
from bracketalg.invariants.catalog import read_catalog
from bracketalg.invariants.forms import FormSystem
from tests._robust import CATALOGS, PNG, first_line, run_cli


def test_an_absurd_degree_is_refused_by_its_estimate_before_any_work():
    start = time.perf_counter()
    rc, out, err = run_cli("catalog", "--form", "binary", "--degree", "1000", "--max-degree",
                           "4", timeout=60)
    assert rc == 2 and out == ""
    # oracle: C(1001 + 4 - 1, 4) monomials of degree 4 in the 1001 coefficients
    n = math.comb(1001 + 3, 4)
    assert first_line(err) == (
        f"bracketalg catalog: error: degree 4 in 1,001 coefficients: up to {n:,} monomials "
        f"per invariant, beyond the limit of 10,000,000; to force it: --max-monomials {n}")
    assert time.perf_counter() - start < 30


def test_the_estimate_counts_what_enumeration_counts():
    from bracketalg.invariants.forms import exponent_vectors

    for kind, degrees, m in (("ternary", [2], 3), ("binary", [2, 3], 2), ("quaternary", [1], 4)):
        system = FormSystem.of(kind, degrees)
        coefficients = sum(len(exponent_vectors(system.nvars, d)) for d in degrees)
        assert system.coefficient_count == coefficients
        # monomials of degree m in the coefficients, enumerated as exponent vectors
        assert system.monomial_count(m) == len(exponent_vectors(coefficients, m))


def test_resume_with_a_smaller_max_degree_leaves_the_file_and_says_so(tmp_path, capsys):
    out = tmp_path / "c.json"
    out.write_bytes((CATALOGS / "ternary2_affine.json").read_bytes())
    before = out.read_bytes()
    argv = ["catalog", "--form", "ternary", "--degree", "2", "--group", "affine",
            "--max-degree", "3", "-o", str(out), "--resume"]
    assert main(argv) == 0
    assert out.read_bytes() == before
    assert "already holds degrees 1 to 8 (>= --max-degree 3): left unchanged" in \
        capsys.readouterr().err


def test_resume_and_codegen_on_bytes_that_are_not_a_catalog(tmp_path, capsys):
    png = tmp_path / "c.json"
    png.write_bytes(PNG)
    rc, _, err = run_cli("codegen", str(png))
    assert rc == 2 and first_line(err) == (
        f"bracketalg codegen: error: {png}:1:1: not UTF-8 text (byte 0x89); save the file as "
        "UTF-8")
    latin = tmp_path / "l.json"
    latin.write_bytes(b'{"schema": "bracketalg.catalog/1", "note": "caf\xe9"}')
    for argv in (["codegen", str(latin)],
                 ["catalog", "--form", "ternary", "--degree", "2", "--max-degree", "3", "-o",
                  str(latin), "--resume"]):
        assert main(argv) == 2
        assert f"{latin}:1:48: not UTF-8 text" in first_line(capsys.readouterr().err)
    holes = json.loads((CATALOGS / "ternary2_affine.json").read_text())
    holes["absolute"] = [42]
    bad = tmp_path / "holes.json"
    bad.write_text(json.dumps(holes))
    assert main(["codegen", str(bad)]) == 2
    assert "holes.json: absolute[0] is not an object" in capsys.readouterr().err


def test_markdown_says_which_polynomials_it_leaves_out(tmp_path, capsys):
    cat = read_catalog(CATALOGS / "ternary4_affine.json")
    big = [inv.id for inv in cat.invariants if inv.terms > 40]
    assert "I4_2" in big  # the Quick start's I4_2, used by A1
    out = tmp_path / "c.md"
    assert main(["catalog", "--form", "ternary", "--degree", "4", "--group", "affine",
                 "--max-degree", "4", "--format", "markdown", "-o", str(out), "-q"]) == 0
    text = out.read_text()
    assert "I4_2 (66 terms)" in text and "JSON rendering" in text
    assert "**I4_2** =" not in text
    assert "leaves out the polynomials of I4_2" in capsys.readouterr().err


def test_joint_invariants_keep_each_forms_letters(capsys):
    assert main(["catalog", "--form", "binary", "--degree", "2", "--degree", "2",
                 "--max-degree", "2", "-q"]) == 0
    data = json.loads(capsys.readouterr().out)
    by_id = {inv["id"]: inv for inv in data["invariants"]}
    for inv in by_id.values():
        letters = {c for c in inv["symbol"] if c.isalpha()}
        names = set(inv["polynomial"].replace("*", " ").replace("-", " ").split())
        forms = {n[0] for n in names if n[0].isalpha()}
        # oracle: letters a.. belong to the first form (coefficients a*), p.. to the second
        assert (forms == {"a"}) == (letters <= set("abcdefghijklmno"))
        assert (forms == {"b"}) == (letters <= set("pqrstuvw"))
    assert by_id["I2_3"]["symbol"] == "[pq]^2"


def test_catalog_progress_has_no_carriage_returns(capsys):
    assert main(["catalog", "--form", "ternary", "--degree", "2", "--max-degree", "4"]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and "degree 3: dimension 1" in err
    assert err.splitlines()[-1].startswith("catalog: 4/4 degrees")


def test_a_refused_write_is_a_one_line_error(tmp_path, capsys, monkeypatch):
    import bracketalg.cli.codegen as codegen

    def refuse(plan, output, backend, **options):
        raise PermissionError(13, "Permission denied", str(output))

    monkeypatch.setattr(codegen, "write_plan", refuse)
    out = tmp_path / "x.py"
    assert main(["codegen", str(CATALOGS / "binary2_projective.json"), "-o", str(out)]) == 2
    assert first_line(capsys.readouterr().err) == (
        f"bracketalg codegen: error: {out}: Permission denied")


def test_resume_refuses_a_catalog_of_another_form_before_anything(tmp_path, capsys):
    out = tmp_path / "c.json"
    data = json.loads((CATALOGS / "ternary2_affine.json").read_text())
    out.write_text(json.dumps(data))
    argv = ["catalog", "--form", "ternary", "--degree", "3", "--group", "affine",
            "--max-degree", "2", "-o", str(out), "--resume"]
    assert main(argv) == 2  # not "left unchanged": the file is another form's catalog
    assert "another form or group" in capsys.readouterr().err
    data["coefficients"] = {"q" + k[1:]: v for k, v in data["coefficients"].items()}
    for inv in data["invariants"]:
        inv["polynomial"] = inv["polynomial"].replace("a", "q")
    out.write_text(json.dumps(data))
    assert main(["catalog", "--form", "ternary", "--degree", "2", "--group", "affine",
                 "--max-degree", "9", "-o", str(out), "--resume"]) == 2
    assert "names its coefficients differently" in capsys.readouterr().err
