"""Proving AlphaGeometry problems: the translation decided by the geometry strategy.

:func:`prove_problem` reads the problem's fixed angles in one way or two (free angles, then
an exact frame; :class:`~bracketalg.alphageometry.angles._Angles`) and hands each reading to
:func:`bracketalg.geometry.strategy.decide`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from time import perf_counter

from bracketalg.alphageometry.angles import _angle_values
from bracketalg.alphageometry.syntax import Problem
from bracketalg.alphageometry.translate import translate
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InputError
from bracketalg.geometry.checker import check_trials
from bracketalg.geometry.strategy import ProblemResult, decide
from bracketalg.geometry.verdicts import Status

__all__ = ["prove_problem"]


def prove_problem(
    problem: Problem,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    progress: Callable[[ProblemResult], None] | None = None,
    angles: str | None = None,
    deadline: Deadline = NEVER,
    gauge: bool = True,
) -> ProblemResult:
    """Translate ``problem`` and decide its goals (:func:`bracketalg.geometry.strategy.decide`).

    Parameters
    ----------
    problem : Problem
        A problem read by :func:`~bracketalg.alphageometry.syntax.parse_problem`.
    seed, trials, exact
        As for :func:`~bracketalg.geometry.strategy.decide` (``trials`` at least 1).
    progress : callable, optional
        Receives the provisional (probabilistic) result before the exact reductions.
    angles : {"free", "frame"}, optional
        How fixed angles are read (:class:`~bracketalg.alphageometry.angles._Angles`); None
        tries the free angles first, then the exact frame (:func:`_prove_fixed_angles`).
    deadline : Deadline
        Over during an exact reduction: the probabilistic verdicts stand; elsewhere the
        result is ``timeout``.
    gauge : bool
        Whether the provers fix a gauge (:class:`~bracketalg.geometry.strategy.Task`).

    Returns
    -------
    ProblemResult
        ``unsupported`` (with the constructions named) when the problem cannot be expressed.

    Raises
    ------
    InputError
        A problem without a goal, or a point used before it is constructed.

    Examples
    --------
    >>> from bracketalg.alphageometry.syntax import parse_problem
    >>> p = parse_problem("a b c = triangle a b c; h = on_tline h b a c, on_tline h c a b "
    ...                   "? perp a h b c", "orthocentre")
    >>> prove_problem(p).status
    <Status.PROVED: 'proved'>
    """
    check_trials(trials)
    if problem.error:
        return ProblemResult(
            problem.name, Status.UNSUPPORTED, 0.0,
            unsupported=(f"reading error: {problem.error}",),
        )
    return _prove_fixed_angles(problem, seed, trials, exact, progress, angles, deadline, gauge)


def _prove_reading(problem, angles, seed, trials, exact, progress, deadline,
                   gauge: bool = True) -> ProblemResult:
    """One reading of the fixed angles, translated and decided."""
    t0 = perf_counter()
    tr = translate(problem, angles)
    if tr.unsupported:
        return ProblemResult(problem.name, Status.UNSUPPORTED, perf_counter() - t0,
                             unsupported=tr.unsupported)
    if not tr.goals:
        raise InputError(f"problem {problem.name!r} has no goal ('? predicate ...')")
    return decide(replace(tr, gauge=gauge), deadline, seed=seed, trials=trials, exact=exact,
                  progress=progress)




def _prove_fixed_angles(problem, seed, trials, exact, progress, angles, deadline,
                        gauge: bool = True) -> ProblemResult:
    """:func:`_prove_reading` with the fixed angles free (an identity in free angles holds at
    their real values), then, unless proved and when some angle is a multiple of 15 or 36
    degrees (or is computed), with the exact frame (``angles`` given: that reading only); the
    frame first where it draws rotations (:func:`_rotated`).  A goal that fails while some
    angle is free is undecided, not refuted: it may need the angle's real value; one that the
    frame refutes is not tried again, and is undecided when the ray reading of ``s_angle``
    chose the branch."""
    t0 = perf_counter()
    values = _angle_values(problem) if not problem.error else []
    exact15 = any(v % 90 and (v % 15 == 0 or v % 36 == 0) for v in values)
    modes = ["free"]
    if exact15 or any(t.name == "acompute" for t in problem.goals):
        # the frame first where it draws points as rotations: then they are rational, while
        # the free reading has them on circles (quadratic) and needs the values anyway
        # when the rotations close up (a regular polygon)
        rotations = exact15 and not problem.error and translate(problem, "frame").rotations
        modes = ["frame", "free"] if rotations else ["free", "frame"]
    if angles is not None:
        modes = [angles]
    result = None
    for mode in modes:
        res = _prove_reading(problem, mode, seed, trials, exact, progress, deadline, gauge)
        if (not values and len(modes) == 1) or res.status == Status.TIMEOUT:  # one reading
            return res
        res = replace(res, seconds=perf_counter() - t0)
        reading = translate(problem, mode)
        free = reading.free_angles
        if res.status == "refuted" and free:
            why = f"the goal fails with free angles {', '.join(free)}: it may need their values"
            res = replace(res, status=Status.UNDECIDED, note=why)
        if res.status == "refuted" and mode == "frame":  # the free reading cannot prove it
            if reading.rotations:  # but the ray reading dropped a branch
                why = (f"the goal fails with {', '.join(reading.rotations)} the rotations of "
                       "their s_angle (ray reading): the line's other point may be meant")
                res = replace(res, status=Status.UNDECIDED, note=f"{res.note}; {why}")
            return res
        if res.status == "proved":
            if free:
                why = f"an identity in the free angles {', '.join(free)}"
                res = replace(res, note="; ".join(filter(None, (res.note, why))))
            return res
        usable = res.status != "unsupported"
        if result is None or (usable and (mode != "free" or result.status == "unsupported")):
            result = res  # the frame's verdict where both readings fail
    return result
