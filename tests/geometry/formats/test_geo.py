"""The native .geo reader: located errors, goals, the shipped examples."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from bracketalg.errors import InputError
from bracketalg.geometry.formats.geo import parse_configuration, read_configuration

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


def test_goals_are_kept_with_raw_bracket_text():
    cfg = parse_configuration(
        "dimension 2\npoint A B C D E F\nprove collinear A B C\n"
        "prove bracket |A B C| |D E F| - |A B D| |C E F|   # note\n",
        source="t.geo",
    )
    g0, g1 = cfg.goals
    assert (g0.kind, g0.args) == ("collinear", ("A", "B", "C"))
    assert g1.kind == "bracket" and g1.text == "|A B C| |D E F| - |A B D| |C E F|"
    assert (g1.location.line, g1.location.column) == (4, 15)


@pytest.mark.parametrize(
    "text, line, column, message",
    [
        ("dimension 2\npoint A B\non A $\n", 3, 6, "unexpected character"),
        ("dimension 2\npoint A B\nline l\non A m\n", 4, 6, "undeclared name 'm'"),
        ("dimension 2\npoint A B C\nmidpoint A B\n", 3, 1, "midpoint expects three points"),
        ("dimension 2\npoint A B\ntangent A B\n", 3, 1, "unknown statement 'tangent'"),
        ("dimension 2\npoint A B\npoint A\n", 3, 7, "already declared"),
        ("dimension 2\npoint A B\nprove frobnicate A B\n", 3, 7, "unknown goal"),
        ("point A B\n", 1, 1, "missing 'dimension"),
        ("dimension 4\n", 1, 11, "expected 2 or 3"),
        ("dimension 2\npoint A\nline l\non l A\n", 4, 1, "a point on a line"),
    ],
)
def test_located_geo_errors(text, line, column, message):
    with pytest.raises(InputError, match=message) as info:
        parse_configuration(text, source="bad.geo")
    loc = info.value.location
    assert (loc.file, loc.line, loc.column) == ("bad.geo", line, column)


def test_every_shipped_example_reads():
    files = sorted(EXAMPLES.glob("*.geo")) + sorted(EXAMPLES.glob("*.mpl"))
    assert len(files) >= 10
    for f in files:
        read_configuration(f)


@pytest.mark.parametrize(
    "goal, message",
    [
        ("bracket |A B C| |C", "expected"),
        ("bracket |A B Z|", "undeclared name 'Z'"),
        ("bracket |A B l|", "l is a line, not a point"),
        ("bracket |A B C D|", "brackets of 4 points in a 2D"),
    ],
)
def test_bracket_goals_are_checked_when_read(goal, message):
    with pytest.raises(InputError, match=re.escape(message)) as info:
        parse_configuration(f"dimension 2\npoint A B C D\nline l\nprove {goal}\n", source="b.geo")
    assert info.value.location.file == "b.geo" and info.value.location.line == 4
