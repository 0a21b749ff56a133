"""Multi-start adjustment: the same fit from several seeds, the best kept.

The seed of :func:`~bracketalg.adjust.solve.adjust` picks the constructive order (the
parameterization), the solver's frame and the initial directions of the planes and lines
nothing measures; a poor choice can leave the solver in a local minimum.  Start ``k`` uses
seed ``seed + k`` (start 0 is the single run), the starts are independent jobs on an executor
(:func:`bracketalg.parallel.map_unordered`, the scene and observations sent to each worker
once), and the start of least final cost wins (a converged start before any that did not
converge), the lowest index among equal costs, so the
answer does not depend on the executor or on the order in which the starts finish.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from bracketalg.adjust.observations import Observations
from bracketalg.adjust.solve import Adjustment, Status, adjust
from bracketalg.errors import InfeasibleError
from bracketalg.geometry.config import Configuration
from bracketalg.parallel import map_unordered

__all__ = ["MultiStart", "StartOutcome", "adjust_multistart"]


@dataclass(frozen=True)
class StartOutcome:
    """One start: its seed, its final cost (``None`` when its constructive order had no
    non-degenerate realization; ``failure`` says why) and its solver status."""

    seed: int
    cost: float | None
    status: str
    failure: str = ""


@dataclass(frozen=True)
class MultiStart:
    """The best adjustment, the seed that gave it, and every start's outcome (by index)."""

    best: Adjustment
    seed: int
    starts: tuple[StartOutcome, ...]


def _one_start(shared: tuple[Configuration, Observations, Mapping[str, Any]], seed: int
               ) -> Adjustment | InfeasibleError:
    config, obs, options = shared
    try:
        return adjust(config, obs, seed=seed, **options)
    except InfeasibleError as exc:  # this start's order is degenerate here; others may not be
        return exc


def adjust_multistart(
    config: Configuration,
    observations: Observations,
    starts: int,
    *,
    seed: int = 0,
    executor: Any = None,
    on_start: Callable[[int, StartOutcome], None] | None = None,
    **options: Any,
) -> MultiStart:
    """Run :func:`~bracketalg.adjust.solve.adjust` from ``starts`` seeds and keep the best.

    Parameters
    ----------
    config, observations
        As for :func:`~bracketalg.adjust.solve.adjust`.
    starts : int
        Number of starts (>= 1); start ``k`` has seed ``seed + k``.
    seed : int
        Seed of start 0.
    executor : optional
        Where the starts run (:func:`bracketalg.parallel.map_unordered`; ``None``: here).
    on_start : callable, optional
        ``on_start(index, outcome)`` as each start finishes.
    **options
        The other keyword arguments of :func:`~bracketalg.adjust.solve.adjust` (a list of
        consequences rather than ``True``, so that discovery runs once).

    Returns
    -------
    MultiStart

    Raises
    ------
    ValueError
        For ``starts < 1``.
    InfeasibleError
        When no start has a realization.
    InputError
        As :func:`~bracketalg.adjust.solve.adjust`.

    Examples
    --------
    >>> from bracketalg.adjust.simulate import simulate
    >>> cfg = Configuration.build(3, [(f"p{i}", "point") for i in range(4)] + [("H", "plane")],
    ...                           [("on", f"p{i}", "H") for i in range(4)])
    >>> obs, _ = simulate(cfg, cameras=4, noise=0.5, seed=1)
    >>> run = adjust_multistart(cfg, obs, 2)
    >>> len(run.starts), run.best.cost == min(s.cost for s in run.starts)
    (2, True)
    """
    if starts < 1:
        raise ValueError(f"need at least one start, got {starts}")
    results: dict[int, Adjustment] = {}
    outcomes: dict[int, StartOutcome] = {}
    seeds = [seed + k for k in range(starts)]
    for k, res in map_unordered(_one_start, seeds, executor,
                                shared=(config, observations, dict(options))):
        if isinstance(res, InfeasibleError):
            outcomes[k] = StartOutcome(seeds[k], None, "infeasible", str(res))
        else:
            results[k] = res
            outcomes[k] = StartOutcome(seeds[k], res.cost, res.status.value)
        if on_start is not None:
            on_start(k, outcomes[k])
    if not results:
        raise InfeasibleError(f"none of the {starts} starts has a non-degenerate realization "
                              f"({outcomes[0].failure})")
    best = min(results, key=lambda k: (results[k].status is not Status.CONVERGED,
                                       results[k].cost if math.isfinite(results[k].cost)
                                       else math.inf, k))
    return MultiStart(results[best], seeds[best], tuple(outcomes[k] for k in range(starts)))
