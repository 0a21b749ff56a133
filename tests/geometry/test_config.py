"""The configuration model: building, validation, normalization."""

from __future__ import annotations

from pathlib import Path

import pytest

from bracketalg.errors import InputError
from bracketalg.geometry.config import Configuration, parse_configuration

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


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
