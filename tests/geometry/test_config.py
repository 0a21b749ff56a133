"""The configuration model and its two readers (.geo, the paper's Maple syntax)."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import pytest

from bracketalg.errors import InputError
from bracketalg.geometry.config import Configuration, parse_configuration, read_configuration

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_arcades_scene_counts():
    # the paper (section 5.1): 23 points, 17 lines, 8 planes; reference: 114 constraint instances
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    assert Counter(o.kind for o in cfg.objects) == {"point": 23, "line": 17, "plane": 8}
    assert len(cfg.constraints) == 114
    assert cfg.dimension == 3
    kinds = Counter(c.kind for c in cfg.constraints)
    # 11 line-plane + 49 point-plane + 37 point-line incidences, 9 parallel, 8 perpendicular
    assert kinds == {"on": 11 + 49 + 37, "parallel": 9, "perpendicular": 8}


def test_shared_copy_is_identical(shared_dir):
    for name in ("place_des_arcades.mpl", "arcades_example1.mpl"):
        assert (shared_dir / "examples" / name).read_text() == (EXAMPLES / name).read_text()


def test_geo_and_maple_agree():
    geo = """dimension 3
point p1 p2
line l
plane H
on p1 H
on p2 H
on p1 l
on l H
perpendicular l H
"""
    mpl = """seq(point(p.i),i=1..2), line(l), map(x->plane(x),[H]):
op(map(OnObject,[p1,p2],H)), OnObject(p1,l), OnObject(l,H), PerpendicularConstraint(l,H):"""
    a = parse_configuration(geo)
    b = parse_configuration(mpl, format="mpl")
    assert a.objects == b.objects and a.constraints == b.constraints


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


def test_build_from_python_validates_in_one_place():
    cfg = Configuration.build(
        2,
        [("A", "point"), ("B", "point"), ("l", "line")],
        [("on", "A", "l"), ("on", "B", "l")],
        [("parallel", "l", "l2")][:0],
    )
    assert cfg.kind_of("l") == "line"
    with pytest.raises(InputError, match="undeclared"):
        Configuration.build(2, [("A", "point")], [("on", "A", "m")])
    with pytest.raises(InputError, match="declared twice"):
        Configuration.build(2, [("A", "point"), ("A", "line")])
    with pytest.raises(InputError, match="needs dimension 3"):
        Configuration.build(2, [("H", "plane")])


def test_normalized_shares_lines_through_two_points():
    cfg = parse_configuration(
        "dimension 2\npoint B C D P\nline l\non B l\non C l\n"
        "collinear B C D\nperpendicular P D B C\n"
    )
    norm = cfg.normalized
    aux = [o.name for o in norm.objects if o.auxiliary]
    # B C D lie on l; the perpendicular's line BC is l too; only the line PD is new
    assert aux == ["line_P_D"]
    assert ("on", ("D", "l")) in [(c.kind, c.args) for c in norm.constraints]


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


@pytest.mark.parametrize(
    "text, line, column, message",
    [
        ("point(p1), plane(H):\nOnObject(p1 H):", 2, 13, "expected ',' or ')'"),
        ("point(p1):\nOnObject(p1, H):", 2, 1, "undeclared name 'H'"),
        ("point(p1), plane(H):\nTangent(p1, H):", 2, 1, "unknown function 'Tangent'"),
        ("point(p1), plane(H):\nOnObject(p1):", 2, 1, "OnObject expects two arguments"),
        ("seq(point(p.i),i=1..2), point(p2):", 1, 25, "already declared"),
        ("point(p1) plane(H):", 1, 11, "between statements"),
    ],
)
def test_located_maple_errors(text, line, column, message):
    with pytest.raises(InputError, match=re.escape(message)) as info:
        parse_configuration(text, source="bad.mpl", format="mpl")
    loc = info.value.location
    assert (loc.file, loc.line, loc.column) == ("bad.mpl", line, column)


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
