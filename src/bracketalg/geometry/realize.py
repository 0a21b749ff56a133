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
from dataclasses import dataclass
from typing import Any

import flint

from bracketalg.errors import InfeasibleError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import Analysis, Field, Form, analyze, ncoords, object_equations

#: The failure when a quadratic has no root in the field (another prime may have one).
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
    last = "no attempt"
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
    raise InfeasibleError(f"no non-degenerate realization along the order: {last}")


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
    is computed.  Raises :class:`InfeasibleError` when no non-degenerate instance exists.
    """
    from bracketalg.geometry.planner import plan as make_plan

    if plan is None:
        plan = make_plan(config, seed=seed, p=p)
    rng = random.Random(seed)
    field = Field(p)
    return [
        homogeneous_points(
            config, realize_order(config, plan.order, field, rng, identified=plan.identified), p
        )
        for _ in range(count)
    ]
