"""Random realizations of configurations along a constructive order.

Each object is placed from its solution set (:func:`bracketalg.geometry.dof.analyze`) at the
already placed objects: random values for its free parameters, the dependent coordinates
solved.  On a circle or sphere a point is taken as the *second* intersection of a random line
through an already placed point of that circle, when there is one, so that the instance stays
rational; otherwise a square root is needed (found mod p about half of the time, rarely over
QQ -- :class:`InfeasibleError` says so after a few tries).
"""

from __future__ import annotations

import random
from collections.abc import Sequence

import flint

from bracketalg.errors import InfeasibleError, NoPointError
from bracketalg.geometry.blocks import plan_with_blocks as make_plan
from bracketalg.geometry.blocks import realize_plan
from bracketalg.geometry.config import Configuration
from bracketalg.geometry.dof import Field

#: The failure when a quadratic has no root in the field (another prime may have one).
from bracketalg.geometry.placement import (  # re-exported: the public names of this module
    NO_POINT,
    Step,
    active_constraints,
    analysis_of,
    candidates,
    form_value,
    known_point_names,
    may_coincide,
    place,
)

__all__ = [
    "NO_POINT",
    "Step",
    "active_constraints",
    "analysis_of",
    "candidates",
    "form_value",
    "homogeneous_points",
    "known_point_names",
    "may_coincide",
    "place",
    "realize_order",
    "sample_instances",
]


def realize_order(
    config: Configuration,
    order: Sequence[str],
    field: Field,
    rng: random.Random,
    tries: int = 8,
    identified: Sequence[tuple[str, str]] = (),
) -> dict[str, tuple]:
    """A random non-degenerate realization along a fixed ``order`` (every object placed, no two
    objects of a kind equal, except the pairs ``identified`` by the plan,
    :attr:`~bracketalg.geometry.planner.Plan.identified`, when every candidate value of the
    first is the second); retried ``tries`` times before :class:`InfeasibleError`."""
    config = config.normalized
    active = active_constraints(config, order)
    same = dict(identified)
    last, no_point = "no attempt", False
    for _ in range(tries):
        values: dict[str, tuple] = {}
        seen: dict[tuple, str] = {}
        for name in order:
            an, cands = place(config, name, active[name], values, field, rng)
            if not an.consistent:
                last = f"{name}: constraints {', '.join(map(str, active[name]))} are inconsistent"
                break
            kind = config.kind_of(name)
            good = [v for v in cands if (kind,) + v not in seen]
            if not good and name in same:  # forced onto an earlier object: it is that one
                good = [v for v in cands if seen[(kind,) + v] == same[name]]
            if not good:
                no_point = not cands
                last = (
                    f"{name}: {NO_POINT}"
                    if not cands
                    else f"{name} coincides with {seen[(kind,) + cands[0]]}"
                )
                break
            values[name] = good[0]
            seen.setdefault((kind,) + good[0], name)
        else:
            return values
    error = NoPointError if no_point else InfeasibleError
    raise error(f"no non-degenerate realization along the order: {last}")


def homogeneous_points(
    config: Configuration, values: dict[str, tuple], p: int | None
) -> dict[str, tuple]:
    """Every point's homogeneous coordinates ``(x, y[, z], 1)``: ints in [0, p) or ``fmpq``."""
    out = {}
    for o in config.objects:
        if o.kind == "point":
            v = values[o.name]
            out[o.name] = tuple(int(x) for x in v) + (1,) if p else tuple(v) + (flint.fmpq(1),)
    return out


def sample_instances(
    config: Configuration, count: int, *, p: int | None = None, seed: int = 0, plan=None
) -> list[dict[str, tuple]]:
    """``count`` generic random instances: point name -> homogeneous coordinates.

    Over GF(p) (Python ints in [0, p)) when ``p`` is given, else exact ``flint.fmpq``.  The
    constructive order comes from ``plan`` (a :class:`bracketalg.geometry.planner.Plan`) or
    is computed (with coupled blocks when there is no constructive order,
    :func:`bracketalg.geometry.blocks.plan_with_blocks`; each block is then solved at fresh
    random values, at one of its roots).  Raises :class:`InfeasibleError` when no
    non-degenerate instance exists.
    """
    if plan is None:
        plan = make_plan(config, seed=seed, p=p)
    rng = random.Random(seed)
    field = Field(p)
    if plan.blocks:
        # instances in GF(p) itself (discover's linear algebra is mod p): a block without a
        # point there is drawn again at other values, not solved in an extension
        return [homogeneous_points(config, realize_plan(plan, field, rng, extend=False)[0], p)
                for _ in range(count)]
    return [
        homogeneous_points(
            config, realize_order(config, plan.order, field, rng, identified=plan.identified), p
        )
        for _ in range(count)
    ]
