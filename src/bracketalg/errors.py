"""Typed errors raised by the library; the CLI turns them into messages and exit codes."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "BracketalgError",
    "SourceLocation",
    "InputError",
    "SchemaError",
    "InfeasibleError",
    "TooExpensiveError",
]


class BracketalgError(Exception):
    """Base class of every error the library raises on purpose."""


@dataclass
class SourceLocation:
    """Where in a user file something happened (1-based line and column)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class InputError(BracketalgError):
    """Bad user input. Carries the location when the input came from a file.

    >>> str(InputError("expected a name", SourceLocation("a.geo", 3, 7)))
    'a.geo:3:7: expected a name'
    """

    def __init__(self, message: str, location: SourceLocation | None = None):
        self.message = message
        self.location = location
        super().__init__(f"{location}: {message}" if location else message)


class SchemaError(InputError):
    """A data file (catalog, index) of an unknown or corrupt format."""


class InfeasibleError(BracketalgError):
    """A request that is well formed but has no answer (no realization, no order...)."""


class NoPointError(InfeasibleError):
    """A point without coordinates in the field of the computation (a square root that does
    not exist mod p, as ``sqrt 3`` for an equilateral triangle mod some primes): another prime
    may have one."""


class DeadlineExceeded(BracketalgError):
    """The time granted by a :class:`bracketalg.deadline.Deadline` ran out (the library's
    long computations check it between steps; the caller decides what stands)."""


class TooExpensiveError(BracketalgError):
    """A request whose cost is beyond the configured limit; the message says how to force it."""
