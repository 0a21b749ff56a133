"""The benchmark harness: AlphaGeometry problem files proved under a wall-clock limit.

Each problem runs in a forked child process that is killed at the limit (the process timeout
belongs here, not in the library); inside it, the library's deadline at 80% of the limit lets
the probabilistic verdicts stand for exact reductions still running.  The child is a plain
``os.fork`` (not a ``multiprocessing`` process), so that the limit holds in daemonic processes
too: the workers of ``dask worker``, which ``multiprocessing`` forbids to have children.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import statistics
from collections.abc import Callable, Sequence
from dataclasses import replace
from time import perf_counter

# the prover's modules (networkx, flint, ...) are imported before the fork, once per worker
# process: not on every problem's clock
from bracketalg.alphageometry.prove import prove_problem
from bracketalg.alphageometry.syntax import Problem
from bracketalg.deadline import Deadline
from bracketalg.errors import InfeasibleError, InputError
from bracketalg.geometry.strategy import ProblemResult
from bracketalg.geometry.verdicts import PROOF_METHODS, Status
from bracketalg.parallel import map_unordered

__all__ = ["bench_problems", "prove_with_timeout", "summarize"]


def _prove_soft(problem: Problem, seed: int, soft: float | None, progress=None) -> ProblemResult:
    """``prove_problem`` with a soft deadline ``soft`` seconds from now: an exact reduction
    still running then gives way to the probabilistic verdicts (the process is killed at the
    hard limit by :func:`prove_with_timeout`)."""
    try:
        return prove_problem(problem, seed=seed, progress=progress,
                             deadline=Deadline(soft, soft=True))
    except InfeasibleError as exc:  # e.g. no instance off a degenerate case (touching circles)
        return ProblemResult(problem.name, Status.UNDECIDED, 0.0,
                             note=f"no generic instance: {exc}")
    except InputError as exc:
        return ProblemResult(
            problem.name, Status.UNSUPPORTED, 0.0, unsupported=(f"reading error: {exc}",)
        )


def _child(conn, problem: Problem, seed: int, soft: float | None) -> None:
    """The forked child: its verdicts down the pipe, then out (no clean-up of the parent's
    state: ``os._exit``, whatever happened)."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
        conn.send(_prove_soft(problem, seed, soft, lambda r: conn.send(("partial", r))))
        conn.close()
    finally:
        os._exit(0)


def prove_with_timeout(job: tuple) -> ProblemResult:
    """``prove_problem`` under a wall-clock limit (``job = (problem, timeout, seed)``).

    The problem runs in a forked child that is killed at the limit (flint's C code cannot be
    interrupted otherwise); at 80% of it, the child's deadline lets the probabilistic
    verdicts stand for exact reductions still running.  No limit: run here.
    """
    problem, timeout, seed = job
    if not timeout:
        return _prove_soft(problem, seed, None)
    t0 = perf_counter()
    recv, send = multiprocessing.Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:
        recv.close()
        _child(send, problem, seed, 0.8 * timeout)
    send.close()
    partial = None
    try:
        while True:
            left = timeout - (perf_counter() - t0)
            if left <= 0 or not recv.poll(left):
                break
            msg = recv.recv()
            if isinstance(msg, ProblemResult):
                return msg
            partial = msg[1]
    except EOFError:  # the child died without a final answer (e.g. out of memory)
        pass
    finally:
        os.kill(pid, signal.SIGKILL)  # gone already, or stopped at the limit: no zombie
        os.waitpid(pid, 0)
        recv.close()
    if partial is not None:  # the probabilistic verdicts (their time); the exact one unfinished
        return replace(partial, note=f"{partial.note} (stopped at {timeout:g} s)")
    return ProblemResult(
        problem.name, Status.TIMEOUT, perf_counter() - t0, note=f"over {timeout:g} s"
    )


def bench_problems(
    problems: Sequence[Problem],
    *,
    timeout: float | None = 10.0,
    seed: int = 0,
    executor=None,
    progress: Callable[[int, ProblemResult], None] | None = None,
) -> list[ProblemResult]:
    """Every problem's result, in file order, each under :func:`prove_with_timeout`.

    Parameters
    ----------
    problems : sequence of Problem
        As read by :func:`~bracketalg.alphageometry.syntax.read_problems` (``strict=False``:
        a line that cannot be read is an ``unsupported`` result).
    timeout : float or None
        Seconds per problem (a forked process killed at the limit); None: no limit.
    seed : int
        Seed of the random instances.
    executor : concurrent.futures.Executor, optional
        Runs the problems (serial by default).
    progress : callable, optional
        ``progress(index, result)`` as each problem finishes.

    Returns
    -------
    list of ProblemResult
        In the order of ``problems``.

    Examples
    --------
    >>> from bracketalg.alphageometry.syntax import parse_problems
    >>> ps = parse_problems("mid\\na b = segment a b; m = midpoint m a b ? coll a m b")
    >>> [(r.name, str(r.status)) for r in bench_problems(ps, timeout=None)]
    [('mid', 'proved')]
    """
    out: list[ProblemResult | None] = [None] * len(problems)
    jobs = [(p, timeout, seed) for p in problems]
    for i, res in map_unordered(prove_with_timeout, jobs, executor):
        out[i] = res
        if progress is not None:
            progress(i, res)
    return out  # type: ignore[return-value]


def summarize(results: Sequence[ProblemResult]) -> dict:
    """Counts by status, the proved ones by method, the unsupported constructions
    (name -> problems), and the median and maximum seconds of the proved problems."""
    counts = {str(s): sum(r.status == s for r in results) for s in Status}
    missing: dict[str, int] = {}
    for r in results:
        for u in r.unsupported:
            missing[u] = missing.get(u, 0) + 1
    times = [r.seconds for r in results if r.status == Status.PROVED]
    methods = {str(m): sum(r.status == Status.PROVED and r.method == m for r in results)
               for m in PROOF_METHODS}
    return {
        "problems": len(results),
        **counts,
        "proved_by_method": methods,
        "unsupported_constructions": dict(sorted(missing.items(), key=lambda kv: -kv[1])),
        "median_seconds": statistics.median(times) if times else None,
        "max_seconds": max(times) if times else None,
    }

