"""Configurations without a constructive order: coupled blocks, placed together.

The paper's planner (:mod:`bracketalg.geometry.planner`) builds one object at a time.  A
scene given by its properties rather than by its construction -- "ABCD a parallelogram such
that AC = BD" (the paper's Example 5) -- has no such order: whichever of C and D comes first,
its own constraints leave it too free, and the last one is over-constrained.  Following the
decomposition plans of Hoffmann, Lomonosov and Sitharam (J. Symbolic Computation 2001) on top
of the paper's order, :func:`plan_with_blocks` places such objects together:

* a **single** object is built as in the paper (minimal degree of freedom first), but only
  when it is *safe*: the rank of the Jacobian of the constraints around it (a ball of unbuilt
  objects in the constraint graph, at random values) equals the rank of its own constraints
  at its placed value plus the rank of the others' once it is placed -- placing it does not
  over-constrain the rest;
* otherwise the **smallest block**: a connected set of unbuilt objects, with the constraints
  among them and the built ones, that passes the same test; it is solved
  (:func:`bracketalg.geometry.solve.solve_system`: free coordinates at random, the
  zero-dimensional rest exactly mod p or over QQ; several roots are several branches) and its
  degree of freedom is the corank of its Jacobian at the solution, exactly.

A configuration with a constructive order gets the planner's own plan: blocks are used only
when it fails.  The search backtracks over the roots and the alternatives; when nothing
works, :class:`InconsistentBlockError` names the smallest block found without any solution
(over the algebraic closure, at generic values of the objects before it), and a consistent
block with more constraints than it needs lists them (``Block.redundant``).

Examples
--------
>>> from bracketalg.geometry.formats.geo import parse_geo
>>> cfg = parse_geo("dimension 2\\npoint A B C D\\nparallel A B C D\\nparallel A D B C\\n"
...                 "equal_distance A C B D")
>>> pl = plan_with_blocks(cfg)
>>> [(b.objects, b.dof) for b in pl.blocks], pl.free_parameters
([(('C', 'D', 'line_A_D', 'line_B_C'), 0)], 5)
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import flint

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InfeasibleError, InputError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import (
    SPLIT_PRIME,
    Analysis,
    Field,
    constraint_equations,
    coordinate_names,
    ncoords,
)
from bracketalg.geometry.extension import Extension, hashable, solve_in_extension
from bracketalg.geometry.placement import place
from bracketalg.geometry.planner import (
    GEOMETRIC_DIMENSION,
    Block,
    DegenerateOrderError,
    NoOrderError,
    ObjectPlan,
    Plan,
    plan,
)
from bracketalg.geometry.solve import Jet, SolveStatus, jacobian_rank, mpoly_context, solve_system

__all__ = [
    "BALL",
    "MAX_BLOCK",
    "InconsistentBlockError",
    "block_constraints",
    "block_plan",
    "plan_with_blocks",
    "the_cause",
    "realize_plan",
    "solve_block",
]

#: most objects in one block
MAX_BLOCK = 8
#: most unbuilt objects around a step in its safety test
BALL = 14
#: candidate blocks examined per size at one state of the search
MAX_CANDIDATES = 300
#: the blocks tried contain one of the first objects (in the planner's order) found unsafe
SEEDS = 2


class InconsistentBlockError(InfeasibleError):
    """No realization with blocks: ``objects`` is the smallest set found whose constraints
    (``constraints``, with the objects built before it, ``built``) have no solution at all --
    a non-zero constant follows from them -- or, when no such set was met, empty (then the
    message says which failures the search met)."""

    def __init__(self, message: str, objects: tuple[str, ...] = (),
                 constraints: tuple[Constraint, ...] = (), built: tuple[str, ...] = ()):
        super().__init__(message)
        self.objects, self.constraints, self.built = objects, constraints, built
        self.trace = message


def block_constraints(config: Configuration, objects: Sequence[str], built) -> list[Constraint]:
    """The constraints of ``config`` (normalized) that involve one of ``objects`` and whose
    other objects are among ``objects`` or ``built``."""
    inside = set(objects)
    allowed = inside | set(built)
    return [c for c in config.constraints
            if inside & set(c.args) and set(c.args) <= allowed]


def _equations(config: Configuration, cons: Sequence[Constraint], coords: dict) -> list:
    kinds = config.kind_of
    out = []
    for c in cons:
        out.append(constraint_equations(c.kind, [kinds(a) for a in c.args],
                                        [coords[a] for a in c.args], config.dimension))
    return out


def _jets(config: Configuration, objects: Sequence[str], point: dict):
    """First-order jets of the objects' coordinates at ``point`` (one column each)."""
    out, col = {}, 0
    for n in objects:
        k = ncoords(config.kind_of(n), config.dimension)
        out[n] = tuple(Jet(point[n][i], {col + i: 1}) for i in range(k))
        col += k
    return out, col


def _constants(values: dict, fld) -> dict:
    """``values`` as jets without gradient when they lie in an extension field (whose
    elements do not combine with jets themselves)."""
    if not isinstance(fld, Extension):
        return values
    return {n: tuple(Jet(x, {}) for x in v) for n, v in values.items()}


def _rank(config, objects, point, known, fld, rng) -> int:
    """Rank of the Jacobian, in the objects' coordinates at ``point``, of the constraints on
    them whose other objects are in ``known`` (values).  A cross product (parallel lines or
    planes in space, a line perpendicular to a plane) has codimension 2: two random
    combinations of its three equations stand for it, so that the rank at a point off the
    constraint's solution set is not larger than on it."""
    if not objects:
        return 0
    jets, ncols = _jets(config, objects, point)
    cons = block_constraints(config, objects, known)
    rows = []
    for eqs in _equations(config, cons, {**_constants(known, fld), **jets}):
        if len(eqs) == 3 and config.dimension == 3:
            eqs = [sum((f * fld.random(rng) for f in eqs[1:]), eqs[0] * fld.random(rng))
                   for _ in range(2)]
        rows += eqs
    return jacobian_rank(rows, ncols, fld)


def solve_block(config: Configuration, objects: Sequence[str], values: dict, fld,
                rng: random.Random, extend: bool = False):
    """The points of a block: ``(solutions, status, free, constraints, field)``, each solution
    a dict object -> coordinate tuple; ``free`` the coordinates that got random values
    (:func:`~bracketalg.geometry.solve.solve_system`); ``field`` the field of the solutions:
    ``fld``, or the :class:`~bracketalg.geometry.extension.Extension` adjoined when the block
    has no point in ``fld`` and ``extend`` is set, or when ``fld`` is one."""
    cons = block_constraints(config, objects, values)
    if isinstance(fld, Extension):
        return _solve_extended(config, objects, values, fld, rng, cons)
    out, status, free = _solve_base(config, objects, values, fld, rng, cons)
    if status == SolveStatus.NO_POINT and extend:
        return _solve_extended(config, objects, values, fld, rng, cons, free)
    return out, status, free, cons, fld


def _solve_extended(config, objects, values, fld, rng, cons, fix=()):
    """:func:`solve_block` in an extension of the field (the one of ``fld`` when it is one)."""
    dim = config.dimension
    names = [v for n in objects for v in coordinate_names(n, config.kind_of(n), dim)]
    earlier = list(dict.fromkeys(a for c in cons for a in c.args if a not in objects))
    known_names = {n: coordinate_names(n, config.kind_of(n), dim) for n in earlier}
    ring = mpoly_context(names + [v for n in earlier for v in known_names[n]], None)
    gens = dict(zip(ring.names(), ring.gens(), strict=True))
    coords = {n: tuple(gens[v] for v in coordinate_names(n, config.kind_of(n), dim))
              for n in list(objects) + earlier}
    zero = ring.from_dict({})
    polys = [zero + f for eqs in _equations(config, cons, coords) for f in eqs]
    known = {v: x for n in earlier for v, x in zip(known_names[n], values[n], strict=True)}
    ext = fld if isinstance(fld, Extension) else None
    base = fld.base if ext is not None else fld.p
    if base:  # the equations mod p
        ring = mpoly_context(ring.names(), base)
        polys = [ring.from_dict({e: int(flint.nmod(int(c.p), base) / int(c.q))
                                 for e, c in f.to_dict().items()}) for f in polys]
    sols, field, free = solve_in_extension(polys, names, base, rng, known, ext, fix)
    field = field if field is not None else fld
    out = [{n: tuple(s[v] for v in coordinate_names(n, config.kind_of(n), dim))
            for n in objects} for s in sols]
    return out, SolveStatus.SOLVED if out else SolveStatus.NO_POINT, free, cons, field


def _solve_base(config, objects, values, fld, rng, cons):
    names = [v for n in objects for v in coordinate_names(n, config.kind_of(n), config.dimension)]
    ctx = mpoly_context(names, fld.p)
    gens = dict(zip(names, ctx.gens(), strict=True))
    coords = dict(values)
    for n in objects:
        coords[n] = tuple(gens[v] for v in coordinate_names(n, config.kind_of(n),
                                                            config.dimension))
    zero = ctx.from_dict({})
    polys = [zero + (int(f) if fld.p and not hasattr(f, "context") else f)
             for eqs in _equations(config, cons, coords) for f in eqs]
    sols, status, free = solve_system(polys, names, fld, rng)
    out = []
    for s in sols:
        out.append({n: tuple(fld(0) + s[v] for v in coordinate_names(
            n, config.kind_of(n), config.dimension)) for n in objects})
    return out, status, free


@dataclass
class _Step:
    objects: tuple[str, ...]
    values: dict
    block: Block | None = None
    analysis: Analysis | None = None
    constraints: tuple[Constraint, ...] = ()
    safe: bool = True  # passed the structural test
    field: object = None  # the field of the values (an extension), None: the search's


class _BlockSearch:
    """The search state: built objects, their values, the steps."""

    def __init__(self, config: Configuration, fld: Field, rng: random.Random,
                 prefer: Sequence[str], max_backtracks: int, deadline: Deadline,
                 budget: Deadline = NEVER, order: Sequence[str] | None = None):
        self.config, self.field, self.rng = config, fld, rng
        self.names = [o.name for o in config.objects]
        #: an imposed order (auxiliary objects it leaves out after it), else None
        self.listed = list(order) if order is not None else None
        self.forced = None if order is None else self.listed + [
            o.name for o in config.objects if o.auxiliary and o.name not in self.listed]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.prefer = [n for n in prefer if n in self.index]
        self.nbrs: dict[str, set[str]] = {n: set() for n in self.names}
        for c in config.constraints:
            for a in c.args:
                self.nbrs[a].update(b for b in c.args if b != a)
        self.values: dict[str, tuple] = {}
        self.seen: dict[tuple, str] = {}
        self.steps: list[_Step] = []
        self.backtracks, self.max_backtracks = 0, max_backtracks
        self.deadline, self.budget = deadline, budget
        self.inconsistent: tuple | None = None  # smallest (objects, constraints, built)
        self.failures: dict[str, None] = {}
        self.no_point = False  # a block had solutions, none in the field
        self.fields: list = []  # the fields before each extension adjoined on the way

    # -- helpers ----------------------------------------------------------------------------

    def kind(self, n: str) -> str:
        return self.config.kind_of(n)

    def unbuilt(self) -> list[str]:
        return [n for n in self.names if n not in self.values]

    def random_point(self, objects) -> dict:
        return {n: tuple(self.field.random(self.rng)
                         for _ in range(ncoords(self.kind(n), self.config.dimension)))
                for n in objects}

    def ball(self, objects: Sequence[str]) -> list[str]:
        """The unbuilt objects around ``objects`` (breadth first, at most :data:`BALL`)."""
        out = list(objects)
        seen = set(out)
        k = 0
        while k < len(out) and len(out) < BALL:
            for m in sorted(self.nbrs[out[k]], key=self.index.__getitem__):
                if m not in seen and m not in self.values:
                    seen.add(m)
                    out.append(m)
                    if len(out) >= BALL:
                        break
            k += 1
        return out

    def structural(self, objects: Sequence[str], point: dict | None = None) -> bool:
        """Whether placing ``objects`` at ``point`` (a solution; random values when None)
        leaves the constraints around them to the others: the Jacobian of the ball around
        them, in all their coordinates, has the rank of their own constraints plus the rank
        of the others' in the others' coordinates (at random values of the others)."""
        ball = self.ball(objects)
        rest = [b for b in ball if b not in objects]
        fld = self.field
        rng = self.rng
        at = point if point is not None else self.random_point(objects)
        around = self.random_point(rest)
        before = _rank(self.config, ball, {**around, **at}, self.values, fld, rng)
        own = _rank(self.config, objects, at, self.values, fld, rng)
        after = _rank(self.config, rest, around, {**self.values, **at}, fld, rng)
        return before == own + after

    def key_of(self, n: str, v: tuple) -> tuple:
        return (self.kind(n),) + tuple(map(hashable, v))

    def distinct(self, values: dict) -> bool:
        keys = [self.key_of(n, v) for n, v in values.items()]
        return len(set(keys)) == len(keys) and not any(k in self.seen for k in keys)

    def key(self, n: str):
        """The planner's order of preference: preferred objects, then the fewest coordinates
        left free by the active constraints (a first guess of the dof, cheaper than the
        analysis), the smallest dimension, the most active constraints."""
        act = block_constraints(self.config, [n], self.values)
        first = 0 if n in self.prefer else 1
        return (first, ncoords(self.kind(n), self.config.dimension) - len(act),
                GEOMETRIC_DIMENSION[self.kind(n)], -len(act), self.index[n])

    # -- steps ------------------------------------------------------------------------------

    def push(self, step: _Step) -> None:
        for n, v in step.values.items():
            self.values[n] = v
            self.seen[self.key_of(n, v)] = n
        self.steps.append(step)
        if step.field is not None and step.field is not self.field:
            self.fields.append(self.field)  # the values lie in an extension from here on
            self.field = step.field
            step.field = self.fields[-1]

    def pop(self) -> None:
        step = self.steps.pop()
        for n, v in step.values.items():
            del self.values[n]
            del self.seen[self.key_of(n, v)]
        if step.field is not None and self.fields and step.field is self.fields[-1]:
            self.field = self.fields.pop()
            step.field = None

    def single(self, n: str) -> list[_Step]:
        """``n`` alone at each of its candidate values (none when its constraints clash or
        every value equals another object); ``safe`` from the structural test.  Once the
        values lie in an extension field, ``n`` is solved as a block of one object."""
        if isinstance(self.field, Extension):
            return list(self.solved((n,)))
        cons = block_constraints(self.config, [n], self.values)
        an, cands = place(self.config, n, cons, self.values, self.field, self.rng)
        if not an.consistent:
            self.failures[f"{n}: its constraints {'; '.join(map(str, cons))} are "
                          "inconsistent"] = None
            return []
        good = [v for v in cands if self.distinct({n: v})]
        if not cands:
            self.no_point = True
        if not good:
            return []
        safe = self.structural([n], {n: good[0]})
        return [_Step((n,), {n: v}, analysis=an, constraints=tuple(cons), safe=safe)
                for v in good]

    def follows_order(self, s: frozenset) -> bool:
        """With an imposed order: whether the listed objects of ``s`` are the next ones of
        the order (the auxiliary objects it leaves out may join any block)."""
        if self.forced is None:
            return True
        rest = [m for m in self.listed if m not in self.values]
        mine = [m for m in rest if m in s]
        return mine == rest[:len(mine)]

    def candidates(self, k: int, seeds: Sequence[str]) -> list[tuple[str, ...]]:
        """Connected sets of ``k`` unbuilt objects containing one of ``seeds``, that pass the
        structural test at random values (and follow the imposed order, if any)."""
        unbuilt = set(self.unbuilt())
        found: dict[frozenset, None] = {}
        for seed in seeds:
            layer = {frozenset([seed])}
            for _ in range(k - 1):
                nxt = set()
                for s in layer:
                    for a in s:
                        nxt.update(s | {b} for b in self.nbrs[a] if b in unbuilt and b not in s)
                layer = set(sorted(nxt, key=lambda s: sorted(map(self.index.get, s)))
                            [:MAX_CANDIDATES])
            for s in sorted(layer, key=lambda s: sorted(map(self.index.get, s))):
                found.setdefault(s, None)
        out = []
        for s in found:
            if not self.follows_order(s):
                continue
            objs = tuple(sorted(s, key=self.index.__getitem__))
            cons = block_constraints(self.config, objs, self.values)
            if not any(len(set(c.args) & s) > 1 for c in cons):
                continue  # nothing couples them
            if self.structural(objs):
                out.append(objs)
        return out

    def blocks(self, seeds: Sequence[str]) -> Iterator[_Step]:
        for k in range(2, min(MAX_BLOCK, len(self.unbuilt())) + 1):
            for objs in self.candidates(k, seeds):
                self.deadline.check()
                if self.budget.expired():
                    return
                yield from self.solved(objs)

    def solved(self, objs: tuple[str, ...]) -> Iterator[_Step]:
        sols, status, free, cons, fld = solve_block(self.config, objs, self.values,
                                                    self.field, self.rng,
                                                    extend=self.field.p is None)
        if status == SolveStatus.INCONSISTENT:
            self._no_solution(objs, cons, degenerate=False)
            return
        if status == SolveStatus.NO_POINT:
            self.no_point = True
            self.failures[f"{' '.join(objs)}: no point of the block in the field"] = None
            return
        good = [s for s in sols if self.distinct(s)]
        if not good:
            self._no_solution(objs, cons, degenerate=True)
            self.failures[f"{' '.join(objs)}: every solution of the block makes two objects "
                          "equal (degenerate)"] = None
            return
        before = self.field
        self.field = fld  # the ranks at the solution are taken in its field
        try:
            if not self.structural(objs, good[0]):
                return
            steps = [_Step(objs, s, block=self.describe(objs, s, cons, free, len(good)),
                           constraints=tuple(cons), field=fld if fld is not before else None)
                     for s in good]
        finally:
            self.field = before
        yield from steps

    def _no_solution(self, objs, cons, degenerate: bool) -> None:
        """Keep the smallest block without a solution (``degenerate``: only solutions where
        two objects are equal), met where every step before it was safe."""
        if not all(step.safe for step in self.steps):
            return
        if self.inconsistent is None or len(objs) < len(self.inconsistent[0]):
            self.inconsistent = (objs, tuple(cons), tuple(self.values), degenerate)

    def describe(self, objs, sol, cons, free, roots) -> Block:
        """The block with its exact degree of freedom and redundant constraints at ``sol``."""
        jets, ncols = _jets(self.config, objs, sol)
        coords = {**_constants(self.values, self.field), **jets}
        rows, owner = [], []
        for ci, eqs in enumerate(_equations(self.config, cons, coords)):
            rows += eqs
            owner += [ci] * len(eqs)
        rank, chosen = jacobian_rank(rows, ncols, self.field, select=True)
        used = {owner[i] for i in chosen}
        parents = tuple(dict.fromkeys(a for c in cons for a in c.args if a not in objs))
        return Block(objs, ncols - rank, parents, tuple(cons),
                     tuple(c for i, c in enumerate(cons) if i not in used), tuple(free), roots)

    def options(self) -> Iterator[_Step]:
        """The steps to try, best first: the planner's choice (minimal degree of freedom...)
        when it is safe; when the first objects in that order are not, the smallest blocks
        around them first, then the safe objects further down; last the unsafe ones."""
        if self.forced is not None:
            yield from self.ordered()
            return
        unsafe: list[_Step] = []
        seeds: list[str] = []
        tried_blocks = False
        for n in sorted(self.unbuilt(), key=self.key):
            steps = self.single(n)
            if not steps:
                continue
            if not steps[0].safe:
                unsafe += steps
                if len(seeds) < SEEDS:
                    seeds.append(n)
                continue
            if seeds and not tried_blocks:
                tried_blocks = True
                yield from self.blocks(seeds)
            yield from steps
        if not tried_blocks:
            yield from self.blocks(seeds or sorted(self.unbuilt(), key=self.key)[:SEEDS])
        yield from unsafe

    def ordered(self) -> Iterator[_Step]:
        """The steps along an imposed order: an auxiliary object it leaves out as soon as the
        built objects determine it (dof 0, safe); else the next object of the order alone
        when that is safe, else the smallest blocks that contain it and follow the order,
        else it alone (unsafe)."""
        rest = [m for m in self.forced if m not in self.values]
        listed = set(self.listed)
        for m in rest:
            if m in listed:
                continue
            steps = self.single(m)
            if steps and steps[0].safe and steps[0].analysis is not None and \
                    steps[0].analysis.dof == 0:
                yield from steps
                return
        n = rest[0]
        steps = self.single(n)
        if steps and steps[0].safe:
            yield from steps
        yield from self.blocks([n])
        if steps and not steps[0].safe:
            yield from steps

    def search(self) -> bool:
        if len(self.values) == len(self.names):
            return True
        for step in self.options():
            self.push(step)
            if self.search():
                return True
            self.pop()
            self.backtracks += 1
            if self.backtracks > self.max_backtracks or self.budget.expired():
                return False
        return False


def _finish(norm: Configuration, search: _BlockSearch, seed: int, p) -> Plan:
    objects: dict[str, ObjectPlan] = {}
    blocks: list[Block] = []
    order: list[str] = []
    for step in search.steps:
        if step.block is None:
            (n,) = step.objects
            an, cons = step.analysis, step.constraints
            names = coordinate_names(n, norm.kind_of(n), norm.dimension)
            objects[n] = ObjectPlan(
                n, norm.kind_of(n), an.dof,
                tuple(dict.fromkeys(a for c in cons for a in c.args if a != n)),
                tuple(cons[i] for i in an.used), tuple(cons[i] for i in an.redundant),
                tuple(names[f] for f in an.free[: an.dof]), an)
            order.append(n)
            continue
        b, k = step.block, len(blocks)
        blocks.append(b)
        for n in b.objects:
            mine = tuple(c for c in b.constraints if n in c.args)
            names = coordinate_names(n, norm.kind_of(n), norm.dimension)
            free = tuple(v for v in names if v in b.free)
            objects[n] = ObjectPlan(
                n, norm.kind_of(n), len(free),
                tuple(dict.fromkeys(a for c in mine for a in c.args if a != n)),
                mine, (), free, None, k)
            order.append(n)
    ext = search.field if isinstance(search.field, Extension) else None
    return Plan(norm, tuple(order), objects, search.backtracks, dict(search.values), seed, p,
                (), tuple(blocks), ext)


#: searches with blocks at other random values when a block had no point in the field
ATTEMPTS = 6


def _block_plan(norm, seed, p, prefer, max_backtracks, deadline, budget, order=None) -> Plan:
    for attempt in range(ATTEMPTS):  # a square root exists mod p at about half the values
        search = _BlockSearch(norm, Field(p), random.Random(seed + attempt), prefer,
                              max_backtracks, deadline, budget, order)
        if search.search():
            return _finish(norm, search, seed + attempt, p)
        if search.inconsistent is not None or not search.no_point or budget.expired():
            break
    if search.inconsistent is not None:
        objs, cons, built, degenerate = search.inconsistent
        raise InconsistentBlockError(
            f"the constraints of {', '.join(objs)} have no solution"
            f"{' with distinct objects' if degenerate else ''} once "
            f"{', '.join(built) or 'nothing'} {'is' if len(built) == 1 else 'are'} placed: "
            f"{'; '.join(map(str, cons))}", objs, cons, built)
    failures = list(search.failures)
    if budget.expired():
        raise InconsistentBlockError(f"no realization with blocks found within "
                                     f"{budget.seconds:g} s")
    raise InconsistentBlockError(
        "no realization with blocks of at most "
        f"{MAX_BLOCK} objects: " + ("; ".join(failures[:6]) or "every step over-constrains "
                                    "the objects after it"))


def the_cause(no_order: InfeasibleError, failure: InfeasibleError) -> InfeasibleError:
    """Which of two failures to report: ``no_order`` (the planner's, a
    :class:`~bracketalg.geometry.planner.NoOrderError` naming what cannot be built one at a
    time) when it names one object whose constraints clash, else ``failure`` (of the search
    with blocks) when it names the smallest block without a solution."""
    one = isinstance(no_order, NoOrderError) and len(no_order.cause.objects) == 1
    named = isinstance(failure, InconsistentBlockError) and bool(failure.objects)
    return failure if named and not one else no_order


def plan_with_blocks(config: Configuration, *, seed: int = 0, p: int | None = DEFAULT_PRIME,
                     prefer: Sequence[str] = (), order: Sequence[str] | None = None,
                     max_backtracks: int = 60, deadline: Deadline = NEVER) -> Plan:
    """The planner's constructive order when there is one, else an order of single objects
    and coupled blocks (the module docstring).

    Parameters
    ----------
    config : Configuration
        The configuration (normalized here).
    seed : int
        Seed of the random realization.
    p : int or None
        The prime of the computations; None: over QQ.
    prefer : sequence of str
        Objects to try first.
    order : sequence of str, optional
        An imposed order: :func:`~bracketalg.geometry.planner.plan`; when it leaves a set
        of coupled objects, the search with blocks along it (``block_plan(order=...)``).
    max_backtracks : int
        The budget of the search with blocks.
    deadline : Deadline
        Checked between candidate blocks.

    Returns
    -------
    Plan
        ``Plan.blocks`` lists the blocks (empty for a constructive order).

    Raises
    ------
    InconsistentBlockError
        No realization with blocks; its ``objects`` name the smallest block without any
        solution when one was found.
    DegenerateOrderError
        An imposed order that is degenerate even with blocks.
    """
    try:
        return plan(config, seed=seed, p=p, prefer=prefer, order=order)
    except DegenerateOrderError as exc:
        if order is None:
            return block_plan(config, seed=seed, p=p, prefer=prefer,
                              max_backtracks=max_backtracks, deadline=deadline)
        try:
            return block_plan(config, seed=seed, p=p, prefer=prefer,
                              max_backtracks=max_backtracks, deadline=deadline, order=order)
        except InconsistentBlockError:
            raise exc from None


def block_plan(config: Configuration, *, seed: int = 0, p: int | None = DEFAULT_PRIME,
               prefer: Sequence[str] = (), max_backtracks: int = 60,
               deadline: Deadline = NEVER, seconds: float | None = None,
               order: Sequence[str] | None = None) -> Plan:
    """The search with blocks of :func:`plan_with_blocks`, without trying the planner's
    constructive order first (for callers that know it fails); the same parameters, and
    ``seconds``, a budget of the search itself (then it gives up with
    :class:`InconsistentBlockError`, unlike ``deadline``, which raises
    :class:`~bracketalg.errors.DeadlineExceeded`).  A failure for want of points in GF(p) is
    retried mod :data:`~bracketalg.geometry.dof.SPLIT_PRIME`.  ``order``: an imposed order
    (every object listed once, auxiliary ones optional), placed one object at a time where
    it can be and as the smallest blocks that follow it where it cannot.

    Raises
    ------
    InconsistentBlockError
        No realization with blocks (along ``order``, when given).
    InputError
        ``order`` does not list every non-auxiliary object exactly once.
    """
    norm = config.normalized
    if order is not None:
        _check_order(norm, order)
    budget = Deadline(seconds)
    try:
        return _block_plan(norm, seed, p, prefer, max_backtracks, deadline, budget, order)
    except InconsistentBlockError as exc:
        if p is None or p == SPLIT_PRIME or exc.objects or budget.expired():
            raise
        return _block_plan(norm, seed, SPLIT_PRIME, prefer, max_backtracks, deadline, budget,
                           order)


def _check_order(norm: Configuration, order: Sequence[str]) -> None:
    names = {o.name for o in norm.objects}
    missing = names - set(order) - {o.name for o in norm.objects if o.auxiliary}
    if missing or len(set(order)) != len(order) or not set(order) <= names:
        raise InputError(f"the order must list every object once (missing: {sorted(missing)}, "
                         f"unknown: {sorted(set(order) - names)})")


def realize_plan(plan: Plan, fld: Field, rng: random.Random, tries: int = 8,
                 branches: int = 1, extend: bool = True) -> list[dict[str, tuple]]:
    """Random realizations along a plan with blocks: each single object placed from its
    constraints, each block solved at fresh random free coordinates.  ``branches`` > 1:
    up to that many realizations that share the random choices and differ by the roots
    chosen (the branches of the blocks and of the quadratics).  ``extend``: a block without
    a point in ``fld`` is solved in an extension field
    (:mod:`bracketalg.geometry.extension`; its conjugate roots are branches), and the steps
    after it in that field.

    Raises
    ------
    InfeasibleError
        No non-degenerate realization in ``tries`` attempts.
    """
    config = plan.config
    steps = plan.steps
    for _ in range(tries):
        out: list[dict] = []
        _realize(config, steps, 0, {}, set(), fld, rng, out, branches, extend)
        if out:
            return out
    raise InfeasibleError("no non-degenerate realization along the plan with blocks")


def _realize(config, steps, k, values, seen, fld, rng, out, limit, extend) -> None:
    if len(out) >= limit:
        return
    if k == len(steps):
        out.append(dict(values))
        return
    objs = steps[k]
    if len(objs) == 1 and not isinstance(fld, Extension):
        n = objs[0]
        cons = block_constraints(config, objs, values)
        an, cands = place(config, n, cons, values, fld, rng)
        options = [{n: v} for v in cands] if an.consistent else []
        nxt = fld
        if not cands and an.consistent and extend:
            options, _, _, _, nxt = solve_block(config, objs, values, fld, rng, extend=True)
    else:
        options, _, _, _, nxt = solve_block(config, objs, values, fld, rng, extend=extend)
    for opt in options:
        keys = [(config.kind_of(n),) + tuple(map(hashable, v)) for n, v in opt.items()]
        if len(set(keys)) < len(keys) or any(key in seen for key in keys):
            continue
        values.update(opt)
        seen.update(keys)
        _realize(config, steps, k + 1, values, seen, nxt, rng, out, limit, extend)
        for n in opt:
            del values[n]
        seen.difference_update(keys)
        if len(out) >= limit:
            return
