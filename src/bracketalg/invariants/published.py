"""Published tables of minimal generating invariants, read from a Markdown table.

The table (e.g. the project's reference file of classical results) has one row per form:
``| binary septic | 4, 8×3, 12×6, … | 30 | source |`` -- the form's name ("binary quintic",
"ternary quartic", "ternary quadratic (conic)"), then the generator degrees, ``d×c`` for c
generators in degree d.  :func:`read_published_generators` turns it into sorted degree lists
keyed by (form kind, form degree), to compare a computed catalog with.  Nothing here knows
where such a file lives; benchmarks and tests pass its path.
"""

from __future__ import annotations

import re
from pathlib import Path

from bracketalg.errors import SchemaError
from bracketalg.fileio import read_text

__all__ = ["DEGREE_NAMES", "parse_generator_degrees", "read_published_generators"]

#: Names of form degrees in the table.
DEGREE_NAMES = {
    "linear": 1, "quadratic": 2, "cubic": 3, "quartic": 4, "quintic": 5, "sextic": 6,
    "septic": 7, "octic": 8, "nonic": 9, "decic": 10,
}
_KINDS = ("binary", "ternary", "quaternary")


def parse_generator_degrees(text: str) -> list[int]:
    """The degrees of ``"4, 8×3, 12"`` (``x`` or ``×`` before a count), sorted.

    >>> parse_generator_degrees("4, 8×3, 12x2")
    [4, 8, 8, 8, 12, 12]

    Raises
    ------
    SchemaError
        On an entry that is not ``d`` or ``d×c`` with positive integers.
    """
    out: list[int] = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)\s*(?:[×x]\s*(\d+))?\s*", part)
        if not match or int(match.group(1)) < 1:
            raise SchemaError(f"not a generator degree list: {text!r}")
        out += [int(match.group(1))] * int(match.group(2) or 1)
    return sorted(out)


def read_published_generators(path: str | Path) -> dict[tuple[str, int], list[int]]:
    """``{(kind, n): degrees}`` from the Markdown table in ``path`` (rows whose first cell
    names a binary/ternary/quaternary form of a known degree; other rows are ignored).

    Raises
    ------
    InputError
        When the file cannot be read.
    SchemaError
        When a form row's generator cell does not parse.
    """
    out: dict[tuple[str, int], list[int]] = {}
    for line in read_text(Path(path)).splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2:
            continue
        words = cells[0].split()
        if len(words) < 2 or words[0] not in _KINDS or words[1] not in DEGREE_NAMES:
            continue
        out[(words[0], DEGREE_NAMES[words[1]])] = parse_generator_degrees(cells[1])
    return out
