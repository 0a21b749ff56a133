"""``bracketalg bench-prove FILE...``: prove every problem of AlphaGeometry problem files."""

from __future__ import annotations

import json
import os
import sys

from bracketalg.alphageometry import (
    bench_problems,
    read_problems,
    summarize,
)
from bracketalg.cli import EXIT_INFEASIBLE
from bracketalg.cli._options import (
    SEED,
    executor_from_args,
    executor_parent,
    float_range,
    output_path,
)
from bracketalg.errors import InputError
from bracketalg.fileio import atomic_write_json, read_text
from bracketalg.geometry.verdicts import Method, Status

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
    p = subparsers.add_parser(
        "bench-prove",
        parents=[executor_parent()],
        help="prove the problems of AlphaGeometry problem files and tabulate the results",
        description="For each file: problems, proved, refuted (a goal false: a reading error "
        "on our side), unsupported (with the constructions), undecided, timed out, and the "
        "median/max seconds of the proved problems.",
    )
    p.add_argument(
        "files", nargs="+", metavar="FILE", help="problem file (name line, problem line)"
    )
    p.add_argument("--timeout", type=float_range(0.0, 86400.0), default=10.0,
                   help="seconds per problem, at most 86400 (0: none; default 10)")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the random instances")
    p.add_argument("--json", action="store_true", help="print per-problem results as JSON")
    p.add_argument(
        "-o",
        "--output",
        type=output_path,
        metavar="FILE.json",
        help="also write the JSON report here, atomically after each problem (a run "
        "interrupted later keeps the problems already finished; an unfinished file has "
        '"complete": false)',
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="with --output: keep the problems already finished there (same seed), prove the rest",
    )
    p.add_argument("--quiet", action="store_true", help="no per-problem progress on stderr")
    p.add_argument("--exact", action="store_true",
                   help="exit 3 when a proved problem's verdict is not certified (it rests on "
                        "random instances or the diagram); those problems are named on stderr")
    p.set_defaults(func=run)


class _Finished:
    """A problem's result read back from an earlier report (what the summary needs)."""

    def __init__(self, data: dict):
        self.data = data
        self.name, self.status = str(data["name"]), str(data["status"])
        self.seconds, self.method = float(data["seconds"]), str(data.get("method", ""))
        self.unsupported = tuple(data.get("unsupported", ()))

    def to_json(self) -> dict:
        return self.data


def _previous(args) -> dict[str, dict[str, _Finished]]:
    """The finished problems of ``--output`` by file and name (``--resume``)."""
    if not args.resume:
        return {}
    if not args.output:
        raise InputError("--resume needs --output (the report to continue)")
    if not os.path.exists(args.output):
        return {}
    try:
        old = json.loads(read_text(args.output))
        if old["seed"] != args.seed:
            raise InputError(f"--resume: {args.output} was made with seed {old['seed']}, "
                             f"not {args.seed}")
        return {f: {str(d["name"]): _Finished(d) for d in entry["problems"]}
                for f, entry in old["files"].items()}
    except (ValueError, KeyError, TypeError, AttributeError):
        raise InputError(f"--resume: {args.output} is not a bench-prove report") from None


def run(args) -> int:
    """Prove every problem of ``args.files`` (:func:`bracketalg.alphageometry.bench.bench_problems`)
    and print the table (or the JSON report); progress on stderr.

    The problems of every file are one stream of jobs (no file waits for the last problem of
    the one before); the report is rewritten as each problem finishes."""
    previous = _previous(args)
    files: list[tuple[str, list, dict[int, object]]] = []
    todo: list[tuple[int, int]] = []  # (file, problem) of the problems to prove
    for f in args.files:
        problems = read_problems(f, strict=False)
        old = previous.get(f, {})
        finished: dict[int, object] = {
            i: old[pr.name] for i, pr in enumerate(problems) if pr.name in old
        }
        if finished and not args.quiet:
            print(f"[{f}] {len(finished)} problems kept from {args.output}", file=sys.stderr)
        todo += [(len(files), i) for i in range(len(problems)) if i not in finished]
        files.append((f, problems, finished))

    def report(complete: bool) -> dict:
        return {f: _entry([finished[k] for k in sorted(finished)], complete=complete)
                for f, _, finished in files if finished or complete}

    def progress(j, res):
        f, problems, finished = files[todo[j][0]]
        finished[todo[j][1]] = res
        if not args.quiet:
            print(f"[{f} {len(finished)}/{len(problems)}] {res.name}: {res.status} "
                  f"({res.seconds:.2f} s)", file=sys.stderr, flush=True)
        if args.output:
            atomic_write_json(args.output, {"files": report(False), "seed": args.seed})

    with executor_from_args(args) as ex:
        bench_problems(
            [files[k][1][i] for k, i in todo],
            timeout=args.timeout or None,
            seed=args.seed,
            executor=ex,
            progress=progress,
        )
    everything = [finished[i] for _, problems, finished in files for i in range(len(problems))]
    final = report(True)
    if args.output:
        atomic_write_json(args.output, {"files": final, "seed": args.seed})
    weak = [r.name for r in everything
            if str(r.status) == Status.PROVED and not Method(str(r.method)).certified]
    code = EXIT_INFEASIBLE if args.exact and weak else 0
    if code:
        print(f"not certified ({len(weak)}): {', '.join(weak)}", file=sys.stderr)
    if args.json:
        print(json.dumps({"files": final, "seed": args.seed}, indent=1))
        return code
    head = (
        "file",
        "problems",
        "proved",
        "refuted",
        "unsupported",
        "undecided",
        "timeout",
        "median s",
        "max s",
    )
    print(" | ".join(head))
    for f, r in final.items():
        s = r["summary"]
        med, mx = s["median_seconds"], s["max_seconds"]
        row = [f] + [str(s[k]) for k in head[1:7]]
        row += [f"{med:.3f}" if med is not None else "-", f"{mx:.3f}" if mx is not None else "-"]
        print(" | ".join(row))
        if s["unsupported_constructions"]:
            what = ", ".join(f"{k} ({v})" for k, v in s["unsupported_constructions"].items())
            print(f"    unsupported: {what}")
    return code


def _entry(results, complete: bool) -> dict:
    return {
        "summary": summarize(results),
        "complete": complete,
        "problems": [r.to_json() for r in results],
    }

