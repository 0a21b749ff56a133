"""``alphageometry.bench``: the per-problem time limit holds in a daemonic process (a
``dask worker``), where ``multiprocessing`` forbids children."""

from __future__ import annotations

import multiprocessing
import time

from bracketalg.alphageometry.bench import prove_with_timeout
from bracketalg.alphageometry.syntax import parse_problems
from bracketalg.geometry.verdicts import Method, Status

# 1995_p1 of Newclid's large examples: several seconds, the first verdict after a second
SLOW = ("slow\na b = segment a b; c = s_angle b a c 30o; h = orthocenter h a b c; "
        "m = midpoint m b c; t = eqdistance t m m h, on_line t h m "
        "? rconst a t b c 2/1; perp h a b c")


def _limited(conn, timeout: float) -> None:
    (problem,) = parse_problems(SLOW)
    t = time.perf_counter()
    res = prove_with_timeout((problem, timeout, 0))
    conn.send((multiprocessing.current_process().daemon, res.status, res.method,
               time.perf_counter() - t))


def test_the_time_limit_holds_in_a_daemonic_process():
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_limited, args=(send, 0.5), daemon=True)
    proc.start()
    assert recv.poll(30)
    daemon, status, method, wall = recv.recv()
    proc.join()
    assert daemon  # where multiprocessing.Process.start would refuse
    # no certified proof within the limit (it takes seconds): a timeout, or the
    # probabilistic verdict with the exact reduction cut off (at 80 % or at the limit)
    assert status == Status.TIMEOUT or not Method(str(method)).certified
    assert wall < 2.5
