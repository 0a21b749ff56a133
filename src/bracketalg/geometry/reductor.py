"""Sparse reductor sets (Bondyfalat, Mourrain, Papadopoulo, section 4.1).

Along a constructive order each object is written from its *own* constraints with earlier
objects only, so every rule involves the new object and a few parents: the set stays sparse.
The geometric type -- which constraints are independent, which coordinates are free, whether a
circle/sphere condition remains -- is read off the planner's random instance (the vanishing of
the relevant minors there, as the paper does), and gives the rule:

* **rational**: the independent linear equations solved by Cramer's rule,
  ``D v - N_v`` for each dependent coordinate ``v`` (common denominator ``D``), the object's
  free coordinates being new parameters (point on two lines, line through two points, plane
  through three points, parallel/perpendicular through a point, circle through three points
  or by centre and point, ...);
* **second intersection**: a point on a line (or in a plane) and a circle/sphere through an
  already built point ``Y``: the sphere equation restricted to the linear solutions is a
  quadratic ``q2 u^2 + q1 u + q0`` with root ``Y_u``, so ``u = -q1/q2 - Y_u`` (Vieta);
* **implicit**: otherwise that quadratic itself (e.g. a general circle-circle intersection),
  used by pseudo-division.

Reduction (:meth:`ReductorSet.reduce`) substitutes the rules from the last object back to the
first (``D^d G(N/D)`` as a resultant with ``D v - N``) and pseudo-divides by implicit rules,
on python-flint ``fmpz_mpoly``; what remains is a polynomial in the free parameters.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property

import flint

from bracketalg.algebra.linalg import determinant
from bracketalg.algebra.polynomials import PolynomialRing, coefficients_in, pseudo_division
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import DeadlineExceeded, TooExpensiveError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import Field, Form, constraint_equations, coordinate_names
from bracketalg.geometry.gauge import PLANE_VALUES, Gauge, choose_gauge, no_gauge
from bracketalg.geometry.placement import active_constraints, analysis_of
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.planner import plan as make_plan

__all__ = [
    "I_UNIT",
    "GUARD_FACTOR",
    "GUARD_SECONDS",
    "STRIP_TERMS",
    "STRIP_TERMS_PER_SECOND",
    "S_TMP",
    "Reduction",
    "ReductorSet",
    "Rule",
    "coefficients_in",
    "describe_condition",
    "display_name",
    "pseudo_remainder",
    "reductor_set",
    "resultant_terms",
]

I_UNIT = "i_unit"  # the symbolic square root of -1 (rule i_unit^2 + 1 = 0) for brackets with I, J

#: the most terms of a polynomial that the elimination factors (a larger one keeps its
#: content only: factoring is the expensive step)
STRIP_TERMS = 30_000
#: with less than :data:`GUARD_SECONDS` left, the most terms per second left that the
#: elimination factors (the factorisation is not interrupted; a larger polynomial keeps its
#: content only)
STRIP_TERMS_PER_SECOND = 3_000
#: the time left (seconds) under which the elimination starts no step that may not fit
GUARD_SECONDS = 60.0
#: a resultant whose proved term bound exceeds this many times ``max_terms`` is such a step
#: (the bound ignores cancellation: on ``imo_2004_p1_generalized`` a step bounded by 937 120
#: terms stays under 400 000; ``r52``'s 25-million-term one is bounded far above)
GUARD_FACTOR = 10

S_TMP = "s_tmp"  # the distance parameter along a secant, eliminated while building a rule


@dataclass(frozen=True)
class Rule:
    """The rewriting rule of one object.

    ``kind`` is ``"free"``, ``"rational"``, ``"second_intersection"`` or ``"implicit"`` (or
    ``"split"`` on a branch: an implicit rule's root, rational there, as ``second``).
    ``dependent[j]`` is rewritten as ``numerators[j] / denominator`` (in terms of the parents
    and the object's remaining coordinates); then a second intersection rewrites those
    coordinates ``second[j]`` as ``second_numerators[j] / second_denominator`` in terms of the
    slope parameters ``free``, and an implicit rule is ``implicit = 0``, quadratic in
    ``implicit_var``.  ``condition`` says in words what the denominator's non-vanishing means.
    """

    name: str
    kind: str
    free: tuple[str, ...]
    dependent: tuple[str, ...]
    numerators: tuple = field(repr=False)
    denominator: object = field(repr=False)
    implicit_var: str | None = None
    implicit: object = field(default=None, repr=False)
    second: tuple[str, ...] = ()
    second_numerators: tuple = field(default=(), repr=False)
    second_denominator: object = field(default=1, repr=False)
    condition: str = ""


@dataclass(frozen=True)
class Reduction:
    """The remainder of a reduction, the rules whose non-degeneracy it assumed, and the number
    of factors dropped as non-zero on the generic component."""

    remainder: object
    conditions: tuple[str, ...]
    implicit_used: bool
    stripped: int = 0


def pseudo_remainder(poly, rule, index: int):
    """Pseudo-remainder of ``poly`` by ``rule`` with respect to variable ``index``
    (:func:`~bracketalg.algebra.polynomials.pseudo_division` without the multiplier)."""
    return pseudo_division(poly, rule, index)[0]


def display_name(config: Configuration, name: str) -> str:
    """An auxiliary object by its points (``line(A B)``), a named one by its name."""
    obj = next((o for o in config.objects if o.name == name), None)
    if obj is None or not obj.auxiliary:
        return name
    pts = [c.args[0] for c in config.constraints if c.kind == "on" and c.args[1] == name]
    return f"{obj.kind}({' '.join(pts)})"


def describe_condition(
    config: Configuration, name: str, cons: Sequence[Constraint], kind: str, dof: int = 0
) -> str:
    """The geometric meaning of a rule's non-degeneracy (denominator != 0); empty when it is a
    condition of the coordinate chart only (an object with free parameters)."""
    dn = lambda x: display_name(config, x)  # noqa: E731
    if kind == "second_intersection":
        return (
            f"{dn(name)} is a second intersection point: the secant through the known point "
            f"is not tangent (nor isotropic)"
        )
    if dof > 0:
        return ""
    okind = config.kind_of(name)
    on = [c.args[1] for c in cons if c.kind == "on" and c.args[0] == name]
    through = [c.args[0] for c in cons if c.kind == "on" and c.args[1] == name]
    kinds_on = [config.kind_of(x) for x in on]
    if (
        okind == "point"
        and len(on) >= 2
        and all(k == "line" for k in kinds_on)
        and config.dimension == 2
    ):
        return f"lines {dn(on[0])} and {dn(on[1])} are not parallel"
    if okind == "point" and sorted(kinds_on) == ["line", "plane"]:
        return (
            f"line {dn(on[kinds_on.index('line')])} is not parallel to plane "
            f"{dn(on[kinds_on.index('plane')])}"
        )
    if okind == "point" and kinds_on.count("plane") >= 3:
        return f"planes {', '.join(on[:3])} meet in a single point"
    if okind in ("line", "plane", "circle") and len(through) == len(cons):
        need = {"line": 2, "plane": 3, "circle": 3}[okind]
        if len(through) >= need:
            what = "distinct" if okind == "line" else "not collinear"
            return f"points {', '.join(through[:need])} are {what}"
    if okind == "point" and all(c.kind == "midpoint" for c in cons):
        return ""  # a midpoint never degenerates
    return (
        f"{dn(name)} is in general position for {'; '.join(map(str, cons))} "
        f"(a minor of its equations, in the chosen frame, is non-zero)"
    )


class ReductorSet:
    """The sparse reductor set of a configuration along a constructive order.

    ``deadline``: checked by :meth:`reduce` between elimination steps (no limit unless the
    caller sets one; :meth:`on_branch` copies keep it).

    ``gauge`` (default True): fix the coordinates of the first free points as the
    configuration's symmetry group allows (:mod:`bracketalg.geometry.gauge`; ``goals``: the
    goals it must respect, the configuration's own when None); the fixed coordinates are
    constants in :attr:`symbols` and in the rules, :attr:`gauge` records them, and
    :attr:`point` is the plan's instance moved onto the gauge's slice.  False: every free
    coordinate is a parameter."""

    deadline: Deadline = NEVER

    def __init__(self, config: Configuration, plan: Plan, *, gauge: bool = True,
                 goals: Sequence | None = None):
        self.config = plan.config
        self.plan = plan
        dim = self.config.dimension
        self.coords = {n: coordinate_names(n, self.config.kind_of(n), dim) for n in plan.order}
        self.p = plan.p
        if self.p is None:
            raise ValueError("the reductor set needs a plan computed mod p")
        active = active_constraints(self.config, plan.order)
        self.gauge, self.realization, self.analyses = self._gauge(active, gauge, goals)
        # a point on a circle/sphere through a built point Y is Y + s (1, m_2, ..., m_k): the
        # slopes m_j are its parameters (the paper's "second intersection" rule)
        self.known = {
            n: self._known_point(n, active[n])
            for n in plan.order
            if self.analyses[n].sphere is not None
        }
        self.slopes = {
            n: [f"{n}_m{j}" for j in range(2, len(self.analyses[n].free) + 1)]
            for n, y in self.known.items()
            if y is not None
        }
        names = [v for n in plan.order for v in self.coords[n] + self.slopes.get(n, [])]
        names += [S_TMP, I_UNIT]
        self.ring = PolynomialRing(tuple(names))
        ctx = self.ring.zz
        self.ctx = ctx
        self.index = {v: i for i, v in enumerate(names)}
        self.gens = dict(zip(names, ctx.gens(), strict=False))
        fixed = self.gauge.values
        self.symbols = {
            n: tuple(self.gens[v] if n not in fixed or fixed[n][j] is None
                     else ctx.constant(fixed[n][j]) for j, v in enumerate(self.coords[n]))
            for n in plan.order
        }
        self.point = self._instance_point(names)
        self.rules: dict[str, Rule] = {}
        self._factor_cache: dict[int, tuple] = {}
        self.cons: dict[str, list[Constraint]] = {}
        for n in plan.order:
            self.cons[n] = active[n]
            self.rules[n] = self._rule(n, active[n])

    # -- construction ---------------------------------------------------------------------

    def _gauge(self, active, on: bool, goals) -> tuple[Gauge, dict, dict]:
        """The gauge (:func:`~bracketalg.geometry.gauge.choose_gauge` on the points without
        constraints), the plan's instance on its slice and each object's analysis there (the
        solved coordinates are chosen where the gauge's zeros are: ``n.A + 1 = 0`` with
        ``A = (1, 0)`` solves ``n_1``).  When the instance has no image there (a line through
        the origin) or an object's type changes there, the next values are tried
        (:data:`~bracketalg.geometry.gauge.PLANE_VALUES`), then no gauge."""
        plan = self.plan
        ungauged = {n: plan.objects[n].analysis for n in plan.order}
        if not on:
            return no_gauge("switched off"), plan.realization, ungauged
        if plan.blocks or plan.extension is not None:
            return no_gauge("coupled blocks (a realization in an extension field)"), \
                plan.realization, ungauged
        free = [n for n in plan.order if not active[n]]
        field = Field(self.p)
        tries = []
        for variant in range(len(PLANE_VALUES)):
            gauge = choose_gauge(self.config, free, goals, variant)
            if not gauge.fixes:
                break
            tries.append(gauge)
        if not tries:
            return gauge, plan.realization, ungauged
        if len(tries[0].fixes) > 1:  # at last a translation only (a rigid motion's |b - a|
            # may have no square root mod p)
            tries.append(replace(tries[0], fixes=tries[0].fixes[:1],
                                 reason="a translation only: the larger gauges do not fit"))
        why = ""
        for gauge in tries:
            moved = gauge.normalize(plan.realization, self.config.kinds, field)
            if moved is None:
                why = "the plan's instance has no image on the slice"
                continue
            analyses = self._analyses(active, moved, ungauged, field)
            if analyses is None:
                why = "an object is special on the slice"
                continue
            return gauge, moved, analyses
        return no_gauge(why, tries[0].invariance), plan.realization, ungauged

    def _analyses(self, active, moved, ungauged, field) -> dict | None:
        """Each object's analysis at the instance ``moved``; None when one's type differs
        from the plan's there."""
        analyses, before = {}, {}
        for n in self.plan.order:
            an = analysis_of(self.config, n, active[n], before, field)[0]
            old = ungauged[n]
            if (not an.consistent or an.dof != old.dof or len(an.free) != len(old.free)
                    or (an.sphere is None) != (old.sphere is None)):
                return None
            analyses[n] = an
            before[n] = moved[n]
        return analyses

    def _instance_point(self, names: list[str]) -> list[int]:
        """Values mod p of every ring variable at the plan's instance (slopes included)."""
        value = {}
        for n in self.plan.order:
            v = self.realization[n]
            value.update({c: int(x) for c, x in zip(self.coords[n], v, strict=True)})
            if n in self.slopes:
                free = self.analyses[n].free
                y = self.realization[self.known[n]]
                d = [v[f] - y[f] for f in free]
                if d[0] == 0:
                    raise ValueError(f"{n}: degenerate instance for its slope parameters")
                value.update(
                    {m: int(dj / d[0]) for m, dj in zip(self.slopes[n], d[1:], strict=True)}
                )
        return [value.get(x, 0) for x in names]

    def as_poly(self, x):
        """``x`` (an integer or a polynomial of the ring) as an ``fmpz_mpoly`` of the ring."""
        return x + self.ctx.constant(0) if not isinstance(x, flint.fmpz_mpoly) else x

    def _rule(self, name: str, cons: list[Constraint]) -> Rule:
        cfg, an = self.config, self.analyses[name]
        xs_names = self.coords[name]
        n = len(xs_names)
        fixed = self.gauge.values.get(name)
        if fixed is not None:  # a gauged point: its fixed coordinates are constants
            keep = [j for j, v in enumerate(fixed) if v is None]
            set_ = [j for j, v in enumerate(fixed) if v is not None]
            return Rule(name, "rational", tuple(xs_names[j] for j in keep),
                        tuple(xs_names[j] for j in set_),
                        tuple(self.ctx.constant(fixed[j]) for j in set_),
                        self.ctx.constant(1), condition="")
        if not cons:
            return Rule(name, "free", tuple(xs_names), (), (), 1, condition="")
        unknown = [Form.variable(i) for i in range(n)]
        rows, sphere, sphere_q = [], None, None
        for c in cons:
            coords = [unknown if a == name else self.symbols[a] for a in c.args]
            kinds = [cfg.kind_of(a) for a in c.args]
            for f in constraint_equations(c.kind, kinds, coords, cfg.dimension):
                if not isinstance(f, Form):
                    f = Form({(): f})
                if f.degree() <= 1:
                    rows.append(f)
                elif sphere is None:
                    sphere, sphere_q = f, f.coefficient((0, 0))
                else:
                    rows.append(f * sphere_q - sphere * f.coefficient((0, 0)))
        sel = [rows[i] for i in an.rows]
        piv, free = list(an.pivots), list(an.free)
        a_piv = [[self.as_poly(r.coefficient((j,))) for j in piv] for r in sel]
        x_free = [self.gens[xs_names[f]] for f in free]
        rhs = []
        for r in sel:
            total = -self.as_poly(r.coefficient(()))
            for f, xf in zip(free, x_free, strict=False):
                total = total - r.coefficient((f,)) * xf
            rhs.append(total)
        den = self.as_poly(determinant(a_piv))
        nums = []
        for j in range(len(piv)):
            m = [row[:j] + [rhs[i]] + row[j + 1 :] for i, row in enumerate(a_piv)]
            nums.append(self.as_poly(determinant(m)))
        g = den
        for x in nums:
            g = g.gcd(x)
        if g != 0 and g != 1:
            den, nums = den / g, [x / g for x in nums]
        if den.leading_coefficient() < 0 if den != 0 else False:
            den, nums = -den, [-x for x in nums]
        dep_names = tuple(xs_names[j] for j in piv)
        free_names = tuple(xs_names[f] for f in free)
        cond = describe_condition(cfg, name, [cons[i] for i in an.used], "rational", an.dof)
        if an.sphere is None:
            return Rule(name, "rational", free_names, dep_names, tuple(nums), den, condition=cond)
        # the sphere equation on the linear solutions: quadratic in the last free coordinate
        u = free[-1]
        values = {j: nums[k] for k, j in enumerate(piv)}
        for f, xf in zip(free, x_free, strict=False):
            values[f] = den * xf
        q = self.ctx.constant(0)
        for key, c in sphere.terms.items():
            term = self.as_poly(c) * den ** (2 - len(key))
            for i in key:
                term = term * values[i]
            q = q + term
        known = self.known.get(name)
        if known is not None:
            return self._second_intersection(name, q, free, dep_names, nums, den, cons, an.dof)
        return Rule(
            name,
            "implicit",
            free_names[:-1],
            dep_names,
            tuple(nums),
            den,
            implicit_var=xs_names[u],
            implicit=q,
            condition=cond,
        )

    def _second_intersection(self, name, q, free, dep_names, nums, den, cons, dof) -> Rule:
        """``t = t_Y + s (1, m_2, ..., m_k)`` in the free coordinates ``t``: the quadratic
        ``q(t) = a s^2 + b s`` (``s = 0`` is Y) gives the other root ``s = -b / a``."""
        xs_names = self.coords[name]
        y = self.symbols[self.known[name]]
        s = self.gens[S_TMP]
        direction = [self.ctx.constant(1)] + [self.gens[m] for m in self.slopes[name]]
        images = list(self.ctx.gens())
        for f, d in zip(free, direction, strict=True):
            images[self.index[xs_names[f]]] = y[f] + s * d
        qs = coefficients_in(q.compose(*images), self.index[S_TMP])
        a = qs.get(2, self.ctx.constant(0))
        b = qs.get(1, self.ctx.constant(0))
        snums = [a * y[f] - b * d for f, d in zip(free, direction, strict=True)]
        g = a
        for x in snums:
            g = g.gcd(x)
        if not g.is_constant() or abs(int(g.leading_coefficient())) > 1:
            a, snums = a / g, [x / g for x in snums]
        cond = describe_condition(self.config, name, cons, "second_intersection", dof)
        return Rule(
            name,
            "second_intersection",
            tuple(self.slopes[name]),
            dep_names,
            tuple(nums),
            den,
            second=tuple(xs_names[f] for f in free),
            second_numerators=tuple(snums),
            second_denominator=a,
            condition=cond,
        )

    def _known_point(self, name: str, cons) -> str | None:
        """A built point on the same circle/sphere that solves ``name``'s system at the
        plan's instance (so that ``name`` is the other intersection), or None."""
        from bracketalg.geometry.dof import Field, object_equations
        from bracketalg.geometry.realize import form_value, known_point_names

        values = {
            n: self.plan.realization[n] for n in self.plan.order[: self.plan.order.index(name)]
        }
        eqs = object_equations(self.config, cons, name, values, Field(self.p))
        for p_name in known_point_names(self.config, name, cons, values):
            y = values[p_name]
            if y != self.plan.realization[name] and all(
                form_value(f, y) == 0 for e in eqs for f in e if isinstance(f, Form)
            ):
                return p_name
        return None

    # -- output ---------------------------------------------------------------------------

    @property
    def free_variables(self) -> list[str]:
        return [v for n in self.plan.order for v in self.rules[n].free]

    @property
    def dependent_variables(self) -> list[str]:
        out = []
        for n in self.plan.order:
            r = self.rules[n]
            out.extend(r.dependent)
            out.extend(r.second)
            if r.implicit_var is not None:
                out.append(r.implicit_var)
        return out

    def polynomials(self) -> list[tuple[str, object]]:
        """The triangular set: (main variable, polynomial) in the variable order."""
        out = []
        for n in self.plan.order:
            r = self.rules[n]
            for v, num in zip(r.dependent, r.numerators, strict=False):
                out.append((v, r.denominator * self.gens[v] - num))
            for v, num in zip(r.second, r.second_numerators, strict=True):
                out.append((v, r.second_denominator * self.gens[v] - num))
            if r.kind == "implicit":
                out.append((r.implicit_var, r.implicit))
        return out

    def to_json(self) -> dict:
        to_s = self.ring.to_string
        polys = self.polynomials()
        return {
            "order": list(self.plan.order),
            "free_variables": self.free_variables,
            "dependent_variables": self.dependent_variables,
            "polynomials": [
                {
                    "variable": v,
                    "polynomial": to_s(p),
                    "terms": len(p),
                    "variables": len(_support(p)),
                }
                for v, p in polys
            ],
            "count": len(polys),
            "max_variables_per_polynomial": max((len(_support(p)) for _, p in polys), default=0),
            "rules": [
                {
                    "object": n,
                    "type": r.kind,
                    "rules": [
                        f"{v} = ({to_s(num)}) / ({to_s(r.denominator)})"
                        for v, num in zip(r.dependent, r.numerators, strict=False)
                    ]
                    + [
                        f"{v} = ({to_s(num)}) / ({to_s(r.second_denominator)})"
                        for v, num in zip(r.second, r.second_numerators, strict=True)
                    ],
                    "implicit": to_s(r.implicit) if r.kind == "implicit" else None,
                    "nondegeneracy": r.condition,
                }
                for n, r in self.rules.items()
                if r.kind != "free"
            ],
            "seed": self.plan.seed,
            "gauge": self.gauge.to_json(),
        }

    def on_branch(self, rules: dict[str, Rule], point: Sequence[int]) -> ReductorSet:
        """A copy that reduces with the rules of one branch (:mod:`~bracketalg.geometry.components`:
        split roots as rational rules) and strips factors at ``point``, an instance mod p of
        that branch (the plan's instance may lie on another)."""
        other = copy.copy(self)
        other.rules = dict(rules)
        other.point = list(point)
        other._factor_cache = {}
        other.__dict__.pop("degree_bounds", None)
        other.__dict__.pop("_ungauged", None)  # (its ungauged set is not on the branch)
        return other

    def for_goal(self, goal) -> ReductorSet:
        """This reductor set when ``goal`` is invariant under the gauge's group
        (:meth:`~bracketalg.geometry.gauge.Gauge.admits`), else one of the same class and plan
        without the gauge (made once): a goal given apart from the configuration (on the
        command line) may break the symmetry the gauge was chosen for.  On a copy of
        :meth:`on_branch` the answer is the ungauged set of the whole configuration (its
        branches are to be computed again)."""
        if self.gauge.admits(self.config, goal):
            return self
        return self.ungauged()

    def ungauged(self) -> ReductorSet:
        """This reductor set without its gauge (itself when it has none; made once): the
        parameters of instances drawn by the planner, which do not lie on the slice."""
        if not self.gauge.fixes:
            return self
        other = self.__dict__.get("_ungauged")
        if other is None:
            other = type(self)(self.config, self.plan, gauge=False)
            other.deadline = self.deadline
            self.__dict__["_ungauged"] = other
        return other

    # -- reduction ------------------------------------------------------------------------

    def reduce(self, poly, max_terms: int = 400_000) -> Reduction:
        """Reduce ``poly`` (in the coordinates) to a polynomial in the free parameters.

        :attr:`deadline` is checked after each elimination step
        (:class:`~bracketalg.errors.DeadlineExceeded`).  With less than
        :data:`GUARD_SECONDS` left, a step is not started when it may not fit (flint's C code
        is not interrupted): a resultant whose proved term bound (:func:`resultant_terms`)
        exceeds :data:`GUARD_FACTOR` times ``max_terms`` raises
        :class:`~bracketalg.errors.DeadlineExceeded` before it is computed (the time, not the
        size, is what it would exceed: the bound ignores cancellation, the result may stay
        under ``max_terms``), and only a polynomial of at most
        :data:`STRIP_TERMS_PER_SECOND` terms per second left is factored (a larger one keeps
        its content only, as past the size limit)."""
        deadline = self.deadline
        conditions: dict[str, None] = dict.fromkeys(self.gauge.conditions)
        implicit_used = False
        stripped = 0
        bounded = deadline.remaining() < GUARD_SECONDS

        def strip(g):
            if not bounded:
                return self._strip(g)
            return self._strip(g, min(STRIP_TERMS, int(STRIP_TERMS_PER_SECOND
                                                       * deadline.remaining())))

        def eliminate(g, v, den, num, n):
            bound = resultant_terms(g, self.index[v], den, num) if bounded else 0
            if bound > GUARD_FACTOR * max_terms:
                raise DeadlineExceeded(
                    f"an elimination step at {n} of up to {bound} terms (over {GUARD_FACTOR} "
                    f"x {max_terms}) would outlast the {deadline.remaining():.3g} s left"
                )
            g = g.resultant(den * self.gens[v] - num, v)
            deadline.check()
            if len(g) > max_terms:
                raise TooExpensiveError(
                    f"exact reduction exceeds {max_terms} terms at {n}; "
                    "the probabilistic check still applies"
                )
            return self._divide_out(g, den)

        g, stripped = strip(poly) if poly != 0 else (poly, 0)
        for n in reversed(self.plan.order):
            r = self.rules[n]
            if r.kind == "free" or g == 0:
                continue
            used = False
            for v, num in zip(r.dependent, r.numerators, strict=False):
                if self.index[v] in _support(g):
                    g, k = eliminate(g, v, r.denominator, num, n)
                    stripped += k
                    used = True
            for v, num in zip(r.second, r.second_numerators, strict=True):
                if self.index[v] in _support(g):
                    g, k = eliminate(g, v, r.second_denominator, num, n)
                    stripped += k
                    used = True
            if r.kind == "implicit" and self.index[r.implicit_var] in _support(g):
                g = pseudo_remainder(g, r.implicit, self.index[r.implicit_var])
                deadline.check()
                used, implicit_used = True, True
            if used:
                if r.condition and not (r.denominator.is_constant() and not r.second):
                    conditions[r.condition] = None
                if g != 0:
                    g, k = strip(g)
                    stripped += k
        if self.index[I_UNIT] in _support(g):
            i = self.gens[I_UNIT]
            g = pseudo_remainder(g, i * i + 1, self.index[I_UNIT])
        return Reduction(g, tuple(conditions), implicit_used, stripped)

    def _factors(self, poly) -> list:
        key = id(poly)
        if key not in self._factor_cache:
            self._factor_cache[key] = (poly, [f for f, _ in poly.factor()[1]])
        return self._factor_cache[key][1]

    def _divide_out(self, g, den):
        """Divide ``g`` by the factors of the denominator ``den`` as often as they divide it
        (each is non-zero on the generic component: ``den`` does not vanish at the instance)."""
        if den.is_constant() or g == 0:
            return g, 0
        dropped = 0
        for f in self._factors(den):
            while True:
                q, rem = divmod(g, f)
                if rem != 0:
                    break
                g, dropped = q, dropped + 1
        return g, dropped

    def _strip(self, g, full_below: int = STRIP_TERMS):
        """Drop the irreducible factors of ``g`` that do not vanish at the plan's instance.

        Such a factor is non-zero on the generic component (the instance lies on it and
        satisfies every rule), so ``g`` vanishes there iff the product of the other factors
        does -- each taken once.  This keeps the reduction small: the substituted
        denominators are exactly such factors.  Returns the kept product and how many
        factors were dropped.
        """
        if g.is_constant():
            return g, 0
        if len(g) > full_below:  # factoring is the expensive step: then keep the content only
            return g.primitive()[1], 0
        # factor in the ring of the variables that occur (much faster than in all of them)
        sup = _support(g)
        ctx = flint.fmpz_mpoly_ctx.get(tuple(self.ring.names[i] for i in sup), "degrevlex")
        local = g.project_to_context(ctx)
        point = [self.point[i] for i in sup]
        imag = sup.index(self.index[I_UNIT]) if self.index[I_UNIT] in sup else None
        keep, dropped = ctx.constant(1), 0
        for f, _e in local.factor()[1]:
            if (imag is None or f.degrees()[imag] == 0) and int(f(*point)) % self.p != 0:
                dropped += 1
            else:
                keep = keep * f
        return keep.project_to_context(self.ctx), dropped

    @cached_property
    def degree_bounds(self) -> dict[str, tuple[int, int]]:
        """For each coordinate, bounds (numerator, denominator degree) as a rational function of
        the free parameters; None-free only along rational rules (see :meth:`degree_bound`)."""
        bounds: dict[int, tuple[int, int]] = {}
        for n in self.plan.order:
            r = self.rules[n]
            for v in r.free:
                bounds[self.index[v]] = (1, 0)
            if r.kind == "implicit":
                bounds[self.index[r.implicit_var]] = (1, 0)  # algebraic: heuristic only
            for v, num in zip(r.second, r.second_numerators, strict=True):
                bounds[self.index[v]] = _ratio(num, r.second_denominator, bounds)
            for v, num in zip(r.dependent, r.numerators, strict=False):
                bounds[self.index[v]] = _ratio(num, r.denominator, bounds)
        return {self.ring.names[i]: b for i, b in bounds.items()}

    def degree_bound(self, poly) -> int:
        """A bound on the degree of ``poly``'s numerator as a function of the free parameters."""
        b = {self.index[k]: v for k, v in self.degree_bounds.items()}
        b[self.index[I_UNIT]] = (1, 0)
        b[self.index[S_TMP]] = (1, 0)
        return _bound(poly, b)[0]


def _support(poly) -> list[int]:
    return [i for i, d in enumerate(poly.degrees()) if d > 0]


def _bound(poly, bounds: dict[int, tuple[int, int]]) -> tuple[int, int]:
    """(numerator, denominator) degree bounds of ``poly`` after substituting rational functions
    with the given bounds (common denominator prod d_j^{max e_j})."""
    if poly == 0 or (hasattr(poly, "is_constant") and poly.is_constant()):
        return 0, 0
    top = [(i, int(d)) for i, d in enumerate(poly.degrees()) if d]
    den = sum(d * bounds[i][1] for i, d in top)
    num = 0
    for exps in poly.monoms():
        s = 0
        for i, d in top:
            e = int(exps[i])
            s += e * bounds[i][0] + (d - e) * bounds[i][1]
        num = max(num, s)
    return num, den


def _ratio(num, den, bounds) -> tuple[int, int]:
    """Bounds of ``num / den`` from those of numerator and denominator."""
    dn_n, dd_n = _bound(num, bounds)
    dn_d, dd_d = _bound(den, bounds)
    return dn_n + dd_d, dd_n + dn_d


def reductor_set(config: Configuration, plan: Plan | None = None, *, seed: int = 0,
                 gauge: bool = True) -> ReductorSet:
    """The sparse reductor set of ``config`` (computing its constructive order if needed).

    Parameters
    ----------
    config : Configuration
        The configuration.
    plan : Plan, optional
        Its constructive order (mod p); planned with ``seed`` when absent.
    seed : int
        Seed of the planner's random instance.
    gauge : bool
        Fix the first free points' coordinates by the configuration's symmetry group
        (:mod:`bracketalg.geometry.gauge`); False: every free coordinate a parameter.

    Returns
    -------
    ReductorSet
        One rule per object (rational, second intersection or implicit), the triangular set.

    Raises
    ------
    InfeasibleError
        When no constructive order exists.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> red = reductor_set(parse_geo("dimension 2\\npoint A B M\\nmidpoint M A B"))
    >>> red.rules["M"].kind, red.reduce(red.as_poly(0)).remainder == 0
    ('rational', True)
    >>> red.gauge.describe(), red.free_variables
    ('gauge (direct similarity): A = (0, 0), B = (1, 0); gauge: A != B', [])
    """
    if plan is None:
        plan = make_plan(config, seed=seed)
    return ReductorSet(config, plan, gauge=gauge)


def resultant_terms(g, i: int, den, num) -> int:
    """A proved bound on the number of terms of ``Res_{x_i}(g, den x_i - num)``.

    With ``g = sum_j c_j x_i^j`` of degree ``k`` in ``x_i``, the resultant is
    ``(-1)^k sum_j c_j num^j den^(k - j)`` (the Sylvester matrix of a linear polynomial): at
    most ``len(g) max_j M(num, j) M(den, k - j)`` terms, ``M(f, j) = C(len(f) + j - 1, j)``
    the number of multisets of ``j`` of ``f``'s terms (a bound on the terms of ``f^j``); and
    at most the number of monomials in its degree box, ``prod_v (d_v + 1)`` with ``d_v <=
    deg_v g + k max(deg_v num, deg_v den)`` (the other variables; ``x_i`` is gone).  The
    smaller of the two; no pass over ``g``'s terms.

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y", "z"), "lex")
    >>> x, y, z = ctx.gens()
    >>> g = x**3 + y * x + 1
    >>> r = g.resultant(z * x - (y + 1), "x")
    >>> len(r), resultant_terms(g, 0, z, y + 1)
    (7, 12)
    """
    def multisets(f, j: int) -> int:
        return 1 if j == 0 else math.comb(len(f) + j - 1, j)

    k = g.degrees()[i]
    terms = len(g) * max(multisets(num, j) * multisets(den, k - j) for j in range(k + 1))
    box = 1
    for v, (dg, dn, dd) in enumerate(zip(g.degrees(), num.degrees(), den.degrees(),
                                         strict=True)):
        if v != i:
            box *= max(dg, 0) + k * max(dn, dd, 0) + 1
    return min(terms, box)
