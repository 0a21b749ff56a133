"""The one progress reporter of the command line and the scripts (on standard error).

On a terminal it draws a ``tqdm`` bar (redrawn in place, cleared properly: no ``\\r`` junk);
when standard error is not a terminal (a log file, a pipe, CI) it writes whole lines, at most
one every ``interval`` seconds plus the last one; with ``quiet`` it writes nothing.  Library
functions never print: they take callbacks, which the CLI connects to a :class:`Progress`.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm

__all__ = ["Progress"]


def _plural(unit: str) -> str:
    """``shape`` -> ``shapes``, ``query`` -> ``queries``, ``degrees`` unchanged.

    >>> [_plural(u) for u in ("shape", "query", "day", "degrees")]
    ['shapes', 'queries', 'days', 'degrees']
    """
    if unit.endswith("s"):
        return unit
    if unit.endswith("y") and unit[-2:-1] not in tuple("aeiou"):
        return unit[:-1] + "ies"
    return unit + "s"


class Progress:
    """Progress of one job of ``total`` steps (``None``: unknown) on standard error.

    Parameters
    ----------
    desc
        What is being done (``"catalog"``, ``"fitting shapes"``).
    total
        Number of steps, or ``None`` when unknown.
    unit
        What a step is (``"shape"``, ``"component"``).
    quiet
        Write nothing.
    stream
        Where to write (default ``sys.stderr``).
    interval
        Seconds between two lines when the stream is not a terminal.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with Progress("fitting", total=3, unit="shape", stream=out, interval=0) as bar:
    ...     for _ in range(3):
    ...         bar.update(status="ok")
    >>> out.getvalue().splitlines()[-1].split(" [")[0]
    'fitting: 3/3 shapes, ok'
    """

    def __init__(
        self,
        desc: str,
        total: int | None = None,
        *,
        unit: str = "step",
        quiet: bool = False,
        stream: TextIO | None = None,
        interval: float = 2.0,
    ):
        self.desc, self.total, self.unit, self.quiet = desc, total, unit, quiet
        self.stream = sys.stderr if stream is None else stream
        self.interval = interval
        self.count = 0
        self.status = ""
        self.start = self.last = time.perf_counter()
        self._bar = None
        self._closed = False
        self._pending = False  # a state not written yet (line mode)
        isatty = getattr(self.stream, "isatty", None)
        if not quiet and callable(isatty) and isatty():
            self._bar = tqdm(total=total, desc=desc, unit=unit, file=self.stream, leave=True,
                             dynamic_ncols=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def update(self, n: int = 1, status: str | None = None) -> None:
        """``n`` more steps are done; ``status`` is a short note shown with the count."""
        self.count += n
        if status is not None:
            self.status = status
        if self.quiet:
            return
        if self._bar is not None:
            if self._bar.total != self.total:  # the total became known
                self._bar.total = self.total
            if status is not None:
                self._bar.set_postfix_str(status, refresh=False)
            self._bar.update(n)
            return
        self._pending = True
        now = time.perf_counter()
        if now - self.last >= self.interval or (self.total is not None
                                                 and self.count >= self.total):
            self._line()

    def set_status(self, status: str) -> None:
        """Change the note without a step (e.g. inside a long step)."""
        self.update(0, status)

    def write(self, message: str) -> None:
        """A line of its own (above the bar on a terminal)."""
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.write(message, file=self.stream)
        else:
            print(message, file=self.stream, flush=True)

    def close(self) -> None:
        """Finish: the bar stays on the terminal, a last line is written otherwise."""
        if self._closed:
            return
        self._closed = True
        if self._bar is not None:
            self._bar.close()
        elif not self.quiet and self._pending:
            self._line()

    def _line(self) -> None:
        units = _plural(self.unit)
        count = f"{self.count}/{self.total}" if self.total is not None else f"{self.count}"
        note = f", {self.status}" if self.status else ""
        seconds = time.perf_counter() - self.start
        print(f"{self.desc}: {count} {units}{note} [{seconds:.1f} s]", file=self.stream,
              flush=True)
        self.last, self._pending = time.perf_counter(), False
