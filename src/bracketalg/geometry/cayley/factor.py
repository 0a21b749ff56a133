"""Cayley factorization: a Grassmann–Cayley expression whose expansion is a bracket relation.

Given a homogeneous bracket polynomial R (brackets, ``H``, ``Q``; in the plane possibly the
circular points ``I``, ``J``), :func:`cayley_factor` looks for a Grassmann–Cayley expression
E (:mod:`~bracketalg.geometry.cayley.expressions`) with the same letters such that
``expand(E) = c R`` exactly, for a rational c ≠ 0, modulo the identities of the bracket ring.

The search follows the structure of White's multilinear algorithm ("Multilinear Cayley
factorization", J. Symbolic Comput. 11, 1991) and of Sturmfels–Whiteley (1991):

1. **Atomic extensors.**  If two points a, b lie in one join of a Cayley expression, the
   expression vanishes when a = b.  So a pair may be joined only if R(b := a) ≡ 0 (tested at
   random points mod p; a false "vanishes" has probability ≤ deg/p per sample).  White's
   theorem is the converse for multilinear R: the classes of this relation are the atomic
   extensors.  Here the test prunes every join of leaves.
2. **Content.**  The factors common to every term are taken out and the rest is factored
   (Li 2008's first step in the non-multilinear case).
3. **Bounded synthesis.**  From the admissible lines (planes) the search builds the
   constructed points of depth one -- meets of two lines (plane), of a line and a plane,
   of a line with ``H``, the point ``H ∧ Q(u) ∧ Q(v)`` (space) -- and the scalar atoms on
   them: brackets of three (four) points, ``H(x)``, ``Q(x, y)``, ``Q*(l, m)``; then
   products of two atoms.  Only expressions with exactly the letters of R are expanded.
4. **Proof.**  A candidate is kept when it is proportional to R at random points mod p,
   then confirmed exactly: :func:`~bracketalg.geometry.cayley.expressions.exact_ratio`
   compares both as polynomials in generic homogeneous coordinates (flint).  A returned
   :class:`Factorization` is therefore certain; a :class:`NoFactorization` only says that no
   expression of the searched shapes matched (the general problem is open: Sturmfels–
   Whiteley give a factorization after a rational change, Li 2008 heuristics for
   non-multilinear R; neither is exhausted here).

Repeated letters (non-multilinear R) go through the same search -- a letter may occur in
several extensors -- which covers Li's "one repeated point" cases such as ``[a b c x]`` with
x built from a.
"""

from __future__ import annotations

import random
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from enum import Enum
from fractions import Fraction
from itertools import combinations

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.geometry.brackets import (
    CIRCULAR,
    Bracket,
    BracketExpression,
    HForm,
    Monomial,
    QForm,
    sqrt_minus_one,
)
from bracketalg.geometry.cayley.expressions import (
    Bracketed,
    CayleyProduct,
    Harmonic,
    Infinity,
    Join,
    LineMetric,
    Meet,
    Metric,
    Midpoint,
    Point,
    Polar,
    UnsupportedExpression,
    exact_ratio,
    expand,
    leaf_letters,
)
from bracketalg.geometry.interpret import proportional_on_random_points

__all__ = ["SearchBound", "Factorization", "NoFactorization", "NotFoundReason", "cayley_factor"]


@dataclass(frozen=True)
class SearchBound:
    """How far :func:`cayley_factor` searches.

    ``max_atoms`` bounds the scalar atoms generated, ``max_tests`` the candidates expanded and
    tested, ``samples`` the random points of the modular tests (each false positive has
    probability ≤ degree / p, p = 2^62 - 143; every hit is then confirmed exactly).
    """

    max_atoms: int = 20_000
    max_tests: int = 4_000
    samples: int = 3
    seed: int = 0


@dataclass(frozen=True)
class Factorization:
    """``expansion = ratio * relation`` exactly; ``expression`` is the Cayley form."""

    relation: BracketExpression
    expression: object
    expansion: BracketExpression
    ratio: Fraction
    tested: int

    def __str__(self) -> str:
        return str(self.expression)


class NotFoundReason(Enum):
    """Why :func:`cayley_factor` gave no factorization."""

    NOT_HOMOGENEOUS = "the relation is not homogeneous"
    NO_MATCH = "no Cayley factorization found within the search bound"
    BOUND_REACHED = "the search bound was reached before a factorization was found"


@dataclass(frozen=True)
class NoFactorization:
    """The honest negative answer: no expression of the searched shapes matched."""

    relation: BracketExpression
    reason: NotFoundReason
    tested: int
    atoms: int

    def __str__(self) -> str:
        return f"{self.reason.value} ({self.tested} candidates expanded, {self.atoms} atoms)"


# -- modular tests ---------------------------------------------------------------------------

def _rename(expr: BracketExpression, old: str, new: str) -> BracketExpression:
    """``expr`` with the letter ``old`` replaced by ``new`` (b := a)."""
    def r(x: str) -> str:
        return new if x == old else x

    terms = []
    for c, m in expr.terms:
        fs = []
        for f in m.factors:
            if isinstance(f, Bracket):
                fs.append(Bracket(tuple(r(x) for x in f.letters)))
            elif isinstance(f, HForm):
                fs.append(HForm(r(f.point)))
            else:
                fs.append(QForm(r(f.first), r(f.second)))
        terms.append((c, Monomial(tuple(fs))))
    return BracketExpression(tuple(terms))


class _Sampler:
    """Random points mod p; values of expressions there."""

    def __init__(self, relation: BracketExpression, dimension: int, bound: SearchBound):
        self.p = PRIME_1_MOD_4
        self.i_unit = sqrt_minus_one(self.p)
        self.dimension = dimension
        rng = random.Random(f"cayley-{bound.seed}")
        names = sorted(relation.points)
        self.points = [{n: tuple(rng.randrange(1, self.p) for _ in range(dimension + 1))
                        for n in names} for _ in range(bound.samples)]
        self.proportional = proportional_on_random_points(relation, dimension, bound.seed,
                                                          bound.samples)

    def values(self, expr: BracketExpression) -> list[int]:
        return [expr.evaluate(pt, self.dimension, self.i_unit) % self.p for pt in self.points]


# -- the search -----------------------------------------------------------------------------

@dataclass(frozen=True)
class _Item:
    node: object
    letters: Counter
    size: int  # number of meets: simpler first

    def fits(self, target: Counter) -> bool:
        return all(target[x] >= m for x, m in self.letters.items())


def _item(node, size: int) -> _Item:
    return _Item(node, Counter(leaf_letters(node)), size)


def _harmonic_cost(a: str, b: str, line: Counter) -> int:
    """Simpler first: a real harmonic conjugate (1), a circular a or b (2: a midpoint on an
    isotropic line), circular points elsewhere (4)."""
    circ = set(CIRCULAR)
    if not ({a, b} | set(line)) & circ:
        return 1
    return 2 if not set(line) & circ and len({a, b} & circ) == 1 else 4


def _is_dual(node) -> bool:
    """A point given as a meet of hyperplanes only (``H ∧ Q(u) ∧ Q(v)``)."""
    return isinstance(node, Meet) and all(isinstance(p, (Infinity, Polar)) for p in node.parts)


def _key(letters: Counter) -> tuple:
    return tuple(sorted((x, m) for x, m in letters.items() if m > 0))


def _add(a: Counter, b: Counter) -> Counter:
    out = Counter(a)
    out.update(b)
    return out


class _Search:
    def __init__(self, relation: BracketExpression, dimension: int, bound: SearchBound):
        self.relation, self.dimension, self.bound = relation, dimension, bound
        self.target = Counter(relation.support)
        self.sampler = _Sampler(relation, dimension, bound)
        self.circular = dimension == 2 and bool(set(CIRCULAR) & set(self.target))
        self.has_h = self.target["H"] > 0 and not self.circular
        self.has_q = self.target["Q"] > 0
        self.leaves = sorted(x for x in self.target if x not in ("H", "Q"))
        self._pairs: dict[tuple[str, str], bool] = {}
        self.atoms = 0
        self.tested = 0

    def pair_ok(self, a: str, b: str) -> bool:
        """May a and b lie in one join?  R(b := a) vanishes (White's separation test)."""
        key = (min(a, b), max(a, b))
        if key not in self._pairs:
            self._pairs[key] = a != b and not any(
                self.sampler.values(_rename(self.relation, key[1], key[0])))
        return self._pairs[key]

    def joinable(self, letters: Sequence[str]) -> bool:
        return all(self.pair_ok(a, b) for a, b in combinations(letters, 2))

    # building blocks
    def lines(self) -> list[_Item]:
        return [_item(Join((Point(a), Point(b))), 0) for a, b in combinations(self.leaves, 2)
                if self.pair_ok(a, b)]

    def planes(self) -> list[_Item]:
        return [_item(Join(tuple(Point(x) for x in t)), 0)
                for t in combinations([x for x in self.leaves if x not in CIRCULAR], 3)
                if self.joinable(t)]

    def points(self) -> list[_Item]:
        """Leaves and constructed points of depth one."""
        out = [_item(Point(x), 0) for x in self.leaves]
        lines = self.lines()
        if self.dimension == 2:
            for a, b in combinations(lines, 2):
                if not set(a.letters) & set(b.letters):
                    out.append(_item(Meet((a.node, b.node)), 1))
        else:
            for ln in lines:
                for pl in self.planes():
                    if not set(ln.letters) & set(pl.letters):
                        out.append(_item(Meet((ln.node, pl.node)), 1))
            real = [x for x in self.leaves if x not in CIRCULAR]
            if self.has_h and self.target["Q"] >= 2:
                for u, v in combinations(real, 2):
                    out.append(_item(Meet((Infinity(), Polar(u), Polar(v))), 2))
            if self.target["Q"] >= 3:  # the origin, weighted by det(O u, O v, O w)
                for u, v, w in combinations(real, 3):
                    out.append(_item(Meet((Polar(u), Polar(v), Polar(w))), 3))
        if self.has_h:
            out += [_item(Meet((ln.node, Infinity())), 1) for ln in lines
                    if not set(ln.letters) & set(CIRCULAR)]
        if self.dimension == 2:  # harmonic conjugates of l ∩ p q with respect to p, q
            out += [_item(Harmonic(a, b, ln.node), _harmonic_cost(a, b, ln.letters))
                    for ln in lines for a, b in combinations(self.leaves, 2)
                    if not {a, b} & set(ln.letters)
                    and set(ln.letters) != set(CIRCULAR)]  # harm(a, b; I J) = mid(a, b)
        if self.has_h or (self.circular and self.target["I"] and self.target["J"]):
            real = [x for x in self.leaves if x not in CIRCULAR]
            out += [_item(Midpoint(a, b, self.circular), 1) for a, b in combinations(real, 2)]
        return [x for x in out if x.fits(self.target)]

    def space_lines(self) -> list[_Item]:
        """Lines in space: joins of two points, meets of two planes, planes meet H."""
        lines = self.lines()
        planes = self.planes()
        out = list(lines)
        for a, b in combinations(planes, 2):
            out.append(_item(Meet((a.node, b.node)), 1))
        if self.has_h:
            out += [_item(Meet((pl.node, Infinity())), 1) for pl in planes]
        return [x for x in out if x.fits(self.target)]

    def scalar_atoms(self, exact: bool) -> Iterator[_Item]:
        """Atoms with exactly the target letters (``exact``), else with a strict part."""
        for it in self._atoms(exact):
            if (it.letters == self.target) == exact and it.fits(self.target):
                yield it

    def _atoms(self, exact: bool) -> Iterator[_Item]:
        pts = self._points
        n = self.dimension + 1
        # brackets of n points (at most two constructed ones in space)
        for combo in self._fitting_combinations(pts, n, exact):
            leaves = [p.node.name for p in combo if isinstance(p.node, Point)]
            if sum(1 for p in combo if p.size) > (3 if n == 3 else 2):
                continue
            if not self.joinable(leaves):
                continue
            size = sum(p.size for p in combo)
            dual = [p for p in combo if _is_dual(p.node)]
            if not dual:
                yield _item(Bracketed(Join(tuple(p.node for p in combo))), size)
            elif len(dual) == 1:  # a meet of hyperplanes cannot be joined: [a b c ∧ X]
                rest = tuple(p.node for p in combo if p is not dual[0])
                yield _item(Bracketed(Meet((Join(rest), dual[0].node))), size)
        if self.has_h:
            for p in pts:
                yield _item(Bracketed(Meet((p.node, Infinity()))), p.size)
        if self.has_q:
            for a, b in combinations(pts, 2):
                it = _item(Metric(a.node, b.node), a.size + b.size)
                if it.fits(self.target):
                    yield it
            for a in pts:
                it = _item(Metric(a.node, a.node), 2 * a.size)
                if it.fits(self.target):
                    yield it
        if self.circular and self.target["I"] and self.target["J"]:
            real = [ln for ln in self.lines() if not set(ln.letters) & set(CIRCULAR)]
            for a, b in combinations(real, 2):
                it = _item(LineMetric(a.node, b.node), 0)
                if it.fits(self.target):
                    yield it
        if self.dimension == 3:
            for a, b in combinations(self.space_lines(), 2):
                if a.size + b.size:
                    it = _item(Bracketed(Meet((a.node, b.node))), a.size + b.size)
                    if it.fits(self.target):
                        yield it

    def _fitting_combinations(self, items: Sequence[_Item], k: int, exact: bool
                              ) -> Iterator[tuple]:
        """k-subsets of items whose letters fit the target (``exact``: add up to it; the
        last item is then looked up by the letters left)."""
        by_key: dict[tuple, list[int]] = {}
        for j, it in enumerate(items):
            by_key.setdefault(_key(it.letters), []).append(j)

        def rec(start: int, chosen: list, used: Counter) -> Iterator[tuple]:
            if len(chosen) == k:
                yield tuple(chosen)
                return
            if exact and len(chosen) == k - 1:
                for j in by_key.get(_key(self.target - used), []):
                    if j >= start:
                        yield (*chosen, items[j])
                return
            for j in range(start, len(items)):
                it = items[j]
                total = _add(used, it.letters)
                if all(self.target[x] >= m for x, m in total.items()):
                    chosen.append(it)
                    yield from rec(j + 1, chosen, total)
                    chosen.pop()
        yield from rec(0, [], Counter())

    def test(self, expr) -> Factorization | None:
        self.tested += 1
        try:
            expansion = expand(expr, self.dimension)
        except UnsupportedExpression:
            return None
        if not expansion.terms or not self.sampler.proportional(expansion):
            return None
        ratio = exact_ratio(expansion, self.relation, self.dimension)
        if ratio is None:
            return None
        return Factorization(self.relation, expr, expansion, ratio, self.tested)

    def run(self) -> Factorization | NoFactorization:
        self._points = self.points()
        singles: list[_Item] = []
        for it in self.scalar_atoms(exact=True):
            singles.append(it)
            if len(singles) >= self.bound.max_atoms:
                break
        self.atoms = len(singles)
        for a in sorted(singles, key=lambda a: a.size):
            if self.tested >= self.bound.max_tests:
                return self.give_up(NotFoundReason.BOUND_REACHED)
            found = self.test(a.node)
            if found is not None:
                return found
        # products of two or three atoms (the relation is reducible)
        atoms: list[_Item] = []
        for it in self.scalar_atoms(exact=False):
            atoms.append(it)
            if len(atoms) >= self.bound.max_atoms:
                break
        self.atoms += len(atoms)
        for _, product in sorted(self._products(atoms), key=lambda t: t[0]):
            if self.tested >= self.bound.max_tests:
                return self.give_up(NotFoundReason.BOUND_REACHED)
            found = self.test(CayleyProduct(tuple(a.node for a in product)))
            if found is not None:
                return found
        if len(singles) >= self.bound.max_atoms or len(atoms) >= self.bound.max_atoms:
            return self.give_up(NotFoundReason.BOUND_REACHED)
        return self.give_up(NotFoundReason.NO_MATCH)

    def _products(self, atoms: Sequence[_Item]) -> list[tuple[int, tuple[_Item, ...]]]:
        """Products of 2 or 3 atoms (index order, repeats allowed) with exactly the target
        letters; the last factor is looked up by its letters."""
        partial = list(atoms)
        index = {id(a): k for k, a in enumerate(partial)}
        by_key: dict[tuple, list[_Item]] = {}
        for a in partial:
            by_key.setdefault(_key(a.letters), []).append(a)
        out = []
        budget = self.bound.max_atoms * 10
        for i, a in enumerate(partial):
            rest = self.target - a.letters
            for b in by_key.get(_key(rest), []):
                if index[id(b)] >= i:
                    out.append((a.size + b.size, (a, b)))
            for b in partial[i:]:
                budget -= 1
                if budget < 0:
                    return out
                if not b.fits(rest):
                    continue
                rest2 = rest - b.letters
                for c in by_key.get(_key(rest2), []):
                    if index[id(c)] >= index[id(b)]:
                        out.append((a.size + b.size + c.size, (a, b, c)))
        return out

    def give_up(self, reason: NotFoundReason) -> NoFactorization:
        return NoFactorization(self.relation, reason, self.tested, self.atoms)


def cayley_factor(relation: BracketExpression, dimension: int,
                  bound: SearchBound | None = None) -> Factorization | NoFactorization:
    """A Grassmann–Cayley expression of ``relation``, or why none was found.

    Parameters
    ----------
    relation : BracketExpression
        A homogeneous bracket polynomial (brackets, ``H``, ``Q``; ``I``, ``J`` in the plane).
    dimension : int
        2 or 3.
    bound : SearchBound, optional
        The search limits (default :class:`SearchBound`).

    Returns
    -------
    Factorization or NoFactorization
        A factorization is exact: its ``expansion`` equals ``ratio * relation`` as
        polynomials in generic coordinates.  ``NoFactorization`` names the reason.

    Examples
    --------
    >>> from bracketalg.geometry.brackets import parse_bracket_expression as p
    >>> f = cayley_factor(p("|A B D| |C E F| - |A B C| |D E F|"), 2)
    >>> str(f), f.ratio
    ('[A B (C D ∧ E F)]', Fraction(1, 1))
    >>> cayley_factor(p("|A B C| |D E F| + |A B D| |C E F| + 2 |A C E| |B D F|"), 2).reason.name
    'NO_MATCH'
    """
    if dimension not in (2, 3):
        raise ValueError(f"dimension must be 2 or 3, not {dimension}")
    bound = bound or SearchBound()
    if not relation.terms or not relation.is_homogeneous:
        return NoFactorization(relation, NotFoundReason.NOT_HOMOGENEOUS, 0, 0)
    content, rest = _content(relation.canonical())
    if content and rest.terms and any(m.factors for _, m in rest.terms):
        # Li's first step: take out the factors common to every term, factor the rest
        inner = cayley_factor(rest, dimension, bound)
        if isinstance(inner, NoFactorization):
            return inner
        factors = [_atom_of(f) for f in content]
        inner_atoms = (inner.expression.factors if isinstance(inner.expression, CayleyProduct)
                       else (inner.expression,))
        expr = CayleyProduct(tuple(factors) + tuple(inner_atoms))
        expansion = expand(expr, dimension)
        ratio = exact_ratio(expansion, relation, dimension)
        if ratio is not None:
            return Factorization(relation, expr, expansion, ratio, inner.tested)
    return _Search(relation, dimension, bound).run()


def _content(relation: BracketExpression) -> tuple[list, BracketExpression]:
    """The factors common to every term (as multisets) and the quotient."""
    common = Counter(relation.terms[0][1].factors)
    for _, m in relation.terms[1:]:
        common &= Counter(m.factors)
    if not common:
        return [], relation
    terms = []
    for c, m in relation.terms:
        left = Counter(m.factors) - common
        terms.append((c, Monomial(tuple(left.elements()))))
    return list(common.elements()), BracketExpression(tuple(terms))


def _atom_of(factor) -> object:
    """A bracket-monomial factor as a Cayley atom."""
    if isinstance(factor, Bracket):
        return Bracketed(Join(tuple(Point(x) for x in factor.letters)))
    if isinstance(factor, HForm):
        return Bracketed(Meet((Point(factor.point), Infinity())))
    return Metric(Point(factor.first), Point(factor.second))
