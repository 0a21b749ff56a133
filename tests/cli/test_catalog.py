"""``bracketalg catalog`` end to end: output, bad input, atomic writes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from bracketalg.cli import main


def run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "bracketalg", *args], capture_output=True, text=True
    )


def test_catalog_to_file(tmp_path):
    out = tmp_path / "c.json"
    assert (
        main(
            [
                "catalog",
                "--form",
                "binary",
                "--degree",
                "4",
                "--max-degree",
                "3",
                "-o",
                str(out),
                "-q",
            ]
        )
        == 0
    )
    data = json.loads(out.read_text())
    assert data["schema"] == "bracketalg.catalog/1"
    assert [i["symbol"] for i in data["invariants"]] == ["[ab]^4", "[ab]^2[ac]^2[bc]^2"]
    assert not list(tmp_path.glob(".*tmp"))  # no temporary file left behind


def test_non_integral_weight_gives_an_empty_catalog(capsys):
    assert main(["catalog", "--form", "ternary", "--degree", "2", "--max-degree", "2"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["invariants"] == []
    assert "no invariants exist" in captured.err


@pytest.mark.parametrize(
    "args,message",
    [
        (["--form", "quinary", "--degree", "2", "--max-degree", "2"], "invalid choice"),
        (["--form", "binary", "--degree", "0", "--max-degree", "2"], "at least 1"),
        (
            ["--form", "binary", "--degree", "3", "--group", "affine", "--max-degree", "2"],
            "ternary",
        ),
        (
            ["--form", "binary", "--degree", "3", "--max-degree", "4", "--pruner", "bogus"],
            "invalid choice",
        ),
    ],
)
def test_bad_input(args, message):
    proc = run_cli("catalog", *args)
    assert proc.returncode == 2
    assert message in proc.stderr


def test_too_many_tableaux_is_refused_with_a_way_out():
    proc = run_cli(
        "catalog",
        "--form",
        "binary",
        "--degree",
        "5",
        "--max-degree",
        "8",
        "--max-tableaux",
        "3",
        "-q",
    )
    assert proc.returncode == 2
    assert "--max-tableaux" in proc.stderr
