"""The AlphaGeometry problem syntax: ``clause; clause; ... ? goal`` lines, read with locations.

A clause is ``outputs = construction[, construction]`` (two loci: the outputs lie on both),
e.g. ``a b c = triangle a b c; h = on_tline h b a c, on_tline h c a b ? perp a h b c``; a
construction may omit its output points (``h = on_tline b a c``).  A file alternates name
lines and problem lines.

>>> p = parse_problem("a b c = triangle a b c; m = midpoint m b c ? coll b m c", "mid")
>>> [str(t) for c in p.clauses for t in c.terms], [str(g) for g in p.goals]
(['triangle a b c', 'midpoint m b c'], ['coll b m c'])
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from bracketalg.errors import InputError, SourceLocation
from bracketalg.fileio import read_text

__all__ = [
    "Clause",
    "Problem",
    "Term",
    "find_problem",
    "parse_problem",
    "parse_problems",
    "read_problems",
]

# ----------------------------------------------------------------------------- syntax


@dataclass(frozen=True)
class Term:
    """``name arg ...`` (a construction or a predicate) with its location."""

    name: str
    args: tuple[str, ...]
    location: SourceLocation | None = None

    def __str__(self) -> str:
        return " ".join((self.name,) + self.args)


@dataclass(frozen=True)
class Clause:
    """``outputs = term, term``: new points on all the terms' loci."""

    outputs: tuple[str, ...]
    terms: tuple[Term, ...]
    location: SourceLocation | None = None


@dataclass(frozen=True)
class Problem:
    """One named problem: its clauses in construction order and its goal(s)."""

    name: str
    clauses: tuple[Clause, ...]
    goals: tuple[Term, ...]
    text: str = ""
    error: str = ""  # a reading error (``parse_problems(..., strict=False)``)


# words include Newclid's numeric hints (``t@0.58_0.55``) and goal coefficients (``-1/1``)
_LEX = re.compile(r"(?P<ws>\s+)|(?P<word>[A-Za-z0-9_.'/@*+-]+)|(?P<sym>[=;,?])")


def _tokens(text: str, source: str, line: int) -> list[tuple[str, str, SourceLocation]]:
    out, pos = [], 0
    while pos < len(text):
        m = _LEX.match(text, pos)
        if m is None:
            raise InputError(
                f"unexpected character {text[pos]!r}; expected a name or one of = ; , ?",
                SourceLocation(source, line, pos + 1),
            )
        if m.lastgroup != "ws":
            out.append((m.lastgroup, m.group(), SourceLocation(source, line, pos + 1)))
        pos = m.end()
    return out


def parse_problem(
    text: str, name: str = "problem", source: str = "<string>", line: int = 1
) -> Problem:
    """Parse one problem line (``clauses ? goal``).

    Parameters
    ----------
    text : str
        The problem line.
    name : str
        The problem's name.
    source, line : str, int
        Where the line comes from (for the errors' locations).

    Returns
    -------
    Problem
        Its clauses in construction order and its goals.

    Raises
    ------
    InputError
        With file, line and column.

    Examples
    --------
    >>> parse_problem("a b = segment a b ? coll a b", source="p.txt", line=2).goals[0].name
    'coll'
    >>> parse_problem("a b = segment a b ? coll a b;;", source="p.txt", line=2)
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bracketalg.errors.InputError: p.txt:2:30: expected a goal predicate ..., found ';'
    """
    toks = _tokens(text, source, line)
    end = SourceLocation(source, line, len(text) + 1)
    i = 0

    def peek():
        return toks[i] if i < len(toks) else ("eof", "end of line", end)

    def expect_word(what: str):
        nonlocal i
        kind, val, loc = peek()
        if kind != "word":
            raise InputError(f"expected {what}, found {val!r}", loc)
        i += 1
        return val, loc

    clauses: list[Clause] = []
    while True:
        kind, val, loc = peek()
        if kind == "sym" and val == "?" or kind == "eof":
            break
        outputs = []
        while peek()[0] == "word":
            outputs.append(expect_word("a point name")[0].split("@", 1)[0])
        kind, val, loc2 = peek()
        if not outputs or val != "=":
            raise InputError(
                f"expected {'point names then ' if not outputs else ''}'=', found {val!r}", loc2
            )
        i += 1
        terms = []
        while True:
            cname, cloc = expect_word("a construction name")
            args = []
            while peek()[0] == "word":
                args.append(expect_word("a point name")[0])
            terms.append(Term(cname, tuple(args), cloc))
            kind, val, loc3 = peek()
            if val == ",":
                i += 1
                continue
            if val in (";", "?") or kind == "eof":
                break
            raise InputError(f"expected ',', ';' or '?', found {val!r}", loc3)
        clauses.append(Clause(tuple(outputs), tuple(terms), loc))
        if peek()[1] == ";":
            i += 1
    if not clauses:
        raise InputError("expected a clause 'points = construction'", peek()[2])
    goals = []
    if peek()[1] == "?":
        i += 1
        while True:
            gname, gloc = expect_word("a goal predicate (coll, para, perp, cong, ...)")
            args = []
            while peek()[0] == "word":
                args.append(expect_word("a point name")[0])
            goals.append(Term(gname, tuple(args), gloc))
            if peek()[1] in (";", ","):
                i += 1
                continue
            if peek()[0] != "eof":
                raise InputError(f"expected the end of the line, found {peek()[1]!r}", peek()[2])
            break
    return Problem(name, tuple(clauses), tuple(goals), text)


def parse_problems(text: str, source: str = "<string>", strict: bool = True) -> list[Problem]:
    """A problem file: a name line followed by a problem line, repeatedly (blank lines and
    ``#`` comments skipped).  Unless ``strict``, a line that cannot be read gives a problem
    without clauses whose ``error`` says why (benchmarks report it and go on)."""
    lines = [
        (k + 1, ln.strip())
        for k, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise InputError("no problems (a name line, then a problem line)",
                         SourceLocation(source, 1, 1))
    if len(lines) % 2:
        k, ln = lines[-1]
        raise InputError(
            f"a name line without a problem line: {ln!r}", SourceLocation(source, k, 1)
        )
    out = []
    for (_, name), (k, body) in zip(lines[::2], lines[1::2], strict=True):
        try:
            out.append(parse_problem(body, name, source, k))
        except InputError as exc:
            if strict:
                raise
            out.append(Problem(name, (), (), body, str(exc)))
    return out


def read_problems(path: str | os.PathLike[str], strict: bool = True) -> list[Problem]:
    """Read a problem file (see :func:`parse_problems`)."""
    path = Path(path)
    return parse_problems(read_text(path), str(path), strict)


def find_problem(problems: Sequence[Problem], name: str | None) -> Problem:
    """The problem called ``name`` (the only one when ``name`` is None)."""
    if name is None:
        if len(problems) != 1:
            raise InputError(
                f"the file holds {len(problems)} problems; choose one with --name "
                f"({', '.join(p.name for p in problems[:8])}{', ...' if len(problems) > 8 else ''})"
            )
        return problems[0]
    for p in problems:
        if p.name == name:
            return p
    raise InputError(f"no problem named {name!r}")

