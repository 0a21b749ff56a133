"""Triangular sets along plans with blocks, and the prover that reduces goals through them.

A plan with blocks (:func:`bracketalg.geometry.blocks.plan_with_blocks`) has no rule per
object: a block's coordinates are only determined together.  Its rule is a *triangular set*
(a characteristic set in the sense of Wu and Ritt, as the paper proves Example 5): its
equations, with the coordinates of the objects before it as parameters and its free
coordinates as further parameters, are triangulated by eliminating one dependent coordinate
after the other -- a coordinate of degree one by ``c1 v + c0`` (substituted by a resultant),
else by the polynomial of lowest degree in it (pseudo-division of the others).  Factors that
do not vanish at the plan's instance are dropped all along (they are non-zero on the
component of the instance), so the set describes that component; the leading coefficients
(initials) of its elements are its non-degeneracy conditions.  A single object of such a plan
gets the same treatment (its rule is then the planner's rational rule, or a quadratic).

:class:`TriangularSet` reduces a goal from the last coordinate back to the first:
remainder zero means that the goal holds on the component (where the initials do not vanish);
a non-zero remainder along linear elements only means that it fails there.
:class:`BlockProver` checks goals like :class:`bracketalg.geometry.checker.Prover` (random
instances mod p first -- every root of the blocks, so that a goal holding on one branch only
says so -- then the exact reduction) and returns the same
:class:`~bracketalg.geometry.checker.ProofResult`.
"""

from __future__ import annotations

import itertools
import random
import time
from dataclasses import dataclass

import flint

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.algebra.polynomials import PolynomialRing
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InfeasibleError, TooExpensiveError
from bracketalg.geometry.blocks import block_constraints, block_plan, realize_plan
from bracketalg.geometry.checker import ProofResult, check_trials
from bracketalg.geometry.config import Goal
from bracketalg.geometry.dof import SPLIT_PRIME, Field, constraint_equations, coordinate_names
from bracketalg.geometry.extension import is_extension_value, render
from bracketalg.geometry.goals import goal_polynomials, parse_goal
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.reductor import (
    I_UNIT,
    Reduction,
    coefficients_in,
    describe_condition,
    display_name,
    pseudo_remainder,
)

__all__ = ["BLOCK_SECONDS", "BlockProver", "ChainElement", "Reading", "TriangularSet",
           "block_prover"]


@dataclass(frozen=True)
class Reading:
    """The geometric reading of a factor of a non-degeneracy condition: the factor is (up
    to a constant) the polynomial of ``kind`` on ``args`` -- ``collinear``, ``parallel``,
    ``perpendicular``, ``equal_distance``, ``coplanar`` (points), ``parallel`` /
    ``perpendicular`` (two lines), ``on`` (a point, a line), ``midpoint``, ``isotropic`` (a
    line's normal, or two points: a squared length), ``same_coordinate`` (two points or
    lines, ``axis``), ``coordinate`` (one coordinate, ``axis``: a condition of the frame),
    or ``polynomial`` when none applies; ``text`` says that it does not hold.  ``reduced``:
    the factor is the relation's polynomial reduced by the steps before the block (so the
    reading holds on the configuration as constructed, not at arbitrary coordinates)."""

    kind: str
    args: tuple[str, ...]
    text: str
    axis: int = -1
    reduced: bool = False


@dataclass(frozen=True)
class ChainElement:
    """One element of the triangular set: ``poly`` of degree ``degree`` in its main
    variable ``var``; ``step`` the objects it belongs to; ``conditions`` its
    non-degeneracy conditions in words (for an element of a block: one per irreducible
    factor of its initial, ``factors`` those factors with their :class:`Reading`)."""

    var: str
    poly: object
    degree: int
    step: tuple[str, ...]
    conditions: tuple[str, ...]
    factors: tuple[tuple[object, Reading], ...] = ()


def _total_degree(f, nvars: int) -> int:
    """The total degree of ``f`` in its first ``nvars`` variables (not in ``i_unit``)."""
    return int(max((sum(int(x) for x in e[:nvars]) for e in f.monoms()), default=0))


def _support(poly) -> list[int]:
    return [i for i, d in enumerate(poly.degrees()) if d > 0]


class TriangularSet:
    """The triangular set of a plan (mod p realization required), step by step; ``deadline``
    is checked between eliminations (here and in :meth:`reduce`).

    Raises :class:`~bracketalg.errors.TooExpensiveError` when a step cannot be triangulated
    within ``max_terms`` terms, or leaves an equation in its parameters only."""

    def __init__(self, plan: Plan, max_terms: int = 20_000, deadline: Deadline = NEVER):
        self.deadline = deadline
        if plan.p is None:
            raise ValueError("the triangular set needs a plan computed mod p")
        self.plan, self.config, self.p = plan, plan.config, plan.p
        dim = self.config.dimension
        self.coords = {n: coordinate_names(n, self.config.kind_of(n), dim) for n in plan.order}
        names = [v for n in plan.order for v in self.coords[n]] + [I_UNIT]
        self.ring = PolynomialRing(tuple(names))
        self.ctx = self.ring.zz
        self.index = {v: i for i, v in enumerate(names)}
        self.gens = dict(zip(names, self.ctx.gens(), strict=True))
        self.symbols = {n: tuple(self.gens[v] for v in self.coords[n]) for n in plan.order}
        value = {v: int(x) for n in plan.order
                 for v, x in zip(self.coords[n], plan.realization[n], strict=True)}
        self.point = [value.get(v, 0) for v in names]
        self.max_terms = max_terms
        self.chain: list[ChainElement] = []
        self.free: list[str] = []
        built: list[str] = []
        for step in plan.steps:
            self._triangulate(step, built)
            built.extend(step)

    def as_poly(self, x):
        """``x`` as an ``fmpz_mpoly`` of the ring."""
        return x + self.ctx.constant(0) if not isinstance(x, flint.fmpz_mpoly) else x

    def _vanishes(self, f) -> bool:
        return int(f(*self.point)) % self.p == 0

    def _strip(self, g):
        """``g`` without the irreducible factors that do not vanish at the instance."""
        if g.is_constant():
            return g
        if len(g) > 4000:
            return g.primitive()[1]
        keep = self.ctx.constant(1)
        imag = self.index[I_UNIT]
        for f, _ in g.factor()[1]:
            if f.degrees()[imag] > 0 or self._vanishes(f):
                keep = keep * f
        return keep

    def _triangulate(self, step: tuple[str, ...], built: list[str]) -> None:
        cfg = self.config
        cons = block_constraints(cfg, step, built)
        objs = self.plan.objects
        free = {v for n in step for v in objs[n].free}
        self.free.extend(v for n in step for v in self.coords[n] if v in free)
        left = [v for n in step for v in self.coords[n] if v not in free]
        polys = []
        for c in cons:
            coords = [self.symbols[a] for a in c.args]
            for f in constraint_equations(c.kind, [cfg.kind_of(a) for a in c.args], coords,
                                          cfg.dimension):
                f = self.reduce(self.as_poly(f)).remainder  # by the earlier steps
                if f != 0:
                    polys.append(f)
        single = len(step) == 1 and objs[step[0]].analysis is not None
        reduced = None if single else self._reduced_relations(step)
        if single:
            an = objs[step[0]].analysis
            kind = "rational" if an.sphere is None else "implicit"
            cond = describe_condition(cfg, step[0], [cons[i] for i in an.used], kind, an.dof)
        while left:
            self.deadline.check()
            polys = [f for f in polys if f != 0]
            idx = {v: self.index[v] for v in left}
            best = None
            for f in polys:
                degs = f.degrees()
                for v in left:
                    d = degs[idx[v]]
                    if d == 0:
                        continue
                    lead = coefficients_in(f, idx[v])[d]
                    if not self._vanishes(lead):
                        key = (d, not lead.is_constant(), lead.total_degree(), len(lead),
                               len(f))
                        if best is None or key < best[0]:
                            best = (key, f, v, d)
            if best is None:
                if any(any(f.degrees()[idx[v]] for v in left) for f in polys):
                    raise TooExpensiveError(f"{' '.join(step)}: no triangular set with "
                                            "non-vanishing initials at the instance")
                break  # the rest is free
            _, f, v, d = best
            if single:
                self.chain.append(ChainElement(v, f, d, step, (cond,) if cond else ()))
            else:  # a block: each factor of the initial, read in the geometry
                lead = coefficients_in(f, idx[v])[d]
                factors = [] if lead.is_constant() else [g for g, _ in lead.factor()[1]]
                read = tuple((g, self.reading(g, reduced)) for g in factors)
                where = ", ".join(display_name(cfg, n) for n in step)
                self.chain.append(ChainElement(v, f, d, step, tuple(
                    f"{r.text} (an initial of the block {where})" for _, r in read), read))
            rest = []
            for g in polys:
                if g is f:
                    continue
                if g.degrees()[idx[v]] == 0:
                    rest.append(g)
                    continue
                h = f.resultant(g, v) if d == 1 else pseudo_remainder(g, f, idx[v])
                h = self._strip(h) if h != 0 else h
                if len(h) > self.max_terms:
                    raise TooExpensiveError(f"the triangular set of {' '.join(step)} exceeds "
                                            f"{self.max_terms} terms")
                rest.append(h)
            polys = rest
            left.remove(v)
        if any(f != 0 for f in polys):
            raise TooExpensiveError(f"{' '.join(step)}: the triangulation leaves an equation "
                                    "in the parameters (their values are not free)")

    def _relations(self, owners: list[str], exact_set: bool):
        """Candidate relations ``(kind, args, polys, text, axis)`` among ``owners``: on
        exactly that set (``exact_set``) or on any of its subsets."""
        cfg, dim, sym = self.config, self.config.dimension, self.symbols
        dn = lambda x: display_name(cfg, x)  # noqa: E731
        axes = "xyz"
        kinds = {n: cfg.kind_of(n) for n in owners}
        pts = [n for n in owners if kinds[n] == "point"]
        lines = [n for n in owners if kinds[n] == "line"]

        def sets(items, k):
            if exact_set:
                return [tuple(items)] if len(items) == k == len(owners) else []
            return list(itertools.combinations(items, k))

        for n in ([] if exact_set else owners):
            for k, v in enumerate(self.coords[n]):
                yield ("coordinate", (n,), [self.gens[v]], f"coordinate {v} of {dn(n)} is not 0 "
                       "(a condition of the coordinate frame)", k)
        for a, b in sets(pts, 2) + sets(lines, 2):
            for k in range(len(sym[a])):
                what = (f"{axes[k]} coordinates (so {a} != {b}" if kinds[a] == "point" else
                        f"coordinate {k + 1} (so {dn(a)} != {dn(b)}")
                yield ("same_coordinate", (a, b), [sym[a][k] - sym[b][k]],
                       f"{dn(a)} and {dn(b)} have different {what}; a condition of the "
                       "coordinate frame)", k)
        for trio in sets(pts, 3):
            yield ("collinear", trio, goal_polynomials(cfg, Goal("collinear", trio), sym),
                   f"{', '.join(trio)} are not collinear", -1)
            for m in trio:
                a, b = (x for x in trio if x != m)
                yield ("midpoint", (m, a, b), constraint_equations(
                    "midpoint", ["point"] * 3, [sym[m], sym[a], sym[b]], dim),
                    f"{m} is not the midpoint of {a}{b}", -1)
        for quad in sets(pts, 4):
            a, b, c, d = quad
            for p, q, r, t in ((a, b, c, d), (a, c, b, d), (a, d, b, c)):
                for kind, words in (("parallel", "is not parallel to"),
                                    ("perpendicular", "is not perpendicular to")):
                    yield (kind, (p, q, r, t), goal_polynomials(cfg, Goal(kind, (p, q, r, t)),
                                                               sym),
                           f"{p}{q} {words} {r}{t}", -1)
                yield ("equal_distance", (p, q, r, t), goal_polynomials(
                    cfg, Goal("equal_distance", (p, q, r, t)), sym), f"|{p}{q}| != |{r}{t}|",
                    -1)
            if dim == 3:
                yield ("coplanar", quad, goal_polynomials(cfg, Goal("coplanar", quad), sym),
                       f"{', '.join(quad)} are not coplanar", -1)
        for (a,) in sets(lines, 1) if dim == 2 else []:  # normal (a, b): a^2 + b^2
            yield ("isotropic", (a,), [sym[a][0] ** 2 + sym[a][1] ** 2],
                   f"line {dn(a)} is not isotropic (its normal (a, b) has a^2 + b^2 != 0)", -1)
        for a, b in sets(pts, 2):
            d = [x - y for x, y in zip(sym[a], sym[b], strict=True)]
            yield ("isotropic", (a, b), [sum((x * x for x in d[1:]), d[0] * d[0])],
                   f"|{a}{b}|^2 != 0 ({a} != {b}, and {a}{b} is not an isotropic line)", -1)
        for a, b in sets(lines, 2):
            for kind in ("parallel", "perpendicular"):
                yield (kind, (a, b), constraint_equations(kind, ["line", "line"],
                                                          [sym[a], sym[b]], dim),
                       f"lines {dn(a)} and {dn(b)} are not {kind}", -1)
        for a in pts:
            for b in lines:
                if exact_set and len(owners) != 2:
                    continue
                yield ("on", (a, b), constraint_equations("on", ["point", "line"],
                                                          [sym[a], sym[b]], dim),
                       f"{a} is not on line {dn(b)}", -1)

    @staticmethod
    def _key(g) -> str:
        g = g.primitive()[1]
        lead = g.leading_coefficient()
        return str(g if lead > 0 else -g)

    def _reduced_relations(self, step: tuple[str, ...]) -> dict[str, Reading]:
        """The relations among the step's objects and its parents, each reduced by the
        earlier steps' elements (pseudo-remainders, nothing dropped), by the key of the
        reduced polynomial (:meth:`_key`)."""
        cfg = self.config
        around = list(step) + list(dict.fromkeys(
            a for c in block_constraints(cfg, step, self.plan.order) for a in c.args
            if a not in step and a in self.symbols))
        for n in list(around):  # and the parents of the parents (their coordinates remain)
            if n not in step:
                around += [m for m in self.plan.objects[n].depends_on if m not in around]
        out: dict[str, Reading] = {}
        for kind, args, polys, text, axis in self._relations(around, False):
            if len(polys) != 1:
                continue  # a relation of codimension > 1 has no single polynomial
            g = self.as_poly(polys[0])
            for e in reversed(self.chain):
                i = self.index[e.var]
                if g == 0 or g.degrees()[i] == 0:
                    continue
                g = e.poly.resultant(g, e.var) if e.degree == 1 else pseudo_remainder(
                    g, e.poly, i)
                if len(g) > 2000:
                    break
            if g == 0 or g.is_constant() or len(g) > 2000:
                continue
            out.setdefault(self._key(g), Reading(
                kind, args, f"{text} (the objects before the block as constructed)", axis,
                True))
        return out

    def reading(self, f, reduced: dict[str, Reading] | None = None) -> Reading:
        """The geometric reading of ``f`` (an irreducible factor of an initial): the first
        relation among the objects whose coordinates occur in ``f`` whose polynomial is
        ``f`` up to a constant, else one (in ``reduced``, :meth:`_reduced_relations`) whose
        polynomial reduced by the earlier steps is (:class:`Reading`), else ``f`` itself."""
        target = f.primitive()[1]
        occurs = {i for i, d in enumerate(f.degrees()) if d > 0}
        owners = [n for n in self.plan.order
                  if any(self.index[v] in occurs for v in self.coords[n])]

        def same(g) -> bool:
            g = self.as_poly(g)
            if g.is_constant():
                return False
            g = g.primitive()[1]
            return g == target or g == -target

        names = self.ring.names
        if len(occurs) == 1 and len(owners) == 1:
            (i,) = occurs
            n = owners[0]
            return Reading("coordinate", (n,), f"coordinate {names[i]} of "
                           f"{display_name(self.config, n)} is not 0 (a condition of the "
                           "coordinate frame)", self.coords[n].index(names[i]))
        for kind, args, polys, text, axis in self._relations(owners, True):
            if any(same(g) for g in polys):
                if len(polys) > 1:
                    text += " (one coordinate of the condition: it depends on the frame)"
                return Reading(kind, args, text, axis)
        if reduced and self._key(target) in reduced:
            return reduced[self._key(target)]
        return Reading("polynomial", tuple(owners),
                       f"{self.ring.to_string(target)} != 0 (no geometric reading found)")

    @property
    def implicit(self) -> bool:
        """Whether an element has degree > 1 in its main variable."""
        return any(e.degree > 1 for e in self.chain)

    def polynomials(self) -> list[tuple[str, object]]:
        """The triangular set: (main variable, polynomial), the first coordinates first."""
        return [(e.var, e.poly) for e in self.chain]

    def reduce(self, poly, max_terms: int = 400_000) -> Reduction:
        """Reduce ``poly`` by the triangular set, from the last step back to the first."""
        g = self._strip(self.as_poly(poly)) if poly != 0 else self.as_poly(poly)
        conditions: dict[str, None] = {}
        implicit = False
        by_step: dict[tuple, list[ChainElement]] = {}
        for e in self.chain:
            by_step.setdefault(e.step, []).append(e)
        for step in reversed(list(by_step)):
            for e in by_step[step]:
                i = self.index[e.var]
                if g == 0 or g.degrees()[i] == 0:
                    continue
                g = e.poly.resultant(g, e.var) if e.degree == 1 else pseudo_remainder(g, e.poly, i)
                implicit = implicit or e.degree > 1
                self.deadline.check()
                if len(g) > max_terms:
                    raise TooExpensiveError(f"exact reduction exceeds {max_terms} terms")
                if g != 0:
                    g = self._strip(g)
                for c in e.conditions:
                    conditions[c] = None
        if g != 0 and g.degrees()[self.index[I_UNIT]] > 0:
            u = self.gens[I_UNIT]
            g = pseudo_remainder(g, u * u + 1, self.index[I_UNIT])
        return Reduction(g, tuple(conditions), implicit)

    def to_json(self) -> dict:
        """The triangular set as JSON data (keys of ``bracketalg reductor --json``)."""
        to_s = self.ring.to_string
        return {
            "order": list(self.plan.order),
            "blocks": [list(b.objects) for b in self.plan.blocks],
            "free_variables": list(self.free),
            "dependent_variables": [e.var for e in self.chain],
            "polynomials": [{"variable": e.var, "polynomial": to_s(e.poly), "terms": len(e.poly),
                             "variables": len(_support(e.poly)), "degree": e.degree,
                             "step": list(e.step)} for e in self.chain],
            "count": len(self.chain),
            "max_variables_per_polynomial": max((len(_support(e.poly)) for e in self.chain),
                                                default=0),
            "nondegeneracy": list(dict.fromkeys(c for e in self.chain for c in e.conditions)),
            "seed": self.plan.seed,
        }


class BlockProver:
    """Checks goals on a plan with blocks: ``check`` as
    :meth:`bracketalg.geometry.checker.Prover.check`."""

    def __init__(self, config, plan: Plan, *, seed: int = 0, p: int = PRIME_1_MOD_4,
                 deadline: Deadline = NEVER, branches: int = 8):
        self.config, self.plan, self.norm = config, plan, plan.config
        self.seed, self.deadline, self.branches = seed, deadline, branches
        self._rng = random.Random(seed)
        self._set_prime(p)
        self._triangular: TriangularSet | None = None
        self._degree_ring: tuple | None = None
        self._exact_error: str = ""

    def _set_prime(self, p: int) -> None:
        self.p, self.field = p, Field(p)
        self.i_unit = flint.nmod(p - 1, p).sqrt()
        self._instances: list[list[dict]] = []

    def goal(self, goal: Goal | str) -> Goal:
        return parse_goal(goal, self.config) if isinstance(goal, str) else goal

    def instances(self, count: int) -> list[list[dict]]:
        """``count`` random instances mod p, each the list of its branches (the roots of
        the blocks and quadratics at the same random choices)."""
        while len(self._instances) < count:
            try:
                self._instances.append(realize_plan(self.plan, self.field, self._rng,
                                                    branches=self.branches))
            except InfeasibleError:
                if self.p == SPLIT_PRIME:
                    raise
                self._set_prime(SPLIT_PRIME)
        return self._instances[:count]

    @property
    def triangular(self) -> TriangularSet:
        if self._triangular is None:
            self._triangular = TriangularSet(self.plan, deadline=self.deadline)
        return self._triangular

    def _holds_at(self, goal: Goal, inst: dict) -> bool:
        i_unit = self.i_unit
        lifted = next((x for v in inst.values() for x in v if is_extension_value(x)), None)
        if lifted is not None:  # an instance in GF(p^k): i there
            i_unit = lifted * 0 + int(i_unit)
        return all(v == 0 for v in goal_polynomials(self.norm, goal, inst, i_unit))

    def degree_bound(self, goal: Goal) -> tuple[int, int, int]:
        """``(bezout, goal_degree, equations)``: a proved bound on the degree of the
        polynomial (in the random parameters: the free coordinates of the steps) that
        vanishes where the goal holds by accident.  The realizations lie on a component W
        of the variety of all the plan's equations, so ``deg W <= bezout``, the product of
        their total degrees (Bezout's inequality, in Heintz's form); if the goal G does not
        vanish on W, the parameters where it vanishes at a point of W over them lie in the
        projection of ``W & V(G)``, a hypersurface of degree at most ``bezout * deg G``
        (Schwartz-Zippel then bounds the chance of drawing them by that over p).
        ``equations``: how many equations the product runs over."""
        cfg = self.norm
        names = [v for n in self.plan.order
                 for v in coordinate_names(n, cfg.kind_of(n), cfg.dimension)]
        if self._degree_ring is None:
            ctx = flint.fmpz_mpoly_ctx.get(tuple(names) + (I_UNIT,), "lex")
            gens = dict(zip(names, ctx.gens()[:-1], strict=True))
            syms = {n: tuple(gens[v] for v in coordinate_names(n, cfg.kind_of(n),
                                                               cfg.dimension))
                    for n in self.plan.order}
            bezout, count, built = 1, 0, []
            for step in self.plan.steps:
                for c in block_constraints(cfg, step, built):
                    for f in constraint_equations(c.kind, [cfg.kind_of(a) for a in c.args],
                                                  [syms[a] for a in c.args], cfg.dimension):
                        d = _total_degree(ctx.constant(0) + f, len(names))
                        if d > 0:
                            bezout, count = bezout * d, count + 1
                built.extend(step)
            self._degree_ring = (ctx, syms, bezout, count)
        ctx, syms, bezout, count = self._degree_ring
        polys = goal_polynomials(cfg, goal, syms, ctx.gens()[-1])
        deg = max((_total_degree(ctx.constant(0) + q, len(names)) for q in polys), default=1)
        return bezout, max(deg, 1), count

    def check(self, goal: Goal | str, *, trials: int = 2, exact: bool | str = "auto",
              max_terms: int = 400_000) -> ProofResult:
        """Check one goal (``exact``: True, False or "auto", as for the prover)."""
        check_trials(trials)
        t0 = time.perf_counter()
        goal = self.goal(goal)
        text = str(goal)
        insts = self.instances(trials)
        on_some = False
        for branches in insts:
            good = [self._holds_at(goal, b) for b in branches]
            if not any(good):
                return ProofResult(text, False, "probabilistic", (), time.perf_counter() - t0,
                                   0.0, self.seed, self._counterexample(goal, branches[0]),
                                   "a generic instance violates the goal on every root of the "
                                   "blocks")
            on_some = on_some or not all(good)
        bezout, gdeg, count = self.degree_bound(goal)
        degree = bezout * gdeg
        bound = min(1.0, (degree / self.p) ** trials)
        note = (f"Schwartz-Zippel: {trials} trials mod p={self.p} at every root of the blocks, "
                f"degree bound {degree} = {bezout} (Bezout: the product of the degrees of the "
                f"{count} equations of the plan) x {gdeg} (the goal's degree), proved; "
                f"failure probability <= ({degree}/p)^{trials}")
        if on_some:
            return ProofResult(text, True, "probabilistic", (), time.perf_counter() - t0, bound,
                               self.seed, None, "holds on a branch only: at each instance some "
                               "roots of the blocks satisfy the goal and others do not; " + note)
        if exact is False:
            return ProofResult(text, True, "probabilistic", (), time.perf_counter() - t0, bound,
                               self.seed, None, note)
        try:
            tri = self.triangular
            polys = goal_polynomials(self.norm, goal, tri.symbols, tri.gens[I_UNIT])
            reductions = [tri.reduce(tri.as_poly(q), max_terms) for q in polys]
        except TooExpensiveError as exc:
            if exact is True:
                raise
            return ProofResult(text, True, "probabilistic", (), time.perf_counter() - t0, bound,
                               self.seed, None, f"{note}; {exc}")
        conditions = tuple(dict.fromkeys(c for r in reductions for c in r.conditions))
        if all(r.remainder == 0 for r in reductions):
            return ProofResult(text, True, "exact" if exact is True else "probabilistic+exact",
                               conditions, time.perf_counter() - t0, 0.0, self.seed, None,
                               "the triangular set reduces the goal to zero")
        return ProofResult(text, True, "probabilistic", conditions, time.perf_counter() - t0,
                           bound, self.seed, None, f"{note}; the exact remainder is non-zero "
                           "(the triangular set may split further): inconclusive")

    def _counterexample(self, goal: Goal, modular: dict) -> dict:
        """A rational instance violating the goal (at every root of the blocks: points as
        floats and exact fractions) when one is found quickly, else the modular one."""
        qi = flint.fmpq_mpoly_ctx.get(("i",), "lex")
        i = qi.gens()[0]
        rng = random.Random(self.seed + 1)
        for _ in range(3):
            try:
                found = realize_plan(self.plan, Field(None), rng, tries=2, branches=self.branches,
                                     extend=False)
            except InfeasibleError:
                break
            if all(any(pseudo_remainder(qi.constant(0) + v, i * i + 1, 0) != 0
                       for v in goal_polynomials(self.norm, goal, inst, i)) for inst in found):
                inst = found[0]
                points = {n: v for n, v in inst.items() if self.norm.kind_of(n) == "point"}
                return {"field": "QQ",
                        "points": {n: [float(x.p) / float(x.q) for x in v]
                                   for n, v in points.items() if not n.startswith("_")},
                        "exact": {n: [str(x) for x in v] for n, v in points.items()}}
        lifted = any(is_extension_value(x) for v in modular.values() for x in v)
        if lifted:  # an instance in GF(p) itself, when one violates the goal too
            try:
                found = realize_plan(self.plan, self.field, rng, branches=self.branches,
                                     extend=False)
            except InfeasibleError:
                found = []
            if found and not any(self._holds_at(goal, b) for b in found):
                modular, lifted = found[0], False
        return {"field": f"GF({self.p}^k), z a root the blocks adjoin" if lifted
                else f"GF({self.p})",
                "points": {n: [render(x) if lifted else int(x) for x in v]
                           for n, v in modular.items()
                           if self.norm.kind_of(n) == "point" and not n.startswith("_")}}


#: seconds the strategy gives the search with blocks (a configuration without a
#: constructive order that no small block realizes keeps its no-order verdict quickly)
BLOCK_SECONDS = 10.0


def block_prover(config, *, seed: int = 0, prefer=(), deadline: Deadline = NEVER,
                 seconds: float | None = BLOCK_SECONDS) -> BlockProver:
    """A :class:`BlockProver` on the plan with blocks of ``config`` (for a configuration
    whose constructive order the planner did not find); ``seconds`` bounds the search with
    blocks (:func:`bracketalg.geometry.blocks.block_plan`).

    Raises
    ------
    InconsistentBlockError
        No plan with blocks (:func:`bracketalg.geometry.blocks.block_plan`).

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B C D\\nparallel A B C D\\n"
    ...                 "parallel A D B C\\nequal_distance A C B D")
    >>> r = block_prover(cfg).check("perpendicular A B A D")
    >>> r.holds, r.method
    (True, 'probabilistic+exact')
    """
    pl = block_plan(config, seed=seed, prefer=prefer, deadline=deadline, seconds=seconds)
    return BlockProver(config, pl, seed=seed, deadline=deadline)
