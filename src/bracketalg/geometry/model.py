"""Geometric configurations: objects, constraints between them, goals to prove.

A configuration is plain data: a dimension (2 or 3), named objects (point, line, plane,
circle, sphere), constraints (incidence, parallelism, orthogonality, midpoints, equal
distances, ...) and goals.  It is read from the native ``.geo`` format
(:mod:`bracketalg.geometry.formats.geo`) or from the paper's Maple syntax
(:mod:`bracketalg.geometry.formats.maple`), or built from Python with
:meth:`Configuration.build`.  Names and argument types are validated in one place,
:func:`validate`, whichever way the configuration was made.  This module is the model only;
:mod:`bracketalg.geometry.config` re-exports it with the readers under the historic name.

>>> cfg = Configuration(2, (GeoObject("A", "point"), GeoObject("B", "point"),
...     GeoObject("M", "point")), (Constraint("midpoint", ("M", "A", "B")),))
>>> [o.name for o in cfg.objects], cfg.constraints[0].args
(['A', 'B', 'M'], ('M', 'A', 'B'))
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

from bracketalg.algebra.polynomials import is_identifier
from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.brackets import parse_bracket_expression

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
    "validate",
]

OBJECT_KINDS = ("point", "line", "plane", "circle", "sphere")
CONSTRAINT_KINDS = (
    "on",
    "parallel",
    "perpendicular",
    "midpoint",
    "collinear",
    "coplanar",
    "center",
    "equal_distance",
    "concyclic",
)
#: Sign goals of the ``.geo`` language (planar points): kind -> number of points.  Their
#: polynomials are in :func:`bracketalg.geometry.goals.sign_goals` and docs/geometry.md.
SIGN_GOAL_SHAPES: dict[str, int] = {
    "sameside": 4,  # sameside P Q A B: P and Q on the same side of line AB
    "oppositeside": 4,  # oppositeside P Q A B: on opposite sides of line AB
    "sameclock": 6,  # sameclock A B C D E F: the turns ABC and DEF have one sense
    "obtuse": 3,  # obtuse A B C: the angle at B is obtuse
    "acute": 3,  # acute A B C: the angle at B is acute
    "between": 3,  # between X A B: X inside the segment AB
}
GOAL_KINDS = CONSTRAINT_KINDS + ("concurrent", "bracket") + tuple(SIGN_GOAL_SHAPES)


@dataclass(frozen=True)
class GeoObject:
    """A named geometric object; ``auxiliary`` marks the unnamed ones that sugar introduces."""

    name: str
    kind: str
    auxiliary: bool = False


@dataclass(frozen=True)
class Constraint:
    """A hypothesis ``kind(args...)``, e.g. ``Constraint("on", ("A", "l"))``."""

    kind: str
    args: tuple[str, ...]
    location: SourceLocation | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return " ".join((self.kind,) + self.args)


@dataclass(frozen=True)
class Goal:
    """A property to prove.  ``text`` is the statement as written (for ``bracket``, the
    expression itself, parsed later by :mod:`bracketalg.geometry.brackets`)."""

    kind: str
    args: tuple[str, ...]
    text: str = ""
    location: SourceLocation | None = field(default=None, compare=False)

    def __str__(self) -> str:
        return self.text or " ".join((self.kind,) + self.args)


@dataclass(frozen=True)
class Configuration:
    """Objects, constraints and goals in dimension 2 or 3; validated on construction."""

    dimension: int
    objects: tuple[GeoObject, ...]
    constraints: tuple[Constraint, ...] = ()
    goals: tuple[Goal, ...] = ()
    source: str = "<string>"

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def build(
        cls,
        dimension: int,
        objects: Iterable[GeoObject | tuple[str, str]],
        constraints: Iterable[Constraint | Sequence[str]] = (),
        goals: Iterable[Goal | Sequence[str]] = (),
        source: str = "<python>",
    ) -> Configuration:
        """Build from plain tuples: ``objects`` as ``(name, kind)``, constraints and goals as
        ``(kind, arg, ...)``.

        >>> Configuration.build(2, [("A", "point"), ("l", "line")], [("on", "A", "l")]).kind_of("l")
        'line'
        """
        objs = tuple(o if isinstance(o, GeoObject) else GeoObject(o[0], o[1]) for o in objects)
        cons = tuple(
            c if isinstance(c, Constraint) else Constraint(c[0], tuple(c[1:])) for c in constraints
        )
        gls = tuple(g if isinstance(g, Goal) else Goal(g[0], tuple(g[1:])) for g in goals)
        return cls(dimension, objs, cons, gls, source)

    @cached_property
    def kinds(self) -> dict[str, str]:
        """Object name -> kind."""
        return {o.name: o.kind for o in self.objects}

    def kind_of(self, name: str) -> str:
        return self.kinds[name]

    def with_goals(self, goals: Iterable[Goal]) -> Configuration:
        return Configuration(
            self.dimension, self.objects, self.constraints, tuple(goals), self.source
        )

    @cached_property
    def normalized(self) -> Configuration:
        """The same configuration with the sugar expanded into primitive constraints.

        ``collinear A B C`` becomes an auxiliary line through A, B, C; ``coplanar`` an auxiliary
        plane; ``concyclic`` an auxiliary circle; ``parallel A B C D`` (point pairs) auxiliary
        lines AB and CD.  A sugar line through two points already on a line (named or
        auxiliary) is that line; likewise planes and circles through three points.  Primitive
        constraints are ``on``, ``parallel``, ``perpendicular``
        (between named objects), ``midpoint``, ``center`` and ``equal_distance``.
        """
        objects = list(self.objects)
        used = set(self.kinds)
        cons: list[Constraint] = []
        # points already known to lie on each line/plane/circle: a sugar line through two of
        # them is that object (so that two descriptions of one line never become two lines)
        through: dict[str, list[str]] = {
            o.name: [] for o in self.objects if o.kind in ("line", "plane", "circle")
        }
        for c in self.constraints:
            if c.kind == "on" and c.args[1] in through and self.kinds[c.args[0]] == "point":
                through[c.args[1]].append(c.args[0])
        enough = {"line": 2, "plane": 3, "circle": 3}

        def aux(kind: str, pts: Sequence[str], loc) -> str:
            for name, on in through.items():
                kd = self.kinds.get(name) or next(o.kind for o in objects if o.name == name)
                if kd == kind and len(set(on) & set(pts)) >= enough[kind]:
                    for p in pts:
                        if p not in on:
                            on.append(p)
                            cons.append(Constraint("on", (p, name), loc))
                    return name
            base = f"{kind}_{'_'.join(pts)}"
            name, k = base, 1
            while name in used:
                k += 1
                name = f"{base}_{k}"
            used.add(name)
            through[name] = list(pts)
            objects.append(GeoObject(name, kind, auxiliary=True))
            cons.extend(Constraint("on", (p, name), loc) for p in pts)
            return name

        for c in self.constraints:
            if c.kind in ("collinear", "coplanar", "concyclic"):
                kind = {"collinear": "line", "coplanar": "plane", "concyclic": "circle"}[c.kind]
                aux(kind, c.args, c.location)
            elif c.kind in ("parallel", "perpendicular") and len(c.args) == 4:
                a = aux("line", c.args[:2], c.location)
                b = aux("line", c.args[2:], c.location)
                cons.append(Constraint(c.kind, (a, b), c.location))
            else:
                cons.append(c)
        return Configuration(self.dimension, tuple(objects), tuple(cons), self.goals, self.source)


# ----------------------------------------------------------------------------- validation

_LINEAR = ("line", "plane")


def _err(message: str, location: SourceLocation | None) -> InputError:
    return InputError(message, location)


def check_arguments(
    kind: str,
    args: Sequence[str],
    kinds: dict[str, str],
    dimension: int,
    location: SourceLocation | None = None,
    goal: bool = False,
) -> None:
    """Raise :class:`InputError` unless ``kind(args)`` is a well-typed constraint (or goal)."""
    allowed = GOAL_KINDS if goal else CONSTRAINT_KINDS
    what = "goal" if goal else "constraint"
    if kind not in allowed:
        raise _err(f"unknown {what} {kind!r}; expected one of {', '.join(allowed)}", location)
    if kind == "bracket":
        return
    for a in args:
        if a not in kinds:
            raise _err(f"undeclared name {a!r} in {kind}", location)
    pairs = (
        kind in ("equal_distance", "parallel", "perpendicular", "concurrent")
        and len(args) % 2 == 0
        and len(args) >= 4
    )
    if pairs:  # lines/segments given by point pairs may share points, not within a pair
        if any(args[i] == args[i + 1] for i in range(0, len(args), 2)):
            raise _err(f"{kind}: a pair of equal points in {' '.join(args)}", location)
    elif len(set(args)) != len(args) and kind not in SIGN_GOAL_SHAPES:
        raise _err(f"{kind} repeats an argument: {' '.join(args)}", location)
    types = [kinds[a] for a in args]

    def need(cond: bool, expected: str) -> None:
        if not cond:
            got = ", ".join(f"{a} ({t})" for a, t in zip(args, types, strict=False)) or "nothing"
            raise _err(f"{kind} expects {expected}; got {got}", location)

    points = all(t == "point" for t in types)
    if kind == "on":
        need(len(args) == 2, "two arguments: an object and what it lies on")
        ok = {
            ("point", "line"),
            ("point", "plane"),
            ("point", "circle"),
            ("point", "sphere"),
            ("line", "plane"),
        }
        need(tuple(types) in ok, "a point on a line/plane/circle/sphere, or a line in a plane")
    elif kind in ("parallel", "perpendicular"):
        if len(args) == 4:
            need(points, "four points (lines AB and CD) or two lines/planes")
        else:
            need(
                len(args) == 2 and all(t in _LINEAR for t in types),
                "two lines/planes, or four points (lines AB and CD)",
            )
            need(dimension == 3 or "plane" not in types, "lines (planes exist in 3D only)")
    elif kind == "midpoint":
        need(len(args) == 3 and points, "three points M A B")
    elif kind == "collinear":
        need(len(args) >= 3 and points, "at least three points")
    elif kind == "coplanar":
        need(len(args) >= 4 and points and dimension == 3, "at least four points in 3D")
    elif kind == "concyclic":
        need(len(args) >= 4 and points and dimension == 2, "at least four points in 2D")
    elif kind == "center":
        need(
            len(args) == 2 and types[0] == "point" and types[1] in ("circle", "sphere"),
            "a point and a circle/sphere",
        )
    elif kind == "equal_distance":
        need(len(args) == 4 and points, "four points A B C D (|AB| = |CD|)")
    elif kind in SIGN_GOAL_SHAPES:
        n = SIGN_GOAL_SHAPES[kind]
        need(len(args) == n and points and dimension == 2, f"{n} points in 2D")
    elif kind == "concurrent":
        need(
            (len(args) == 6 and points) or (len(args) == 3 and all(t == "line" for t in types)),
            "six points (lines through pairs) or three lines",
        )
        need(dimension == 2, "a planar configuration (concurrency is checked in 2D)")


def validate(config: Configuration) -> None:
    """Check names (identifiers, declared once), kinds, dimension and every argument list."""
    src = config.source
    if config.dimension not in (2, 3):
        raise InputError(f"{src}: dimension must be 2 or 3, got {config.dimension}")
    seen: dict[str, GeoObject] = {}
    for o in config.objects:
        if not o.auxiliary and not is_identifier(o.name):
            raise InputError(f"{src}: object name {o.name!r} is not an identifier")
        if o.kind not in OBJECT_KINDS:
            raise InputError(f"{src}: unknown object kind {o.kind!r} for {o.name}")
        if o.name in seen:
            raise InputError(f"{src}: {o.name} is declared twice")
        dim_ok = {"plane": 3, "sphere": 3, "circle": 2}
        if o.kind in dim_ok and dim_ok[o.kind] != config.dimension:
            raise InputError(f"{src}: a {o.kind} ({o.name}) needs dimension {dim_ok[o.kind]}")
        seen[o.name] = o
    kinds = config.kinds
    for c in config.constraints:
        check_arguments(c.kind, c.args, kinds, config.dimension, c.location)
    for g in config.goals:
        check_arguments(g.kind, g.args, kinds, config.dimension, g.location, goal=True)
        if g.kind == "bracket":
            _check_bracket(g, kinds, config.dimension)


def _check_bracket(goal: Goal, kinds: dict[str, str], dimension: int) -> None:
    """A bracket goal parses, names declared points only, and has brackets of the right size."""
    expr = parse_bracket_expression(goal.text, goal.location)
    for name in sorted(expr.points):
        if kinds.get(name) != "point":
            what = (
                "undeclared name"
                if name not in kinds
                else f"{name} is a {kinds[name]}, not a point:"
            )
            raise InputError(f"{what} {name!r} in the bracket expression", goal.location)
    if expr.dimension not in (None, dimension):
        raise InputError(
            f"brackets of {expr.dimension + 1} points in a {dimension}D configuration",
            goal.location,
        )
