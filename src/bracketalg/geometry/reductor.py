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

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import flint

from bracketalg.algebra.polynomials import PolynomialRing
from bracketalg.errors import TooExpensiveError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import Form, constraint_equations, coordinate_names
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.planner import plan as make_plan

I_UNIT = "i_unit"  # the symbolic square root of -1 (rule i_unit^2 + 1 = 0) for brackets with I, J


@dataclass(frozen=True)
class Rule:
    """The rewriting rule of one object.

    ``kind`` is ``"free"``, ``"rational"``, ``"second_intersection"`` or ``"implicit"``.
    ``dependent[j]`` is rewritten as ``numerators[j] / denominator`` (these may involve
    ``implicit_var``); then an implicit rule is ``implicit = 0``, quadratic in ``implicit_var``,
    and a second intersection rewrites ``implicit_var`` as ``implicit_numerator / implicit``.
    ``condition`` says in words what the denominator's non-vanishing means.
    """

    name: str
    kind: str
    free: tuple[str, ...]
    dependent: tuple[str, ...]
    numerators: tuple = field(repr=False)
    denominator: object = field(repr=False)
    implicit_var: str | None = None
    implicit: object = field(default=None, repr=False)
    implicit_numerator: object = field(default=None, repr=False)
    condition: str = ""


@dataclass(frozen=True)
class Reduction:
    """The remainder of a reduction, the rules whose non-degeneracy it assumed, and the number
    of factors dropped as non-zero on the generic component."""

    remainder: object
    conditions: tuple[str, ...]
    implicit_used: bool
    stripped: int = 0


def _det(m: list[list]):
    """Determinant by Laplace expansion (sizes up to 4; the objects have <= 4 coordinates)."""
    n = len(m)
    if n == 0:
        return 1
    if n == 1:
        return m[0][0]
    total = 0
    for j in range(n):
        if m[0][j] == 0:
            continue
        minor = [row[:j] + row[j + 1 :] for row in m[1:]]
        term = m[0][j] * _det(minor)
        total = total + term if j % 2 == 0 else total - term
    return total


def _coefficients(poly, index: int) -> dict[int, object]:
    """``poly`` as a polynomial in variable ``index``: degree -> coefficient."""
    ctx = poly.context()
    parts: dict[int, dict] = {}
    for exps, c in poly.to_dict().items():
        e = list(exps)
        d, e[index] = e[index], 0
        parts.setdefault(d, {})[tuple(e)] = c
    return {d: ctx.from_dict(t) for d, t in parts.items()}


def pseudo_remainder(poly, rule, index: int):
    """Pseudo-remainder of ``poly`` by ``rule`` with respect to variable ``index``."""
    ctx = poly.context()
    rc = _coefficients(rule, index)
    dr = max(rc)
    lc = rc[dr]
    x = ctx.gens()[index]
    while True:
        pc = _coefficients(poly, index)
        dp = max(pc) if pc else -1
        if dp < dr or poly == 0:
            return poly
        poly = lc * poly - pc[dp] * x ** (dp - dr) * rule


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
    if dof > 0:
        return ""
    okind = config.kind_of(name)
    dn = lambda x: display_name(config, x)  # noqa: E731
    on = [c.args[1] for c in cons if c.kind == "on" and c.args[0] == name]
    through = [c.args[0] for c in cons if c.kind == "on" and c.args[1] == name]
    kinds_on = [config.kind_of(x) for x in on]
    if kind == "second_intersection":
        return (
            f"{dn(name)} is a second intersection point: the line (plane) and the "
            f"circle (sphere) through it are not tangent"
        )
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
    """The sparse reductor set of a configuration along a constructive order."""

    def __init__(self, config: Configuration, plan: Plan):
        self.config = plan.config
        self.plan = plan
        dim = self.config.dimension
        self.coords = {n: coordinate_names(n, self.config.kind_of(n), dim) for n in plan.order}
        names = [v for n in plan.order for v in self.coords[n]] + [I_UNIT]
        self.ring = PolynomialRing(tuple(names))
        ctx = self.ring.zz
        self.ctx = ctx
        self.index = {v: i for i, v in enumerate(names)}
        self.gens = dict(zip(names, ctx.gens(), strict=False))
        self.symbols = {n: tuple(self.gens[v] for v in self.coords[n]) for n in plan.order}
        self.p = plan.p
        if self.p is None:
            raise ValueError("the reductor set needs a plan computed mod p")
        self.point = [int(x) for n in plan.order for x in plan.realization[n]] + [0]
        self.rules: dict[str, Rule] = {}
        self._factor_cache: dict[int, tuple] = {}
        self.cons: dict[str, list[Constraint]] = {}
        active = _active(self.config, plan.order)
        for n in plan.order:
            self.cons[n] = active[n]
            self.rules[n] = self._rule(n, active[n])

    # -- construction ---------------------------------------------------------------------

    def _poly(self, x):
        return x + self.ctx.constant(0) if not isinstance(x, flint.fmpz_mpoly) else x

    def _rule(self, name: str, cons: list[Constraint]) -> Rule:
        cfg, an = self.config, self.plan.objects[name].analysis
        cfg.kind_of(name)
        xs_names = self.coords[name]
        n = len(xs_names)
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
        a_piv = [[self._poly(r.coefficient((j,))) for j in piv] for r in sel]
        x_free = [self.gens[xs_names[f]] for f in free]
        rhs = []
        for r in sel:
            total = -self._poly(r.coefficient(()))
            for f, xf in zip(free, x_free, strict=False):
                total = total - r.coefficient((f,)) * xf
            rhs.append(total)
        den = self._poly(_det(a_piv))
        nums = []
        for j in range(len(piv)):
            m = [row[:j] + [rhs[i]] + row[j + 1 :] for i, row in enumerate(a_piv)]
            nums.append(self._poly(_det(m)))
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
            term = self._poly(c) * den ** (2 - len(key))
            for i in key:
                term = term * values[i]
            q = q + term
        ui = self.index[xs_names[u]]
        qc = _coefficients(q, ui)
        known = self._known_point(name, cons, u)
        if known is not None and len(free) == 1:
            q2, q1 = qc.get(2, self.ctx.constant(0)), qc.get(1, self.ctx.constant(0))
            num_u = -q1 - q2 * known
            return Rule(
                name,
                "second_intersection",
                free_names[:-1],
                dep_names,
                tuple(nums),
                den,
                implicit_var=xs_names[u],
                implicit=q2,
                implicit_numerator=num_u,
                condition=describe_condition(cfg, name, cons, "second_intersection", an.dof),
            )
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

    def _known_point(self, name: str, cons, u: int):
        """The symbolic coordinate ``u`` of a built point on the same circle/sphere that solves
        ``name``'s system at the plan's instance (so it is the other root), or None."""
        from bracketalg.geometry.dof import Field, object_equations
        from bracketalg.geometry.realize import form_value, known_point_names

        values = {n: v for n, v in self.plan.realization.items() if n != name}
        eqs = object_equations(self.config, cons, name, values, Field(self.plan.p))
        for p_name in known_point_names(self.config, name, cons, values):
            y = values[p_name]
            if y != self.plan.realization[name] and all(
                form_value(f, y) == 0 for e in eqs for f in e if isinstance(f, Form)
            ):
                return self.symbols[p_name][u]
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
            if r.kind == "implicit":
                out.append((r.implicit_var, r.implicit))
            elif r.kind == "second_intersection":
                out.append(
                    (r.implicit_var, r.implicit * self.gens[r.implicit_var] - r.implicit_numerator)
                )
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
                    ],
                    "implicit": to_s(r.implicit) if r.kind == "implicit" else None,
                    "nondegeneracy": r.condition,
                }
                for n, r in self.rules.items()
                if r.kind != "free"
            ],
            "seed": self.plan.seed,
        }

    # -- reduction ------------------------------------------------------------------------

    def reduce(self, poly, max_terms: int = 200_000) -> Reduction:
        """Reduce ``poly`` (in the coordinates) to a polynomial in the free parameters."""
        conditions: dict[str, None] = {}
        implicit_used = False
        stripped = 0
        g, stripped = self._strip(poly) if poly != 0 else (poly, 0)
        for n in reversed(self.plan.order):
            r = self.rules[n]
            if r.kind == "free" or g == 0:
                continue
            used = False
            for v, num in zip(r.dependent, r.numerators, strict=False):
                if self.index[v] in _support(g):
                    g = g.resultant(r.denominator * self.gens[v] - num, v)
                    g, k = self._divide_out(g, r.denominator)
                    stripped += k
                    used = True
                    if len(g) > max_terms:
                        raise TooExpensiveError(
                            f"exact reduction exceeds {max_terms} terms at {n}; "
                            "the probabilistic check still applies"
                        )
            if r.kind == "second_intersection" and self.index[r.implicit_var] in _support(g):
                g = g.resultant(
                    r.implicit * self.gens[r.implicit_var] - r.implicit_numerator, r.implicit_var
                )
                g, k = self._divide_out(g, r.implicit)
                stripped += k
                used = True
            if r.kind == "implicit" and self.index[r.implicit_var] in _support(g):
                g = pseudo_remainder(g, r.implicit, self.index[r.implicit_var])
                used, implicit_used = True, True
            if used:
                if r.condition and not r.denominator.is_constant():
                    conditions[r.condition] = None
                if g != 0:
                    g, k = self._strip(g)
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

    def _strip(self, g, full_below: int = 3000):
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
        _, factors = g.factor()
        keep, dropped = self.ctx.constant(1), 0
        for f, _e in factors:
            if self.index[I_UNIT] not in _support(f) and int(f(*self.point)) % self.p != 0:
                dropped += 1
            else:
                keep = keep * f
        return keep, dropped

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
            if r.kind == "second_intersection":
                bounds[self.index[r.implicit_var]] = _ratio(
                    r.implicit_numerator, r.implicit, bounds
                )
            for v, num in zip(r.dependent, r.numerators, strict=False):
                bounds[self.index[v]] = _ratio(num, r.denominator, bounds)
        return {self.ring.names[i]: b for i, b in bounds.items()}

    def degree_bound(self, poly) -> int:
        """A bound on the degree of ``poly``'s numerator as a function of the free parameters."""
        b = {self.index[k]: v for k, v in self.degree_bounds.items()}
        b[self.index[I_UNIT]] = (1, 0)
        return _bound(poly, b)[0]


def _support(poly) -> list[int]:
    return [i for i, d in enumerate(poly.degrees()) if d > 0]


def _bound(poly, bounds: dict[int, tuple[int, int]]) -> tuple[int, int]:
    """(numerator, denominator) degree bounds of ``poly`` after substituting rational functions
    with the given bounds (common denominator prod d_j^{max e_j})."""
    if poly == 0 or (hasattr(poly, "is_constant") and poly.is_constant()):
        return 0, 0
    degs = [int(d) for d in poly.degrees()]
    top = {i: d for i, d in enumerate(degs) if d}
    den = sum(d * bounds[i][1] for i, d in top.items())
    num = 0
    for exps in poly.monoms():
        exps = [int(e) for e in exps]
        s = sum(
            e * bounds[i][0] + (top[i] - e) * bounds[i][1] for i, e in enumerate(exps) if i in top
        )
        num = max(num, s)
    return num, den


def _ratio(num, den, bounds) -> tuple[int, int]:
    """Bounds of ``num / den`` from those of numerator and denominator."""
    dn_n, dd_n = _bound(num, bounds)
    dn_d, dd_d = _bound(den, bounds)
    return dn_n + dd_d, dd_n + dn_d


def _active(config: Configuration, order: Sequence[str]) -> dict[str, list[Constraint]]:
    from bracketalg.geometry.realize import active_constraints

    return active_constraints(config, order)


def reductor_set(config: Configuration, plan: Plan | None = None, *, seed: int = 0) -> ReductorSet:
    """The sparse reductor set of ``config`` (computing its constructive order if needed)."""
    if plan is None:
        plan = make_plan(config, seed=seed)
    return ReductorSet(config, plan)
