"""The translator: an AlphaGeometry problem as a :class:`~bracketalg.geometry.strategy.Task`.

A problem line is ``clause; clause; ... ? goal``; a clause is ``outputs = construction[,
construction]`` (two loci: the outputs lie on both), e.g.
``a b c = triangle a b c; h = on_tline h b a c, on_tline h c a b ? perp a h b c``.  A
construction may omit its output points (``h = on_tline b a c``).

Each construction becomes points and constraints of :mod:`bracketalg.geometry.config`
(``collinear``, ``parallel``, ``perpendicular``, ``midpoint``, ``equal_distance``,
``concyclic``); angle constructions are rewritten with auxiliary points (named ``_...``)
into *rational* ones, so that the planner finds a constructive order without square roots
and with the right component:

* the internal bisector of angle ``a b c`` is the line from ``b`` to the midpoint of ``a``
  and the point ``d`` of ray ``b c`` with ``|bd| = |ba|``; the planner builds ``d`` on the
  circle (centre ``b``, through ``a``) first and ``c`` on line ``b d`` after (the reordering
  that makes incentres and excentres rational: a polynomial identity on the region where
  ``d`` is on the ray holds everywhere, so the component is the right one);
* an angle is copied through inscribed angles: on a circle through ``a``, the chords cut by
  lines through ``a`` in directions ``u, v, w, x`` satisfy ``angle(u, v) = angle(w, x)``
  iff ``P_u P_x`` is parallel to ``P_v P_w`` -- every point is a second intersection;
* ``eqdistance x a b c`` is the circle of centre ``a`` through ``a + c - b``.

Goals become our goals; ``eqangle`` and ``eqratio`` are bracket relations through the
circular points: with ``|X Y I| = i (Y - X)`` as a complex number and ``|X Y J|`` its
conjugate (times ``-i``), ``angle(AB, CD) = angle(PQ, UV)`` (directed, mod pi) is Laguerre's
``|C D I| |A B J| |P Q I| |U V J| - |C D J| |A B I| |P Q J| |U V I| = 0`` and
``|AB|^2 = |A B I| |A B J|``.  Newclid's ratio and similarity constructions (``simtri``,
``contri``, ``eqratio``, ``rconst``, ``rconst2``) and numeric lengths (``lconst``, in a free
auxiliary unit) are rational as well (:meth:`_Builder.similar`, :meth:`_Builder.scaled`).
Fixed angles (``s_angle``, ``aconst``, ``acompute``, ``aequation``) are free angles (an
identity in them holds at their real values) or, for multiples of 15 degrees, exact angles
read off an auxiliary frame with the plane's orientation and ``sqrt 3`` (for multiples of 36
degrees: a regular-pentagon frame, ``sqrt 5`` and ``sin 36``; :class:`_Angles`).
Constructions we cannot express (trisections, common tangents, ...) are reported by name in
:attr:`Translation.unsupported`.
"""


from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from bracketalg.alphageometry.angles import (
    _angle_values,
    _Angles,
    _ray_degrees,
    _rotated,
    _rotation,
)
from bracketalg.alphageometry.builder import Unsupported, _Builder, _none
from bracketalg.alphageometry.constructions import (
    CONSTRUCTIONS,
    NUMERIC_LAST,
    UNSUPPORTED,
    construction_points,
)
from bracketalg.alphageometry.goals import _GOAL_ARITY, _angle_goals, _goals
from bracketalg.alphageometry.syntax import Clause, Problem, Term
from bracketalg.errors import InputError
from bracketalg.geometry.config import Configuration, GeoObject, Goal
from bracketalg.geometry.goals import is_inequality_goal
from bracketalg.geometry.strategy import Task

__all__ = [
    "Translation",
    "translate",
]


@dataclass(frozen=True)
class Translation(Task):
    """A problem as a :class:`~bracketalg.geometry.strategy.Task` (our configuration, goals
    and the construction's hints); ``config`` is None and ``unsupported`` names what we
    cannot express when something is unsupported.  ``free_angles``: fixed angles read as
    free ones (a failure is then no refutation); ``rotations``: points drawn as rotations by
    the angle frame (rational, see :func:`~bracketalg.alphageometry.angles._rotated`)."""

    problem: Problem | None = None
    unsupported: tuple[str, ...] = ()
    free_angles: tuple[str, ...] = ()
    rotations: tuple[str, ...] = ()









def translate(problem: Problem, angles: str = "free") -> Translation:
    """The problem as a :class:`Translation` (a task of :mod:`bracketalg.geometry.strategy`).

    Parameters
    ----------
    problem : Problem
        A parsed problem.
    angles : {"free", "frame"}
        How fixed angles are read (:class:`~bracketalg.alphageometry.angles._Angles`).

    Returns
    -------
    Translation
        Our configuration, goals and hints; ``unsupported`` names what we cannot express
        (then ``config`` is None).

    Raises
    ------
    InputError
        A point constructed twice or used before it is constructed, a goal on an unknown point.

    Examples
    --------
    >>> from bracketalg.alphageometry.syntax import parse_problem
    >>> tr = translate(parse_problem("a b = segment a b; m = midpoint m a b ? coll a m b"))
    >>> [c.kind for c in tr.config.constraints], [g.kind for g in tr.goals]
    (['midpoint'], ['collinear'])
    """
    b = _Builder()
    values = _angle_values(problem)
    fine = any(v % 30 for v in values if v % 15 == 0) or not values
    exact = [v for v in values if v % 90]
    pentagon = any(v % 36 == 0 for v in exact) and not any(v % 15 == 0 for v in exact)
    b.angles = _Angles(b, angles, fine, pentagon)
    missing: list[str] = []
    for clause in problem.clauses:
        for o in clause.outputs:
            if o in b.points and o not in b.aux:
                raise InputError(f"point {o} is constructed twice", clause.location)
        rotation = _rotation_terms(b, clause)
        for i, term in enumerate(clause.terms):
            b.location = term.location
            if term.name in UNSUPPORTED or term.name not in CONSTRUCTIONS:
                missing.append(term.name)
                continue
            pts = construction_points(term, clause.outputs)
            for x in pts[:-1] if term.name in NUMERIC_LAST else pts:
                if x not in b.points and x not in clause.outputs:
                    raise InputError(f"point {x} is used before it is constructed", term.location)
            for o in clause.outputs:
                b.point(o)
            if rotation is not None and i in rotation[:2]:  # both terms: one rotation
                if i == rotation[0]:
                    _rotated(b, pts[1], pts[2], rotation[2])
                continue
            _, k, build = CONSTRUCTIONS[term.name]
            if build is _none:
                b.free.extend(pts)
            try:
                build(b, pts)
            except Unsupported as exc:
                missing.append(f"{term.name} ({exc})")
        for o in clause.outputs:
            b.point(o)
        order = _clause_order(clause, [a for a in b.points if a in b.aux and a not in b.sequence])
        b.sequence.extend(x for x in order if x not in b.sequence)
    goals: list[Goal] = []
    choices: list[tuple[int, tuple[Goal, ...]]] = []
    for g in problem.goals:
        if g.name in ("aconst", "acompute", "aequation"):
            b.location = g.location
            try:
                alternatives = _angle_goals(g, b)
            except Unsupported as exc:
                missing.append(f"goal {g.name} ({exc})")
                continue
            if len(alternatives) > 1:
                choices.append((len(goals), tuple(alternatives)))
            goals.append(alternatives[0])
            continue
        if g.name not in _GOAL_ARITY:
            missing.append(f"goal {g.name}")
            continue
        where = {"rconst": 4, "r2const": 4, "aconst": 4, "lconst": 2, "lequation": 0}
        for x in g.args[: where.get(g.name)]:
            if x not in b.points or x in b.aux:
                raise InputError(f"goal names an unknown point {x!r}", g.location)
        try:
            goals.extend(_goals(g, b.unit, b.points))
        except Unsupported as exc:
            missing.append(str(exc))
    if missing:
        return Translation(problem.name, None, (), problem=problem,
                           unsupported=tuple(dict.fromkeys(missing)))
    # points made by goals (a unit, the angle frame: built from the unit only) come last
    b.sequence.extend(q for q in b.points if q not in b.sequence)
    for d in b.first:  # build d before c when a and b come first: the bisector is rational
        vertex, a, c = b.ray[d]
        seq = b.sequence
        if c in b.free and max(seq.index(vertex), seq.index(a)) < seq.index(c):
            seq.remove(d)
            seq.insert(seq.index(c), d)
    objects = [GeoObject(n, "point", auxiliary=n in b.aux) for n in b.points]
    equalities = tuple(g for g in goals if not is_inequality_goal(g))  # signs: checked apart
    config = Configuration(2, tuple(objects), tuple(b.cons), equalities, problem.name)
    prefer = [p for p in b.free if p not in b.deferred] + b.first if b.first else []
    # the first two named free points (a triangle's a b) built first: the gauge fixes them
    # (geometry.gauge), and the lines and circles through them come after, as rational rules
    pair = [p for p in b.free if p not in b.deferred and p not in b.aux][:2]
    prefer = pair + prefer if len(pair) == 2 else prefer
    return Translation(
        problem.name,
        config,
        tuple(goals),
        prefer=tuple(dict.fromkeys(prefer)),
        sequence=tuple(b.sequence),
        through=frozenset(b.through),
        choices=tuple(choices),
        rays=tuple((d, *v) for d, v in b.ray.items()),
        problem_order_first=b.angles.used_frame,
        problem=problem,
        free_angles=b.angles.describe(),
        rotations=tuple(x for x, (_, _, theta) in b.rotations.items() if theta % 180),
    )


# shapes whose last output is built from the others through auxiliary points
_LAST_FROM_AUX = {
    "parallelogram",
    "rectangle",
    "square",
    "isquare",
    "shift",
    "eq_trapezoid",
    "eq_quadrangle",
    "eqdia_quadrangle",
    "triangle12",
}


def _clause_order(clause: Clause, aux: list[str]) -> list[str]:
    """The clause's new points in construction order (as the problem builds them)."""
    outs = list(clause.outputs)
    names = {t.name for t in clause.terms}
    if names & {"incenter2", "excenter2"}:  # the centre first, then its feet
        return aux + outs[3:] + outs[:3]
    if names & _LAST_FROM_AUX:
        return outs[:-1] + aux + outs[-1:]
    return aux + outs




def _rotation_terms(b: _Builder, clause: Clause) -> tuple[int, int, tuple] | None:
    """``(i, j, rotation)`` when term ``i`` is ``s_angle a v x theta`` and term ``j`` puts
    ``x`` on the circle of centre ``v`` through a point at the distance ``|va|``, with the
    rotation about ``v`` by ``theta`` drawn exactly (:func:`_rotation`): then ``x`` is the
    image of ``a`` under it (the ray reading of ``s_angle``: its line meets the circle there
    and at the mirror point ``2 v - x``, the other branch, which is dropped)."""
    if len(clause.outputs) != 1 or len(clause.terms) != 2:
        return None
    sides = []
    for term in clause.terms:
        if term.name not in CONSTRUCTIONS or term.name in UNSUPPORTED:
            return None
        sides.append(construction_points(term, clause.outputs))
    for i, j in ((0, 1), (1, 0)):
        circle = _circle_of(clause.terms[j], sides[j])
        if clause.terms[i].name != "s_angle" or circle is None:
            continue
        a, v, x, angle = sides[i]
        if circle[:2] != (x, v) or not b.equal_known((v, circle[2]), (v, a)):
            continue
        rotation = _rotation(b, a, v, _ray_degrees(angle, clause.terms[i].location))
        if rotation is not None:
            return i, j, rotation
    return None


def _circle_of(term: Term, p: Sequence[str]) -> tuple[str, str, str] | None:
    """``(x, centre, through)`` when ``term`` (signature ``p``) puts its output ``x`` on the
    circle of ``centre`` through a named point."""
    if term.name == "on_circle":
        return p[0], p[1], p[2]
    if term.name == "eqdistance" and p[1] in p[2:]:  # |xa| = |a c| or |c a|
        return p[0], p[1], p[3] if p[2] == p[1] else p[2]
    return None
