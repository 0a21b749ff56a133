"""``bracketalg prove FILE [GOAL ...]``: check goals on a configuration (exit 0/1/2)."""

from __future__ import annotations

import json

from bracketalg.cli._options import SEED, int_range
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.goals import parse_goal
from bracketalg.geometry.prove import Prover


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "prove",
        help="check goals on a configuration",
        description="Check the file's 'prove' goals and/or goals given on the command line "
        "(in .geo syntax, e.g. 'collinear A B C').  Exit status 0 when every goal holds, 1 when "
        "one does not, 2 on bad input, 3 when the configuration cannot be realized at all "
        "(nothing is refuted then).",
    )
    p.add_argument("file", help="configuration (.geo or .mpl), or a problem file (--format)")
    p.add_argument(
        "--format",
        choices=("native", "alphageometry"),
        default="native",
        help="alphageometry: a file of AlphaGeometry-language problems (choose one with --name)",
    )
    p.add_argument("--name", help="the problem to prove in an alphageometry file")
    p.add_argument("goals", nargs="*", metavar="GOAL", help="a goal, e.g. 'parallel A B C D'")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instances")
    p.add_argument("--trials", type=int_range(1, 10_000), default=2,
                   help="random instances per goal (1 to 10000; default 2)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--exact", action="store_true", help="always reduce symbolically")
    mode.add_argument("--probabilistic", action="store_true", help="never reduce symbolically")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.format == "alphageometry":
        from bracketalg.cli.bench_prove import run_problem

        return run_problem(args)
    config = read_configuration(args.file)
    goals = list(config.goals) + [parse_goal(g, config) for g in args.goals]
    if not goals:
        from bracketalg.errors import InputError

        raise InputError(
            f"{args.file}: no goals (add 'prove ...' lines or give goals on the command line)"
        )
    prover = Prover(config, seed=args.seed)
    exact = True if args.exact else (False if args.probabilistic else "auto")
    results = [prover.check(g, trials=args.trials, exact=exact) for g in goals]
    if args.json:
        print(json.dumps({"goals": [r.to_json() for r in results], "seed": args.seed}, indent=1))
    else:
        for r in results:
            print(result_line(r))
            if getattr(r, "note", None):
                print(f"    note: {r.note}")
            for c in r.nondegeneracy:
                print(f"    provided {c}")
            if r.counterexample:
                pts = ", ".join(
                    f"{n}=({', '.join(f'{x:.6g}' if isinstance(x, float) else str(x) for x in v)})"
                    for n, v in r.counterexample["points"].items()
                )
                print(f"    counterexample over {r.counterexample['field']}: {pts}")
    return 0 if all(r.holds for r in results) else 1


def result_line(r, seconds: bool = True) -> str:
    """One goal's verdict: ``GOAL: holds|FALSE [method, time] (failure probability <= …)``."""
    verdict = "holds" if r.holds else "FALSE"
    if getattr(r, "status", "") in ("undecided", "proved (generic)"):  # inequality goals
        verdict = r.status
    p = r.failure_probability
    extra = f" (failure probability <= {p:.3g})" if p else ""
    timing = f", {r.seconds:.3f} s" if seconds else ""
    return f"{r.goal}: {verdict} [{r.method}{timing}]{extra}"
