from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

from bracketalg.parallel import SerialExecutor, map_unordered, worker_count


def _square(x: int) -> int:
    return x * x


def test_worker_count_follows_the_pool_size():
    assert worker_count(None) == 1
    assert worker_count(SerialExecutor()) == 1
    with ThreadPoolExecutor(max_workers=3) as pool:
        assert worker_count(pool) == 3
    with ProcessPoolExecutor(max_workers=2) as pool:
        assert worker_count(pool) == 2


def test_map_unordered_returns_every_index_once():
    with ThreadPoolExecutor(max_workers=3) as pool:
        got = dict(map_unordered(_square, range(20), pool))
    assert got == {i: i * i for i in range(20)}
