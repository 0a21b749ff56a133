"""Geometric configurations: objects, constraints between them, goals to prove.

A configuration is plain data: a dimension (2 or 3), named objects (point, line, plane,
circle, sphere), constraints (incidence, parallelism, orthogonality, midpoints, equal
distances, ...) and goals.  It is read from the native ``.geo`` format (DESIGN.md) or from the
paper's Maple syntax (:mod:`bracketalg.geometry.formats.maple`), or built from Python with
:meth:`Configuration.build`.  Names and argument types are validated in one place,
:func:`validate`, whichever way the configuration was made.

>>> text = "dimension 2\\npoint A B C M\\nmidpoint M B C\\nprove collinear B C M"
>>> cfg = parse_configuration(text)
>>> [o.name for o in cfg.objects], cfg.constraints[0].args, cfg.goals[0].kind
(['A', 'B', 'C', 'M'], ('M', 'B', 'C'), 'collinear')
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from bracketalg.algebra.polynomials import is_identifier
from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.formats import Token, tokenize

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
GOAL_KINDS = CONSTRAINT_KINDS + ("concurrent", "bracket")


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
    elif len(set(args)) != len(args):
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
    from bracketalg.geometry.brackets import parse_bracket_expression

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


# ----------------------------------------------------------------------------- .geo reader

_GEO_LEX = re.compile(
    r"(?P<ws>[ \t\r]+|#[^\n]*)|(?P<nl>\n)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<num>\d+)"
    r"|(?P<sym>[|()+\-*,^])"
)


def _split_lines(tokens: list[Token]) -> list[list[Token]]:
    lines, cur = [], []
    for t in tokens:
        if t.kind == "nl":
            if cur:
                lines.append(cur)
            cur = []
        else:
            cur.append(t)
    if cur:
        lines.append(cur)
    return lines


def _names(tokens: Sequence[Token], what: str) -> tuple[str, ...]:
    for t in tokens:
        if t.kind != "name":
            raise InputError(f"expected {what}, found {t.text!r}", t.location)
    return tuple(t.text for t in tokens)


def parse_geo(text: str, source: str = "<string>") -> Configuration:
    """Read the native ``.geo`` format (one statement per line, ``#`` comments)."""
    dimension: int | None = None
    objects: list[GeoObject] = []
    declared: dict[str, SourceLocation] = {}
    cons: list[Constraint] = []
    goals: list[Goal] = []
    lines = _split_lines(tokenize(text, source, _GEO_LEX))
    for toks in lines:
        head, rest = toks[0], toks[1:]
        if head.kind != "name":
            raise InputError(
                f"expected a keyword (dimension, an object kind, a constraint or "
                f"prove), found {head.text!r}",
                head.location,
            )
        key = head.text
        if key == "dimension":
            if len(rest) != 1 or rest[0].text not in ("2", "3"):
                where = rest[0].location if rest else head.location
                raise InputError("expected 2 or 3 after 'dimension'", where)
            if dimension is not None or objects:
                raise InputError("'dimension' must come once, before the objects", head.location)
            dimension = int(rest[0].text)
        elif key in OBJECT_KINDS:
            if not rest:
                raise InputError(f"expected object names after {key!r}", head.location)
            for t, name in zip(rest, _names(rest, f"a {key} name"), strict=False):
                if name in declared:
                    raise InputError(f"{name} is already declared at {declared[name]}", t.location)
                declared[name] = t.location
                objects.append(GeoObject(name, key))
        elif key in CONSTRAINT_KINDS:
            args = _names(rest, "an object name")
            _check_located(key, args, rest, declared, head.location)
            cons.append(Constraint(key, args, head.location))
        elif key == "prove":
            goals.append(_parse_goal(rest, head, text, declared))
        else:
            raise InputError(
                f"unknown statement {key!r}; expected dimension, "
                f"{', '.join(OBJECT_KINDS)}, {', '.join(CONSTRAINT_KINDS)} or prove",
                head.location,
            )
    if dimension is None:
        loc = lines[0][0].location if lines else SourceLocation(source, 1, 1)
        raise InputError("missing 'dimension 2' or 'dimension 3'", loc)
    kinds = {o.name: o.kind for o in objects}
    for c in cons:
        check_arguments(c.kind, c.args, kinds, dimension, c.location)
    for g in goals:
        check_arguments(g.kind, g.args, kinds, dimension, g.location, goal=True)
    return Configuration(dimension, tuple(objects), tuple(cons), tuple(goals), source)


def _check_located(key, args, toks, declared, loc) -> None:
    for t in toks:
        if t.text not in declared:
            raise InputError(f"undeclared name {t.text!r} in {key}", t.location)
    if not args:
        raise InputError(f"expected object names after {key!r}", loc)


def _parse_goal(rest: list[Token], head: Token, text: str, declared) -> Goal:
    if not rest or rest[0].kind != "name":
        where = rest[0].location if rest else head.location
        raise InputError(f"expected a goal kind after 'prove' ({', '.join(GOAL_KINDS)})", where)
    kind_tok, args_toks = rest[0], rest[1:]
    if kind_tok.text not in GOAL_KINDS:
        raise InputError(
            f"unknown goal {kind_tok.text!r}; expected one of {', '.join(GOAL_KINDS)}",
            kind_tok.location,
        )
    if kind_tok.text == "bracket":
        if not args_toks:
            raise InputError(
                "expected a bracket expression after 'prove bracket'", kind_tok.location
            )
        line = text.splitlines()[args_toks[0].location.line - 1]
        raw = line[args_toks[0].location.column - 1 :].split("#", 1)[0].strip()
        return Goal("bracket", (), raw, args_toks[0].location)
    args = _names(args_toks, "an object name")
    _check_located(kind_tok.text, args, args_toks, declared, kind_tok.location)
    return Goal(kind_tok.text, args, " ".join((kind_tok.text,) + args), kind_tok.location)


def parse_goal_line(text: str, config: Configuration, source: str = "<string>") -> Goal:
    """One goal statement (what follows ``prove``) against the objects of ``config``."""
    toks = tokenize(text.strip(), source, _GEO_LEX)
    if not toks:
        raise InputError("expected a goal", SourceLocation(source, 1, 1))
    head = Token("name", "prove", SourceLocation(source, 1, 1))
    declared = {o.name: None for o in config.objects}
    goal = _parse_goal([t for t in toks if t.kind != "nl"], head, text.strip(), declared)
    check_arguments(goal.kind, goal.args, config.kinds, config.dimension, goal.location, goal=True)
    return goal


def parse_configuration(text: str, source: str = "<string>", format: str = "geo") -> Configuration:
    """Parse ``text`` in ``format`` ``"geo"`` (native) or ``"mpl"`` (the paper's Maple syntax)."""
    if format == "geo":
        return parse_geo(text, source)
    if format in ("mpl", "maple"):
        from bracketalg.geometry.formats.maple import parse_maple

        return parse_maple(text, source)
    raise InputError(f"unknown configuration format {format!r}; expected 'geo' or 'mpl'")


def read_configuration(path: str | os.PathLike[str]) -> Configuration:
    """Read a ``.geo`` or ``.mpl`` file (chosen by suffix)."""
    path = Path(path)
    fmt = {".geo": "geo", ".mpl": "mpl"}.get(path.suffix.lower())
    if fmt is None:
        raise InputError(
            f"{path}: unknown configuration suffix {path.suffix!r} (expected .geo or .mpl)"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from exc
    return parse_configuration(text, str(path), fmt)
