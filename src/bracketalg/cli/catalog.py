"""``bracketalg catalog``: invariants of forms under a group, as a catalog file."""

from __future__ import annotations

import argparse
import json
import sys

from bracketalg.cli._options import (
    SEED,
    executor_from_args,
    executor_parent,
    int_range,
    output_path,
)
from bracketalg.errors import InputError, SchemaError
from bracketalg.invariants.catalog import omitted_invariants, read_catalog, render_catalog
from bracketalg.invariants.forms import FORM_KINDS, FormSystem
from bracketalg.invariants.groups import GROUPS
from bracketalg.invariants.pipeline import (
    DEFAULT_MAX_MONOMIALS,
    METHODS,
    PRUNERS,
    build_catalog,
    check_resume,
)
from bracketalg.invariants.tables import build_generator_table
from bracketalg.progress import Progress

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "catalog",
        parents=[executor_parent()],
        help="generate the invariants of a form (or joint forms) under a group",
        description="Invariants by the symbolic method (standard tableaux, umbral evaluation), "
        "degree by degree, written as a bracketalg.catalog/1 file.",
    )
    p.add_argument("--form", required=True, choices=sorted(FORM_KINDS), help="number of variables")
    p.add_argument(
        "--degree",
        required=True,
        type=int_range(1, 1000),
        action="append",
        help="degree of the form (1 to 1000); repeat for joint invariants of several forms",
    )
    p.add_argument("--group", default="projective", choices=GROUPS)
    p.add_argument(
        "--max-degree",
        required=True,
        type=int_range(1, 1000),
        help="largest degree of the invariants in the coefficients (1 to 1000)",
    )
    p.add_argument(
        "--pruner",
        default="linear",
        choices=PRUNERS,
        help="linear (default, the faster) or groebner: flag the minimal generators "
        "among each degree's basis; none: the bases only",
    )
    p.add_argument(
        "--method",
        default="symbolic",
        choices=METHODS,
        help="symbolic (bracket symbols recorded) or kernel (Lie-operator kernel)",
    )
    p.add_argument("-o", "--output", type=output_path,
                   help="output file (default: standard output)")
    p.add_argument("--format", default="json", choices=("json", "markdown", "latex"))
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random screening points")
    p.add_argument(
        "--max-tableaux",
        type=int_range(1),
        default=None,
        help="stop with an error beyond this many candidate tableaux per degree",
    )
    p.add_argument(
        "--max-monomials",
        type=int_range(1),
        default=DEFAULT_MAX_MONOMIALS,
        help="refuse, before any work, a top degree whose invariants could have more "
        f"monomials than this (default {DEFAULT_MAX_MONOMIALS:,})",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="extend the catalog already in --output instead of starting over",
    )
    p.add_argument(
        "--generators-only",
        action="store_true",
        help="write a generator table (bracketalg.generators/1: the minimal generators by "
        "symbol, counts confirmed exactly; projective, one form) instead of a catalog of "
        "full bases; an --output ending in .gz is compressed",
    )
    p.add_argument(
        "--expand-terms",
        type=int_range(0),
        default=5000,
        help="with --generators-only: expand a generator's polynomial when its weight space "
        "has at most this many monomials (default 5,000)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on standard error")
    p.set_defaults(func=run, force_options={"max_monomials": "--max-monomials",
                                            "max_candidates": "--max-tableaux"})


def run(args: argparse.Namespace) -> int:
    system = FormSystem.of(args.form, args.degree)
    if args.generators_only:
        return _run_table(args, system)
    resume = None
    if args.resume:
        if not args.output:
            raise InputError("--resume needs --output (the catalog to extend)")
        try:
            resume = read_catalog(args.output)
        except SchemaError as exc:
            raise InputError(f"--resume: cannot read {args.output}: {exc}") from exc
        check_resume(resume, system, args.group)
        if resume.max_degree >= args.max_degree:
            print(
                f"{args.output} already holds degrees 1 to {resume.max_degree} "
                f"(>= --max-degree {args.max_degree}): left unchanged",
                file=sys.stderr,
            )
            return 0

    done = resume.max_degree if resume is not None else 0
    bar = Progress("catalog", total=args.max_degree - done, unit="degree", quiet=args.quiet)

    def progress(message: str) -> None:
        if message.endswith("\n"):  # a degree is complete
            bar.write(message.rstrip())
            bar.update(1, status="")
        else:
            bar.set_status(message)

    with bar, executor_from_args(args) as executor:
        catalog = build_catalog(
            system,
            args.group,
            args.max_degree,
            method=args.method,
            pruner=args.pruner,
            seed=args.seed,
            output=args.output,
            format=args.format,
            resume=resume,
            executor=executor,
            max_candidates=args.max_tableaux,
            max_monomials=args.max_monomials,
            progress=progress,
        )
    if not args.output:
        sys.stdout.write(render_catalog(catalog, args.format))
    elif not args.quiet:
        n = len(catalog.invariants)
        print(
            f"wrote {args.output}: {n} invariants through degree {catalog.max_degree}",
            file=sys.stderr,
        )
    omitted = omitted_invariants(catalog, args.format)
    if omitted:  # said even with --quiet: the output is incomplete
        print(f"bracketalg catalog: note: the {args.format} output leaves out the polynomials "
              f"of {', '.join(inv.id for inv in omitted)} (too long); --format json has them",
              file=sys.stderr)
    if all(v == 0 for v in catalog.dimensions.values()) and not args.quiet:
        print(
            "no invariants exist in these degrees (the weight is not integral, or the "
            "spaces are zero)",
            file=sys.stderr,
        )
    return 0


def _run_table(args: argparse.Namespace, system: FormSystem) -> int:
    """``--generators-only``: a generator table instead of a catalog."""
    if args.group != "projective" or len(system.forms) != 1:
        raise InputError("--generators-only is for the projective invariants of one form")
    if args.resume or args.format != "json" or args.method != "symbolic":
        raise InputError("--generators-only takes neither --resume, --format nor --method "
                         "(a table is JSON, by the symbolic method)")
    bar = Progress("table", total=args.max_degree, unit="degree", quiet=args.quiet)

    def progress(message: str) -> None:
        if message.endswith("\n"):
            bar.write(message.rstrip())
            bar.update(1, status="")
        else:
            bar.set_status(message)

    with bar, executor_from_args(args) as executor:
        table = build_generator_table(system, args.max_degree, seed=args.seed,
                                      expand_terms=args.expand_terms, executor=executor,
                                      output=args.output, progress=progress)
    if not args.output:
        sys.stdout.write(json.dumps(table.to_json_dict(), indent=1) + "\n")
    elif not args.quiet:
        print(f"wrote {args.output}: {len(table.generators)} generators through degree "
              f"{table.max_degree} (degrees {', '.join(map(str, table.generator_degrees))})",
              file=sys.stderr)
    return 0
