"""Real (floating-point) witnesses of a plan with blocks, step by step, and the sign goals
decided on them branch by branch.

The realizations of :mod:`bracketalg.geometry.blocks` live in GF(p) or QQ; a diagram needs
real coordinates.  :func:`real_witness` follows the plan's steps: each single object or block
is solved in floating point, its earlier objects fixed, by Newton's method in scipy's least
squares from random starts until the residuals vanish and the objects stay apart from the
others of their kind.  The free coordinates of a step are whatever the solver leaves them.

:func:`real_branches` fixes the free coordinates of each step at random values instead and
keeps every distinct real solution of the rest: the real branches of the blocks (and of the
quadratic single objects) at one generic real instance.  :func:`block_signs` decides sign
goals on them, as the constructive path decides them on its diagram
(:data:`bracketalg.geometry.signs.DIAGRAM`): a sign goal holds on the diagram of each
branch where the equality goals hold and the sign is right, and is refuted when it fails on
every such branch (the instance is a counterexample); each verdict names its branches.

Examples
--------
>>> import random
>>> from bracketalg.geometry.blocks import plan_with_blocks
>>> from bracketalg.geometry.formats.geo import parse_geo
>>> cfg = parse_geo("dimension 2\\npoint A B C D M\\nmidpoint M A C\\nmidpoint M B D\\n"
...                 "equal_distance A C B D")
>>> w = real_witness(plan_with_blocks(cfg), random.Random(0))
>>> a, b, c, d = (w[n] for n in "ABCD")
>>> abs((b[0] - a[0]) * (d[0] - a[0]) + (b[1] - a[1]) * (d[1] - a[1])) < 1e-8
True
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from bracketalg.errors import InfeasibleError
from bracketalg.geometry.blocks import block_constraints
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.config import Goal
from bracketalg.geometry.dof import constraint_equations, coordinate_names, ncoords
from bracketalg.geometry.goals import (
    GENERIC_GOAL_KINDS,
    goal_polynomials,
    negated_goal,
    sign_polynomial,
)
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.signs import DIAGRAM, DIAGRAM_MEANING, SignResult
from bracketalg.geometry.solve import Jet
from bracketalg.geometry.verdicts import GoalStatus

__all__ = ["Branch", "block_signs", "real_branches", "real_witness"]

#: relative size below which a float goal polynomial counts as zero
ZERO = 1e-7


def real_witness(plan: Plan, rng: random.Random, starts: int = 12, tol: float = 1e-10,
                 apart: float = 1e-3) -> dict[str, tuple[float, ...]]:
    """Real coordinates of every object along ``plan`` (object -> tuple of floats).

    Raises
    ------
    InfeasibleError
        A step without a real solution found from ``starts`` random starts.
    """
    config = plan.config
    dim = config.dimension
    values: dict[str, tuple[float, ...]] = {}
    for step in plan.steps:
        cons = block_constraints(config, step, values)
        sizes = [ncoords(config.kind_of(n), dim) for n in step]
        cuts = np.cumsum([0] + sizes)

        def unpack(x, step=step, cuts=cuts):
            return {n: tuple(float(t) for t in x[cuts[i]:cuts[i + 1]])
                    for i, n in enumerate(step)}

        def residuals(x, cons=cons, unpack=unpack):
            coords = {**values, **unpack(x)}
            out = []
            for c in cons:
                out += constraint_equations(c.kind, [config.kind_of(a) for a in c.args],
                                            [coords[a] for a in c.args], dim)
            return np.array([float(v) for v in out] or [0.0])

        for _ in range(starts):
            x0 = np.array([rng.uniform(-2.0, 2.0) for _ in range(int(cuts[-1]))])
            res = least_squares(residuals, x0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
            found = unpack(res.x)
            if np.max(np.abs(res.fun)) < tol and _apart(config, values, found, apart):
                values.update(found)
                break
        else:
            raise InfeasibleError(f"no real solution found for {' '.join(step)}")
    return values


def _apart(config, values, found, apart: float) -> bool:
    """Whether each new object is away from the others of its kind."""
    items = list(values.items())
    for k, (n, v) in enumerate(found.items()):
        others = items + list(found.items())[:k]
        for m, w in others:
            if config.kind_of(m) == config.kind_of(n) and np.linalg.norm(
                    np.subtract(v, w)) < apart:
                return False
    return True


@dataclass(frozen=True)
class Branch:
    """One real branch: ``values`` (object -> floats) and ``choices``, per step with
    several real solutions, ``(objects, k, n)``: the k-th of its n real roots (1-based, in
    the order of their first coordinates)."""

    values: dict
    choices: tuple[tuple[tuple[str, ...], int, int], ...]

    def describe(self) -> str:
        """The branch in words (``block C D ...: real root 1 of 2``)."""
        if not self.choices:
            return "the only real branch"
        return "; ".join(f"{' '.join(objs)}: real root {k} of {n}"
                         for objs, k, n in self.choices)


def _step_solutions(plan: Plan, step, values, rng, starts, tol, apart) -> list[dict]:
    """The distinct real solutions of one step with its free coordinates fixed at random
    values (least squares from random starts)."""
    config = plan.config
    dim = config.dimension
    cons = block_constraints(config, step, values)
    names = [v for n in step for v in coordinate_names(n, config.kind_of(n), dim)]
    free = {v for n in step for v in plan.objects[n].free}
    fixed = {v: rng.uniform(-2.0, 2.0) for v in names if v in free}
    unknown = [v for v in names if v not in free]
    sizes = [ncoords(config.kind_of(n), dim) for n in step]

    def unpack(x):
        full = dict(fixed)
        full.update(zip(unknown, (float(t) for t in x), strict=True))
        out, k = {}, 0
        for n, size in zip(step, sizes, strict=True):
            out[n] = tuple(full[v] for v in names[k:k + size])
            k += size
        return out

    def equations(point):
        coords = {**values, **point}
        out = []
        for c in cons:
            out += constraint_equations(c.kind, [config.kind_of(a) for a in c.args],
                                        [coords[a] for a in c.args], dim)
        return out

    def residuals(x):
        return np.array([float(v) for v in equations(unpack(x))] or [0.0])

    def jacobian(x):  # exact first derivatives: the equations on jets
        jets = [Jet(float(t), {i: 1.0}) for i, t in enumerate(x)]
        full = dict(fixed)
        full.update(zip(unknown, jets, strict=True))
        point, k = {}, 0
        for n, size in zip(step, sizes, strict=True):
            point[n] = tuple(full[v] for v in names[k:k + size])
            k += size
        rows = equations(point) or [0.0]
        out = np.zeros((len(rows), len(unknown)))
        for i, r in enumerate(rows):
            if isinstance(r, Jet):
                for j, g in r.grad.items():
                    out[i, j] = g
        return out

    if not unknown:
        found = unpack(np.zeros(0))
        return [found] if np.max(np.abs(residuals(np.zeros(0)))) < tol else []
    sols: list[np.ndarray] = []
    ob = plan.objects[step[0]]
    if ob.block is not None:  # as many real roots as the block has roots mod p, at most
        most = plan.blocks[ob.block].roots
    else:
        most = 2 if ob.analysis is not None and ob.analysis.sphere is not None else 1
    for attempt in range(starts):
        if len(sols) >= most or (attempt >= starts // 2 and not sols):
            break  # enough roots, or none from half the starts: no real point here
        x0 = np.array([rng.uniform(-3.0, 3.0) for _ in unknown])
        res = least_squares(residuals, x0, jac=jacobian, xtol=1e-15, ftol=1e-15, gtol=1e-15,
                            max_nfev=200)
        if np.max(np.abs(res.fun)) >= tol or not _apart(config, values, unpack(res.x), apart):
            continue
        if all(np.linalg.norm(res.x - y) > 1e-6 * (1 + np.linalg.norm(y)) for y in sols):
            sols.append(res.x)
    sols.sort(key=lambda y: tuple(np.round(y, 9)))
    return [unpack(y) for y in sols]


def real_branches(plan: Plan, rng: random.Random, starts: int = 16, limit: int = 16,
                  tol: float = 1e-10, apart: float = 1e-3) -> list[Branch]:
    """The real branches of ``plan`` at one random real instance: every step's free
    coordinates at random values, each distinct real solution of the rest a branch (at most
    ``limit`` in all).

    Raises
    ------
    InfeasibleError
        A step without a real solution at the values drawn (after a few draws).
    """
    for _ in range(4):
        out: list[Branch] = []
        if _branches(plan, 0, {}, (), rng, starts, tol, apart, out, limit):
            return out
    raise InfeasibleError("no real instance of the plan found (a step without real solution)")


def _branches(plan, k, values, choices, rng, starts, tol, apart, out, limit) -> bool:
    steps = plan.steps
    if k == len(steps):
        out.append(Branch(dict(values), choices))
        return True
    sols = _step_solutions(plan, steps[k], values, rng, starts, tol, apart)
    if not sols:
        return False
    for i, sol in enumerate(sols):
        more = choices + ((steps[k], i + 1, len(sols)),) if len(sols) > 1 else choices
        if not _branches(plan, k + 1, {**values, **sol}, more, rng, starts, tol, apart, out,
                         limit):
            return False
        if len(out) >= limit:
            break
    return True


def _scale(values: dict) -> float:
    return 1.0 + max((abs(x) for v in values.values() for x in v), default=0.0)


def _equalities_hold(plan: Plan, goals, values: dict) -> bool:
    s = _scale(values)
    for g in goals:
        for v in goal_polynomials(plan.config, g, values, 1j):
            if abs(complex(v)) > ZERO * s ** 4:
                return False
    return True


def block_signs(plan: Plan, goals: list[Goal], equalities: list[Goal], seed: int = 0
                ) -> tuple[SignResult, ...]:
    """The sign and non-degeneracy ``goals`` of a plan with blocks, decided on its real
    branches (:func:`real_branches`) where the ``equalities`` hold numerically.

    Parameters
    ----------
    plan : Plan
        A plan with blocks.
    goals : list of Goal
        Sign goals (:data:`~bracketalg.geometry.goals.SIGN_GOAL_KINDS`) or non-degeneracy
        goals (:data:`~bracketalg.geometry.goals.GENERIC_GOAL_KINDS`).
    equalities : list of Goal
        The equality goals that select the component (empty: every branch).
    seed : int
        The seed of the random real instance (reported with the verdicts).

    Returns
    -------
    tuple of SignResult
        Per goal: :data:`~bracketalg.geometry.signs.DIAGRAM` on the branches named in the
        note where it holds, ``refuted`` when it fails on every branch where the equalities
        hold (the note gives the instance), ``undecided`` when no branch qualifies.
    """
    t0 = time.perf_counter()
    if not goals:
        return ()
    try:
        brs = real_branches(plan, random.Random(seed))
    except InfeasibleError as exc:
        return tuple(SignResult(str(g), GoalStatus.UNDECIDED, "", 0.0, (), str(exc), seed=seed)
                     for g in goals)
    good = [b for b in brs if _equalities_hold(plan, equalities, b.values)]
    out = []
    for g in goals:
        seconds = time.perf_counter() - t0
        if not good:
            out.append(SignResult(str(g), GoalStatus.UNDECIDED, "", seconds, (),
                                  "no real branch of the blocks where the equality goals hold",
                                  seed=seed))
            continue
        ok, bad = [], []
        for b in good:
            (ok if _sign_holds(plan, g, b.values) else bad).append(b)
        names = "; ".join(b.describe() for b in ok)
        if g.kind in GENERIC_GOAL_KINDS:
            status = GoalStatus.PROVED_GENERIC if ok else GoalStatus.UNDECIDED
            note = (f"the equality it denies is non-zero at a real instance ({names})" if ok
                    else "the equality it denies vanishes at every real branch found")
            out.append(SignResult(str(g), status, "witness", seconds, (), note, seed=seed))
        elif ok:
            also = (f"; it fails on {'; '.join(b.describe() for b in bad)}" if bad else "")
            out.append(SignResult(str(g), DIAGRAM, "diagram", seconds, (),
                                  f"{DIAGRAM_MEANING}; holds on {names}{also}", seed=seed))
        else:
            pts = {n: [round(x, 6) for x in v] for n, v in bad[0].values.items()
                   if plan.config.kind_of(n) == "point" and not n.startswith("_")}
            out.append(SignResult(str(g), GoalStatus.REFUTED, "witness", seconds, (),
                                  "fails at a random real instance on every real branch of the "
                                  f"blocks where the equalities hold "
                                  f"({'; '.join(b.describe() for b in bad)}): {pts}",
                                  seed=seed))
    return tuple(out)


# the degree of each sign goal's polynomial in the coordinates of its points
# (``nonnegative``: a bracket expression of any degree; 6 covers three plane brackets)
_SIGN_DEGREE = {"same_orientation": 4, "opposite_orientation": 4, "same_arc": 4,
                "opposite_arc": 4, "obtuse": 2, "acute": 2}


def _sign_holds(plan: Plan, goal: Goal, values: dict) -> bool:
    """The sign goal at the real instance ``values``, with values within ``ZERO`` times the
    scale of the goal's own points (to the polynomial's degree) counted as zero.  (The
    scale of every object, lines included, made a rhombus's true ``sameclock`` fail: its
    value 7.6 lay under a threshold of 50 built from a line's coefficient 27.2.)"""
    if goal.kind in GENERIC_GOAL_KINDS:
        return not _equalities_hold(plan, [negated_goal(goal)], values)
    poly, strict = sign_polynomial(goal, values)
    names = (parse_bracket_expression(goal.text, goal.location).points
             if goal.kind == "nonnegative" else goal.args)
    s = _scale({n: values[n] for n in names})
    eps = ZERO * s ** _SIGN_DEGREE.get(goal.kind, 6)
    return float(poly) > eps if strict else float(poly) > -eps
