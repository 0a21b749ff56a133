"""``bracketalg order`` on configurations with coupled blocks, and ``--order`` / ``--prefer``."""

from __future__ import annotations

import json
from pathlib import Path

from bracketalg.cli import main
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.planner import plan

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE5 = EXAMPLES / "coupled" / "rectangle_example5.geo"


def test_order_prints_blocks_in_text_json_dot_and_png(capsys, tmp_path):
    dot, png = tmp_path / "g.dot", tmp_path / "g.png"
    assert main(["order", str(EXAMPLE5), "--dot", str(dot), "--png", str(png)]) == 0
    out = capsys.readouterr().out
    assert "block 0" in out and "dof 0" in out
    assert "free parameters: 5" in out
    text = dot.read_text()
    assert 'subgraph "cluster_block_0"' in text and "dof 0" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["order", str(EXAMPLE5), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (block,) = data["blocks"]
    assert {"C", "D"} <= set(block["objects"]) and block["dof"] == 0
    assert data["objects"]["C"]["block"] == 0 and data["objects"]["A"]["block"] is None
    # every constraint is used exactly once: by a single object or by the block
    used = [c for o in data["objects"].values() if o["block"] is None for c in o["constraints"]]
    assert len(used) + len(block["constraints"]) + len(data["redundant_constraints"]) == 11


def test_order_without_blocks_keeps_its_json(capsys):
    assert main(["order", str(EXAMPLES / "parallelogram.geo"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert "blocks" not in data and "block" not in data["objects"]["A"]


def test_order_and_prefer_options(capsys):
    path = EXAMPLES / "arcades_example1.mpl"
    assert main(["order", str(path), "--prefer", "H3", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = plan(read_configuration(path), prefer=["H3"])
    assert data["order"] == list(expected.order) and data["backtracks"] == expected.backtracks
    assert data["backtracks"] > 0  # the paper's Example 1: H3 first leads to a backtrack
    given = "A,B,D,line_A_B,line_A_D,line_C_D,line_B_C,C,M"
    assert main(["order", str(EXAMPLES / "parallelogram.geo"), "--order", given, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["order"] == given.split(",")
    assert main(["order", str(EXAMPLES / "parallelogram.geo"), "--order", "A,,B"]) == 2
    assert "separated by commas" in capsys.readouterr().err


def test_order_names_the_smallest_inconsistent_block(tmp_path, capsys):
    f = tmp_path / "bad.geo"
    f.write_text("dimension 2\npoint A B C D\nparallel A B C D\nparallel A D B C\n"
                 "equal_distance A C B D\nparallel A C B D\n")
    assert main(["order", str(f)]) == 3
    err = capsys.readouterr().err
    assert "the constraints of C, D" in err and "have no solution" in err


def test_order_exact_realizes_the_rhombus_in_qq_sqrt_d(capsys):
    """The rhombus has no rational realization at rational free values: its exact order
    adjoins a square root (it failed as "inconsistent" before)."""
    assert main(["order", "--exact", str(EXAMPLES / "coupled" / "rhombus.geo"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["field"].startswith("QQ[z]/(z^2 - ")
    (block,) = data["blocks"]
    assert block["dof"] == 0 and block["roots"] == 2
    assert any("z" in str(x) for x in data["realization"]["C"])


def test_an_imposed_order_that_leaves_a_coupled_set_places_it_as_a_block(capsys):
    """Example 5 along A, B, C, D: C cannot follow A and B alone, so C and D (with the lines
    through them) form a block after A and B, with the free parameters of the free plan."""
    assert main(["order", str(EXAMPLE5), "--order", "A,B,C,D", "--json"]) == 0
    captured = capsys.readouterr()
    assert "placed together as blocks" in captured.err
    data = json.loads(captured.out)
    (block,) = data["blocks"]
    assert {"C", "D"} <= set(block["objects"]) and not {"A", "B"} & set(block["objects"])
    order = data["order"]
    assert order.index("A") < order.index("B") < min(order.index("C"), order.index("D"))
    assert main(["order", str(EXAMPLE5), "--json"]) == 0
    free = json.loads(capsys.readouterr().out)["free_parameters"]
    assert data["free_parameters"] == free == 5
    # the order D, C, B, A: the block is A, B and the lines, after D and C
    assert main(["order", str(EXAMPLE5), "--order", "D,C,B,A", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    (block,) = data["blocks"]
    assert {"A", "B"} <= set(block["objects"]) and data["order"][:2] == ["D", "C"]
