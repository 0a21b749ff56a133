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
from pathlib import Path

__all__ = [
    "FRACTION",
    "NONNEGATIVE_FLOAT",
    "POSITIVE_FLOAT",
    "SEED",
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
