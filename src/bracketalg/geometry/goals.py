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
from bracketalg.geometry.dof import constraint_equations
from bracketalg.geometry.formats.geo import parse_goal_line
from bracketalg.geometry.model import Configuration, Goal, check_arguments

__all__ = [
    "GENERIC_GOAL_KINDS",
    "SIGN_GOAL_KINDS",
    "goal_polynomials",
    "is_inequality_goal",
    "negated_goal",
    "orientation_ratios",
    "parse_goal",
    "sign_goals",
    "sign_polynomial",
]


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


# ----------------------------------------------------------------------------- inequalities

#: Sign goals ``P > 0`` (``P >= 0`` when not strict) on points: kind -> (points, strict).
#: ``same_orientation a b c d e f``: ``[abc] [def] > 0`` (the turns a b c and d e f have one
#: sense); ``same_arc b a c y x z``: ``(a - b).(c - b) (x - y).(z - y) > 0`` (b sees a c under
#: an acute angle iff y sees x z so: the same kind of arc, or of position on a line);
#: ``opposite_arc``: its negation, ``<= 0``; ``obtuse a b c``: ``(a - b).(c - b) < 0``;
#: ``nonnegative``: the bracket expression ``text`` (without ``I``, ``J``) is ``>= 0``.
SIGN_GOAL_KINDS: dict[str, tuple[int, bool]] = {
    "same_orientation": (6, True),
    "opposite_orientation": (6, True),
    "acute": (3, True),
    "same_arc": (6, True),
    "opposite_arc": (6, False),
    "obtuse": (3, True),
    "nonnegative": (0, False),
}

#: Non-degeneracy goals: kind -> the equality goal that must *not* hold identically.
GENERIC_GOAL_KINDS: dict[str, str] = {"not_parallel": "parallel", "not_collinear": "collinear"}


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def sign_polynomial(goal: Goal, coords: Mapping[str, Sequence]) -> tuple[Any, bool]:
    """``(P, strict)``: the sign goal holds at ``coords`` iff ``P > 0`` (``P >= 0`` when not
    strict).  Planar points only."""
    if goal.kind not in SIGN_GOAL_KINDS:
        raise InputError(f"{goal.kind} is not a sign goal", goal.location)
    n, strict = SIGN_GOAL_KINDS[goal.kind]
    if len(goal.args) != n:
        raise InputError(f"{goal.kind} expects {n} points, got {len(goal.args)}", goal.location)
    if goal.kind == "nonnegative":
        expr = parse_bracket_expression(goal.text, goal.location)
        return expr.evaluate({n: _homogeneous(coords[n]) for n in expr.points}, 2), strict
    pts = [list(coords[a]) for a in goal.args]
    if any(len(p) != 2 for p in pts):
        raise InputError(f"{goal.kind} is a planar goal on points", goal.location)
    if goal.kind in ("same_orientation", "opposite_orientation"):
        tri = [determinant([_homogeneous(p) for p in pts[i : i + 3]]) for i in (0, 3)]
        prod = tri[0] * tri[1]
        return (prod if goal.kind == "same_orientation" else -prod), strict

    def seen(b, a, c):  # (a - b).(c - b)
        return _dot(_sub(a, b), _sub(c, b))

    if goal.kind in ("obtuse", "acute"):
        a, b, c = pts
        return (-seen(b, a, c) if goal.kind == "obtuse" else seen(b, a, c)), strict
    prod = seen(*pts[:3]) * seen(*pts[3:])
    return (prod if goal.kind == "same_arc" else -prod), strict


def orientation_ratios(goal: Goal, coords: Mapping[str, Sequence]) -> list[tuple[Any, str]]:
    """For ``sameclock a b c x y z``: the candidate identities ``[xyz] s - [abc] t = 0``, ``s``
    one or a squared side of ``abc``, ``t`` one or a squared side of ``xyz`` (e.g. a direct
    similarity ``abc -> xyz`` gives ``[xyz] |ab|^2 = [abc] |xy|^2``), with their text.  Where
    one holds, ``[abc][xyz] = [abc]^2 t / s``: positive wherever ``abc`` is not flat and the
    two sides are not zero."""
    if goal.kind != "same_orientation":
        return []
    pts = [list(coords[a]) for a in goal.args]
    tri = [determinant([_homogeneous(p) for p in pts[i : i + 3]]) for i in (0, 3)]
    names = [goal.args[:3], goal.args[3:]]

    def sides(k):
        p, n = pts[3 * k : 3 * k + 3], names[k]
        out = [(1, "1")]
        for i, j in ((0, 1), (1, 2), (2, 0)):
            d = _sub(p[i], p[j])
            out.append((_dot(d, d), f"|{n[i]}{n[j]}|^2"))
        return out

    one, two = (" ".join(n) for n in names)
    return [
        (tri[1] * s - tri[0] * t, f"[{two}] {st} = [{one}] {tt}")
        for s, st in sides(0)
        for t, tt in sides(1)
    ]


def negated_goal(goal: Goal) -> Goal:
    """The equality goal whose identical vanishing a non-degeneracy goal denies
    (``not_parallel a b c d`` -> ``parallel a b c d``)."""
    if goal.kind not in GENERIC_GOAL_KINDS:
        raise InputError(f"{goal.kind} is not a non-degeneracy goal", goal.location)
    return Goal(GENERIC_GOAL_KINDS[goal.kind], goal.args, "", goal.location)


def sign_goals(goal: Goal) -> list[Goal]:
    """The goals that the strategy decides for one goal of the ``.geo`` language: a sign goal
    of :data:`~bracketalg.geometry.model.SIGN_GOAL_SHAPES` becomes the sign goals above (its
    text kept), ``between X A B`` two goals (``collinear X A B`` and ``X A . X B < 0``);
    any other goal is itself.

    >>> [(g.kind, g.args) for g in sign_goals(Goal("sameside", ("P", "Q", "A", "B")))]
    [('same_orientation', ('A', 'B', 'P', 'A', 'B', 'Q'))]
    >>> [str(g) for g in sign_goals(Goal("between", ("X", "A", "B")))]
    ['collinear X A B', 'between X A B']
    """
    k, a = goal.kind, goal.args
    text = goal.text or " ".join((k,) + a)
    loc = goal.location
    if k in ("sameside", "oppositeside"):
        p, q, u, v = a
        kind = "same_orientation" if k == "sameside" else "opposite_orientation"
        return [Goal(kind, (u, v, p, u, v, q), text, loc)]
    if k == "sameclock":
        return [Goal("same_orientation", a, text, loc)]
    if k in ("obtuse", "acute"):
        return [Goal(k, a, text, loc)]
    if k == "between":
        x, u, v = a
        return [Goal("collinear", (x, u, v), f"collinear {x} {u} {v}", loc),
                Goal("obtuse", (u, x, v), text, loc)]
    return [goal]


def is_inequality_goal(goal: Goal) -> bool:
    """Sign and non-degeneracy goals (checked by :mod:`bracketalg.geometry.signs`)."""
    return goal.kind in SIGN_GOAL_KINDS or goal.kind in GENERIC_GOAL_KINDS
