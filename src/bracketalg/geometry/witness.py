"""A real (floating-point) witness of a plan with blocks, step by step.

The realizations of :mod:`bracketalg.geometry.blocks` live in GF(p) or QQ; a diagram needs
real coordinates.  :func:`real_witness` follows the plan's steps: each single object or block
is solved in floating point, its earlier objects fixed, by Newton's method in scipy's least
squares from random starts until the residuals vanish and the objects stay apart from the
others of their kind.  The free coordinates of a step are whatever the solver leaves them.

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

import numpy as np
from scipy.optimize import least_squares

from bracketalg.errors import InfeasibleError
from bracketalg.geometry.blocks import block_constraints
from bracketalg.geometry.dof import constraint_equations, ncoords
from bracketalg.geometry.planner import Plan

__all__ = ["real_witness"]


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
