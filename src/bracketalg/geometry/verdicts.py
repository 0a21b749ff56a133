"""The vocabulary of verdicts: :class:`Status` of a problem and :class:`Method` of a proof.

Both are string enums: their values are the words of the JSON output and of the tables, and
they compare equal to those words (``Status.PROVED == "proved"``).

>>> Status.PROVED == "proved", f"{Method.PROBABILISTIC_EXACT}"
(True, 'probabilistic+exact')
>>> weakest([Method.EXACT, Method.PROBABILISTIC])
<Method.PROBABILISTIC: 'probabilistic'>
>>> Method.PROBABILISTIC_EXACT.certified, Method.DETERMINISTIC.certified, Method.DIAGRAM.certified
(True, True, False)
"""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum
from typing import Protocol

__all__ = ["GoalResult", "GoalStatus", "Method", "PROOF_METHODS", "Status", "weakest"]


class Status(StrEnum):
    """A problem's verdict.

    ``proved``: every goal holds; ``refuted``: a goal is false on the component the problem
    describes; ``unsupported``: something cannot be expressed (named in the result);
    ``undecided``: neither could be shown (e.g. a goal fails at a random root of a quadratic
    rule, which may be the other component, or no constructive order exists); ``timeout``:
    the time limit was over first.
    """

    PROVED = "proved"
    REFUTED = "refuted"
    UNSUPPORTED = "unsupported"
    UNDECIDED = "undecided"
    TIMEOUT = "timeout"


class GoalStatus(StrEnum):
    """A goal's verdict: ``proved``; ``proved (generic)`` (a non-degeneracy goal: the
    equality it denies is not identically zero); ``holds on the diagram`` (a sign goal that
    holds at a real instance of the component only); ``refuted``; ``undecided``.

    >>> GoalStatus("holds on the diagram").holds, GoalStatus.UNDECIDED.holds
    (True, False)
    """

    PROVED = "proved"
    PROVED_GENERIC = "proved (generic)"
    DIAGRAM = "holds on the diagram"
    REFUTED = "refuted"
    UNDECIDED = "undecided"

    @property
    def holds(self) -> bool:
        """Whether the goal is reported to hold."""
        return self in (GoalStatus.PROVED, GoalStatus.PROVED_GENERIC, GoalStatus.DIAGRAM)


class Method(StrEnum):
    """How a verdict was reached, strongest first.

    ``exact``: symbolic reduction to zero; ``probabilistic+exact``: the random screen, then
    the same exact reduction to zero (an exact certificate: the screen only came first);
    ``deterministic``: evaluation at enough instances to decide the identity from a proved
    degree bound (Hong's proving by example); ``probabilistic``: random instances mod p
    (Schwartz-Zippel); ``diagram``: a sign goal holds on a real instance of the component
    only; ``""``: none (a verdict that is not a proof).  The first three are
    :attr:`certified`: the verdict is a theorem under the non-degeneracy conditions it
    lists.
    """

    EXACT = "exact"
    PROBABILISTIC_EXACT = "probabilistic+exact"
    DETERMINISTIC = "deterministic"
    PROBABILISTIC = "probabilistic"
    DIAGRAM = "diagram"
    NONE = ""

    @property
    def strength(self) -> int:
        """0 for the strongest (``exact``); the weakest method of several is their max."""
        return _ORDER.index(self)

    @property
    def certified(self) -> bool:
        """Whether a verdict reached this way is a proof without a failure probability."""
        return self in (Method.EXACT, Method.PROBABILISTIC_EXACT, Method.DETERMINISTIC)


_ORDER = (Method.EXACT, Method.PROBABILISTIC_EXACT, Method.DETERMINISTIC, Method.PROBABILISTIC,
          Method.DIAGRAM, Method.NONE)

#: The methods that prove something, strongest first.
PROOF_METHODS = _ORDER[:5]


def weakest(methods: Iterable[str]) -> Method:
    """The weakest of ``methods`` (their values or members): what a conjunction rests on."""
    return max((Method(m) for m in methods), key=lambda m: m.strength)


class GoalResult(Protocol):
    """What every goal's result offers (:class:`~bracketalg.geometry.checker.ProofResult` for
    an equality goal, :class:`~bracketalg.geometry.signs.SignResult` for a sign or
    non-degeneracy goal): the goal's text, its :class:`GoalStatus` and whether it holds, the
    method, time, non-degeneracy conditions, note, seed and failure bound, and its JSON."""

    goal: str
    method: str
    seconds: float
    nondegeneracy: tuple[str, ...]
    note: str
    seed: int
    failure_probability: float

    @property
    def holds(self) -> bool: ...

    @property
    def status(self) -> GoalStatus: ...

    def to_json(self) -> dict: ...
