"""Goals as polynomials in the objects' coordinates (a goal holds iff all of them vanish).

The formulas are generic in the coordinate ring (numbers mod p, rationals, symbolic
polynomials), like the constraint equations of :mod:`bracketalg.geometry.dof`, which they
reuse for goals on named objects (``on P l``, ``parallel l m``, ``midpoint``, ...).  Points
given by pairs stand for lines: ``parallel A B C D`` is AB // CD.  Bracket goals use
:mod:`bracketalg.geometry.brackets` on homogeneous coordinates ``(x, y[, z], 1)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from bracketalg.errors import InputError
from bracketalg.geometry.brackets import determinant, parse_bracket_expression
from bracketalg.geometry.config import Configuration, Goal, check_arguments, parse_goal_line
from bracketalg.geometry.dof import constraint_equations


def parse_goal(text: str, config: Configuration, source: str = "<command line>") -> Goal:
    """Read one goal in ``.geo`` syntax (``collinear A B C``, ``bracket |A B C| ...``) against
    the objects of ``config``; errors are located in ``text`` (line 1)."""
    return parse_goal_line(text, config, source)


def _homogeneous(v: Sequence) -> list:
    return list(v) + [1]


def _sub(a: Sequence, b: Sequence) -> list:
    return [x - y for x, y in zip(a, b, strict=False)]


def _cross3(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _parallel_vectors(u, v, dim):
    return [u[0] * v[1] - u[1] * v[0]] if dim == 2 else _cross3(u, v)


def goal_polynomials(
    config: Configuration, goal: Goal, coords: Mapping[str, Sequence], i_unit: Any = None
) -> list:
    """The polynomials of ``goal`` at the coordinates ``coords`` (name -> coordinate tuple)."""
    check_arguments(goal.kind, goal.args, config.kinds, config.dimension, goal.location, goal=True)
    dim, k, args = config.dimension, goal.kind, goal.args
    pts = [coords[a] for a in args]
    kinds = [config.kind_of(a) for a in args]
    if k == "bracket":
        expr = parse_bracket_expression(goal.text, goal.location)
        homog = {n: _homogeneous(coords[n]) for n in expr.points}
        for n in expr.points:
            if config.kinds.get(n) != "point":
                raise InputError(f"{n} in the bracket expression is not a point", goal.location)
        return [expr.evaluate(homog, dim, i_unit)]
    if k == "collinear":
        a, b = pts[0], pts[1]
        out = []
        for x in pts[2:]:
            if dim == 2:
                out.append(determinant([_homogeneous(a), _homogeneous(b), _homogeneous(x)]))
            else:
                out.extend(_cross3(_sub(b, a), _sub(x, a)))
        return out
    if k == "coplanar":
        a, b, c = (_homogeneous(p) for p in pts[:3])
        return [determinant([a, b, c, _homogeneous(x)]) for x in pts[3:]]
    if k == "concyclic":
        rows = [[x[0] * x[0] + x[1] * x[1], x[0], x[1], 1] for x in pts]
        return [determinant(rows[:3] + [r]) for r in rows[3:]]
    if k == "concurrent":
        if len(args) == 6:
            lines = [_cross3(_homogeneous(pts[i]), _homogeneous(pts[i + 1])) for i in (0, 2, 4)]
        else:
            lines = [[p[0], p[1], 1] for p in pts]
        return [determinant(lines)]
    if k in ("parallel", "perpendicular") and len(args) == 4:
        u, v = _sub(pts[1], pts[0]), _sub(pts[3], pts[2])
        if k == "parallel":
            return _parallel_vectors(u, v, dim)
        return [sum((x * y for x, y in zip(u, v, strict=False)), 0 * u[0])]
    if k in (
        "collinear",
        "parallel",
        "perpendicular",
        "on",
        "midpoint",
        "center",
        "equal_distance",
    ):
        return constraint_equations(k, kinds, pts, dim)
    raise InputError(f"goal {k} is not supported", goal.location)
