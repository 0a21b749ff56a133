"""``bracketalg prove FILE [GOAL ...]``: check goals on a configuration (exit 0/1/2/3)."""

from __future__ import annotations

import json
import sys
import textwrap

from bracketalg.alphageometry import find_problem, prove_problem, read_problems
from bracketalg.cli import EXIT_FALSE, EXIT_INFEASIBLE, EXIT_OK
from bracketalg.cli._options import SEED, int_range
from bracketalg.errors import InfeasibleError, InputError
from bracketalg.geometry.formats.geo import read_configuration
from bracketalg.geometry.goals import parse_goal
from bracketalg.geometry.strategy import Task, decide
from bracketalg.geometry.verdicts import GoalStatus, Method, Status

__all__ = ["exit_status", "register", "result_line", "run", "run_problem"]


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
    p = subparsers.add_parser(
        "prove",
        help="check goals on a configuration",
        description="Check the file's 'prove' goals and/or goals given on the command line "
        "(in .geo syntax, e.g. 'collinear A B C').  Exit status 0 when every goal holds, 1 when "
        "one does not, 2 on bad input, 3 when there is no verdict: a goal undecided, or the "
        "configuration cannot be realized at all (nothing is refuted then).",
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
    p.add_argument("--verbose", action="store_true",
                   help="when no constructive order exists, print every failure of the search")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instances")
    p.add_argument("--trials", type=int_range(1, 10_000), default=2,
                   help="random instances per goal (1 to 10000; default 2)")
    p.add_argument("--no-gauge", dest="gauge", action="store_false",
                   help="do not fix the coordinates of the first free points (the gauge the "
                   "configuration's symmetry group allows): every free coordinate a parameter; "
                   "the same verdicts, larger reductions")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--exact", action="store_true",
                      help="accept certified verdicts only (exact reduction or deterministic "
                      "check): a proof that rests on random instances or the diagram exits 3")
    mode.add_argument("--probabilistic", action="store_true", help="never reduce symbolically")
    p.set_defaults(func=run)


def run(args) -> int:
    """Decide the goals (:func:`bracketalg.geometry.strategy.decide`); exit 0 when proved."""
    if args.format == "alphageometry":
        return run_problem(args)
    return _run_configuration(args)


def _run_configuration(args) -> int:
    """A native configuration file's goals (and those of the command line)."""
    config = read_configuration(args.file)
    goals = list(config.goals) + [parse_goal(g, config) for g in args.goals]
    if not goals:
        raise InputError(
            f"{args.file}: no goals (add 'prove ...' lines or give goals on the command line)"
        )
    exact = False if args.probabilistic else "auto"
    res = decide(Task.of(config, goals, gauge=args.gauge), seed=args.seed, trials=args.trials,
                 exact=exact)
    if res.no_order:  # not a verdict on the goals: the configuration has no realization
        if args.verbose:
            print(res.trace, file=sys.stderr)
        raise InfeasibleError(f"{args.file}: {res.note}")
    if args.json:
        print(json.dumps({"goals": [r.to_json() for r in res.goals], "seed": args.seed,
                          "status": str(res.status), "method": str(res.method),
                          "note": res.note}, indent=1))
        return exit_status(res, args.exact)
    if res.status != Status.PROVED:
        print(f"{res.name}: {res.status} [{res.method or '-'}, {res.seconds:.3f} s]")
        if res.note:
            print(textwrap.indent(res.note, "    "))
    for r in res.goals:
        print(result_line(r))
        if getattr(r, "note", None):
            print(f"    note: {r.note}")
        for c in r.nondegeneracy:
            print(f"    provided {c}")
        if getattr(r, "counterexample", None):
            pts = ", ".join(
                f"{n}=({', '.join(f'{x:.6g}' if isinstance(x, float) else str(x) for x in v)})"
                for n, v in r.counterexample["points"].items()
            )
            print(f"    counterexample over {r.counterexample['field']}: {pts}")
    return exit_status(res, args.exact)


def run_problem(args) -> int:
    """``bracketalg prove --format alphageometry FILE [--name NAME]``: exit 0 when proved."""
    if args.goals:
        raise InputError("with --format alphageometry the goals come from the problem line")
    problem = find_problem(read_problems(args.file), args.name)
    exact = False if args.probabilistic else "auto"
    res = prove_problem(problem, seed=args.seed, trials=args.trials, exact=exact,
                        gauge=args.gauge)
    if args.json:
        print(json.dumps({**res.to_json(), "seed": args.seed}, indent=1))
        return exit_status(res, args.exact)
    print(f"{res.name}: {res.status} [{res.method or '-'}, {res.seconds:.3f} s]")
    if res.unsupported:
        print(f"    unsupported: {', '.join(res.unsupported)}")
    if res.note:
        print(f"    {res.note}")
    for g in res.goals:
        print(f"  {result_line(g, seconds=False)}")
        for c in g.nondegeneracy:
            print(f"    provided {c}")
    return exit_status(res, args.exact)


def exit_status(res, certified: bool = False) -> int:
    """0 proved, 1 refuted (a goal does not hold: the problem is refuted, or a goal has a
    counterexample, a realization of the configuration where it fails), 3 no verdict
    (unsupported, undecided, timed out: nothing is refuted; with ``certified``, also a proof
    whose method is not :attr:`~bracketalg.geometry.verdicts.Method.certified`, said on
    stderr)."""
    if res.status == Status.PROVED:
        if certified and not Method(res.method).certified:
            print(f"{res.name}: proved by the {res.method} method only, not certified",
                  file=sys.stderr)
            return EXIT_INFEASIBLE
        return EXIT_OK
    if res.status == Status.REFUTED or any(
        getattr(g, "counterexample", None) and not g.holds for g in res.goals
    ):
        return EXIT_FALSE
    return EXIT_INFEASIBLE


def result_line(r, seconds: bool = True) -> str:
    """One goal's verdict: ``GOAL: holds|FALSE [method, time] (failure probability <= …)``."""
    verdict = "holds" if r.holds else "FALSE"
    if r.status in (GoalStatus.UNDECIDED, GoalStatus.PROVED_GENERIC):  # inequality goals
        verdict = str(r.status)
    p = r.failure_probability
    extra = f" (failure probability <= {p:.3g})" if p else ""
    timing = f", {r.seconds:.3f} s" if seconds else ""
    return f"{r.goal}: {verdict} [{r.method}{timing}]{extra}"
