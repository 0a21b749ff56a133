"""``bracketalg codegen CATALOG``: write a standalone numeric evaluator of a catalog."""

from __future__ import annotations

from pathlib import Path

from bracketalg.cli._options import output_path
from bracketalg.errors import InputError
from bracketalg.evaluators.codegen import BACKENDS, plan_catalog, write_plan
from bracketalg.invariants.catalog import read_catalog

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "codegen", help="generate a numeric evaluator module from a catalog",
        description="Write a standalone Python module (numpy only; numba, or C via ctypes) that "
        "evaluates the catalog's invariants on rows of float64 coefficients, with optimised "
        "code (shared subexpressions, multivariate Horner); by default every value is within "
        "1e-12 (relative) of the exact one (running error bounds, double-double and exact "
        "re-evaluation of cancelled entries).")
    p.add_argument("catalog", help="catalog JSON (schema bracketalg.catalog/1)")
    p.add_argument("-o", "--output", metavar="FILE", type=output_path,
                   help="module to write (.py; default: CATALOG's name + _eval.py beside it)")
    p.add_argument("--backend", choices=BACKENDS, default="numpy",
                   help="numpy (default), numba, or c (writes FILE.c and builds it with cc)")
    p.add_argument("--ids", metavar="I1,I2,...", help="evaluate only these invariants")
    p.add_argument("--absolute", action="store_true",
                   help="include every absolute invariant of the catalog (and what it needs)")
    p.add_argument("--unchecked", action="store_true",
                   help="raw kernels: no error bounds and no re-evaluation of cancelled entries "
                   "(by default every value is within 1e-12 of the exact one)")
    p.set_defaults(func=run)


def _ids(text: str | None) -> list[str] | None:
    if text is None:
        return None
    ids = [part.strip() for part in text.split(",")]
    if not text.strip() or any(not i for i in ids):
        raise InputError(f"--ids {text!r}: expected comma-separated invariant ids")
    return ids


def run(args) -> int:
    catalog = read_catalog(args.catalog)
    ids = _ids(args.ids)
    source = Path(args.catalog)
    output = Path(args.output) if args.output else source.with_name(source.stem + "_eval.py")
    plan = plan_catalog(catalog, ids, args.absolute)
    for path in write_plan(plan, output, backend=args.backend, checked=not args.unchecked):
        print(f"wrote {path}")
    print(plan.report())
    return 0
