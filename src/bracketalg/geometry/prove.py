"""Proving goals on configurations: ``prove(config, goal)`` and ``prove_all(config)``.

Both run the decision strategy of :mod:`bracketalg.geometry.strategy` (generic case,
branches of quadratic rules, sign certificates, diagram, other orders) and return each
goal's result: a :class:`~bracketalg.geometry.checker.ProofResult` for an equality goal, a
:class:`~bracketalg.geometry.signs.SignResult` for a sign goal.  :class:`Prover` (one goal on
one constructive order) is re-exported from :mod:`bracketalg.geometry.checker`.

>>> from bracketalg.geometry.formats.geo import parse_geo
>>> cfg = parse_geo("dimension 2\\npoint A B C M\\nmidpoint M B C")
>>> r = prove(cfg, "collinear B C M")
>>> r.holds, r.method
(True, 'probabilistic+exact')
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from concurrent.futures import Executor

from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import DeadlineExceeded, InfeasibleError
from bracketalg.geometry.checker import ProofResult, Prover, check_trials
from bracketalg.geometry.config import Configuration, Goal
from bracketalg.geometry.goals import parse_goal, sign_goals
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.strategy import ProblemResult, Task, decide
from bracketalg.geometry.verdicts import Status
from bracketalg.parallel import map_unordered

__all__ = ["ProofResult", "Prover", "prove", "prove_all", "prove_configuration"]


def prove_configuration(
    config: Configuration,
    goals: Iterable[Goal | str] | None = None,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    plan: Plan | None = None,
    deadline: Deadline = NEVER,
    gauge: bool = True,
) -> ProblemResult:
    """Decide the goals (default: the file's ``prove`` lines) together.

    Parameters
    ----------
    config : Configuration
        The configuration.
    goals : iterable of Goal or str, optional
        Goals or their ``.geo`` text (``"sameside P Q A B"``).
    seed, trials, exact, deadline
        As for :func:`bracketalg.geometry.strategy.decide`.
    plan : Plan, optional
        A constructive order to use as is.
    gauge : bool
        Fix the coordinates of the first free points as the configuration's symmetry group
        allows (:mod:`bracketalg.geometry.gauge`; default); False: every free coordinate is
        a parameter (the verdicts are the same, the reductions larger).

    Returns
    -------
    ProblemResult
        The status, the weakest method and each goal's result.

    Raises
    ------
    InputError
        An unparsable goal, no goal at all, or ``trials`` below 1.
    """
    check_trials(trials)
    todo = None if goals is None else [parse_goal(g, config) if isinstance(g, str) else g
                                       for g in goals]
    task = Task.of(config, todo, plan=plan, gauge=gauge)
    return decide(task, deadline, seed=seed, trials=trials, exact=exact)


def prove(
    config: Configuration,
    goal: Goal | str,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    plan: Plan | None = None,
    deadline: Deadline = NEVER,
    gauge: bool = True,
):
    """Check ``goal`` (a :class:`Goal` or its ``.geo`` text, e.g. ``"collinear A B C"``).

    Parameters
    ----------
    config : Configuration
        The configuration.
    goal : Goal or str
        The goal.
    seed, trials, exact, plan, deadline, gauge
        As for :func:`prove_configuration`.

    Returns
    -------
    ProofResult or SignResult
        The goal's result (``between X A B`` is two goals: the result of the first that
        fails, else of the sign).

    Raises
    ------
    InputError
        An unparsable goal or ``trials`` below 1.
    InfeasibleError
        When the configuration has no constructive order (the message names the cause).
    DeadlineExceeded
        When ``deadline`` is over before a verdict.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B M\\nmidpoint M A B")
    >>> prove(cfg, "between M A B").holds, prove(cfg, "between A M B").holds
    (True, False)
    """
    res = prove_configuration(config, [goal], seed=seed, trials=trials, exact=exact,
                              plan=plan, deadline=deadline, gauge=gauge)
    if res.no_order:
        raise InfeasibleError(res.note)
    if res.status == Status.TIMEOUT:
        raise DeadlineExceeded(res.note)
    return next((r for r in res.goals if not r.holds), res.goals[-1])


def _check_one(job: tuple):
    config, goal, seed, trials, exact = job
    return prove(config, goal, seed=seed, trials=trials, exact=exact)


def prove_all(
    config: Configuration,
    goals: Iterable[Goal | str] | None = None,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    executor: Executor | None = None,
) -> list:
    """Check several goals (default: the file's ``prove`` lines), in order, each on its own.

    Serially they share one reductor set when every goal is an equality; with an
    ``executor`` each goal is a job of its own (each worker builds the set again: worth it
    when exact reductions dominate).

    Returns
    -------
    list
        One result per goal (as :func:`prove`).
    """
    check_trials(trials)
    todo: Sequence = list(config.goals if goals is None else goals)
    if executor is None:
        parsed = [parse_goal(g, config) if isinstance(g, str) else g for g in todo]
        if all(sign_goals(g) == [g] and g.kind in _EQUALITY_KINDS for g in parsed):
            prover = Prover(config, seed=seed)
            return [prover.check(g, trials=trials, exact=exact) for g in parsed]
        return [prove(config, g, seed=seed, trials=trials, exact=exact) for g in parsed]
    jobs = [(config, g, seed, trials, exact) for g in todo]
    out: list = [None] * len(jobs)
    for i, res in map_unordered(_check_one, jobs, executor):
        out[i] = res
    return out


_EQUALITY_KINDS = frozenset(
    ("on", "parallel", "perpendicular", "midpoint", "collinear", "coplanar", "center",
     "equal_distance", "concyclic", "concurrent", "bracket")
)
