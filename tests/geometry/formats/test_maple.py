"""The paper's Maple syntax: the arcades scene, located errors, agreement with .geo."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

import pytest

from bracketalg.errors import InputError
from bracketalg.geometry.formats.geo import parse_configuration, read_configuration

EXAMPLES = Path(__file__).resolve().parents[3] / "examples"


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
