"""Run independent jobs on a serial loop, a local process pool or a Dask cluster.

The library never creates hidden pools: callers pass an executor (or ``None`` for serial
execution in the calling process), and :func:`map_unordered` ships the work to it:

* **batched**: items are grouped into batches whose compute time approaches
  ``batch_seconds`` (measured on the workers as the run goes), so that the fixed cost of a
  task (a few milliseconds on Dask, a fraction of one in a local pool) stays a small share;
* **shared input sent once**: ``shared=`` is scattered to every Dask worker once
  (``Client.scatter(broadcast=True)``, under a key of its own: a key named by the content
  could still be in release by the map before, which cancels the tasks of this one), or
  written once to a file that each pool process reads once and keeps (a per-worker cache
  keyed by the content's SHA-256);
* **streamed**: results come back as batches finish, with a bounded number of batches in
  flight, so that progress, checkpoints and Ctrl-C keep working (a closed or interrupted map
  cancels what has not started);
* **retried**: a batch whose worker died (a process pool broken by a killed process; a Dask
  worker lost) runs again, up to ``retries`` times, instead of being dropped.  Errors raised
  by the job itself are not retried: they are deterministic and reach the caller once.

:func:`make_executor` builds the executors of the CLI's ``--executor serial|processes|dask``.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

from bracketalg.errors import ServiceError

__all__ = [
    "DEFAULT_BATCH_SECONDS",
    "DEFAULT_DASK_BATCH_SECONDS",
    "DEFAULT_CONNECT_TIMEOUT",
    "DEFAULT_RETRIES",
    "EXECUTOR_KINDS",
    "MapStats",
    "ProcessPool",
    "SerialExecutor",
    "WorkersLostError",
    "make_executor",
    "map_unordered",
    "recording",
    "worker_count",
]

DEFAULT_CONNECT_TIMEOUT = 10.0
"""Seconds :func:`make_executor` waits for a Dask scheduler before giving up."""

DEFAULT_BATCH_SECONDS = 0.25
"""Compute time :func:`map_unordered` aims at per task on a process pool (~1 ms per task)."""

DEFAULT_DASK_BATCH_SECONDS = 0.5
"""Compute time aimed at per task on Dask, whose tasks cost 2-10 ms each: ~1 %."""

DEFAULT_RETRIES = 2
"""How many times a batch whose worker was lost runs again before the map gives up."""

EXECUTOR_KINDS = ("serial", "processes", "dask")
"""The kinds :func:`make_executor` builds."""

T = TypeVar("T")
R = TypeVar("R")


class WorkersLostError(ServiceError):
    """A batch lost its worker more often than the retries allow (a job that kills its
    process, a machine that keeps failing)."""


class SerialExecutor(Executor):
    """An executor that runs each job immediately in the calling process."""

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future[R]:
        future: Future[R] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the future carries it to the caller
            future.set_exception(exc)
        return future


_LIMITS: list = []  # the BLAS thread limit of a pool process, kept alive


def _pool_process_start() -> None:
    """A pool process leaves Ctrl-C to the parent, which stops it (no traceback each), and
    runs its BLAS on one thread, as Dask's workers do (``OPENBLAS_NUM_THREADS=1``): N
    processes of N-threaded BLAS oversubscribe the cores (the optional ``threadpoolctl``
    sets it in a forked process, where the variable comes too late)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        from threadpoolctl import threadpool_limits  # type: ignore[import-not-found]
    except ImportError:  # pragma: no cover - optional
        return
    _LIMITS.append(threadpool_limits(limits=1, user_api="blas"))


class ProcessPool(Executor):
    """A local process pool that can be started again after one of its processes died
    (``concurrent.futures`` marks the whole pool broken then).

    Its processes ignore Ctrl-C (the parent handles it and terminates them) and run their
    BLAS on one thread each.
    """

    def __init__(self, workers: int):
        self.workers = max(1, int(workers))
        self._pool = self._start()
        self.restarts = 0
        self.generation = 0  # which pool: one more at each restart
        self._lock = threading.Lock()  # several threads' maps may share the pool

    def _start(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self.workers, initializer=_pool_process_start)

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future[R]:
        with self._lock:
            return self._pool.submit(fn, *args, **kwargs)

    def restart(self, seen: int | None = None) -> None:
        """Replace a broken pool by a fresh one (its pending jobs are lost: resubmit them).
        ``seen``: the :attr:`generation` whose pool the caller found broken; when another
        caller (a map on another thread) has replaced it already, nothing is done."""
        with self._lock:
            if seen is not None and seen != self.generation:
                return
            self._stop(wait=False)
            self._pool = self._start()
            self.restarts += 1
            self.generation += 1

    def _stop(self, wait: bool) -> None:
        processes = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        if not wait:
            for proc in processes:  # running jobs too: nobody waits for them any more
                if proc.is_alive():
                    proc.terminate()
        self._pool.shutdown(wait=True)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if cancel_futures or not wait:
            self._stop(wait=False)
        else:
            self._pool.shutdown(wait=True)


@dataclass
class MapStats:
    """What a :func:`map_unordered` run cost: filled in as it goes.

    ``compute`` is the seconds the workers spent in the job function (measured there), and
    ``cpu`` the CPU seconds of it (``time.thread_time`` of the thread running the job: below
    ``compute`` when a worker waited for a core; not ``process_time``, which also counts the
    process's other threads -- a BLAS pool spinning in a fresh worker, the catalog's kernel
    thread beside a serial map); ``wall`` the seconds from the first submission to the last result;
    ``retried`` the batches submitted again after their worker was lost.
    """

    items: int = 0
    batches: int = 0
    compute: float = 0.0
    cpu: float = 0.0
    wall: float = 0.0
    retried: int = 0
    workers: int = 1

    def overhead_per_batch(self) -> float:
        """Seconds per batch not spent computing (``workers x wall - compute``, over the
        batches): shipping, scheduling and idle workers together, so an upper bound."""
        return max(0.0, self.workers * self.wall - self.compute) / max(1, self.batches)

    def overhead_fraction(self) -> float:
        """The share of the workers' time not spent computing, in [0, 1]."""
        total = self.workers * self.wall
        return max(0.0, total - self.compute) / total if total > 0 else 0.0


class _Nothing:
    """No shared value (one object in every process: pickled by name)."""

    def __reduce__(self) -> str:
        return "_NOTHING"


_NOTHING: Any = _Nothing()

_RECORDERS: list[list[MapStats]] = []


@contextmanager
def recording() -> Iterator[list[MapStats]]:
    """Collect the :class:`MapStats` of every :func:`map_unordered` run inside the block
    (for benchmarks: how many tasks a command made, how long they computed).

    >>> with recording() as runs:
    ...     _ = list(map_unordered(abs, [-1, 2]))
    >>> [(r.items, r.batches) for r in runs]
    [(2, 2)]
    """
    runs: list[MapStats] = []
    _RECORDERS.append(runs)
    try:
        yield runs
    finally:
        _RECORDERS.remove(runs)


@dataclass(frozen=True)
class _SharedFile:
    """A shared value a pool process reads from ``path`` once (then from its cache)."""

    path: str
    digest: str


_CACHE: dict[str, Any] = {}  # digest -> value, in each pool process
_CACHE_SIZE = 4


def _resolve(shared: Any) -> Any:
    if not isinstance(shared, _SharedFile):
        return shared
    value = _CACHE.get(shared.digest, _NOTHING)
    if value is _NOTHING:
        with open(shared.path, "rb") as fh:
            value = pickle.load(fh)
        while len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[shared.digest] = value
    return value


@dataclass
class _Outcome:
    """A batch's results, its compute seconds and the job's own error, if one was raised
    (carried as a value, so that only a lost worker counts as a failed task)."""

    results: list
    seconds: float
    error: BaseException | None = None
    cpu: float = 0.0


def _run_batch(fn: Callable, shared: Any, batch: tuple[tuple[int, Any], ...]) -> _Outcome:
    value = _resolve(shared)
    start, cpu = time.perf_counter(), time.thread_time()
    out: list = []
    error = None
    try:
        for i, item in batch:
            out.append((i, fn(item) if value is _NOTHING else fn(value, item)))
    except Exception as exc:  # noqa: BLE001 - raised again by the caller, once
        error = exc
    return _Outcome(out, time.perf_counter() - start, error, time.thread_time() - cpu)


def _is_dask(executor: Any) -> bool:
    return not isinstance(executor, Executor) and hasattr(executor, "scatter")


def map_unordered(
    fn: Callable[..., R],
    items: Iterable[T],
    executor: Any = None,
    *,
    shared: Any = _NOTHING,
    cost: Callable[[T], float] | None = None,
    batch_size: int | None = None,
    batch_seconds: float | None = None,
    retries: int = DEFAULT_RETRIES,
    stats: MapStats | None = None,
) -> Iterator[tuple[int, R]]:
    """Yield ``(index, fn(item))`` as jobs finish (in order for the serial executor).

    Parameters
    ----------
    fn : callable
        ``fn(item)``, or ``fn(shared, item)`` when ``shared`` is given.  For a process pool
        or a Dask cluster it must be picklable (a module-level function).
    items : iterable
        The inputs; each is one job.
    executor : None, SerialExecutor, concurrent.futures.Executor or distributed.Client
        Where the jobs run (``None``: here, in order).
    shared : optional
        A value every job needs (a catalog, a context): sent to each worker once.
    cost : callable, optional
        ``cost(item)``: an estimate of the item's compute time (any unit, non-negative).
        The items are then submitted longest first (so that no long job starts last,
        alone on one worker) and batched by estimated cost rather than by count.
    batch_size : int, optional
        Items per task; by default chosen as the run goes so that a batch computes for about
        ``batch_seconds``.
    batch_seconds : float, optional
        The compute time aimed at per task: :data:`DEFAULT_BATCH_SECONDS` on a process
        pool, :data:`DEFAULT_DASK_BATCH_SECONDS` on Dask (whose tasks cost more).
    retries : int
        How many times a batch runs again after losing its worker.
    stats : MapStats, optional
        Filled in with the run's counts and seconds.

    Returns
    -------
    iterator of (int, object)
        Every index of ``items`` exactly once, as its job finishes.

    Raises
    ------
    WorkersLostError
        A batch lost its worker more than ``retries`` times.
    Exception
        The first error raised by ``fn`` (the other jobs are cancelled).

    Examples
    --------
    >>> sorted(map_unordered(pow, [3, 4], shared=2))  # pow(2, item)
    [(0, 8), (1, 16)]
    >>> [i for i, _ in map_unordered(abs, [1, 5, 3], cost=float)]  # serial: in order
    [0, 1, 2]
    """
    items = list(items)
    stats = stats if stats is not None else MapStats()
    stats.items, stats.workers = len(items), worker_count(executor)
    for runs in _RECORDERS:
        runs.append(stats)
    start = time.perf_counter()
    if executor is None or isinstance(executor, SerialExecutor):
        for i, item in enumerate(items):
            t, cpu = time.perf_counter(), time.thread_time()
            result = fn(item) if shared is _NOTHING else fn(shared, item)
            stats.compute += time.perf_counter() - t
            stats.cpu += time.thread_time() - cpu
            stats.batches += 1
            stats.wall = time.perf_counter() - start
            yield i, result
        return
    backend = _DaskBackend(executor, retries) if _is_dask(executor) else _PoolBackend(executor)
    if batch_seconds is None:
        batch_seconds = backend.batch_seconds
    weights = [1.0] * len(items) if cost is None else [max(0.0, float(cost(x))) for x in items]
    if not any(weights):  # nothing to tell the items apart: count them
        weights = [1.0] * len(items)
    batcher = _Batcher(weights, stats.workers, batch_size, batch_seconds,
                       longest_first=cost is not None)
    yield from _stream(fn, items, backend, backend.share(shared), batcher, retries, stats,
                       start)


class _Batcher:
    """Cuts the items into batches: one item each at first, then as many as take about
    ``target`` seconds at the compute time per unit of weight measured so far, never more
    than a share of the weight left (so that every worker has some of the tail, and the
    batches shrink towards the end).  ``longest_first``: in decreasing weight."""

    def __init__(self, weights: list[float], workers: int, size: int | None, target: float,
                 longest_first: bool = False):
        n = len(weights)
        self.order = sorted(range(n), key=lambda i: -weights[i]) if longest_first else range(n)
        self.weights, self.workers, self.size, self.target = weights, workers, size, target
        self.next, self.left = 0, sum(weights)
        self.weight_done, self.seconds = 0.0, 0.0

    def learn(self, batch: tuple[int, ...], outcome: _Outcome) -> None:
        self.weight_done += sum(self.weights[i] for i in batch)
        self.seconds += outcome.seconds

    def take(self) -> tuple[int, ...] | None:
        n = len(self.order)
        if self.next >= n:
            return None
        if self.size is not None:
            count = self.size
        elif self.seconds <= 0 or self.weight_done <= 0:
            count = 1  # nothing measured yet: one item per task
        else:
            budget = min(self.target * self.weight_done / self.seconds,
                         self.left / (2 * self.workers))
            count, total = 0, 0.0
            while self.next + count < n:
                w = self.weights[self.order[self.next + count]]
                if count and total + w > budget:
                    break
                total += w
                count += 1
        batch = tuple(self.order[self.next:self.next + max(1, count)])
        self.next += len(batch)
        self.left -= sum(self.weights[i] for i in batch)
        return batch


class _Lost(Exception):
    """A task's worker was lost before it returned (the backend's signal to the stream)."""


class _PoolBackend:
    """A ``concurrent.futures`` executor: the shared value in a file read once per process;
    a broken pool (a process killed) loses every pending task and is restarted."""

    batch_seconds = DEFAULT_BATCH_SECONDS

    def __init__(self, executor: Executor):
        self.executor, self.cleanup = executor, None
        self.generation = 0

    def share(self, shared: Any) -> Any:
        if shared is _NOTHING or not isinstance(self.executor,
                                                (ProcessPool, ProcessPoolExecutor)):
            return shared
        payload = pickle.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)
        fd, path = tempfile.mkstemp(prefix="bracketalg-shared-", suffix=".pkl")
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
        self.cleanup = path
        return _SharedFile(path, hashlib.sha256(payload).hexdigest())

    def submit(self, *args: Any) -> Future:
        # the pool this map submitted to last (a restart by another map's thread is not
        # repeated: see ProcessPool.restart)
        self.generation = (self.executor.generation if isinstance(self.executor, ProcessPool)
                           else 0)
        return self.executor.submit(_run_batch, *args)

    def wait(self, futures: list) -> list:
        return list(wait(futures, return_when=FIRST_COMPLETED).done)

    def outcome(self, future: Future) -> _Outcome:
        try:
            return future.result()
        except BrokenProcessPool:
            raise _Lost from None

    def recover(self, pending: dict) -> list:
        """The tasks lost with a worker besides the finished ones: a broken pool fails every
        pending task; it is restarted (or the map stops, for a pool that cannot be)."""
        if not isinstance(self.executor, ProcessPool):
            raise WorkersLostError("a worker process died and this pool cannot be restarted")
        lost = list(pending.values())
        pending.clear()
        self.executor.restart(seen=self.generation)
        return lost

    def close(self, pending: list) -> None:
        for fut in pending:
            fut.cancel()
        if self.cleanup is not None:
            os.unlink(self.cleanup)


class _DaskBackend:
    """A ``distributed.Client``: the shared value scattered to every worker once; results
    collected with the completions (no round trip per result); a lost worker loses only its
    own tasks (the scheduler has rescheduled the others)."""

    batch_seconds = DEFAULT_DASK_BATCH_SECONDS

    def __init__(self, client: Any, retries: int):
        from distributed import KilledWorker, as_completed  # type: ignore[import-not-found]

        self.client, self.retries, self.killed = client, retries, KilledWorker
        self.done = as_completed(with_results=True, raise_errors=False)
        self.results: dict = {}

    def share(self, shared: Any) -> Any:
        if shared is _NOTHING:
            return shared
        # in a list: a tuple or dict would be scattered element by element; hash=False: a
        # key of its own (the same key as the map before's, being released, cancels tasks)
        return self.client.scatter([shared], broadcast=True, hash=False)[0]

    def submit(self, *args: Any) -> Any:
        # pure=False: no hashing of the arguments; retries: a task that erred without an
        # outcome (its worker lost, the scheduler's own rescheduling spent) runs again
        fut = self.client.submit(_run_batch, *args, pure=False, retries=self.retries)
        self.done.add(fut)
        return fut

    def wait(self, futures: list) -> list:
        out = []
        for fut, result in self.done.next_batch(block=True):
            self.results[fut] = result
            out.append(fut)
        return out

    def outcome(self, future: Any) -> _Outcome:
        result = self.results.pop(future)
        if future.status == "finished":
            return result
        if future.status == "error" and not isinstance(result[1], self.killed):
            raise result[1]  # not a lost worker: shipping or unpickling failed
        raise _Lost  # KilledWorker, or cancelled by a restart of the cluster

    def recover(self, pending: dict) -> list:
        return []

    def close(self, pending: list) -> None:
        self.done.clear()
        if pending:
            self.client.cancel(pending)


def _stream(fn, items, backend, shared, batcher, retries, stats, start):
    """The loop of every executor but the serial one: at most 2 tasks per worker in
    flight, results delivered as tasks finish, lost tasks submitted again."""
    pending: dict[Any, tuple[int, ...]] = {}
    attempts: dict[tuple[int, ...], int] = {}

    def submit(batch: tuple[int, ...]) -> None:
        pending[backend.submit(fn, shared, tuple((i, items[i]) for i in batch))] = batch

    try:
        while True:
            while len(pending) < 2 * stats.workers:
                batch = batcher.take()
                if batch is None:
                    break
                submit(batch)
            if not pending:
                break
            lost = []
            done = set(backend.wait(list(pending)))
            for fut in [f for f in pending if f in done]:  # in the order of submission
                batch = pending.pop(fut)
                try:
                    outcome = backend.outcome(fut)
                except _Lost:
                    lost.append(batch)
                    continue
                batcher.learn(batch, outcome)
                stats.batches += 1
                stats.compute += outcome.seconds
                stats.cpu += outcome.cpu
                stats.wall = time.perf_counter() - start
                yield from outcome.results
                if outcome.error is not None:
                    raise outcome.error
            if lost:
                lost += backend.recover(pending)
                for batch in lost:
                    attempts[batch] = attempts.get(batch, 0) + 1
                    if attempts[batch] > retries:
                        raise WorkersLostError(
                            f"the jobs {', '.join(map(str, batch[:5]))}"
                            f"{', ...' if len(batch) > 5 else ''} lost their worker "
                            f"{attempts[batch]} times (retries: {retries})")
                stats.retried += len(lost)
                for batch in sorted(lost):
                    submit(batch)
    finally:
        backend.close(list(pending))


def worker_count(executor: Any) -> int:
    """How many jobs ``executor`` runs at once: 1 for ``None`` and :class:`SerialExecutor`,
    the pool size of a ``concurrent.futures`` pool, the total threads of a Dask client.

    >>> worker_count(None), worker_count(SerialExecutor())
    (1, 1)
    """
    if executor is None or isinstance(executor, SerialExecutor):
        return 1
    if isinstance(executor, ProcessPool):
        return executor.workers
    nthreads = getattr(executor, "nthreads", None)  # distributed.Client
    if callable(nthreads):
        return max(1, sum(nthreads().values()))
    return max(1, int(getattr(executor, "_max_workers", 1) or 1))


@contextmanager
def make_executor(kind: str = "serial", workers: int | None = None,
                  scheduler: str | None = None,
                  connect_timeout: float = DEFAULT_CONNECT_TIMEOUT,
                  processes: bool = True):
    """Context manager giving an executor: ``serial``, ``processes`` or ``dask``.

    Parameters
    ----------
    kind : {"serial", "processes", "dask"}
        ``processes``: a :class:`ProcessPool` of ``workers`` processes.  ``dask``: a client of
        the scheduler at ``scheduler``, or (without one) of a local cluster of ``workers``
        single-threaded worker processes (threads of this process with
        ``processes=False``).  Needs the ``dask`` extra (``pip install 'bracketalg[dask]'``).
    workers : int, optional
        Size of a local pool or cluster (default: the CPU count); not used with a scheduler.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:PORT``).
    connect_timeout : float
        Seconds to wait for ``scheduler``.

    Returns
    -------
    context manager of an executor
        For :func:`map_unordered`; shut down (workers stopped) on exit.

    Raises
    ------
    ServiceError
        When the ``scheduler`` cannot be reached within ``connect_timeout`` seconds.
    ValueError
        For an unknown ``kind``.

    Examples
    --------
    >>> with make_executor("serial") as ex:
    ...     sorted(map_unordered(abs, [-2, 3], ex))
    [(0, 2), (1, 3)]
    """
    if kind not in EXECUTOR_KINDS:
        raise ValueError(f"unknown executor kind {kind!r}: expected serial, processes or dask")
    workers = workers or os.cpu_count() or 1
    if kind == "serial" or (kind == "processes" and workers <= 1):
        yield SerialExecutor()
    elif kind == "processes":
        pool = ProcessPool(workers)
        try:
            yield pool
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown(wait=True)
    else:
        with _dask_client(workers, scheduler, connect_timeout, processes) as client:
            yield client


@contextmanager
def _dask_client(workers: int, scheduler: str | None, connect_timeout: float,
                 processes: bool):
    try:
        import dask  # type: ignore[import-not-found]
        from distributed import Client, LocalCluster  # type: ignore[import-not-found]
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the dask executor needs: pip install 'bracketalg[dask]'") from exc
    if scheduler:
        existing = _running_client(scheduler)
        if existing is not None:
            # a second Client of one scheduler in one process (beside the caller's, on the
            # same IO loop) broke tornado's write buffer under load: use the caller's, and
            # leave closing it to the caller
            yield existing
            return
        try:
            client = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError, ValueError) as exc:  # refused, timed out, bad URL
            raise ServiceError(
                f"cannot reach the Dask scheduler at {scheduler} within "
                f"{connect_timeout:g} s ({type(exc).__name__})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    with (
        dask.config.set({"distributed.scheduler.allowed-failures": DEFAULT_RETRIES}),
        _children_ignore_interrupts(),
    ):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes,
                               dashboard_address=None)
    with cluster, Client(cluster) as client:
        yield client


def _running_client(scheduler: str) -> Any:
    """This process's default Dask client when it is running and connected to
    ``scheduler``, else None."""
    from distributed import default_client  # type: ignore[import-not-found]

    try:
        client = default_client()
    except ValueError:  # no client in this process
        return None
    if client.status != "running" or client.scheduler.address != scheduler:
        return None
    return client


@contextmanager
def _children_ignore_interrupts():
    """Processes started inside the block ignore Ctrl-C (inherited through exec): the parent
    handles it and closes them, rather than every worker printing a traceback."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
