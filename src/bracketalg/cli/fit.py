"""``bracketalg fit POINTS.csv --degree 4``: fit an implicit polynomial to points."""

from __future__ import annotations

import json
import sys

from bracketalg.cli._options import NONNEGATIVE_FLOAT, float_range, int_range, output_path
from bracketalg.datasets import read_points
from bracketalg.evaluators.fitting import (
    DEFAULT_MAX_ENTRIES,
    METHODS,
    ImplicitPolynomial,
    fit_implicit,
)
from bracketalg.evaluators.plots import plot_fit
from bracketalg.fileio import atomic_write_json

__all__ = [
    "register",
    "coefficient_name",
    "result_json",
    "run",
]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "fit",
        help="fit an implicit polynomial (3L) to points",
        description="Fit an implicit polynomial to an ordered 2D contour or unordered 3D points "
        "(CSV, one point per line) by the 3L method; prints the coefficients a_ij of x^i y^j.",
    )
    p.add_argument("points", help="CSV file of points (x,y or x,y,z per line)")
    p.add_argument("--degree", type=int_range(1, 1000), default=4,
                   help="polynomial degree (1 to 1000; default 4)")
    p.add_argument("--method", choices=METHODS, default="3l")
    p.add_argument("--c", type=float_range(0.0, 1.0, lo_open=True, hi_open=True), default=None,
                   help="level-set offset as a fraction of the RMS radius (default 0.05)")
    p.add_argument("--ridge", type=NONNEGATIVE_FLOAT, default=0.0,
                   help="ridge regularization (default 0)")
    p.add_argument("--open", action="store_true", help="the 2D contour is open (not closed)")
    p.add_argument("--max-entries", type=int_range(1), default=DEFAULT_MAX_ENTRIES,
                   help="refuse, before building it, a least-squares system of more entries "
                   f"(3 x points x coefficients; default {DEFAULT_MAX_ENTRIES:,})")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--output", type=output_path, help="also write the JSON result to this file")
    p.add_argument("--png", type=output_path,
                   help="plot the data and the zero set to this PNG file (2D)")
    p.set_defaults(func=run, force_options={"max_entries": "--max-entries"})


def coefficient_name(e: tuple[int, ...]) -> str:
    return "a" + ("".join(map(str, e)) if max(e, default=0) <= 9 else "_" + "_".join(map(str, e)))


def result_json(poly: ImplicitPolynomial, method: str, source: str) -> dict:
    return {
        "source": source,
        "method": method,
        "degree": poly.degree,
        "variables": ["x", "y", "z"][: poly.nvars],
        "coefficients": {coefficient_name(e): c for e, c in poly.coefficients.items()},
    }


def run(args) -> int:
    pts = read_points(args.points)
    poly = fit_implicit(pts, args.degree, method=args.method, c=args.c, ridge=args.ridge,
                        closed=False if args.open else None, name=args.points,
                        max_entries=args.max_entries)
    result = result_json(poly, args.method, args.points)
    if args.output:
        atomic_write_json(args.output, result)
    if args.png:
        if poly.nvars != 2:
            print("bracketalg fit: note: --png plots 2D curves only; no picture written",
                  file=sys.stderr)
        else:
            plot_fit(poly, pts, args.png,
                     f"{args.points}: degree-{poly.degree} {args.method} fit of {len(pts)} points")
    if args.json:
        print(json.dumps(result, indent=1))
    else:
        print(f"degree-{poly.degree} {args.method} fit of {len(pts)} points:")
        for name, c in result["coefficients"].items():
            print(f"  {name} = {c:.12g}")
    return 0
