"""``bracketalg.parallel``: the same results on every executor, shared input sent once per
worker, batching, lost workers retried, job errors raised once, early close cancels."""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from pathlib import Path

import pytest

from bracketalg.errors import ServiceError
from bracketalg.parallel import (
    MapStats,
    ProcessPool,
    SerialExecutor,
    WorkersLostError,
    make_executor,
    map_unordered,
    worker_count,
)

pytest.importorskip("distributed", reason="the dask extra is not installed")


def _square(x: int) -> int:
    return x * x


def _affine(shared: tuple[int, int], x: int) -> int:
    a, b = shared
    return a * x + b


class _Counted:
    """A shared value that appends a line to ``path`` each time it is unpickled (once per
    process that receives it)."""

    def __init__(self, path: str, payload: bytes):
        self.path, self.payload = path, payload

    def __getstate__(self):
        return {"path": self.path, "payload": self.payload}

    def __setstate__(self, state):
        self.__dict__.update(state)
        with open(self.path, "a") as fh:
            fh.write(f"{os.getpid()}\n")


def _payload_size(shared: _Counted, x: int) -> int:
    time.sleep(0.002)
    return len(shared.payload) + x


def _kill_once(marker: str, x: int) -> int:
    """Kill the worker process the first time item 5 runs (the marker file says it did)."""
    if x == 5 and not os.path.exists(marker):
        Path(marker).touch()
        os._exit(3)
    return 10 * x


def _always_kill(_shared: None, x: int) -> int:
    if x == 1:
        os._exit(3)
    return x


def _count_and_fail(path: str, x: int) -> int:
    with open(path, "a") as fh:
        fh.write("call\n")
    if x == 2:
        raise KeyError(x)
    return x


def _slow_mark(folder: str, x: int) -> int:
    Path(folder, str(x)).touch()
    time.sleep(0.05)
    return x


def test_a_scheduler_this_process_already_has_a_client_of_is_used_through_it(cluster):
    """``make_executor("dask", scheduler=...)`` inside a process that already has a client
    of that scheduler (a notebook, the benchmark) uses that client and leaves it open: a
    second Client on the same IO loop broke tornado's write buffer (AssertionError) during a
    septic catalog through degree 16."""
    address = cluster.scheduler.address
    with make_executor("dask", scheduler=address) as client:
        assert client is cluster
        assert sorted(x for _, x in map_unordered(abs, [-1, -2, 3], client)) == [1, 2, 3]
    assert cluster.status == "running"


def test_worker_count_follows_the_pool_size(cluster):
    assert worker_count(None) == 1
    assert worker_count(SerialExecutor()) == 1
    with ThreadPoolExecutor(max_workers=3) as pool:
        assert worker_count(pool) == 3
    with ProcessPoolExecutor(max_workers=2) as pool:
        assert worker_count(pool) == 2
    assert worker_count(ProcessPool(2)) == 2
    assert worker_count(cluster) == 2


def test_every_executor_gives_every_index_once_with_the_same_values(cluster):
    expected = {i: 3 * i + 1 for i in range(300)}  # the formula, not a run
    with ThreadPoolExecutor(max_workers=3) as threads, make_executor("processes", 2) as pool:
        for ex in (None, SerialExecutor(), threads, pool, cluster):
            got = list(map_unordered(_affine, range(300), ex, shared=(3, 1)))
            assert len(got) == 300 and dict(got) == expected, ex
    with make_executor("processes", 2) as pool:
        assert dict(map_unordered(_square, range(50), pool, batch_size=7)) == {
            i: i * i for i in range(50)}


def test_cheap_items_are_batched(cluster):
    stats = MapStats()
    with make_executor("processes", 2) as pool:
        dict(map_unordered(_square, range(2000), pool, stats=stats))
    assert stats.items == 2000 and stats.batches < 2000 / 20
    stats = MapStats()
    dict(map_unordered(_square, range(2000), cluster, stats=stats))
    assert stats.batches < 2000 / 20


def test_shared_input_reaches_each_worker_once(tmp_path, cluster):
    log = tmp_path / "loads"
    shared = _Counted(str(log), b"x" * 200_000)
    n = len(shared.payload)
    with make_executor("processes", 2) as pool:
        got = dict(map_unordered(_payload_size, range(60), pool, shared=shared, batch_size=1))
    assert got == {i: n + i for i in range(60)}
    pids = log.read_text().split()
    assert 1 <= len(pids) <= 2 and len(set(pids)) == len(pids)  # 60 tasks, <= 2 loads
    log.unlink()
    got = dict(map_unordered(_payload_size, range(60), cluster, shared=shared, batch_size=1))
    assert got == {i: n + i for i in range(60)}  # threads: nothing to load (slow test: processes)


def test_a_killed_pool_process_is_retried_not_dropped(tmp_path):
    marker = str(tmp_path / "killed")
    stats = MapStats()
    with make_executor("processes", 2) as pool:
        got = dict(map_unordered(_kill_once, range(12), pool, shared=marker, batch_size=1,
                                 stats=stats))
    assert os.path.exists(marker)  # the worker did die
    assert got == {i: 10 * i for i in range(12)} and stats.retried >= 1


def test_maps_on_two_threads_recover_from_lost_workers_on_one_pool(tmp_path):
    """Two maps on one pool from two threads (as the catalog's kernel thread and its main
    thread), each losing a worker once: the pool is restarted for them (not twice for one
    loss), and neither map drops a result."""
    with make_executor("processes", 2) as pool:
        def run(k):
            return dict(map_unordered(_kill_once, range(12), pool,
                                      shared=str(tmp_path / f"killed-{k}"), batch_size=1))

        with ThreadPoolExecutor(2) as threads:
            got = list(threads.map(run, range(2)))
        assert got == [{i: 10 * i for i in range(12)}] * 2
        assert (tmp_path / "killed-0").exists() and (tmp_path / "killed-1").exists()
        assert 1 <= pool.restarts <= 2 and pool.generation == pool.restarts


def test_a_job_that_always_kills_its_worker_is_an_error(tmp_path):
    with make_executor("processes", 2) as pool, pytest.raises(WorkersLostError) as err:
        dict(map_unordered(_always_kill, range(4), pool, shared=None, batch_size=1, retries=1))
    assert isinstance(err.value, ServiceError)  # the CLI reports it in one line


def test_a_plain_process_pool_cannot_be_restarted(tmp_path):
    with ProcessPoolExecutor(2) as pool, pytest.raises(WorkersLostError):
        dict(map_unordered(_always_kill, range(4), pool, shared=None, batch_size=1))


def test_a_job_error_is_raised_once_not_retried(tmp_path, cluster):
    with make_executor("processes", 2) as pool:
        for ex in (SerialExecutor(), pool, cluster):
            log = tmp_path / f"calls-{type(ex).__name__}"
            with pytest.raises(KeyError):
                dict(map_unordered(_count_and_fail, [2], ex, shared=str(log)))
            assert log.read_text().count("call") == 1


def test_closing_the_stream_early_cancels_what_has_not_started(tmp_path):
    with make_executor("processes", 2) as pool:
        stream = map_unordered(_slow_mark, range(200), pool, shared=str(tmp_path),
                               batch_size=1)
        next(stream)
        stream.close()
        time.sleep(0.3)
    assert len(list(tmp_path.iterdir())) <= 10  # a window of 2 x workers, not 200


def test_make_executor_refuses_an_unknown_kind():
    with pytest.raises(ValueError), make_executor("threads"):
        pass


@pytest.mark.slow
def test_dask_worker_processes_load_shared_input_once_and_lost_ones_are_retried(tmp_path):
    """A LocalCluster of 2 subprocess workers: the shared value is loaded once per worker,
    and a worker process killed mid-run has its task run again; nothing is dropped."""
    marker = str(tmp_path / "killed")
    log = tmp_path / "loads"
    shared = _Counted(str(log), b"x" * 200_000)
    with make_executor("dask", 2) as client:
        got = dict(map_unordered(_payload_size, range(40), client, shared=shared,
                                 batch_size=1))
        assert got == {i: 200_000 + i for i in range(40)}
        workers = [pid for pid in log.read_text().split() if pid != str(os.getpid())]
        # 40 tasks, a load or two per worker (a worker may receive the value from the
        # scheduler's broadcast and again from a peer while the broadcast is under way)
        assert len(set(workers)) == 2 and len(workers) <= 4
        got = dict(map_unordered(_kill_once, range(12), client, shared=marker, batch_size=1))
    assert os.path.exists(marker) and got == {i: 10 * i for i in range(12)}


def _blas_threads(_x: int) -> int:
    threadpoolctl = pytest.importorskip("threadpoolctl")
    return max((i["num_threads"] for i in threadpoolctl.threadpool_info()
                if i["user_api"] == "blas"), default=1)


def test_pool_processes_run_their_blas_on_one_thread():
    pytest.importorskip("threadpoolctl", reason="threadpoolctl (the dask extra) is missing")
    with make_executor("processes", 2) as pool:
        assert set(dict(map_unordered(_blas_threads, range(4), pool)).values()) == {1}


def test_maps_in_a_row_with_the_same_shared_value_lose_nothing(cluster):
    """A second map scattering the value the first one has just released (discover: one map
    per degree, the same context) must not see its tasks cancelled with the old key."""
    for rep in range(8):
        for _ in range(2):
            got = dict(map_unordered(_affine, range(8), cluster, shared=(rep, 1), batch_size=2))
            assert got == {i: rep * i + 1 for i in range(8)}


def test_ctrl_c_in_the_consumer_cancels_the_rest_on_every_executor(tmp_path, cluster):
    """A KeyboardInterrupt in the loop that reads the results (Ctrl-C in the parent) leaves
    the stream at once and cancels what has not started: a window of 2 tasks per worker."""
    with make_executor("processes", 2) as pool:
        for k, ex in enumerate((pool, cluster)):
            folder = tmp_path / str(k)
            folder.mkdir()
            with pytest.raises(KeyboardInterrupt):
                for _ in map_unordered(_slow_mark, range(200), ex, shared=str(folder),
                                       batch_size=1):
                    raise KeyboardInterrupt
            time.sleep(0.3)
            assert len(list(folder.iterdir())) <= 10, ex


def test_items_with_a_cost_run_longest_first():
    """One worker runs the tasks in the order they were submitted: by decreasing cost
    (ties in input order), every index once with its own value."""
    items = [3, 1, 4, 1, 5, 9, 2, 6]
    with ThreadPoolExecutor(max_workers=1) as one:
        got = list(map_unordered(_square, items, one, cost=float, batch_size=1))
    assert [i for i, _ in got] == sorted(range(len(items)), key=lambda i: (-items[i], i))
    assert dict(got) == {i: x * x for i, x in enumerate(items)}


def _sleep_or_spin(seconds: float) -> float:
    """Sleep for ``seconds`` (no CPU) when positive, else spin for ``-seconds`` (all CPU)."""
    if seconds > 0:
        time.sleep(seconds)
        return seconds
    end = time.thread_time() - seconds  # this thread's CPU (what MapStats.cpu counts)
    while time.thread_time() < end:
        pass
    return seconds


@pytest.mark.parametrize("kind", ["serial", "processes"])
def test_map_stats_tell_the_jobs_cpu_from_their_wall_seconds(kind):
    # sleeping costs wall seconds and no CPU; spinning on thread_time costs both
    with make_executor(kind, 2) as ex:
        slept, spun = MapStats(), MapStats()
        list(map_unordered(_sleep_or_spin, [0.1, 0.1], ex, stats=slept))
        list(map_unordered(_sleep_or_spin, [-0.1, -0.1], ex, stats=spun))
    assert slept.compute >= 0.2 and slept.cpu < slept.compute / 2
    assert spun.cpu >= 0.2 and spun.compute >= spun.cpu - 0.01
