"""Command-line interface: ``bracketalg <command> ...``.

Each module of this package defines one command with two functions::

    def register(subparsers) -> None   # adds its sub-parser, sets ``func`` to ``run``
    def run(args) -> int               # calls the library, prints, returns the exit status

Commands are discovered from the package, so adding a command is adding a module.  Library
errors (:mod:`bracketalg.errors`) become one-line messages on stderr.  Exit statuses:

====  =====================================================================================
0     success (``prove``: every goal holds)
1     ``prove``: a goal does not hold (a counterexample was found; an AlphaGeometry problem
      is refuted)
2     bad input, an option out of range, a request refused as too expensive, a service
      (Dask scheduler) that cannot be reached
3     no verdict: the configuration cannot be realized (no non-degenerate instance along
      the constructive order), or an AlphaGeometry problem is unsupported, undecided or
      timed out; nothing is refuted
130   interrupted (Ctrl-C)
141   the reader of standard output went away (``bracketalg ... | head``)
====  =====================================================================================
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys
from collections.abc import Sequence

from bracketalg import __version__
from bracketalg.errors import BracketalgError, InfeasibleError, InputError, TooExpensiveError

EXIT_OK, EXIT_FALSE, EXIT_ERROR, EXIT_INFEASIBLE, EXIT_INTERRUPTED, EXIT_PIPE = 0, 1, 2, 3, 130, 141

__all__ = [
    "EXIT_ERROR",
    "EXIT_FALSE",
    "EXIT_INFEASIBLE",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_PIPE",
    "build_parser",
    "main",
]


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line first (``PROG: error: ...``), then a
    pointer to ``--help`` instead of the whole usage."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n(see {self.prog} --help)\n")


def _force_hint(args: argparse.Namespace, exc: TooExpensiveError) -> str:
    """The option that raises the bound ``exc`` passed, from the command's ``force_options``
    (library parameter name -> CLI option)."""
    option = getattr(args, "force_options", {}).get(exc.parameter)
    if option is None:
        return ""
    value = f" {exc.estimate}" if exc.estimate is not None else ""
    return f"; to force it: {option}{value}"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bracketalg",
        description="Invariants of implicit curves and surfaces, and theorem discovery in "
        "geometric configurations, by the bracket algebra.",
    )
    parser.add_argument("--version", action="version", version=f"bracketalg {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a refused option (message printed)
        return exc.code if isinstance(exc.code, int) else EXIT_ERROR
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return EXIT_ERROR
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("bracketalg: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except TooExpensiveError as exc:
        print(f"bracketalg {args.command}: error: {exc}{_force_hint(args, exc)}", file=sys.stderr)
        return EXIT_ERROR
    except InputError as exc:
        print(f"bracketalg {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except InfeasibleError as exc:
        print(f"bracketalg {args.command}: no answer: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except BracketalgError as exc:
        print(f"bracketalg {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except BrokenPipeError:  # the reader of standard output went away (``| head``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE
    except OSError as exc:  # the file system refused a read or a write (full, read-only, ...)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"bracketalg {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return EXIT_ERROR
