"""Shared test configuration: slow tests run only with ``--runslow``."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SHARED = REPO.parent / "shared"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--runslow", action="store_true", default=False, help="run slow tests")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--runslow"):
        return
    skip_slow = pytest.mark.skip(reason="slow test: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip_slow)


@pytest.fixture
def shared_dir() -> Path:
    """The sibling ``shared/`` folder; tests that need it skip when it is absent."""
    if not SHARED.is_dir():
        pytest.skip("../shared is absent: this test reads the project's shared reference files")
    return SHARED


@pytest.fixture(scope="module")
def cluster():
    """A client of a 2-worker Dask cluster of threads of this process (no external service);
    the test skips when the dask extra is missing."""
    distributed = pytest.importorskip("distributed", reason="the dask extra is not installed")
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                   dashboard_address=None) as c,
          distributed.Client(c) as client):
        yield client
