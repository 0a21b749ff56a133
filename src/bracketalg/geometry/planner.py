"""Constructive order with backtracking (Bondyfalat, Mourrain, Papadopoulo, section 4.1).

Repeatedly build an unbuilt object of minimal degree of freedom (ties: smallest dimension,
then most active constraints -- those whose other objects are all built), placing it at random
(:mod:`bracketalg.geometry.realize`).  A constraint becomes *active* for the last of its
objects to be built; only the objects it activates have their degree of freedom recomputed,
so the work grows with the number of constraints (plus a heap: n log n).  When a choice leads
to a degenerate component (an object equal to another of its kind, or whose constraints have
become inconsistent) the planner undoes the steps back to the last choice -- the other root
of a quadratic, then an untried alternative of the same degree of freedom and dimension, as
the paper does; when that search has tried everything, it is run again with every unbuilt
object as an alternative (an object of least dof may have to wait for one of more).  An
auxiliary object that every order puts on another one (two descriptions of one line) is that
object, when nothing else works (``Plan.identified``).
"""

from __future__ import annotations

import heapq
import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.errors import InfeasibleError, InputError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import SPLIT_PRIME, Analysis, Field, coordinate_names, ncoords
from bracketalg.geometry.extension import is_extension_value, render
from bracketalg.geometry.placement import NO_POINT, analysis_of, may_coincide, place

__all__ = [
    "GEOMETRIC_DIMENSION",
    "Block",
    "DegenerateOrderError",
    "NoOrderCause",
    "NoOrderError",
    "construction_order",
    "explain_no_order",
    "ObjectPlan",
    "Plan",
    "describe_object",
    "plan",
]


class DegenerateOrderError(InfeasibleError):
    """No non-degenerate order; ``coincided`` says whether some branch failed on two equal
    objects (so that identifying auxiliary objects, ``plan(identify=True)``, may help),
    ``no_point`` whether one failed on a point without coordinates in the field (another
    prime may have them)."""

    def __init__(self, message: str, coincided: bool, no_point: bool = False):
        super().__init__(message)
        self.coincided = coincided
        self.no_point = no_point
        self.trace = message  # every failure the search met (the message may be shorter)


@dataclass(frozen=True)
class ObjectPlan:
    """One object of the order: its degree of freedom, parents, constraints used, free
    coordinates (the paper's independent variables) and redundant constraints."""

    name: str
    kind: str
    dof: int
    depends_on: tuple[str, ...]
    constraints: tuple[Constraint, ...]
    redundant: tuple[Constraint, ...]
    free: tuple[str, ...]
    #: None for the members of a block (:class:`Block`: placed together, not one at a time)
    analysis: Analysis | None = field(repr=False, compare=False)
    #: index in :attr:`Plan.blocks` of the block the object belongs to, or None
    block: int | None = None


@dataclass(frozen=True)
class Block:
    """Objects placed together (:mod:`bracketalg.geometry.blocks`): no one of them can be built
    from the earlier objects alone without over-constraining the others.

    ``dof`` is the dimension of the block's solution set at the earlier objects' values (the
    rank of its Jacobian at a solution, exactly); ``free`` the coordinates chosen at random,
    the others solved from the zero-dimensional rest (``roots`` solutions at the plan's
    instance: several roots are several branches); ``redundant`` the constraints that do not
    lower the dimension there (consistent but implied)."""

    objects: tuple[str, ...]
    dof: int
    depends_on: tuple[str, ...]
    constraints: tuple[Constraint, ...]
    redundant: tuple[Constraint, ...]
    free: tuple[str, ...]
    roots: int

    @property
    def name(self) -> str:
        """The block as a word: ``{C D line_A_D}``."""
        return "{" + " ".join(self.objects) + "}"

    def to_json(self) -> dict:
        return {
            "objects": list(self.objects),
            "dof": self.dof,
            "depends_on": list(self.depends_on),
            "constraints": [str(c) for c in self.constraints],
            "redundant": [str(c) for c in self.redundant],
            "free": list(self.free),
            "roots": self.roots,
        }


@dataclass(frozen=True)
class Plan:
    """A constructive order of a (normalized) configuration and one random realization."""

    config: Configuration
    order: tuple[str, ...]
    objects: dict[str, ObjectPlan]
    backtracks: int
    realization: dict[str, tuple]
    seed: int
    p: int | None
    #: (object, earlier object it equals): auxiliary objects identified with another
    identified: tuple[tuple[str, str], ...] = ()
    #: coupled objects placed together (empty when the order is constructive)
    blocks: tuple[Block, ...] = ()
    #: the extension field of the realization when a block has no point in GF(p) / QQ
    #: (:class:`bracketalg.geometry.extension.Extension`), else None
    extension: Any = None

    @property
    def free_parameters(self) -> int:
        singles = sum(o.dof for o in self.objects.values() if o.block is None)
        return singles + sum(b.dof for b in self.blocks)

    @property
    def free_variables(self) -> list[str]:
        return [v for name in self.order for v in self.objects[name].free]

    @property
    def redundant_constraints(self) -> list[Constraint]:
        out = [c for name in self.order for c in self.objects[name].redundant]
        return out + [c for b in self.blocks for c in b.redundant]

    @property
    def steps(self) -> list[tuple[str, ...]]:
        """The order in steps: one object, or the objects of a block together."""
        out: list[tuple[str, ...]] = []
        for name in self.order:
            k = self.objects[name].block
            if k is None:
                out.append((name,))
            elif name == self.blocks[k].objects[0]:
                out.append(self.blocks[k].objects)
        return out

    def to_json(self) -> dict:
        """The plan as JSON data (keys of ``bracketalg order --json``; ``blocks`` and each
        object's ``block`` only when the plan has blocks)."""
        data = self._json()
        if self.blocks:
            data["blocks"] = [b.to_json() for b in self.blocks]
            for n, o in self.objects.items():
                data["objects"][n]["block"] = o.block
        return data

    def _json(self) -> dict:
        return {
            "order": list(self.order),
            "objects": {
                n: {
                    "type": o.kind,
                    "dof": o.dof,
                    "depends_on": list(o.depends_on),
                    "constraints": [str(c) for c in o.constraints],
                    "free": list(o.free),
                }
                for n, o in self.objects.items()
            },
            "free_parameters": self.free_parameters,
            "free_variables": self.free_variables,
            "redundant_constraints": [str(c) for c in self.redundant_constraints],
            "backtracks": self.backtracks,
            "field": (self.extension.name if self.extension is not None
                      else f"GF({self.p})" if self.p else "QQ"),
            "realization": {
                n: describe_object(self.objects[n].kind, v, self.config.dimension)
                for n, v in self.realization.items()
            },
            "seed": self.seed,
            "identified": dict(self.identified),
        }

    def graph(self) -> nx.DiGraph:
        """Dependence graph: an edge parent -> child for each constraint used to build child."""
        g = nx.DiGraph()
        for name in self.order:
            o = self.objects[name]
            g.add_node(name, kind=o.kind, dof=o.dof, block=o.block)
        for name in self.order:
            for c in self.objects[name].constraints:
                for a in c.args:
                    if a != name and not (self.objects[name].block is not None
                                          and self.objects[a].block == self.objects[name].block):
                        prev = g.get_edge_data(a, name, {}).get("label")
                        label = c.kind if prev is None else f"{prev}, {c.kind}"
                        g.add_edge(a, name, label=label)
        return g

    def to_dot(self) -> str:
        """The graph in the paper's style: points ellipses, lines diamonds, planes boxes, grey
        levels by degree of freedom (dark grey 3, grey 2, light grey 1, white 0)."""
        shapes = {
            "point": "ellipse",
            "line": "diamond",
            "plane": "box",
            "circle": "circle",
            "sphere": "doublecircle",
        }
        greys = {0: "white", 1: "lightgrey", 2: "grey", 3: "darkgrey"}
        g = self.graph()
        lines = ["digraph constructive_order {", "  node [style=filled];"]
        for n, d in g.nodes(data=True):
            if d["block"] is not None:
                continue
            colour = greys.get(d["dof"], "dimgrey")
            lines.append(f'  "{n}" [shape={shapes[d["kind"]]}, fillcolor={colour}];')
        for k, b in enumerate(self.blocks):  # a block is a cluster, grey by its dof
            lines.append(f'  subgraph "cluster_block_{k}" {{')
            lines.append(f'    label="block {k}: dof {b.dof}"; style=filled; '
                         f'fillcolor={greys.get(b.dof, "dimgrey")};')
            for n in b.objects:
                lines.append(f'    "{n}" [shape={shapes[g.nodes[n]["kind"]]}, fillcolor=white];')
            lines.append("  }")
        for a, b, d in g.edges(data=True):
            lines.append(f'  "{a}" -> "{b}" [label="{d["label"]}"];')
        lines.append("}")
        return "\n".join(lines) + "\n"


#: Dimension of the object as a set (the paper's tie-break: points, then lines, then planes).
GEOMETRIC_DIMENSION = {"point": 0, "line": 1, "circle": 1, "plane": 2, "sphere": 2}


class _Search:
    """Mutable state of the planner: built objects, active-constraint counts, dof cache."""

    def __init__(
        self,
        config: Configuration,
        fld: Field,
        rng: random.Random,
        prefer: Sequence[str],
        identify: bool = False,
    ):
        self.config, self.field, self.rng = config, fld, rng
        self.names = [o.name for o in config.objects]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.cons = list(config.constraints)
        self.cons_of: dict[str, list[int]] = {n: [] for n in self.names}
        for ci, c in enumerate(self.cons):
            for a in dict.fromkeys(c.args):
                self.cons_of[a].append(ci)
        self.remaining = [len(set(c.args)) for c in self.cons]
        self.values: dict[str, tuple] = {}
        self.seen: dict[tuple, str] = {}  # value -> the object built there
        self.named_at: dict[tuple, str] = {}  # value -> the named object there (one at most)
        self.identify = identify
        self.coincided = False  # a build failed on an object equal to an earlier one
        # failures on a point without coordinates in the field (another prime may have them)
        self.no_point: set[str] = set()
        self.shared = may_coincide(config)
        self.identified: dict[str, str] = {}  # object -> the earlier object it equals
        self.alternatives: dict[str, list[tuple]] = {}
        self.order: list[str] = []
        self.steps: dict[str, tuple[Analysis, list[Constraint]]] = {}
        self.info: dict[str, tuple[int, int]] = {}  # name -> (dof, nactive)
        self.version = dict.fromkeys(self.names, 0)
        self.heap: list = []
        self.log: list[tuple[str, dict]] = []
        self.prefer = [n for n in prefer if n in self.index]
        for n in self.names:
            self.info[n] = (ncoords(config.kind_of(n), config.dimension), 0)
            self._push(n)

    def _key(self, n: str):
        dof, nact = self.info[n]
        return (dof, GEOMETRIC_DIMENSION[self.config.kind_of(n)], -nact, self.index[n])

    def _push(self, n: str) -> None:
        self.version[n] += 1
        heapq.heappush(self.heap, (self._key(n), self.version[n], n))

    def active(self, n: str) -> list[Constraint]:
        return [self.cons[ci] for ci in self.cons_of[n] if self.remaining[ci] == 1]

    def select(self, tried: set[str], group) -> str | None:
        """The best unbuilt object not in ``tried`` whose (dof, ncoords) is ``group`` (any
        group when ``group`` is None); (dof, dimension) for the tie group."""
        popped, found = [], None
        while self.heap:
            entry = heapq.heappop(self.heap)
            key, ver, n = entry
            if n in self.values or ver != self.version[n]:
                continue
            popped.append(entry)
            if group is not None and key[:2] != group:
                break
            if n not in tried:
                found = n
                break
        for e in popped:
            heapq.heappush(self.heap, e)
        return found

    def group_of(self, n: str):
        return self._key(n)[:2]

    def build(self, n: str) -> str | None:
        """Place ``n``; None on success, else why the branch is degenerate (the build is
        still logged, so that :meth:`undo` restores the state).  The other candidate values
        (the second root of a quadratic) are kept for :meth:`next_value`."""
        cons = self.active(n)
        an, cands = place(self.config, n, cons, self.values, self.field, self.rng)
        if not an.consistent:
            return f"{n}: its constraints {'; '.join(map(str, cons))} are inconsistent"
        kind = self.config.kind_of(n)
        good = [v for v in cands if (kind,) + v not in self.seen]
        if not good and self.identify:
            good = [v for v in cands if self._may_share(n, self.seen[(kind,) + v])
                    and (n in self.shared or (kind,) + v not in self.named_at)]
        if not good:
            if not cands:
                why = f"{n}: {NO_POINT}"
                self.no_point.add(why)
                return why
            self.coincided = True
            return (
                f"{n} ({'; '.join(map(str, cons)) or 'free'}) coincides with "
                f"{self.seen[(kind,) + cands[0]]} (degenerate component)"
            )
        return self._commit(n, an, cons, good)

    def _may_share(self, n: str, m: str) -> bool:
        """Whether ``n`` may be identified with ``m``: one of them is auxiliary (and two named
        objects are never made equal through a third, :meth:`build`)."""
        return n in self.shared or m in self.shared

    def next_value(self) -> str | None:
        """Rebuild the last object at its next candidate value (see :meth:`build`)."""
        n = self.order[-1]
        an, cons = self.steps[n]
        rest = self.alternatives[n]
        self.undo()
        return self._commit(n, an, cons, rest)

    def _commit(self, n: str, an: Analysis, cons: list[Constraint], good: list) -> str | None:
        kind = self.config.kind_of(n)
        value = good[0]
        self.values[n] = value
        key = (kind,) + value
        if key in self.seen:
            self.identified[n] = self.seen[key]
        else:
            self.seen[key] = n
        if n not in self.shared:
            self.named_at.setdefault(key, n)
        self.alternatives[n] = good[1:]
        self.order.append(n)
        self.steps[n] = (an, cons)
        saved: dict[str, tuple[int, int]] = {}
        self.log.append((n, saved))
        dirty = []
        for ci in self.cons_of[n]:
            self.remaining[ci] -= 1
            if self.remaining[ci] == 1:
                dirty.extend(a for a in self.cons[ci].args if a not in self.values)
        for m in dict.fromkeys(dirty):
            saved.setdefault(m, self.info[m])
            act = self.active(m)
            an_m, _ = analysis_of(self.config, m, act, self.values, self.field)
            if not an_m.consistent:
                return (
                    f"{m}: its constraints {'; '.join(map(str, act))} are inconsistent "
                    f"once {n} is built"
                )
            self.info[m] = (an_m.dof, len(act))
            self._push(m)
        return None

    def has_next_value(self) -> bool:
        return bool(self.order) and bool(self.alternatives[self.order[-1]])

    def undo(self) -> None:
        n, saved = self.log.pop()
        self.order.pop()
        key = (self.config.kind_of(n),) + self.values.pop(n)
        if self.identified.pop(n, None) is None:
            del self.seen[key]
        if self.named_at.get(key) == n:
            del self.named_at[key]
        del self.steps[n]
        for ci in self.cons_of[n]:
            self.remaining[ci] += 1
        for m, old in saved.items():
            self.info[m] = old
            self._push(m)
        self._push(n)


def plan(
    config: Configuration,
    *,
    seed: int = 0,
    p: int | None = DEFAULT_PRIME,
    prefer: Sequence[str] = (),
    order: Sequence[str] | None = None,
    max_backtracks: int = 1000,
    identify: bool | None = None,
) -> Plan:
    """A constructive order of ``config`` with degrees of freedom and a random realization.

    Computations are exact over GF(p) (default) or over QQ (``p=None``).  ``prefer`` lists
    objects to try first whenever they are unbuilt (a hint the planner backs out of when it
    leads to a degenerate component); ``order`` imposes the whole order instead of searching.
    When a point has no coordinates in GF(p) (a square root that does not exist mod p, as
    sqrt(3) for an equilateral triangle mod some primes), the search is redone mod
    :data:`~bracketalg.geometry.dof.SPLIT_PRIME`; ``Plan.p`` says which prime was used.
    ``identify`` False: every object is distinct from the others of its kind; True: an
    auxiliary object (:func:`~bracketalg.geometry.realize.may_coincide`) that every
    candidate value puts on an earlier object is that object (``Plan.identified``); None
    (default): distinct objects if possible, else identified ones.
    Raises :class:`InfeasibleError` (:class:`DegenerateOrderError` for degenerate branches)
    when no order with a non-degenerate realization is found.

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
        The whole order, imposed.
    max_backtracks : int
        The search's budget.
    identify : bool or None
        Whether auxiliary objects may be identified with earlier ones (see above).

    Returns
    -------
    Plan
        The order, per-object degrees of freedom, parents and constraints, the realization.

    Raises
    ------
    DegenerateOrderError
        No non-degenerate order was found (:func:`explain_no_order` names the cause).
    InputError
        An imposed order that does not list every object once.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> pl = plan(parse_geo("dimension 2\\npoint A B M\\nmidpoint M A B"))
    >>> pl.order, pl.free_parameters
    (('A', 'B', 'M'), 4)
    """
    try:
        return _plan_identifying(config, seed, p, prefer, order, max_backtracks, identify)
    except DegenerateOrderError as exc:
        if p is None or p == SPLIT_PRIME or not exc.no_point:
            raise
        return _plan_identifying(config, seed, SPLIT_PRIME, prefer, order, max_backtracks, identify)


def _plan_identifying(config, seed, p, prefer, order, max_backtracks, identify) -> Plan:
    if identify is not None:
        return _plan(config, seed, p, prefer, order, max_backtracks, identify)
    try:
        return _plan(config, seed, p, prefer, order, max_backtracks, False)
    except DegenerateOrderError as strict:
        if not strict.coincided or not may_coincide(config.normalized):
            raise  # identifying objects would change nothing
        try:
            return _plan(config, seed, p, prefer, order, max_backtracks, True)
        except InfeasibleError:
            raise strict from None


def _plan(config, seed, p, prefer, order, max_backtracks, identify) -> Plan:
    norm = config.normalized
    search = _Search(norm, Field(p), random.Random(seed), prefer, identify)
    backtracks = 0
    if order is not None:
        missing = set(search.names) - set(order) - {o.name for o in norm.objects if o.auxiliary}
        if missing or len(set(order)) != len(order) or not set(order) <= set(search.names):
            unknown = sorted(set(order) - set(search.names))
            raise InputError(
                f"the order must list every object once (missing: {sorted(missing)}, "
                f"unknown: {unknown})"
            )
        forced = list(order) + [o.name for o in norm.objects if o.auxiliary and o.name not in order]
        first_failure = None
        while len(search.order) < len(forced):
            why = search.build(forced[len(search.order)])
            while why is not None:  # back to the last object with another root to try
                first_failure = first_failure or why
                backtracks += 1
                while search.order and not search.has_next_value():
                    search.undo()
                if not search.order or backtracks > max_backtracks:
                    raise DegenerateOrderError(
                        f"the given order is degenerate: {first_failure}", search.coincided,
                        first_failure in search.no_point,
                    )
                why = search.next_value()
        return _finish(norm, search, backtracks, seed, p)
    try:
        return _search_order(norm, search, seed, p, max_backtracks, widen=False)
    except _Exhausted as tied:
        if tied.spent:
            raise tied.error from None
        # every order of the paper's search failed: it tries the alternatives of one (dof,
        # dimension) only, so that an object of least dof is always built first; but such an
        # object may need to wait for one of more dof (the circumcentre's O, free on the
        # first perpendicular bisector, must wait for C).  Widen the alternatives to every
        # unbuilt object, least dof first, within the same budget.
        search = _Search(norm, Field(p), random.Random(seed), prefer, identify)
        try:
            return _search_order(norm, search, seed, p, max_backtracks, widen=True,
                                 failures=tied.failures, backtracks=tied.backtracks)
        except _Exhausted as wide:
            raise wide.error from None


class _Exhausted(Exception):
    """The order search tried every alternative (or spent its budget): ``error`` is the
    :class:`DegenerateOrderError` to raise, with the failures met, the backtracks and
    whether the budget was spent."""

    def __init__(self, error: DegenerateOrderError, failures: dict[str, None],
                 backtracks: int, spent: bool):
        super().__init__(str(error))
        self.error, self.failures = error, failures
        self.backtracks, self.spent = backtracks, spent


def _search_order(norm: Configuration, search: _Search, seed: int, p, max_backtracks: int,
                  widen: bool, failures: dict[str, None] | None = None,
                  backtracks: int = 0) -> Plan:
    """The backtracking search of :func:`plan` (no imposed order).  Each step builds the
    preferred object, else the best one (least dof, then dimension, ...); on a failure the
    last step with an untried alternative tries it: the other root of its object, then an
    object of the step's (dof, dimension) group -- or, with ``widen``, any unbuilt object.
    Raises :class:`_Exhausted` when no alternative is left or the budget is spent
    (``max_backtracks`` in all, counted from ``backtracks``, those of an earlier search)."""
    frames: list[tuple[set[str], Any]] = []  # (tried, group) per step
    failures = {} if failures is None else dict(failures)  # distinct reasons, in order met
    while len(search.order) < len(search.names):
        first = next((n for n in search.prefer if n not in search.values), None)
        best = search.select(set(), None)
        if first is None:
            first = best
        frames.append(({first}, None if widen else search.group_of(best)))
        why = search.build(first)
        while why is not None:
            backtracks += 1
            failures[why] = None
            if backtracks > max_backtracks:
                raise _Exhausted(DegenerateOrderError(
                    f"no non-degenerate constructive order found after "
                    f"{max_backtracks} backtracks; {_summary(failures)}",
                    search.coincided,
                    _no_point_shown(failures, search.no_point),
                ), failures, backtracks, spent=True)
            while frames:
                tried, group = frames[-1]
                while len(search.order) > len(frames):
                    search.undo()
                if len(search.order) == len(frames) and search.has_next_value():
                    why = search.next_value()  # the same object at its other root
                    break
                while len(search.order) >= len(frames):
                    search.undo()
                alt = search.select(tried, group)
                if alt is not None:
                    tried.add(alt)
                    why = search.build(alt)
                    break
                frames.pop()
            else:
                raise _Exhausted(DegenerateOrderError(
                    f"no non-degenerate realization: {_summary(failures)}", search.coincided,
                    _no_point_shown(failures, search.no_point),
                ), failures, backtracks, spent=False)
    return _finish(norm, search, backtracks, seed, p)


class NoOrderError(InfeasibleError):
    """No constructive order, with its cause (:class:`NoOrderCause`): the message is the
    cause's :meth:`~NoOrderCause.summary` (three lines); ``trace`` lists every failure the
    searches met."""

    def __init__(self, cause: NoOrderCause, trace: str = ""):
        super().__init__(f"no constructive order: {cause.summary()}")
        self.cause = cause
        self.trace = trace


@dataclass(frozen=True)
class NoOrderCause:
    """Why a configuration has no constructive order (:func:`explain_no_order`).

    ``objects``: the smallest set of objects that cannot be built one at a time once
    ``built`` are placed -- mutually dependent when there are several, or one object whose
    constraints clash; ``constraints``: theirs; ``reason``: the first failure met on them;
    ``order``: a complete order found one object at a time when there is one (then the
    search, not the configuration, failed)."""

    objects: tuple[str, ...]
    constraints: tuple[Constraint, ...]
    built: tuple[str, ...]
    reason: str
    order: tuple[str, ...] = ()
    kind: str = "inconsistent"  # of the failure: "inconsistent", "coincides" or "no point"

    def summary(self) -> str:
        """At most three lines: the objects, the first failure, what to try."""
        if self.order:
            return ("the planner's search gave up, but the objects can be built one at a time "
                    f"in the order {' '.join(self.order)}\n  try: impose that order")
        many = len(self.objects) > 1
        head = (f"{', '.join(self.objects)} cannot be built one at a time"
                + (" (each needs another of them first)" if many else ""))
        if self.kind == "coincides":
            hint = "drop one of its constraints, or use the earlier object instead"
        elif self.kind == "no point":
            hint = "a square root does not exist in the field at the instances tried: retry "\
                   "with another seed"
        elif many:
            hint = ("build one of them from objects that come before it (an intersection, a "
                    "midpoint, ...) or drop a constraint between them")
        else:
            hint = "check these constraints: they contradict each other, or one is implied"
        return f"{head}\n  {self.reason}\n  try: {hint}"


def explain_no_order(config: Configuration, *, seed: int = 0, p: int | None = DEFAULT_PRIME,
                     sequence: Sequence[str] = ()) -> NoOrderCause:
    """The cause of a failed :func:`plan`: objects are built greedily, one at a time, the
    author's order first (:func:`construction_order` of ``sequence``, by default the points
    in declaration order), as long as one of the unbuilt ones can be; the rest are grouped by
    shared constraints and the smallest group is the cause.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint P\\nline l m\\non P l\\non P m\\n"
    ...                 "parallel l m")
    >>> cause = explain_no_order(cfg)
    >>> cause.objects, cause.built
    (('m',), ('P', 'l'))
    >>> print(cause.summary())
    m cannot be built one at a time
      m (on P m; parallel l m) coincides with l (degenerate component)
      try: drop one of its constraints, or use the earlier object instead
    """
    norm = config.normalized
    search = _Search(norm, Field(p), random.Random(seed), ())
    points = [o.name for o in config.objects if o.kind == "point"]
    rank = {n: i for i, n in enumerate(construction_order(config, sequence or points))}
    failures: dict[str, tuple[str, str]] = {}  # object -> (first failure, its kind)
    progress = True
    while progress and len(search.order) < len(search.names):
        progress = False
        unbuilt = (n for n in search.names if n not in search.values)
        for n in sorted(unbuilt, key=lambda n: (rank.get(n, len(rank)), search._key(n))):
            k, search.coincided = len(search.order), False
            why = search.build(n)
            if why is None:
                progress = True
                failures.pop(n, None)
                break
            while len(search.order) > k:
                search.undo()
            kind = ("no point" if why in search.no_point else
                    "coincides" if search.coincided else "inconsistent")
            failures.setdefault(n, (why, kind))
    stuck = [n for n in search.names if n not in search.values]
    if not stuck:
        return NoOrderCause((), (), tuple(search.order), "", tuple(search.order))
    g = nx.Graph()
    g.add_nodes_from(stuck)
    mine: dict[str, list[Constraint]] = {n: [] for n in stuck}
    for c in norm.constraints:
        inside = [a for a in dict.fromkeys(c.args) if a in mine]
        for a in inside:
            mine[a].append(c)
        g.add_edges_from(zip(inside, inside[1:], strict=False))
    group = min(nx.connected_components(g), key=lambda s: (len(s), min(map(search.index.get, s))))
    objects = tuple(n for n in stuck if n in group)
    cons = tuple(dict.fromkeys(c for n in objects for c in mine[n]))
    why, kind = failures[objects[0]]
    return NoOrderCause(objects, cons, tuple(search.order), why, kind=kind)


def _no_point_shown(failures: dict[str, None], no_point: set[str], most: int = 6) -> bool:
    """Whether one of the failures that :func:`_summary` reports is a point without
    coordinates in the field (then another prime is tried: the first failures are the ones
    that the search met at the top of its tree)."""
    return any(r in no_point for r in list(failures)[:most])


def _summary(failures: dict[str, None], most: int = 6) -> str:
    reasons = list(failures)
    more = f" (and {len(reasons) - most} more)" if len(reasons) > most else ""
    return "every order met a failure: " + "; ".join(reasons[:most]) + more


def _finish(norm: Configuration, search: _Search, backtracks: int, seed: int, p) -> Plan:
    objects = {}
    for n in search.order:
        an, cons = search.steps[n]
        kind = norm.kind_of(n)
        names = coordinate_names(n, kind, norm.dimension)
        parents = tuple(dict.fromkeys(a for c in cons for a in c.args if a != n))
        objects[n] = ObjectPlan(
            n,
            kind,
            an.dof,
            parents,
            tuple(cons[i] for i in an.used),
            tuple(cons[i] for i in an.redundant),
            tuple(names[f] for f in an.free[: an.dof]),
            an,
        )
    return Plan(
        norm,
        tuple(search.order),
        objects,
        backtracks,
        dict(search.values),
        seed,
        p,
        tuple(search.identified.items()),
    )


def _num(x):
    """A JSON number for a field element: an int mod p, an int or "p/q" string over QQ."""
    if is_extension_value(x):  # in GF(p^k) or QQ(alpha): a polynomial in its root z
        return render(x)
    if hasattr(x, "q"):
        return int(x.p) if x.q == 1 else f"{x.p}/{x.q}"
    return int(x)


def describe_object(kind: str, v: Sequence, dimension: int) -> Any:
    """Geometric description of coordinates: point -> list; line -> ``{point, direction}``;
    plane -> ``{normal, offset}`` (normal . x = offset); circle/sphere -> ``{center, radius2}``."""
    if kind == "point":
        return [_num(x) for x in v]
    if kind == "line":
        if dimension == 3:
            return {"point": [_num(v[0]), _num(v[1]), 0], "direction": [_num(v[2]), _num(v[3]), 1]}
        a, b = v
        pt = [0, (b * 0 - 1) / b] if b != 0 else [(a * 0 - 1) / a, 0]
        return {"point": [_num(x) for x in pt], "direction": [_num(b), _num(-a)]}
    if kind == "plane":
        return {"normal": [_num(x) for x in v], "offset": -1}
    centre = [-x / 2 for x in v[:dimension]]
    r2 = sum((c * c for c in centre), v[0] * 0) - v[dimension]
    return {"center": [_num(x) for x in centre], "radius2": _num(r2)}


def construction_order(config: Configuration, sequence: Sequence[str]) -> list[str]:
    """A full order for :func:`bracketalg.geometry.planner.plan` following the problem's
    construction ``sequence``: each auxiliary line/circle of the normalized configuration is
    inserted once enough of its points (two, three for a circle, one for a line parallel or
    perpendicular to another) and the lines it refers to are placed."""
    norm = config.normalized
    on: dict[str, list[str]] = {}
    partners: dict[str, set[str]] = {}
    for c in norm.constraints:
        if c.kind == "on":
            on.setdefault(c.args[1], []).append(c.args[0])
        elif c.kind in ("parallel", "perpendicular") and len(c.args) == 2:
            partners.setdefault(c.args[0], set()).add(c.args[1])
            partners.setdefault(c.args[1], set()).add(c.args[0])
    order = list(sequence)
    pending = [o.name for o in norm.objects if o.kind != "point"]
    while pending:  # place the object with the earliest spot first (lines before their users)
        pos = {n: i for i, n in enumerate(order)}
        best: tuple[int, str] | None = None
        for name in pending:
            pts = sorted(pos[q] for q in on.get(name, []) if q in pos)
            need = 3 if norm.kind_of(name) == "circle" else 2
            spots = [pts[need - 1] + 1] if len(pts) >= need else []
            placed = [pos[r] for r in partners.get(name, ()) if r in pos]
            if pts and placed:  # through a point, parallel/perpendicular to a placed line
                spots.append(max(pts[0], min(placed)) + 1)
            if spots and (best is None or min(spots) < best[0]):
                best = (min(spots), name)
        if best is None:  # nothing placeable is left: append the rest
            order.extend(pending)
            break
        order.insert(best[0], best[1])
        pending.remove(best[1])
    return order
