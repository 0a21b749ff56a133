"""``bracketalg order``: output, JSON keys, DOT/PNG files, exit status on infeasible input."""

from __future__ import annotations

import json
from pathlib import Path

from bracketalg.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_order_json_for_the_arcades_scene(capsys, tmp_path):
    dot = tmp_path / "g.dot"
    rc = main(
        [
            "order",
            str(EXAMPLES / "place_des_arcades.mpl"),
            "--json",
            "--dot",
            str(dot),
            "--seed",
            "4",
        ]
    )
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {
        "order",
        "objects",
        "free_parameters",
        "redundant_constraints",
        "backtracks",
        "realization",
        "seed",
    }
    assert data["free_parameters"] == 30 and data["seed"] == 4
    assert sum(o["dof"] for o in data["objects"].values()) == 30
    assert set(data["objects"]["l1"]) >= {"type", "dof", "depends_on", "constraints"}
    # the realization satisfies an incidence the file states: p1 on H1 (normal . x = offset)
    h1, p1 = data["realization"]["H1"], data["realization"]["p1"]
    p = int(data["field"][3:-1])
    assert (sum(a * b for a, b in zip(h1["normal"], p1, strict=False)) - h1["offset"]) % p == 0
    assert set(data["realization"]["l1"]) == {"point", "direction"}
    assert dot.read_text().startswith("digraph")


def test_order_exact_realization_is_rational(capsys):
    assert main(["order", str(EXAMPLES / "circle_diameter.geo"), "--json", "--exact"]) == 0
    data = json.loads(capsys.readouterr().out)
    from fractions import Fraction

    c = data["realization"]["c"]
    a, b = (
        (Fraction(x) for x in data["realization"]["A"]),
        (Fraction(x) for x in data["realization"]["B"]),
    )
    a, b = list(a), list(b)
    centre = [Fraction(x) for x in c["center"]]
    assert centre == [
        (x + y) / 2 for x, y in zip(a, b, strict=False)
    ]  # centred at the midpoint of AB
    assert Fraction(c["radius2"]) == sum((x - y) ** 2 for x, y in zip(a, centre, strict=False))
    assert data["redundant_constraints"] == ["on B c"]


def test_order_png(tmp_path):
    png = tmp_path / "g.png"
    assert main(["order", str(EXAMPLES / "arcades_example1.mpl"), "--png", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_order_infeasible_exit_status(tmp_path, capsys):
    f = tmp_path / "bad.geo"
    f.write_text("dimension 3\npoint P\nplane H K\nparallel H K\non P H\non P K\n")
    assert main(["order", str(f)]) == 3  # no realization: exit 3, not a refutation
    err = capsys.readouterr().err
    # the cause in three lines: the plane forced onto the other one through P
    assert len(err.strip().splitlines()) == 3
    assert "no constructive order: K cannot be built one at a time" in err
    assert "coincides with H" in err
    assert main(["order", "--verbose", str(f)]) == 3
    assert "no non-degenerate" in capsys.readouterr().err  # the searches' own trace


def test_order_located_input_error(tmp_path, capsys):
    f = tmp_path / "bad.geo"
    f.write_text("dimension 2\npoint A\non A l\n")
    assert main(["order", str(f)]) == 2
    assert f"{f}:3:6: undeclared name 'l'" in capsys.readouterr().err
