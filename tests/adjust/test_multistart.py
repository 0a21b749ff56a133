"""``adjust.multistart``: the best of independent single runs, the cost recomputed from the
reported residuals, the same answer on a process pool."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.adjust.multistart import adjust_multistart
from bracketalg.adjust.simulate import simulate
from bracketalg.adjust.solve import adjust
from bracketalg.geometry.config import Configuration
from bracketalg.parallel import make_executor


@pytest.fixture(scope="module")
def corner():
    cfg = Configuration.build(
        3, [(n, "point") for n in "abcde"] + [("F", "plane"), ("l", "line")],
        [("on", p, "F") for p in "abcde"] + [("on", "a", "l"), ("on", "b", "l")])
    obs, _ = simulate(cfg, cameras=4, noise=0.7, seed=3)
    return cfg, obs


def test_the_cost_is_half_the_squared_residuals_in_sigmas(corner):
    cfg, obs = corner
    res = adjust(cfg, obs, seed=2)
    # linear loss, parameterization: only the image residuals enter the cost
    du = np.array([[r[2], r[3]] for r in res.residuals]) / obs.sigma
    assert res.cost == pytest.approx(0.5 * float((du ** 2).sum()), rel=1e-9)


def test_the_best_start_is_the_least_cost_of_the_single_runs(corner):
    cfg, obs = corner
    run = adjust_multistart(cfg, obs, 3, seed=5)
    singles = [adjust(cfg, obs, seed=5 + k) for k in range(3)]
    costs = [s.cost for s in singles]
    assert [s.cost for s in run.starts] == costs and [s.seed for s in run.starts] == [5, 6, 7]
    k = int(np.argmin(costs))
    assert run.seed == 5 + k and run.best.cost == min(costs)
    assert run.best.points.keys() == singles[k].points.keys()
    assert all(np.array_equal(run.best.points[n], singles[k].points[n]) for n in run.best.points)


def test_a_process_pool_gives_the_same_best_start(corner):
    cfg, obs = corner
    serial = adjust_multistart(cfg, obs, 3)
    with make_executor("processes", 2) as pool:
        pooled = adjust_multistart(cfg, obs, 3, executor=pool)
    assert pooled.seed == serial.seed and pooled.starts == serial.starts
    assert all(np.array_equal(pooled.best.points[n], serial.best.points[n])
               for n in serial.best.points)


def test_no_start_is_refused():
    with pytest.raises(ValueError):
        adjust_multistart(None, None, 0)
