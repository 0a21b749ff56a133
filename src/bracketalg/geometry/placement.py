"""Placing one object at the already placed ones: its solution set and candidate values.

:func:`place` analyses an object's active constraints at the placed objects
(:func:`bracketalg.geometry.dof.analyze`) and draws its candidate values (random free
parameters, dependent coordinates solved; on a circle the second intersection of a random
line through a point of it, so that the value stays rational).  The planner searches orders
with it; :mod:`bracketalg.geometry.realize` realizes a fixed order.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import Analysis, Field, Form, analyze, ncoords, object_equations

__all__ = [
    "NO_POINT",
    "Step",
    "active_constraints",
    "analysis_of",
    "candidates",
    "form_value",
    "known_point_names",
    "may_coincide",
    "place",
]

NO_POINT = "no point of its solution set in the field"


def form_value(f: Form, xs: Sequence) -> Any:
    """The value of a :class:`Form` at ``xs``."""
    total: Any = 0
    for key, c in f.terms.items():
        term = c
        for i in key:
            term = term * xs[i]
        total = total + term
    return total


def _combine(x0, basis, t, field: Field) -> tuple:
    out = list(x0)
    for tj, b in zip(t, basis, strict=False):
        out = [o + tj * bi for o, bi in zip(out, b, strict=False)]
    return tuple(field(0) + o for o in out)


def candidates(
    an: Analysis, field: Field, rng: random.Random, known: Sequence[tuple] = ()
) -> list[tuple]:
    """Candidate values of the object (random along its free parameters); one value, or the
    two points of a line-quadric intersection; empty when no point was found in the field."""
    k = len(an.basis)
    if an.sphere is None:
        return [_combine(an.x0, an.basis, [field.random(rng) for _ in range(k)], field)]
    q = an.sphere
    for y in known:  # t_Y: the free coordinates of Y relative to x0
        ty = [y[f] - an.x0[f] for f in an.free]
        u = [field.random(rng) for _ in range(k)]
        line = [Form({(): ty[j]}) + Form({(0,): u[j]}) for j in range(k)]
        g = _reparam(q, line)
        a2, a1 = g.coefficient((0, 0)), g.coefficient((0,))
        if a2 != 0:
            s = -a1 / a2
            return [_combine(an.x0, an.basis, [ty[j] + s * u[j] for j in range(k)], field)]
    for _ in range(24):
        fixed = [field.random(rng) for _ in range(k - 1)]
        line = [Form({(): v}) for v in fixed] + [Form({(0,): 1})]
        g = _reparam(q, line)
        a2, a1, a0 = g.coefficient((0, 0)), g.coefficient((0,)), g.coefficient(())
        if a2 == 0:
            if a1 == 0:
                continue
            roots = [-a0 / a1]
        else:
            r = field.sqrt(a1 * a1 - 4 * a2 * a0)
            if r is None:
                continue
            roots = [(-a1 + r) / (2 * a2), (-a1 - r) / (2 * a2)]
        rng.shuffle(roots)
        return [_combine(an.x0, an.basis, fixed + [t], field) for t in roots]
    return []


def _reparam(q: Form, line: Sequence[Form]) -> Form:
    """``q(line(s))`` for forms ``line`` in one variable ``s``."""
    return form_value(q, line) + Form({})


@dataclass(frozen=True)
class Step:
    """One placed object: its solution analysis and its active constraints."""

    name: str
    constraints: tuple[Constraint, ...]
    analysis: Analysis


def active_constraints(config: Configuration, order: Sequence[str]) -> dict[str, list[Constraint]]:
    """Constraint -> the object among its arguments built last along ``order``."""
    pos = {name: i for i, name in enumerate(order)}
    out: dict[str, list[Constraint]] = {name: [] for name in order}
    for c in config.normalized.constraints:
        out[max(c.args, key=pos.__getitem__)].append(c)
    return out


def _equal_segments(config: Configuration) -> dict[frozenset, frozenset]:
    """Segment (a pair of points) -> the class of segments of equal length that the
    ``equal_distance`` constraints give, closed transitively."""
    parent: dict[frozenset, frozenset] = {}

    def root(s: frozenset) -> frozenset:
        while parent.setdefault(s, s) != s:
            parent[s] = parent[parent[s]]
            s = parent[s]
        return s

    for c in config.normalized.constraints:
        if c.kind == "equal_distance":
            a, b = root(frozenset(c.args[:2])), root(frozenset(c.args[2:]))
            parent[a] = b
    classes: dict[frozenset, set] = {}
    for s in parent:
        classes.setdefault(root(s), set()).add(s)
    return {s: frozenset(classes[root(s)]) for s in parent}


def known_point_names(
    config: Configuration, name: str, cons: Sequence[Constraint], values
) -> list[str]:
    """Placed points lying on a circle/sphere that ``name`` must lie on: on named circles,
    and, for ``|P name| = |P Q|``, every placed ``R`` with ``|PR| = |PQ|`` by a chain of
    ``equal_distance`` constraints (the circle of centre P through Q)."""
    round_ = {
        c.args[1]
        for c in cons
        if c.kind == "on"
        and c.args[0] == name
        and config.kind_of(c.args[1]) in ("circle", "sphere")
    }
    pts = []
    for c in config.normalized.constraints:
        if c.kind == "on" and c.args[1] in round_ and c.args[0] != name and c.args[0] in values:
            pts.append(c.args[0])
    segments = None
    for c in cons:
        if c.kind == "equal_distance" and name in c.args:
            segments = segments if segments is not None else _equal_segments(config)
            for centre in sorted(set(c.args) - {name}):
                radius = frozenset((centre, name))
                for seg in sorted(segments.get(radius, ()), key=sorted):
                    if centre in seg and len(seg) == 2:
                        (q,) = seg - {centre}
                        if q != name and q in values:
                            pts.append(q)
    return list(dict.fromkeys(pts))


def analysis_of(
    config: Configuration, name: str, cons: Sequence[Constraint], values: dict, field: Field
) -> tuple[Analysis, list[list]]:
    """The solution set of ``name`` under its active constraints ``cons`` at ``values``."""
    kind = config.kind_of(name)
    eqs = object_equations(config, cons, name, values, field)
    an = analyze(
        eqs, ncoords(kind, config.dimension), field, config.dimension if kind == "point" else 0
    )
    return an, eqs


def place(
    config: Configuration,
    name: str,
    cons: Sequence[Constraint],
    values: dict,
    field: Field,
    rng: random.Random,
) -> tuple[Analysis, list[tuple]]:
    """Analyze ``name``'s active constraints at ``values`` and propose candidate values."""
    an, eqs = analysis_of(config, name, cons, values, field)
    if not an.consistent:
        return an, []
    known = (
        [values[y] for y in known_point_names(config, name, cons, values)]
        if an.sphere is not None
        else []
    )
    known = [
        y
        for y in known
        if all(form_value(f, y) == 0 for e in eqs for f in e if isinstance(f, Form))
    ]
    return an, candidates(an, field, rng, known)


def may_coincide(config: Configuration) -> frozenset[str]:
    """The objects that may equal another object of their kind without making a realization
    degenerate: the auxiliary ones (sugar lines and circles, points a translation adds).  An
    auxiliary line is *the* line through its points, and a second description of one line
    is that line (the perpendicular at ``a`` to a perpendicular at ``a``); an auxiliary
    point may be a named one (the midpoint of a diagonal is the centre of a square).  Named
    objects must be distinct, as in the paper."""
    return frozenset(o.name for o in config.objects if o.auxiliary)
