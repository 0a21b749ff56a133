"""Run independent jobs on any ``concurrent.futures.Executor``.

The library never creates hidden pools: callers pass an executor (or ``None`` for serial
execution in the calling process).  :func:`make_executor` builds the usual ones for the CLI.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any, TypeVar

from bracketalg.errors import ServiceError

__all__ = [
    "DEFAULT_CONNECT_TIMEOUT",
    "SerialExecutor",
    "make_executor",
    "map_unordered",
    "worker_count",
]

DEFAULT_CONNECT_TIMEOUT = 10.0
"""Seconds :func:`make_executor` waits for a Dask scheduler before giving up."""

T = TypeVar("T")
R = TypeVar("R")


class SerialExecutor(Executor):
    """An executor that runs each job immediately in the calling process."""

    def submit(self, fn: Callable[..., R], /, *args: Any, **kwargs: Any) -> Future[R]:
        future: Future[R] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the future carries it to the caller
            future.set_exception(exc)
        return future


def map_unordered(
    fn: Callable[[T], R], items: Iterable[T], executor: Executor | None = None
) -> Iterator[tuple[int, R]]:
    """Yield ``(index, fn(item))`` as jobs finish (in order for the serial executor).

    Works with ``concurrent.futures`` executors and with a Dask ``distributed.Client``
    (whose ``submit`` returns futures with a ``result()`` method).
    """
    items = list(items)
    if executor is None or isinstance(executor, SerialExecutor):
        for i, item in enumerate(items):
            yield i, fn(item)
        return
    futures = {executor.submit(fn, item): i for i, item in enumerate(items)}
    if all(isinstance(f, Future) for f in futures):
        from concurrent.futures import as_completed

        for fut in as_completed(list(futures)):
            yield futures[fut], fut.result()
    else:  # a Dask client's futures are not concurrent.futures.Future
        from distributed import as_completed as dask_as_completed  # type: ignore[import-not-found]

        for fut in dask_as_completed(list(futures)):
            yield futures[fut], fut.result()


def worker_count(executor: Executor | None) -> int:
    """How many jobs ``executor`` runs at once: 1 for ``None`` and :class:`SerialExecutor`,
    the pool size of a ``concurrent.futures`` pool, the total threads of a Dask client."""
    if executor is None or isinstance(executor, SerialExecutor):
        return 1
    nthreads = getattr(executor, "nthreads", None)  # distributed.Client
    if callable(nthreads):
        return max(1, sum(nthreads().values()))
    return max(1, int(getattr(executor, "_max_workers", 1) or 1))


@contextmanager
def make_executor(kind: str = "serial", workers: int = 1, scheduler: str | None = None,
                  connect_timeout: float = DEFAULT_CONNECT_TIMEOUT):
    """Context manager giving an executor: ``serial``, ``processes`` or ``dask``.

    ``dask`` starts a local cluster with ``workers`` processes unless ``scheduler`` names
    an existing one.  Requires the ``dask`` extra (``pip install 'bracketalg[dask]'``).

    Raises
    ------
    ServiceError
        When the ``scheduler`` cannot be reached within ``connect_timeout`` seconds.
    """
    if kind == "serial" or (kind == "processes" and workers <= 1):
        yield SerialExecutor()
    elif kind == "processes":
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield pool
    elif kind == "dask":
        try:
            from distributed import Client, LocalCluster  # type: ignore[import-not-found]
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("the dask executor needs: pip install 'bracketalg[dask]'") from exc
        if scheduler:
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
        else:
            with (
                LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cluster,
                Client(cluster) as client,
            ):
                yield client
    else:
        raise ValueError(f"unknown executor kind {kind!r}: expected serial, processes or dask")
