"""Time limits for library computations, without signals.

A :class:`Deadline` is handed down to the long computations (the prover's exact reductions,
the enumeration of components); they call :meth:`Deadline.check` between steps and stop with
:class:`~bracketalg.errors.DeadlineExceeded`, which the caller turns into a verdict (e.g. the
probabilistic one stands).  Hard limits -- killing a process stuck in C code -- belong to the
command-line and benchmark layers.

>>> d = Deadline(None)
>>> d.expired(), d.remaining()
(False, inf)
>>> Deadline(0.0).expired()
True
"""

from __future__ import annotations

import math
import time

from bracketalg.errors import DeadlineExceeded

__all__ = ["NEVER", "Deadline", "DeadlineExceeded"]


class Deadline:
    """A point in time (``seconds`` from now on a monotonic clock; None: never).

    Parameters
    ----------
    seconds : float or None
        Seconds from now; None for no limit.
    soft : bool
        A soft deadline interrupts once: the first :meth:`check` past the limit raises, the
        later ones pass, so that what the caller does with the interrupted step's partial
        result runs on (a harness that kills the process at a later hard limit uses it to let
        the probabilistic verdicts stand for exact reductions still running).

    Examples
    --------
    >>> d = Deadline(60)
    >>> 0 < d.remaining() <= 60
    True
    >>> d.check()  # nothing happens before the limit
    >>> Deadline(0).check()
    Traceback (most recent call last):
    ...
    bracketalg.errors.DeadlineExceeded: the time limit of 0 s is over
    >>> soft = Deadline(0, soft=True)
    >>> try:
    ...     soft.check()
    ... except DeadlineExceeded:
    ...     print("interrupted once")
    interrupted once
    >>> soft.check()  # then the caller's next steps run on
    """

    __slots__ = ("_at", "_fired", "seconds", "soft")

    def __init__(self, seconds: float | None = None, *, soft: bool = False):
        if seconds is not None and not seconds >= 0:
            raise ValueError(f"a deadline needs a non-negative number of seconds, got {seconds}")
        self.seconds, self.soft = seconds, soft
        self._at = math.inf if seconds is None else time.monotonic() + seconds
        self._fired = False

    def remaining(self) -> float:
        """Seconds left (``inf`` without a limit, 0 once over)."""
        return max(0.0, self._at - time.monotonic()) if self._at != math.inf else math.inf

    def expired(self) -> bool:
        """Whether the limit is over."""
        return time.monotonic() >= self._at

    def check(self) -> None:
        """Raise :class:`~bracketalg.errors.DeadlineExceeded` once the limit is over (a soft
        deadline: at the first check past it only)."""
        if time.monotonic() >= self._at and not (self.soft and self._fired):
            self._fired = True
            raise DeadlineExceeded(f"the time limit of {self.seconds:g} s is over")

    def __repr__(self) -> str:
        return f"Deadline({self.seconds!r}{', soft=True' if self.soft else ''})"


#: No limit (the default of every library function that takes a deadline).
NEVER = Deadline(None)
