"""Command-line interface: ``bracketalg <command> ...``.

Each module of this package defines one command with two functions::

    def register(subparsers) -> None   # adds its sub-parser, sets ``func`` to ``run``
    def run(args) -> int               # calls the library, prints, returns the exit status

Commands are discovered from the package, so adding a command is adding a module.  Library
errors (:mod:`bracketalg.errors`) become one-line messages on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

from bracketalg import __version__
from bracketalg.errors import BracketalgError, InfeasibleError, InputError, TooExpensiveError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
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
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("bracketalg: interrupted", file=sys.stderr)
        return 130
    except (InputError, TooExpensiveError) as exc:
        print(f"bracketalg {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except InfeasibleError as exc:
        print(f"bracketalg {args.command}: {exc}", file=sys.stderr)
        return 1
    except BracketalgError as exc:
        print(f"bracketalg {args.command}: error: {exc}", file=sys.stderr)
        return 2
