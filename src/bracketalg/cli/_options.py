"""The one place where the CLI checks its option values (argparse ``type=`` functions).

Every numeric option of every command takes one of these types, so that a value out of its
documented range (``--trials 0``, ``--workers -3``, ``--missing 1.5``, ``--timeout nan``) is
refused by argparse with a one-line message and exit status 2 before any work starts.  Output
paths are checked the same way: a folder, a missing parent folder or an unwritable place is
refused before the work (which may take minutes) rather than after it.

The ranges are documented in ``docs/robustness.md``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

from bracketalg.errors import InputError
from bracketalg.parallel import EXECUTOR_KINDS, make_executor

__all__ = [
    "FRACTION",
    "NONNEGATIVE_FLOAT",
    "POSITIVE_FLOAT",
    "MAX_WORKERS",
    "SCHEDULER_ENV",
    "SEED",
    "ExecutorChoice",
    "executor_choice",
    "executor_from_args",
    "executor_parent",
    "float_range",
    "int_range",
    "output_path",
    "scheduler_address",
]


def _int(text: str) -> int:
    try:
        return int(text, 10)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def _float(text: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def int_range(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]`` (either end may be open: ``None``).

    >>> int_range(1)("3")
    3
    >>> int_range(1, 10)("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be at least 1, got 0
    """

    def convert(text: str) -> int:
        value = _int(text)
        if lo is not None and value < lo:
            raise argparse.ArgumentTypeError(f"must be at least {lo}, got {value}")
        if hi is not None and value > hi:
            raise argparse.ArgumentTypeError(f"must be at most {hi}, got {value}")
        return value

    return convert


def float_range(
    lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
    hi_open: bool = False,
) -> Callable[[str], float]:
    """An argparse type: a finite number between ``lo`` and ``hi`` (``*_open``: excluded).

    >>> float_range(0.0, 1.0, hi_open=True)("0.25")
    0.25
    >>> float_range(0.0, 1.0, hi_open=True)("1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be below 1, got 1.0
    """

    def convert(text: str) -> float:
        value = _float(text)
        if lo is not None and (value <= lo if lo_open else value < lo):
            raise argparse.ArgumentTypeError(
                f"must be {'above' if lo_open else 'at least'} {lo:g}, got {value!r}")
        if hi is not None and (value >= hi if hi_open else value > hi):
            raise argparse.ArgumentTypeError(
                f"must be {'below' if hi_open else 'at most'} {hi:g}, got {value!r}")
        return value

    return convert


SEED = int_range(0, 2**63 - 1)
"""A seed of the random generators: a non-negative integer (numpy refuses negative seeds)."""

FRACTION = float_range(0.0, 1.0, hi_open=True)
"""A fraction in [0, 1)."""

NONNEGATIVE_FLOAT = float_range(0.0)
POSITIVE_FLOAT = float_range(0.0, lo_open=True)


def output_path(text: str) -> str:
    """An argparse type: a file the command may write, checked before the work starts.

    Refused: an empty name, a folder, a path whose parent folder does not exist (it is not
    created silently), and a place the user may not write.

    >>> output_path("/")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: '/' is a folder; give a file name
    """
    if not text:
        raise argparse.ArgumentTypeError("expected a file name")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder; give a file name")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise argparse.ArgumentTypeError(
            f"folder {str(parent)!r} does not exist; create it first")
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{str(parent)!r} is not a folder")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r} is not writable")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"folder {str(parent)!r} is not writable")
    return text


_ADDRESS = re.compile(r"^(?:(tcp|tls|inproc|ucx|ws|wss)://)?(\[[0-9A-Fa-f:.]+\]|[\w.-]+):(\d+)$")


def scheduler_address(text: str) -> str:
    """An argparse type: a Dask scheduler address ``[tcp://]HOST:PORT``.

    >>> scheduler_address("tcp://127.0.0.1:8786")
    'tcp://127.0.0.1:8786'
    >>> scheduler_address("localhost")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected HOST:PORT or tcp://HOST:PORT, got 'localhost'
    """
    m = _ADDRESS.match(text.strip())
    if not m or not 0 < int(m.group(3)) < 65536:
        raise argparse.ArgumentTypeError(
            f"expected HOST:PORT or tcp://HOST:PORT, got {text!r}")
    return text.strip()


MAX_WORKERS = 256
"""The largest ``--workers``."""

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
"""The environment variable naming the Dask scheduler of ``--executor dask``."""


def executor_parent() -> argparse.ArgumentParser:
    """The options of every command with parallel work, as an argparse parent parser
    (``add_parser(..., parents=[executor_parent()])``): ``--executor``, ``--workers``,
    ``--scheduler``; :func:`executor_from_args` turns them into an executor.

    >>> p = argparse.ArgumentParser(parents=[executor_parent()])
    >>> p.parse_args(["--workers", "3"]).workers
    3
    """
    parent = argparse.ArgumentParser(add_help=False)
    g = parent.add_argument_group(
        "parallel execution", "where the independent jobs run (docs/parallel.md); every "
        "executor gives the same output")
    g.add_argument("--executor", choices=EXECUTOR_KINDS, default=None,
                   help="serial (here), processes (a local pool) or dask (a local cluster, or "
                   "the scheduler of --scheduler / $" + SCHEDULER_ENV + "); default: "
                   "processes with --workers above 1, dask with --scheduler, else serial")
    g.add_argument("--workers", type=int_range(1, MAX_WORKERS), default=None,
                   help=f"processes of a local pool or cluster (1 to {MAX_WORKERS}; default: "
                   "the CPU count)")
    g.add_argument("--scheduler", type=scheduler_address, default=None, metavar="ADDRESS",
                   help="a running Dask scheduler, [tcp://]HOST:PORT (implies --executor "
                   f"dask; default ${SCHEDULER_ENV} with --executor dask)")
    return parent


@dataclass(frozen=True)
class ExecutorChoice:
    """The executor the options ask for: a kind of :data:`~bracketalg.parallel.EXECUTOR_KINDS`,
    the local workers (``None``: the CPU count) and the scheduler address (Dask)."""

    kind: str
    workers: int | None
    scheduler: str | None


def executor_choice(args: argparse.Namespace,
                    environ: dict[str, str] | None = None) -> ExecutorChoice:
    """Resolve ``--executor``, ``--workers``, ``--scheduler`` and ``$DASK_SCHEDULER_ADDRESS``.

    ``--scheduler`` implies ``--executor dask``; the environment variable only names the
    scheduler of an ``--executor dask`` without ``--scheduler`` (it never turns a serial run
    into a cluster run); ``--workers`` above 1 without ``--executor`` means ``processes``.

    Raises
    ------
    InputError
        For contradictory options (``--executor serial --workers 4``, a scheduler with
        ``--executor processes``, ``--workers`` with a scheduler) or a malformed variable.

    Examples
    --------
    >>> ns = argparse.Namespace(executor=None, workers=2, scheduler=None)
    >>> executor_choice(ns, {})
    ExecutorChoice(kind='processes', workers=2, scheduler=None)
    >>> ns = argparse.Namespace(executor="dask", workers=None, scheduler=None)
    >>> executor_choice(ns, {"DASK_SCHEDULER_ADDRESS": "tcp://h:8786"}).scheduler
    'tcp://h:8786'
    """
    environ = os.environ if environ is None else environ
    kind, workers, scheduler = args.executor, args.workers, args.scheduler
    if scheduler and kind not in (None, "dask"):
        raise InputError(f"--scheduler names a Dask scheduler: it needs --executor dask, "
                         f"not {kind}")
    if kind is None:
        kind = "dask" if scheduler else "processes" if (workers or 1) > 1 else "serial"
    if kind == "serial" and (workers or 1) > 1:
        raise InputError(f"--workers {workers} runs several processes: use it with "
                         "--executor processes or dask")
    if kind == "dask" and not scheduler and environ.get(SCHEDULER_ENV):
        text = environ[SCHEDULER_ENV]
        try:
            scheduler = scheduler_address(text)
        except argparse.ArgumentTypeError as exc:
            raise InputError(f"${SCHEDULER_ENV}: {exc}") from None
    if scheduler and workers is not None:
        raise InputError(f"--workers sizes a local pool or cluster; the scheduler at "
                         f"{scheduler} has its own workers (leave --workers out)")
    return ExecutorChoice(kind, workers, scheduler)


def executor_from_args(args: argparse.Namespace) -> AbstractContextManager:
    """The executor of :func:`executor_choice`, from :func:`bracketalg.parallel.make_executor`
    (a context manager: the pool or cluster stops on exit)."""
    choice = executor_choice(args)
    return make_executor(choice.kind, choice.workers, choice.scheduler)
