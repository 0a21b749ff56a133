"""The native ``.geo`` reader (one statement per line, ``#`` comments; see docs/geometry.md).

>>> text = "dimension 2\\npoint A B C M\\nmidpoint M B C\\nprove collinear B C M"
>>> cfg = parse_configuration(text)
>>> [o.name for o in cfg.objects], cfg.constraints[0].args, cfg.goals[0].kind
(['A', 'B', 'C', 'M'], ('M', 'B', 'C'), 'collinear')
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path

from bracketalg.errors import InputError, SourceLocation
from bracketalg.fileio import read_text
from bracketalg.geometry.formats import Token, tokenize
from bracketalg.geometry.formats.maple import parse_maple
from bracketalg.geometry.model import (
    CONSTRAINT_KINDS,
    GOAL_KINDS,
    OBJECT_KINDS,
    Configuration,
    Constraint,
    GeoObject,
    Goal,
    check_arguments,
)

__all__ = ["parse_configuration", "parse_geo", "parse_goal_line", "read_configuration"]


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
        return parse_maple(text, source)
    raise InputError(f"unknown configuration format {format!r}; expected 'geo' or 'mpl'")


def read_configuration(path: str | os.PathLike[str]) -> Configuration:
    """Read a ``.geo`` or ``.mpl`` file (chosen by suffix).

    Parameters
    ----------
    path : str or os.PathLike
        The file; its suffix chooses the reader (``.geo`` native, ``.mpl`` the paper's Maple
        syntax).

    Returns
    -------
    Configuration
        Validated; its ``source`` is the path.

    Raises
    ------
    InputError
        An unknown suffix, an unreadable file, or a located syntax or type error
        (``file:line:column``).

    Examples
    --------
    >>> from pathlib import Path
    >>> cfg = read_configuration(Path(__file__).parents[4] / "examples" / "circumcentre.geo")
    >>> [g.kind for g in cfg.goals]
    ['equal_distance', 'equal_distance']
    """
    path = Path(path)
    fmt = {".geo": "geo", ".mpl": "mpl"}.get(path.suffix.lower())
    if fmt is None:
        raise InputError(
            f"{path}: unknown configuration suffix {path.suffix!r} (expected .geo or .mpl)"
        )
    return parse_configuration(read_text(path), str(path), fmt)
