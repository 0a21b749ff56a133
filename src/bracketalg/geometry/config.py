"""Geometric configurations under their historic module name: the model
(:mod:`bracketalg.geometry.model`) and its readers (:mod:`bracketalg.geometry.formats.geo`,
:mod:`bracketalg.geometry.formats.maple`), re-exported for callers that import them from here.

>>> cfg = parse_configuration("dimension 2\\npoint A B\\nprove parallel A B A B")
>>> cfg.goals[0].kind
'parallel'
"""

from __future__ import annotations

from bracketalg.geometry.formats.geo import (
    parse_configuration,
    parse_geo,
    parse_goal_line,
    read_configuration,
)
from bracketalg.geometry.model import (
    CONSTRAINT_KINDS,
    GOAL_KINDS,
    OBJECT_KINDS,
    SIGN_GOAL_SHAPES,
    Configuration,
    Constraint,
    GeoObject,
    Goal,
    check_arguments,
    validate,
)

__all__ = [
    "CONSTRAINT_KINDS",
    "GOAL_KINDS",
    "OBJECT_KINDS",
    "SIGN_GOAL_SHAPES",
    "Configuration",
    "Constraint",
    "GeoObject",
    "Goal",
    "check_arguments",
    "parse_configuration",
    "parse_geo",
    "parse_goal_line",
    "read_configuration",
    "validate",
]
