"""``bracketalg discover FILE --degree D``: theorems of a configuration, component by component."""

from __future__ import annotations

import json
import os
import sys
import time

from bracketalg.cli._options import (
    SEED,
    executor_choice,
    executor_parent,
    int_range,
    output_path,
)
from bracketalg.errors import InputError, SchemaError, SourceLocation
from bracketalg.fileio import atomic_write_json, atomic_write_text, read_text
from bracketalg.geometry.brackets import reserved_aliases
from bracketalg.geometry.cayley.discovered import CayleyScope
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.discover import (
    GROUPS,
    VERIFICATIONS,
    ComponentResult,
    Discovery,
    Relation,
    discover,
)
from bracketalg.parallel import make_executor
from bracketalg.progress import Progress

__all__ = ["register", "run"]


def register(subparsers) -> None:
    """Add the command's sub-parser to ``subparsers``."""
    p = subparsers.add_parser(
        "discover", parents=[executor_parent()],
        help="discover the bracket relations (theorems) of a configuration",
        description="Search every homogeneous component of degree <= D of the bracket algebra "
        "for relations that hold on the configuration (Bondyfalat-Mourrain-Papadopoulo, 4.2).")
    p.add_argument("file", help="configuration (.geo or .mpl)")
    p.add_argument("--degree", type=int_range(1, 100), required=True,
                   help="largest number of factors (1 to 100)")
    p.add_argument("--group", choices=GROUPS, default="projective",
                   help="projective: points only; affine: + H; euclidean: + I, J (plane) "
                   "or + H, Q (space)")
    p.add_argument("--points", help="comma-separated subset of the points (default: all)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--explain", action="store_true",
                   help="text mode: show each relation with its Cayley factorization, its "
                   "reading in words and the goal that proves it")
    p.add_argument("--output", type=output_path,
                   help="also write the JSON here, rewritten as components finish")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--verify", choices=VERIFICATIONS, default="auto",
                   help="check every relation: exact (symbolic reduction by the reductor set), "
                   "probabilistic (fresh instances), auto (exact for small configurations), none")
    p.add_argument("--fast", action="store_true", help="the same as --verify none")
    p.add_argument("--max-monomials", type=int_range(1), default=500_000,
                   help="refuse a degree with more monomials than this (default 500000)")
    p.add_argument("--resume", action="store_true",
                   help="with --output: continue the result of the same request found there "
                   "(file, degree, group, points, seed, verification): the components it "
                   "holds are kept, the others computed; a finished one is reused")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run, force_options={"max_monomials": "--max-monomials"})


#: a partial ``--output`` is rewritten at most every this many seconds (each write is the
#: whole file, synced: 2 MB for the arcades at degree 2 on p1..p10, ~15 ms of I/O) ...
_CHECKPOINT_SECONDS = 2.0
#: ... and at most this share of the time (it runs in the parent beside the workers)
_CHECKPOINT_SHARE = 0.05


class _Stream:
    """Progress on stderr and the partial result rewritten (atomically) to ``--output``.

    Each component's JSON is encoded once, when it arrives: a checkpoint joins the texts
    (re-encoding the whole result, 2 MB for the arcades at degree 2 on p1..p10, took ~0.2 s
    of the parent's CPU per write, beside the workers)."""

    def __init__(self, args, group: str, names: tuple[tuple[str, str], ...] = ()):
        self.args, self.group, self.names = args, group, names
        self.done: list[ComponentResult] = []
        self.texts: list[str] = []  # the components' JSON, as they finished
        self.hypotheses: list[str] = []  # the JSON of their hypotheses
        self.last_write = 0.0
        self.write_seconds = 0.0  # the last write's duration
        self.found = 0
        self.start = time.perf_counter()
        self.bar = Progress("discover", unit="component", quiet=args.quiet)

    def __call__(self, result: ComponentResult, done: int, total: int) -> None:
        self.done.append(result)
        if self.args.output:
            part = Discovery((result,), self.args.seed, 0.0, self.group, self.names).to_json()
            self.texts += map(json.dumps, part["components"])
            self.hypotheses += map(json.dumps, part["hypotheses"])
        self.found += sum(1 for r in result.relations if not r.hypothesis)
        self.bar.total = total
        self.bar.update(status=f"degree {result.degree}, {self.found} relations")
        now = time.perf_counter()
        wait = max(_CHECKPOINT_SECONDS, self.write_seconds / _CHECKPOINT_SHARE)
        if self.args.output and (now - self.last_write > wait or done == total):
            self.write(complete=False)
            self.last_write = time.perf_counter()
            self.write_seconds = self.last_write - now

    def write(self, complete: bool, final: Discovery | None = None) -> None:
        """The final result (``final``), or the components finished so far (the JSON of
        :meth:`Discovery.to_json`, as if they were the whole result)."""
        if final is not None:
            atomic_write_json(self.args.output, dict(final.to_json(), complete=complete,
                                                     request=_request(self.args)))
            return
        rest = json.dumps({"group": self.group, "seed": self.args.seed,
                           "seconds": round(time.perf_counter() - self.start, 3),
                           "complete": complete, "request": _request(self.args)})
        atomic_write_text(self.args.output,
                          '{"components": [\n' + ",\n".join(self.texts) + '\n],\n'
                          '"hypotheses": [\n' + ",\n".join(self.hypotheses) + '\n],\n'
                          + rest[1:] + "\n")


def _request(args) -> dict:
    """What a result answers (a resumed output must answer the same)."""
    return {"file": str(args.file), "degree": args.degree, "group": args.group,
            "points": args.points, "seed": args.seed,
            "verify": "none" if args.fast else args.verify}


def _saved(args) -> dict | None:
    """The result of this request in ``--output`` (finished or not), if there is one."""
    if not args.resume:
        return None
    if not args.output:
        raise InputError("--resume needs --output (the result to continue)")
    if not os.path.exists(args.output):
        return None
    try:
        old = json.loads(read_text(args.output))
    except json.JSONDecodeError as exc:
        raise InputError(f"--resume: not a discover result (not JSON: {exc.msg})",
                         SourceLocation(str(args.output), exc.lineno, exc.colno)) from None
    except (ValueError, RecursionError) as exc:  # an integer too long, nesting too deep
        raise InputError(f"--resume: {args.output} is not a discover result ({exc})") from None
    if not isinstance(old, dict) or old.get("request") != _request(args):
        raise InputError(f"--resume: {args.output} holds the result of another request")
    return old


def run(args) -> int:
    """Discover the relations (:func:`bracketalg.geometry.discover.discover`) and print them."""
    config = read_configuration(args.file)
    points = [x.strip() for x in args.points.split(",") if x.strip()] if args.points else None
    old = _saved(args)
    if old is not None and old.get("complete") is True:
        print(f"bracketalg discover: {args.output} already holds this result: not recomputed",
              file=sys.stderr)
        if args.json:
            print(json.dumps(old, indent=1))
        else:
            _print_saved(old, args.degree)
        return 0
    choice = executor_choice(args)  # before the work: contradictory options are refused
    names = tuple((a, u) for u, a in reserved_aliases(o.name for o in config.objects).items())
    stream = _Stream(args, args.group, names)
    with stream.bar, make_executor(choice.kind, choice.workers,
                                                  choice.scheduler) as executor:
        try:
            result = discover(config, args.degree, group=args.group, points=points,
                              executor=executor, seed=args.seed,
                              verification="none" if args.fast else args.verify,
                              on_result=stream, max_monomials=args.max_monomials,
                              cayley=CayleyScope.ALL if args.explain else CayleyScope.UNREAD,
                              resume=old)
        except SchemaError as exc:  # only the resumed file is read as a schema here
            raise SchemaError(f"--resume: {args.output}: {exc.message}") from None
        except KeyboardInterrupt:  # keep every finished component for --resume
            if args.output and stream.done:
                stream.write(complete=False)
            raise
    if old is not None:
        kept = len(old.get("components") or ())
        print(f"bracketalg discover: resumed {args.output}: {kept} components kept, "
              f"{len(result.components) - kept} computed", file=sys.stderr)
    if args.output:
        stream.write(complete=True, final=result)
    if args.json:
        print(json.dumps(dict(result.to_json(), complete=True), indent=1))
        return 0
    print(f"{len(result.components)} components of degree <= {args.degree} ({args.group}), "
          f"seed {result.seed}, {result.seconds:.2f} s")
    show = result.show
    for c in result.components:
        for r in c.relations:
            if r.hypothesis:
                continue
            note = ("" if r.verified is None else f"  [verified: {r.verification}]"
                    if r.verified else "  [VERIFICATION FAILED]")
            print(f"{show(_reading(r), False)}: {show(str(r.relation))} = 0{note}")
            if args.explain:
                _explain(r, show)
            for e in r.equivalent:
                print(f"    = {show(e.interpretation or '(no reading)', False)}: "
                      f"{show(str(e.relation))}")
    hyps = result.hypotheses
    if hyps:
        print(f"implied by the hypotheses ({len(hyps)}):")
        for r in hyps:
            print(f"    {show(_reading(r), False)}: {show(str(r.relation))} = 0")
    return 0


def _reading(r: Relation) -> str:
    if r.interpretation:
        return r.interpretation
    if r.cayley is not None and r.cayley.reading:
        return r.cayley.reading
    return "(no reading)"


def _explain(r: Relation, show) -> None:
    """The Cayley factorization of a relation, its reading and goal (``--explain``)."""
    cay = r.cayley
    if cay is None:
        return
    if cay.expression is None:
        print(f"    Cayley: {show(cay.note, False)}")
        return
    of = "" if cay.of == str(r.relation) else f" (of the equivalent form {show(cay.of)})"
    print(f"    Cayley: {show(cay.expression)} = 0{of}")
    print(f"    reads: {show(cay.reading, False)}")
    goal = cay.goal or ""
    print(f"    prove: {show(goal, goal.startswith('bracket'))}")


def _print_saved(data: dict, degree: int) -> None:
    """The text report of a finished discovery read back from its JSON (``--resume``)."""
    print(f"{len(data['components'])} components of degree <= {degree} ({data['group']}), "
          f"seed {data['seed']}, {data['seconds']:.2f} s")
    for c in data["components"]:
        for r in c["relations"]:  # the components' JSON leaves the hypotheses out
            note = ("" if r["verified"] is None else f"  [verified: {r['verification']}]"
                    if r["verified"] else "  [VERIFICATION FAILED]")
            reading = r["interpretation"] or r.get("reading") or "(no reading)"
            print(f"{reading}: {r['relation']} = 0{note}")
            for e in r["equivalent"]:
                print(f"    = {e['interpretation'] or '(no reading)'}: {e['relation']}")
    hyps = data["hypotheses"]
    if hyps:
        print(f"implied by the hypotheses ({len(hyps)}):")
        for r in hyps:
            print(f"    {r['interpretation'] or r.get('reading') or '(no reading)'}: "
                  f"{r['relation']} = 0")
