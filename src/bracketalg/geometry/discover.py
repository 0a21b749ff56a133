"""Theorem discovery in the homogeneous components of the bracket algebra.

Section 4.2 (Algorithm 3) of Bondyfalat–Mourrain–Papadopoulo: the theorems of a configuration
are homogeneous bracket relations of small degree.  For every *support* (multiset of letters:
points, ``H``, ``Q``, or in the plane ``I``, ``J``) the monomials with that support form a
*homogeneous component*; a relation Σ u_k m_k = 0 that holds on the configuration is a
linear condition on ``u``.  Here the reduction by the reductor set is replaced by its
equivalent on instances: the monomials are evaluated on random instances of the
configuration (GF(p), p = 1 mod 4, so that ``I``, ``J`` exist) and the kernel is taken.

Three subspaces of the coefficient space of a component (all monomials ``M`` of the support)
are separated:

* the identities of the bracket ring (Grassmann–Plücker, and Cramer-type identities between
  brackets and ``H``): the kernel of the evaluation at *generic* points.  A basis of the
  component free of them is chosen among the standard monomials -- bracket parts that are
  standard tableaux (straightening law, :mod:`bracketalg.algebra.tableaux`) times ``H``/``Q``
  factors -- as the pivot columns of the generic evaluation matrix (for pure bracket
  components these are all the standard tableaux, by the straightening law);
* the multiples of lower-degree relations (including the degree-1 consequences of the
  hypotheses): products of every relation found at a sub-support with the monomials of the
  complementary support;
* the new relations: the kernel modulo the two others.  Each is reported as a sparse integer
  form (single monomials, binomials from proportional columns, table properties, LLL-reduced
  kernel vectors; sparsest first), with the other sparse forms congruent to it (modulo the
  two subspaces above) as ``equivalent``.  A relation no table property reads is
  Cayley-factored (:func:`bracketalg.geometry.cayley.discovered.read_unmatched`).

Certificates: a reported relation is non-zero at a generic integer point (so it is not an
identity: deterministic) and independent, mod p, of the multiples of lower relations (which
implies independence over QQ).  That it holds on the configuration is checked by the
prover of :mod:`bracketalg.geometry.prove`: fresh instances, then (for configurations small
enough) symbolic reduction by the sparse reductor set (exact, under the rules'
non-degeneracy conditions).
:func:`discover_instances` (no configuration, hence no reductor) checks at given rational
instances instead (probabilistic).  The kernel being complete holds with probability
>= 1 - n d / p.
"""

from __future__ import annotations

import hashlib
import math
import pickle
import random
import time
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from itertools import combinations, combinations_with_replacement
from typing import Any

import flint

from bracketalg.algebra.linalg import (
    PRIME_1_MOD_4,
    IncrementalEchelon,
    nullspace_exact,
    rational_reconstruction,
    saturated_kernel_basis,
)
from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.geometry.blocks import plan_with_blocks
from bracketalg.geometry.brackets import (
    Bracket,
    BracketExpression,
    Factor,
    HForm,
    Monomial,
    QForm,
    canonical_factors,
    evaluate_factor,
    point_names_ok,
    reserved_aliases,
    sqrt_minus_one,
)
from bracketalg.geometry.cayley.discovered import CayleyScope, read_unmatched
from bracketalg.geometry.checker import Prover
from bracketalg.geometry.config import Goal
from bracketalg.geometry.discovery import (
    Component,
    ComponentResult,
    Discovery,
    Reading,
    Relation,
    Support,
    components_from_json,
)
from bracketalg.geometry.interpret import (
    PRIORITY,
    Facts,
    Property,
    candidate_properties,
    ratio_reading,
    read,
)
from bracketalg.geometry.realize import sample_instances
from bracketalg.geometry.triangular import BlockProver
from bracketalg.parallel import map_unordered

__all__ = [
    "GROUPS",
    "VERIFICATIONS",
    "EXACT_OBJECT_LIMIT",
    "EXACT_MAX_TERMS",
    "MAX_EQUIVALENT",
    "Support",
    "extra_letters",
    "Component",
    "all_factors",
    "enumerate_components",
    "Reading",
    "Relation",
    "ComponentResult",
    "Discovery",
    "Context",
    "Job",
    "Verifier",
    "analyze_component",
    "HypothesisTable",
    "facts_of",
    "plan_components",
    "components_from_json",
    "instances_needed",
    "generic_points",
    "run_components",
    "discover_instances",
    "discover",
]


GROUPS = ("projective", "affine", "euclidean")
VERIFICATIONS = ("auto", "exact", "probabilistic", "none")
#: ``verification="auto"`` reduces symbolically up to this many objects (plan order, auxiliary
#: lines included).  Measured: the 36 objects of the arcades' Example 6 reduce a
#: perpendicularity in 1.4 s; on the 48 of the whole scene one coplanarity exceeds 20000 terms
#: or exhausts memory inside a resultant.
EXACT_OBJECT_LIMIT = 40
#: Exact reductions give up (and stay probabilistic) beyond this many terms.
EXACT_MAX_TERMS = 50_000
#: At most this many equivalent forms are listed with a relation.
MAX_EQUIVALENT = 8


def extra_letters(group: str, dimension: int) -> tuple[str, ...]:
    """The letters besides points: none (projective), ``H`` (affine), and for the Euclidean
    group ``I``, ``J`` in the plane (they stand for ``Q``, and ``|P I J|`` for ``H(P)``) or
    ``H``, ``Q`` in space."""
    if group not in GROUPS:
        raise InputError(f"unknown group {group!r}: expected one of {', '.join(GROUPS)}")
    if group == "projective":
        return ()
    if group == "affine":
        return ("H",)
    return ("I", "J") if dimension == 2 else ("H", "Q")


# -- components ---------------------------------------------------------------------------

def all_factors(points: Sequence[str], dimension: int, letters: Sequence[str]) -> list[Factor]:
    """Every bracket, ``H(P)`` and ``Q(P, R)`` over the points and letters, in canonical order."""
    bracket_letters = list(points) + [x for x in ("I", "J") if x in letters]
    out: list[Factor] = [Bracket(c) for c in combinations(bracket_letters, dimension + 1)]
    if "H" in letters:
        out += [HForm(x) for x in points]
    if "Q" in letters:
        out += [QForm(a, b) for a, b in combinations_with_replacement(points, 2)]
    return out


def _is_standard(factors: Sequence[Factor], rank: Mapping[str, int]) -> bool:
    """The bracket rows (sorted, in lexicographic order) have non-decreasing columns."""
    rows = [[rank[x] for x in f.letters] for f in factors if isinstance(f, Bracket)]
    return all(a <= b for r, s in zip(rows, rows[1:], strict=False)
               for a, b in zip(r, s, strict=True))


def enumerate_components(points: Sequence[str], dimension: int, degree: int,
                         letters: Sequence[str] = (), max_monomials: int = 500_000
                         ) -> list[Component]:
    """The homogeneous components of monomials with exactly ``degree`` factors.

    A factor is a bracket of ``dimension + 1`` distinct letters (points, and ``I``, ``J``
    when in ``letters``), ``H(P)`` or ``Q(P, R)``.  Components are sorted by support.
    """
    factors = all_factors(points, dimension, letters)
    count = math.comb(len(factors) + degree - 1, degree)
    if count > max_monomials:
        raise TooExpensiveError(
            f"{count} monomials of degree {degree} over {len(factors)} factors: restrict the "
            f"points (--points) or raise the limit (--max-monomials {count})")
    rank = {x: k for k, x in enumerate(list(points) + ["I", "J"])}
    letters_of = [tuple(f.support) for f in factors]
    key_of = {x: _support_key(x, rank) for ls in letters_of for x in ls}
    groups: dict[Support, list[tuple[Factor, ...]]] = {}
    for idx in combinations_with_replacement(range(len(factors)), degree):
        count = Counter(x for i in idx for x in letters_of[i])
        key = tuple(sorted(count.items(), key=lambda xm: key_of[xm[0]]))
        groups.setdefault(key, []).append(tuple(factors[i] for i in idx))
    out = []
    for key in sorted(groups, key=lambda s: [(key_of[x], m) for x, m in s]):
        monos = groups[key]
        standard = [_is_standard(m, rank) for m in monos]
        std = [m for m, ok in zip(monos, standard, strict=True) if ok]
        rest = [m for m, ok in zip(monos, standard, strict=True) if not ok]
        out.append(Component(key, degree, tuple(Monomial(m) for m in std + rest), len(std)))
    return out


def _support_key(letter: str, rank: Mapping[str, int]) -> tuple[int, int]:
    return ({"H": 1, "Q": 2}.get(letter, 0), rank.get(letter, -1))


def _sub_multiset(small: Support, big: Mapping[str, int]) -> dict[str, int] | None:
    rest = dict(big)
    for x, m in small:
        if rest.get(x, 0) < m:
            return None
        rest[x] -= m
    return {x: m for x, m in rest.items() if m}


def _renamed(config, alias: Mapping[str, str]):
    """The configuration with its objects renamed by ``alias`` (goals dropped)."""
    def ren(x: str) -> str:
        return alias.get(x, x)

    return type(config)(config.dimension,
                        tuple(replace(o, name=ren(o.name)) for o in config.objects),
                        tuple(replace(c, args=tuple(map(ren, c.args)))
                              for c in config.constraints), (), config.source)


# -- the per-component computation ---------------------------------------------------------

@dataclass(frozen=True)
class Context:
    """Everything a worker needs besides the component (plain, picklable data)."""

    dimension: int
    order: tuple[str, ...]  # point order (the tableau order; I, J after)
    p: int
    instances: tuple[dict, ...]  # configuration instances, coordinates ints mod p
    generic: tuple[dict, ...]  # generic points, ints mod p
    exact: tuple[dict, ...] = ()  # rational instances for verification (empty: none)
    facts: Facts = field(default_factory=Facts)
    is_hypothesis: Callable[[Property], bool] | None = None
    #: the configuration's checker (None: no configuration), in the jobs: it verifies each
    #: relation when ``verify``, and decides the Cayley readings' vanishing factors
    verifier: Verifier | None = None
    verify: bool = False
    #: the relations the jobs Cayley-factor (:func:`read_unmatched`; None: none, the caller's)
    cayley: CayleyScope | None = None

    @property
    def i_unit(self) -> int:
        return sqrt_minus_one(self.p)


@dataclass(frozen=True)
class Job:
    component: Component
    multiples: tuple[BracketExpression, ...]  # lower relations times complementary monomials


_PROVERS: dict[str, Any] = {}  # Verifier.digest -> prover, in each process


class Verifier:
    """The check of a relation on a configuration (:class:`~bracketalg.geometry.prove.
    Prover`, or a :class:`~bracketalg.geometry.triangular.BlockProver` for a plan with
    coupled blocks), run where the relation's component is analysed: in the workers, so
    that verification is parallel too.

    It travels as its inputs (the configuration, the seed, the prime, the mode): the plan
    and the prover are built where it is first used, once per process (a plan's values are
    ``nmod``s, which do not pickle; kept by the digest of the inputs, so that the maps of
    successive degrees, each with its own copy of the context on Dask, share one), and the
    plan must have the ``order`` of the caller's.
    A check depends only on the relation (each draws from its own seeded generator, on the
    prover's first instances), so the verdicts are those of a serial run.

    Parameters
    ----------
    config : Configuration
        The configuration (with the internal aliases of reserved point names).
    seed, p : int
        Of the plan and the prover.
    exact : bool
        Symbolic reduction (up to :data:`EXACT_MAX_TERMS` terms) after the instances.
    trials : int
        Instances checked per relation.
    plan : Plan
        The caller's plan (its ``order`` is the one every process's must have); used in
        this process, not shipped.

    Examples
    --------
    >>> from bracketalg.geometry.blocks import plan_with_blocks
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B M\\nmidpoint M A B")
    >>> v = Verifier(cfg, 0, PRIME_1_MOD_4, False, 2,
    ...              plan_with_blocks(cfg, seed=0, p=PRIME_1_MOD_4))
    >>> copy = pickle.loads(pickle.dumps(v))  # plans again where it is used
    >>> v.holds("equal_distance M A M B"), copy.holds("equal_distance M A M B")
    (True, True)
    >>> copy.holds("equal_distance A M A B")
    False
    """

    def __init__(self, config, seed: int, p: int, exact: bool, trials: int, plan: Any):
        self.config, self.seed, self.p = config, seed, p
        self.exact, self.trials, self.order = exact, trials, tuple(plan.order)
        self.digest = hashlib.sha256(pickle.dumps(
            (config, seed, p, exact, trials, self.order))).hexdigest()
        self._plan: Any = plan
        self._prover: Any = None

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in ("_plan", "_prover")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state, _plan=None, _prover=None)

    def prover(self) -> Any:
        """This process's prover (built on the first call: in the caller's process from its
        plan, elsewhere from a plan made again)."""
        if self._prover is None:
            self._prover = _PROVERS.get(self.digest)
        if self._prover is None:
            plan = self._plan
            if plan is None:
                plan = plan_with_blocks(self.config, seed=self.seed, p=self.p)
            if tuple(plan.order) != self.order:  # a planner that is not deterministic
                raise RuntimeError(f"the plan of this process has another order: "
                                   f"{' '.join(plan.order)}")
            self._prover = (BlockProver(self.config, plan, seed=self.seed, p=self.p)
                            if plan.blocks else
                            Prover(self.config, plan=plan, seed=self.seed, p=self.p))
            while len(_PROVERS) >= 2:  # a process serves one request at a time
                _PROVERS.pop(next(iter(_PROVERS)))
            _PROVERS[self.digest] = self._prover
        return self._prover

    def holds(self, goal: Any) -> bool:
        """Whether ``goal`` (a goal, its text, or a bracket expression) holds on ``trials``
        instances."""
        if isinstance(goal, BracketExpression):
            goal = Goal("bracket", (), str(goal))
        return self.prover().check(goal, trials=self.trials, exact=False).holds

    def __call__(self, expr: BracketExpression) -> tuple[bool, str]:
        """``(holds, method)`` for a relation: ``method`` is ``"exact"`` when the symbolic
        reduction decided, else ``"probabilistic"``."""
        res = self.prover().check(Goal("bracket", (), str(expr)), trials=self.trials,
                                  exact="auto" if self.exact else False,
                                  max_terms=EXACT_MAX_TERMS)
        return res.holds, "exact" if "exact" in res.method else "probabilistic"


def _evaluate_rows(monomials: Sequence[Monomial], instances: Sequence[Mapping], ctx: Context
                   ) -> list[list[int]]:
    p, dim, i_unit = ctx.p, ctx.dimension, ctx.i_unit
    factors = {f for m in monomials for f in m.factors}
    rows = []
    for inst in instances:
        vals = {f: int(evaluate_factor(f, inst, dim, i_unit)) % p for f in factors}
        row = []
        for m in monomials:
            v = 1
            for f in m.factors:
                v = v * vals[f] % p
            row.append(v)
        rows.append(row)
    return rows


def _matrix(rows: Sequence[Sequence[int]], ncols: int, p: int) -> flint.nmod_mat:
    return flint.nmod_mat(len(rows), ncols, [x for r in rows for x in r], p)


def _small_ratio(a: int, b: int, p: int, limit: int = 1000) -> tuple[int, int] | None:
    """(u, v) small with u * a + v * b = 0 mod p, or None."""
    rr = rational_reconstruction(-b * pow(a, -1, p) % p, p, math.isqrt(p // 2))  # u / v = -b / a
    if rr is None or abs(rr[0]) > limit or rr[1] > limit:
        return None
    return rr


class _Space:
    """Vectors of F_p^r modulo a subspace (an incremental echelon basis)."""

    def __init__(self, r: int, p: int, base: IncrementalEchelon | None = None):
        self.ech = IncrementalEchelon(ncols=r, p=p, rows=dict(base.rows) if base else {})

    def contains(self, x: Sequence[int]) -> bool:
        return not any(self.ech.reduce(x))

    def add(self, x: Sequence[int]) -> bool:
        return self.ech.add(x)

    def copy(self) -> _Space:
        return _Space(self.ech.ncols, self.ech.p, self.ech)


def analyze_component(job: Job, ctx: Context) -> ComponentResult:
    """Basis, relation space, lower multiples and sparse new relations of one component."""
    start = time.perf_counter()
    comp = job.component
    p = ctx.p
    monos = comp.monomials
    n = len(monos)
    index = {m.factors: k for k, m in enumerate(monos)}
    rank_order = {x: k for k, x in enumerate(list(ctx.order) + ["I", "J"])}
    need = comp.candidates + 3
    if len(ctx.generic) < need or len(ctx.instances) < need:
        raise ValueError(f"component {dict(comp.support)} needs {need} instances")
    # 1. ring identities: the generic evaluation; its RREF maps M to basis coordinates
    gen = _matrix(_evaluate_rows(monos, ctx.generic[:need], ctx), n, p)
    rref, r = gen.rref()
    rows_r = [[int(x) for x in row] for row in rref.tolist()[:r]]
    pivots = [next(j for j, x in enumerate(row) if x) for row in rows_r]
    if comp.pure_brackets and pivots != list(range(comp.candidates)):
        raise RuntimeError(f"standard monomials of {dict(comp.support)} are not a basis "
                           "(straightening law violated: evaluation bug)")
    basis = tuple(monos[j] for j in pivots)

    def coords(vec: Mapping[int, int]) -> list[int]:
        return [sum(row[j] * c for j, c in vec.items()) % p for row in rows_r]

    def to_vec(expr: BracketExpression) -> dict[int, int]:
        out: dict[int, int] = {}
        for c, m in expr.terms:
            sign, fs = canonical_factors(m.factors, rank_order)
            if sign:
                out[index[fs]] = out.get(index[fs], 0) + sign * c
        return {j: c for j, c in out.items() if c}

    # 2. relations on the configuration (in basis coordinates)
    conf_rows = _evaluate_rows(monos, ctx.instances[:need], ctx)
    e_basis = _matrix([[row[j] for j in pivots] for row in conf_rows], r, p)
    kernel, k = e_basis.nullspace()
    if k == 0:
        return ComponentResult(comp.support, comp.degree, basis, 0, 0, (),
                               time.perf_counter() - start)
    kcols = kernel.tolist()
    kernel_vectors = [[int(kcols[i][j]) for i in range(r)] for j in range(k)]

    def vanishes(x: Sequence[int]) -> bool:
        return all(sum(int(row[j]) * c for j, c in zip(pivots, x, strict=True)) % p == 0
                   for row in conf_rows)

    # 3. multiples of lower-degree relations
    lower = _Space(r, p)
    for expr in job.multiples:
        x = coords(to_vec(expr))
        if not vanishes(x):
            raise RuntimeError(f"a lower relation's multiple {expr} does not vanish")
        lower.add(x)
    l_dim = lower.ech.rank
    new = k - l_dim
    if new == 0:
        return ComponentResult(comp.support, comp.degree, basis, k, l_dim, (),
                               time.perf_counter() - start)

    # 4. sparse candidates: vanishing monomials, binomials, table properties, LLL vectors
    props = candidate_properties(dict(comp.support), ctx.dimension, ctx.order)
    prop_vecs = [(pr, to_vec(pr.expression)) for pr in props]
    prop_coords = {pr.expression: coords(v) for pr, v in prop_vecs}
    cands: list[tuple[dict[int, int], Property | None]] = []
    columns: dict[tuple[int, ...], list[int]] = {}
    for j in range(n):
        col = [row[j] for row in conf_rows]
        lead = next((x for x in col if x), None)
        if lead is None:
            cands.append(({j: 1}, None))
            continue
        inv = pow(lead, -1, p)
        columns.setdefault(tuple(x * inv % p for x in col), []).append(j)
    for group in columns.values():
        row0 = next(i for i, row in enumerate(conf_rows) if row[group[0]])
        for a, b in combinations(group, 2):
            ratio = _small_ratio(conf_rows[row0][a], conf_rows[row0][b], p)
            if ratio is not None:
                cands.append(({a: ratio[0], b: ratio[1]}, None))
    cands += [(v, pr) for pr, v in prop_vecs]
    cands += [({pivots[i]: c for i, c in enumerate(vec) if c}, None)
              for vec in _short_integer_basis(kernel_vectors, p)]

    def reading(x: Sequence[int]) -> Property | None:
        """The table property proportional to x modulo ring identities only."""
        found = read(props, lambda e: _proportional(x, prop_coords[e], p), ctx.facts)
        return found[0] if found else None

    scored = []
    seen: set[tuple] = set()
    for vec, prop in cands:
        ident = tuple(sorted(_expression(vec, range(n)).terms))
        if ident in seen:
            continue
        seen.add(ident)
        x = coords(vec)
        if not any(x) or (prop is not None and not vanishes(x)):
            continue  # a ring identity (e.g. a binomial Grassmann–Plücker relation) or false
        rd = reading(x) or ratio_reading(_expression(vec, monos))
        key = (len(vec), rd is None, PRIORITY.index(rd.name) if rd else 0,
               max(abs(c) for c in vec.values()), sorted(vec.items()))
        scored.append((key, vec, x, rd))
    scored.sort(key=lambda t: t[0])

    space = lower.copy()
    chosen: list[tuple[dict[int, int], list[int], Property | None, _Space]] = []
    others = []
    for _, vec, x, rd in scored:
        if lower.contains(x):
            continue
        if len(chosen) < new and space.add(x):
            with_s = lower.copy()
            with_s.add(x)
            chosen.append((vec, x, rd, with_s))
        else:
            others.append((vec, x, rd))
    relations: list[Relation] = []
    for vec, _x, rd, with_s in chosen:
        expr = _expression(vec, monos)
        eq: dict[str, tuple[Reading, Property | None]] = {}
        for vec2, x2, rd2 in others:
            if not with_s.contains(x2) or (rd2 is not None and str(rd2) == str(rd)):
                continue
            form = _expression(vec2, monos)
            eq.setdefault(str(rd2) if rd2 is not None else str(form),
                          (Reading(form, str(rd2) if rd2 is not None else None), rd2))
        equivalent = sorted(eq.values(), key=lambda t: (t[1] is None, len(t[0].relation.terms)))
        props_here = [q for q in [rd, *(q for _, q in equivalent)] if q is not None]
        hyp = ctx.is_hypothesis is not None and any(ctx.is_hypothesis(q) for q in props_here)
        verified, how = None, None
        if ctx.exact:
            verified = all(_exact_zero(expr, inst, ctx.dimension) for inst in ctx.exact)
            how = "probabilistic"
        relations.append(Relation(expr, str(rd) if rd is not None else None,
                                  tuple(e for e, _ in equivalent[:MAX_EQUIVALENT]), hyp,
                                  verified, how))
    # the hypotheses last (stably), as ComponentResult.from_json rebuilds them
    relations.sort(key=lambda rel: rel.hypothesis)
    return ComponentResult(comp.support, comp.degree, basis, k, l_dim, tuple(relations),
                           time.perf_counter() - start, new - len(relations))


def _proportional(x: Sequence[int], y: Sequence[int], p: int) -> bool:
    """x and y are non-zero and proportional mod p."""
    ref = next((k for k, a in enumerate(x) if a), None)
    if ref is None or not y[ref]:
        return False
    return all((a * y[ref] - x[ref] * b) % p == 0 for a, b in zip(x, y, strict=True))


def _expression(vec: Mapping[int, int], monos: Sequence[Monomial]) -> BracketExpression:
    """The relation Σ vec[j] monos[j], leading coefficient positive."""
    items = sorted(vec.items())
    sign = -1 if items and items[0][1] < 0 else 1
    return BracketExpression(tuple((sign * c, monos[j]) for j, c in items if c))


def _short_integer_basis(vectors: Sequence[Sequence[int]], p: int) -> list[list[int]]:
    """Small integer vectors spanning the same space as ``vectors`` mod p.

    The reduced echelon basis is lifted to QQ by rational reconstruction (the kernel of an
    integer matrix has a rational echelon basis; its entries are recovered when their
    heights are below sqrt(p/2)), cleared of denominators, saturated and LLL-reduced.  Rows
    that do not lift are dropped -- the caller then reports fewer relations than the kernel
    holds (``unresolved``).
    """
    if not vectors:
        return []
    r = len(vectors[0])
    mat = flint.nmod_mat(len(vectors), r, [x for v in vectors for x in v], p)
    red, rank = mat.rref()
    lifted = []
    for row in red.tolist()[:rank]:
        fracs = []
        for x in row:
            rr = rational_reconstruction(int(x), p, math.isqrt(p // 2))
            if rr is None:
                break
            fracs.append(rr)
        else:
            den = math.lcm(*(d for _, d in fracs))
            lifted.append([num * (den // d) for num, d in fracs])
    if not lifted:
        return []
    # the saturated lattice span(lifted) ∩ Z^r, as the kernel of the dual, LLL-reduced
    return saturated_kernel_basis(nullspace_exact(lifted, r), r)


def _exact_zero(expr: BracketExpression, instance: Mapping[str, Sequence], dimension: int) -> bool:
    """Does ``expr`` vanish exactly at a rational instance?  With I, J: in QQ[i]/(i^2 + 1)."""
    letters = expr.letters
    if not ({"I", "J"} & letters):
        return expr.evaluate(instance, dimension) == 0
    ctx = flint.fmpq_mpoly_ctx.get(("i",), "degrevlex")
    (i,) = ctx.gens()
    value = expr.evaluate(instance, dimension, i_unit=i)
    return (value % (i * i + 1)) == 0


# -- hypotheses of a configuration ---------------------------------------------------------

@dataclass(frozen=True)
class HypothesisTable:
    """Which table properties the constraints of a configuration state directly.

    ``lines``/``planes``/``circles`` are the point sets of the configuration's objects (a
    plane holds the points of its lines, a midpoint lies on its segment's line);
    ``parallel``/``perpendicular`` pairs of point sets of lines given parallel/perpendicular.
    """

    lines: tuple[frozenset[str], ...] = ()
    planes: tuple[frozenset[str], ...] = ()
    circles: tuple[frozenset[str], ...] = ()
    parallel: tuple[tuple[frozenset[str], frozenset[str]], ...] = ()
    perpendicular: tuple[tuple[frozenset[str], frozenset[str]], ...] = ()
    midpoints: frozenset[tuple[str, frozenset[str]]] = frozenset()

    def __call__(self, prop: Property) -> bool:
        sets = [frozenset(a) for a in prop.args]
        if prop.name == "collinear":
            return any(sets[0] <= s for s in self.lines)
        if prop.name == "coplanar":
            return (any(sets[0] <= s for s in self.planes)
                    or any(len(sets[0] & s) >= 3 for s in self.lines))
        if prop.name == "midpoint":
            return (prop.args[0][0], sets[1]) in self.midpoints
        if prop.name == "concyclic":
            return any(sets[0] <= s for s in self.circles)
        if prop.name in ("parallel", "perpendicular"):
            pairs = self.parallel if prop.name == "parallel" else self.perpendicular
            a, b = sets
            return any((a <= s and b <= t) or (a <= t and b <= s) for s, t in pairs)
        return False

    @classmethod
    def from_configuration(cls, config) -> HypothesisTable:
        """The table of a :class:`bracketalg.geometry.config.Configuration`."""
        cfg = config.normalized
        kinds = cfg.kinds
        on: dict[str, set[str]] = {o.name: set() for o in cfg.objects if o.kind != "point"}
        line_in_plane: list[tuple[str, str]] = []
        midpoint_lines, midpoints = [], set()
        for c in cfg.constraints:
            if c.kind == "on" and kinds[c.args[0]] == "point":
                on[c.args[1]].add(c.args[0])
            elif c.kind == "on" and kinds[c.args[0]] == "line" and kinds[c.args[1]] == "plane":
                line_in_plane.append((c.args[0], c.args[1]))
            elif c.kind == "midpoint":
                midpoint_lines.append(frozenset(c.args))
                midpoints.add((c.args[0], frozenset(c.args[1:])))
        for line, plane in line_in_plane:
            on[plane] |= on[line]

        def of(kind: str) -> tuple[frozenset[str], ...]:
            return tuple(frozenset(s) for name, s in on.items() if kinds[name] == kind)

        def pairs(kind: str):
            return tuple((frozenset(on[a]), frozenset(on[b])) for c in cfg.constraints
                         if c.kind == kind and len(c.args) == 2
                         and kinds[c.args[0]] == kinds[c.args[1]] == "line"
                         for a, b in [c.args])

        return cls(of("line") + tuple(midpoint_lines), of("plane"), of("circle"),
                   pairs("parallel"), pairs("perpendicular"), frozenset(midpoints))


def facts_of(config) -> Facts:
    """The midpoints of a configuration, for the reader (harmonic + midpoint = parallel)."""
    return Facts(frozenset(tuple(c.args) for c in config.normalized.constraints
                           if c.kind == "midpoint"))


# -- driving the search ---------------------------------------------------------------------

def plan_components(points: Sequence[str], dimension: int, degree: int, group: str = "projective",
                    max_monomials: int = 500_000) -> list[list[Component]]:
    """The components of degrees 1..degree (one list per degree)."""
    point_names_ok(points)
    if len(set(points)) != len(points):
        raise InputError("repeated point names")
    if degree < 1:
        raise InputError(f"the degree must be at least 1, not {degree}")
    letters = extra_letters(group, dimension)
    return [enumerate_components(points, dimension, d, letters, max_monomials)
            for d in range(1, degree + 1)]


def instances_needed(components: Iterable[Iterable[Component]]) -> int:
    """How many instances the largest component needs (its standard monomials + 3)."""
    return max((c.candidates + 3 for layer in components for c in layer), default=3)


def generic_points(points: Sequence[str], dimension: int, count: int, p: int, seed: int
                   ) -> list[dict[str, tuple[int, ...]]]:
    """Random points of GF(p)^(dimension+1): instances of no constraint (for ring identities)."""
    rng = random.Random(f"generic-{seed}")
    return [{x: tuple(rng.randrange(1, p) for _ in range(dimension + 1)) for x in points}
            for _ in range(count)]


def _mod_p(value: Any, p: int) -> int:
    if isinstance(value, flint.fmpq):
        return int(value.p) * pow(int(value.q), -1, p) % p
    return int(value) % p


def _analyze(ctx: Context, job: Job) -> tuple[ComponentResult, ComponentResult]:
    """A component's result, its relations verified when ``ctx.verify``, and the same with
    the Cayley readings of ``ctx.cayley`` (:func:`_read`)."""
    cr = analyze_component(job, ctx)
    if ctx.verify and ctx.verifier is not None and cr.relations:
        cr = replace(cr, relations=tuple(replace(r, verified=ok, verification=how)
                                         for r in cr.relations
                                         for ok, how in [ctx.verifier(r.relation)]))
    return cr, _read(ctx, cr)


def _read(ctx: Context, cr: ComponentResult) -> ComponentResult:
    """``cr`` with the Cayley readings of its relations (:func:`read_unmatched`: each
    relation's reading depends on it alone, so a component is read where it was found)."""
    if ctx.cayley is None or not cr.relations:
        return cr
    holds = ctx.verifier.holds if ctx.verifier is not None else None
    return read_unmatched(Discovery((cr,), 0, 0.0), ctx.dimension, holds, holds,
                          ctx.is_hypothesis, scope=ctx.cayley).components[0]


def _cost(job: Job) -> int:
    """A component's estimated compute time (microseconds): measured, ~0.15 ms fixed, then
    ~25 us per monomial evaluation and factor."""
    c = job.component
    return 150 + 25 * len(c.monomials) * (c.candidates + 3) * c.degree


def run_components(layers: Sequence[Sequence[Component]], ctx: Context,
                   executor: Executor | None = None,
                   on_result: Callable[[ComponentResult, int, int], None] | None = None,
                   seed: int = 0, group: str = "projective",
                   done: Mapping[Support, ComponentResult] | None = None) -> Discovery:
    """Analyse the components degree by degree (a degree needs the relations below it).

    Within a degree the components are independent jobs on ``executor`` (``None``: serial),
    batched and submitted longest first by their estimated cost.  ``on_result(result, done,
    total)`` is called as each component finishes (before its Cayley readings: what a resumed
    run reads back).  With ``ctx.verify`` every relation is checked, and with ``ctx.cayley``
    Cayley-factored, in the job that found it (on the workers); a resumed component is read
    here.  The result does not depend on the executor.  ``done`` are components already
    analysed (and verified), by support (:func:`components_from_json`): they are kept (and
    given to ``on_result`` first), and the others computed as in a run that never stopped.
    """
    start = time.perf_counter()
    rank = {x: k for k, x in enumerate(list(ctx.order) + ["I", "J"])}
    by_support = {c.support: c for layer in layers for c in layer}
    found: list[tuple[Support, int, BracketExpression]] = []
    done = done or {}
    readings: dict[Support, ComponentResult] = {}  # the components computed here, read
    total = sum(len(layer) for layer in layers)
    if on_result is not None:
        kept = [done[c.support] for layer in layers for c in layer if c.support in done]
        for k, cr in enumerate(kept):
            on_result(cr, k + 1, total)
    for layer in layers:
        jobs = [Job(c, _multiples(c, found, by_support, rank)) for c in layer
                if c.support not in done]
        finished: dict[Support, ComponentResult] = {}
        # the context (instances, facts, checker) is shared: sent to each worker once
        for _, (cr, with_cayley) in map_unordered(_analyze, jobs, executor, shared=ctx,
                                                  cost=_cost):
            finished[cr.support] = cr
            readings[cr.support] = with_cayley
            if on_result is not None:
                on_result(cr, len(done) + len(readings), total)
        for c in layer:  # in plan order
            cr = done.get(c.support) or finished[c.support]
            found += [(cr.support, cr.degree, r.relation) for r in cr.relations]
    results = [readings[c.support] if c.support in readings else _read(ctx, done[c.support])
               for layer in layers for c in layer]
    return Discovery(tuple(results), seed, time.perf_counter() - start, group)


def _multiples(comp: Component, found: Sequence[tuple[Support, int, BracketExpression]],
               by_support: Mapping[Support, Component], rank: Mapping[str, int]
               ) -> tuple[BracketExpression, ...]:
    """Every lower relation with support inside comp's, times the complementary monomials."""
    big = dict(comp.support)
    out = []
    for support, degree, rel in found:
        if degree >= comp.degree:
            continue
        rest = _sub_multiset(support, big)
        if rest is None:
            continue
        key = tuple(sorted(rest.items(), key=lambda xm: _support_key(xm[0], rank)))
        other = by_support.get(key)
        if other is None:
            continue
        for m in other.monomials[:other.candidates]:
            out.append(BracketExpression(tuple((c, mono * m) for c, mono in rel.terms)))
    return tuple(out)


def discover_instances(instances: Sequence[Mapping[str, Sequence]], dimension: int, degree: int,
                       *, points: Sequence[str] | None = None, group: str = "projective",
                       exact: Sequence[Mapping[str, Sequence]] = (), facts: Facts | None = None,
                       is_hypothesis: Callable[[Property], bool] | None = None,
                       executor: Executor | None = None, seed: int = 0, p: int = PRIME_1_MOD_4,
                       on_result: Callable[[ComponentResult, int, int], None] | None = None,
                       max_monomials: int = 500_000) -> Discovery:
    """Discover the relations of degree <= ``degree`` holding on given instances.

    ``instances`` map point names to homogeneous coordinates (ints mod ``p``, ``fmpq`` or
    ints); there must be :func:`instances_needed` of them.  ``exact`` are rational instances
    used to verify every reported relation (empty: no verification).
    """
    names = list(points) if points is not None else list(instances[0])
    layers = plan_components(names, dimension, degree, group, max_monomials)
    need = instances_needed(layers)
    if len(instances) < need:
        raise ValueError(f"{len(instances)} instances given, {need} needed")
    ctx = Context(
        dimension=dimension, order=tuple(names), p=p,
        instances=tuple({x: tuple(_mod_p(v, p) for v in inst[x]) for x in names}
                        for inst in instances[:need]),
        generic=tuple(generic_points(names, dimension, need, p, seed)),
        exact=tuple({x: tuple(inst[x]) for x in names} for inst in exact),
        facts=facts or Facts(), is_hypothesis=is_hypothesis)
    return read_unmatched(run_components(layers, ctx, executor, on_result, seed, group),
                          dimension, is_hypothesis=is_hypothesis)


def discover(config, degree: int, *, group: str = "projective",
             points: Sequence[str] | None = None, executor: Executor | None = None,
             seed: int = 0, verification: str = "auto", verify_instances: int = 2,
             on_result: Callable[[ComponentResult, int, int], None] | None = None,
             max_monomials: int = 500_000, cayley: CayleyScope = CayleyScope.UNREAD,
             resume: Mapping | None = None) -> Discovery:
    """Discover the relations of degree <= ``degree`` of a configuration.

    ``resume`` is the JSON (:meth:`Discovery.to_json`) of an unfinished run of the same
    request (configuration, degree, group, points, seed, verification): its components are
    kept (:func:`components_from_json`) and only the others computed; the result is the one
    of a run that never stopped.

    ``cayley`` says which relations get a Cayley factorization (:func:`read_unmatched`).

    Instances come from :func:`bracketalg.geometry.realize.sample_instances` (GF(p)).  Every
    relation is then checked by :class:`bracketalg.geometry.prove.Prover` according to
    ``verification``: ``"probabilistic"`` (``verify_instances`` fresh instances),
    ``"exact"`` (then symbolic reduction by the sparse reductor set; the relation's
    ``verification`` says ``"probabilistic"`` when the reduction was too large or
    inconclusive), ``"auto"`` (exact for configurations of at most
    :data:`EXACT_OBJECT_LIMIT` objects, else probabilistic) or ``"none"``.  Relations stated
    by the constraints are flagged as hypotheses.
    """
    all_points = [o.name for o in config.objects if o.kind == "point" and not o.auxiliary]
    names = list(points) if points else all_points
    unknown = [x for x in names if x not in all_points]
    if unknown:
        raise InputError(f"not points of the configuration: {', '.join(unknown)}")
    alias = reserved_aliases(o.name for o in config.objects)
    if alias:  # H, Q, I, J are letters of the notation: compute under internal names
        config = _renamed(config, alias)
        names = [alias.get(x, x) for x in names]
    layers = plan_components(names, config.dimension, degree, group, max_monomials)
    done = (components_from_json(resume, layers, {a: u for u, a in alias.items()})
            if resume is not None else None)  # read before any work
    need = instances_needed(layers)
    p = PRIME_1_MOD_4
    plan = plan_with_blocks(config, seed=seed, p=p)
    instances = sample_instances(config, need, p=p, seed=seed, plan=plan)
    if verification not in VERIFICATIONS:
        raise InputError(f"unknown verification {verification!r}: expected one of "
                         f"{', '.join(VERIFICATIONS)}")
    if verification == "auto":
        verification = "exact" if len(plan.order) <= EXACT_OBJECT_LIMIT else "probabilistic"
    verifier = Verifier(config, seed, p, verification == "exact", verify_instances, plan)
    ctx = Context(
        dimension=config.dimension, order=tuple(names), p=p,
        instances=tuple({x: tuple(_mod_p(v, p) for v in inst[x]) for x in names}
                        for inst in instances),
        generic=tuple(generic_points(names, config.dimension, need, p, seed)),
        facts=facts_of(config), is_hypothesis=HypothesisTable.from_configuration(config),
        verifier=verifier, verify=verification != "none", cayley=cayley)
    found = run_components(layers, ctx, executor, on_result, seed, group, done=done)
    return replace(found, names=tuple((a, u) for u, a in alias.items()))
