"""Readers of configuration files, and the located tokenizer they share.

Each reader turns text into a :class:`bracketalg.geometry.config.Configuration`; the native
``.geo`` reader lives in :mod:`bracketalg.geometry.config`, the paper's Maple syntax in
:mod:`bracketalg.geometry.formats.maple`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from bracketalg.errors import InputError, SourceLocation

__all__ = [
    "Token",
    "tokenize",
]


@dataclass(frozen=True)
class Token:
    """One lexeme: its kind (a group name of the lexer pattern), text and location."""

    kind: str
    text: str
    location: SourceLocation


def tokenize(
    text: str, source: str, pattern: re.Pattern, skip: tuple[str, ...] = ("ws",)
) -> list[Token]:
    """Split ``text`` by the named groups of ``pattern``; an unmatched character is an error."""
    tokens: list[Token] = []
    line, line_start, pos = 1, 0, 0
    while pos < len(text):
        m = pattern.match(text, pos)
        if m is None or m.end() == pos:
            loc = SourceLocation(source, line, pos - line_start + 1)
            raise InputError(f"unexpected character {text[pos]!r}", loc)
        kind = m.lastgroup or ""
        if kind not in skip:
            tokens.append(
                Token(kind, m.group(), SourceLocation(source, line, pos - line_start + 1))
            )
        for k in range(pos, m.end()):
            if text[k] == "\n":
                line, line_start = line + 1, k + 1
        pos = m.end()
    return tokens
