"""Geometric readings of bracket relations: a table of basic properties as bracket expressions.

Every basic property is one homogeneous bracket relation (DESIGN.md notation), so a relation is
*read* by finding a property of the same support whose expression is proportional to it --
modulo the identities of the bracket ring (the caller may also quotient by lower-degree
relations).  The table:

========================  ==========================================================  =======
property                  expression                                                  letters
========================  ==========================================================  =======
collinear(P Q R)          ``|P Q R|``                                                 plane
coplanar(P Q R S)         ``|P Q R S|``                                               space
concurrent(XY, ZW, UV)    ``|X Y W| |Z U V| - |X Y Z| |W U V|`` (XY∩ZW on UV)         plane
harmonic(P Q, XY, ZW)     ``|X Y P| |Z W Q| + |X Y Q| |Z W P|`` (P, Q, XY∩PQ, ZW∩PQ)  plane
parallel(XY, ZW)          ``|X Y W| H(Z) - |X Y Z| H(W)`` (XY∩ZW at infinity)         + H
parallel(XY, ZW)          ``|X Y W| |Z I J| - |X Y Z| |W I J|``                       + I, J
parallel(XYZ, UV)         ``|X Y Z U| H(V) - |X Y Z V| H(U)`` (plane XYZ, line UV)    space + H
perpendicular(XY, ZW)     ``|X Y I| |Z W J| + |X Y J| |Z W I|`` (Laguerre)            + I, J
perpendicular(PR, ST)     ``Q(H(P) R - H(R) P, H(S) T - H(T) S)`` expanded            + H, Q
concyclic(A B C D)        ``|A I C||A J D||B I D||B J C| - |A I D||A J C||B I C||B J D|`` + I, J
bisects(XM, PQ)           ``|X P M| H(Q) - |X M Q| H(P)`` (XM through the midpoint)   + H
                          (or ``|P I J|`` for ``H(P)``: the same with ``I``, ``J``)     + I, J
========================  ==========================================================  =======

With the hypothesis ``midpoint(N; P, Q)`` and N on XM, ``bisects(XM, PQ)`` reads
``midpoint(N, PQ)``.  A binomial ``c1 |T1| H(U1) + c2 |T2| H(U2)`` (or with ``|x I J|`` for
``H(x)``) that matches nothing reads as a ratio of normalized areas,
``ratio(T1, T2) = -c2/c1`` (:func:`ratio_reading`).

With the hypothesis ``midpoint(M; P, Q)`` (:class:`Facts`), a harmonic division
``harmonic(P Q, XY, ZW)`` with M on XY puts ZW∩PQ at infinity: it reads ``parallel(ZW, PQ)``
(the paper's proof in Example 4).

Relations the table leaves unread are Cayley-factored by :mod:`bracketalg.geometry.cayley`
(:func:`bracketalg.geometry.cayley.discovered.read_unmatched`, called by ``discover``).
"""

from __future__ import annotations

import random
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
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

__all__ = [
    "PRIORITY",
    "Property",
    "Facts",
    "candidate_properties",
    "with_facts",
    "read",
    "interpret",
    "ratio_reading",
    "proportional_on_random_points",
]


#: Order in which readings are preferred when several properties match.
PRIORITY = ("collinear", "coplanar", "concurrent", "parallel", "perpendicular", "midpoint",
            "concyclic", "bisects", "harmonic", "ratio")


@dataclass(frozen=True)
class Property:
    """A basic property: a name, its arguments (groups of points) and its bracket expression."""

    name: str
    args: tuple[tuple[str, ...], ...]
    expression: BracketExpression = field(compare=False, hash=False, repr=False)
    value: str | None = None  # the ratio of a ``ratio`` reading

    def __str__(self) -> str:
        text = f"{self.name}({', '.join(' '.join(g) for g in self.args)})"
        return text if self.value is None else f"{text} = {self.value}"


@dataclass(frozen=True)
class Facts:
    """Hypotheses the reader may use: midpoints as ``(M, P, Q)`` triples (M midpoint of PQ)."""

    midpoints: frozenset[tuple[str, str, str]] = frozenset()


def _b(*letters: str) -> Bracket:
    return Bracket(tuple(letters))


def _expr(*terms: tuple[int, Sequence]) -> BracketExpression:
    return BracketExpression(tuple((c, Monomial(tuple(fs))) for c, fs in terms))


def _sorted(letters: Sequence[str], rank: Mapping[str, int]) -> tuple[str, ...]:
    return tuple(sorted(letters, key=lambda x: (rank.get(x, len(rank)), x)))


def _line_pairs(letters: Sequence[str], count: int, rank) -> list[tuple[tuple[str, str], ...]]:
    """The splits of a multiset of 2*count letters into ``count`` lines (pairs of distinct
    letters), each split once, lines sorted."""
    key = lambda x: (rank.get(x, len(rank)), x)  # noqa: E731
    letters = sorted(letters, key=key)
    if not letters:
        return [()]
    first, out, seen = letters[0], [], set()
    for k in range(1, len(letters)):
        other = letters[k]
        if other == first or other in seen:
            continue
        seen.add(other)
        rest = letters[1:k] + letters[k + 1:]
        for tail in _line_pairs(rest, count - 1, rank):
            split = tuple(sorted(((first, other),) + tail, key=lambda ln: [key(x) for x in ln]))
            if split not in out:
                out.append(split)
    return out


def candidate_properties(support: Mapping[str, int], dimension: int,
                         order: Sequence[str] | None = None) -> list[Property]:
    """Every property of the table whose expression has exactly this support.

    ``support`` maps letters (points, ``H``, ``Q``, ``I``, ``J``) to multiplicities.
    """
    rank = {x: k for k, x in enumerate(order or ())}
    extra = {x: m for x, m in support.items() if x in ("H", "Q", *CIRCULAR)}
    pts = [x for x, m in support.items() if x not in extra for _ in range(m)]
    distinct = len(set(pts)) == len(pts)
    out: list[Property] = []
    if dimension == 2 and not extra and len(pts) == 3 and distinct:
        p, q, r = _sorted(pts, rank)
        out.append(Property("collinear", ((p, q, r),), _expr((1, [_b(p, q, r)]))))
    if dimension == 3 and not extra and len(pts) == 4 and distinct:
        s = _sorted(pts, rank)
        out.append(Property("coplanar", (s,), _expr((1, [_b(*s)]))))
    if dimension == 2 and not extra and len(pts) == 6 and distinct:
        for (x, y), (z, w), (u, v) in _line_pairs(pts, 3, rank):
            out.append(Property("concurrent", ((x, y), (z, w), (u, v)), _expr(
                (1, [_b(x, y, w), _b(z, u, v)]), (-1, [_b(x, y, z), _b(w, u, v)]))))
    if dimension == 2 and not extra and len(pts) == 6:
        for p, q in combinations(_sorted(set(pts), rank), 2):
            rest = list(pts)
            rest.remove(p)
            rest.remove(q)
            for (x, y), (z, w) in _line_pairs(rest, 2, rank):
                if {x, y} != {z, w} and not {p, q} & ({x, y} & {z, w}):
                    out.append(_harmonic(p, q, (x, y), (z, w)))
    if dimension == 2 and extra == {"I": 1, "J": 1} and len(pts) == 4:
        for (x, y), (z, w) in _line_pairs(pts, 2, rank):
            if {x, y} == {z, w}:
                continue
            out.append(Property("perpendicular", ((x, y), (z, w)), _expr(
                (1, [_b(x, y, "I"), _b(z, w, "J")]), (1, [_b(x, y, "J"), _b(z, w, "I")]))))
            out.append(Property("parallel", ((x, y), (z, w)), _expr(
                (1, [_b(x, y, w), _b(z, "I", "J")]), (-1, [_b(x, y, z), _b(w, "I", "J")]))))
    if dimension == 2 and extra == {"H": 1} and len(pts) == 4:
        for (x, y), (z, w) in _line_pairs(pts, 2, rank):
            if {x, y} == {z, w}:
                continue
            out.append(Property("parallel", ((x, y), (z, w)), _expr(
                (1, [_b(x, y, w), HForm(z)]), (-1, [_b(x, y, z), HForm(w)]))))
    if dimension == 3 and extra == {"H": 1} and len(pts) == 5 and distinct:
        for u, v in combinations(_sorted(pts, rank), 2):
            x, y, z = _sorted([w for w in pts if w not in (u, v)], rank)
            out.append(Property("parallel", ((x, y, z), (u, v)), _expr(
                (1, [_b(x, y, z, u), HForm(v)]), (-1, [_b(x, y, z, v), HForm(u)]))))
    if dimension == 2 and len(pts) == 4 and distinct and extra in ({"H": 1}, {"I": 1, "J": 1}):
        # the line XM through the midpoint of PQ: triangles X P M and X M Q of equal areas
        def h(v: str) -> list:
            return [HForm(v)] if "H" in extra else [_b(v, "I", "J")]

        for (x, m), (p, q) in _bisect_roles(pts, rank):
            out.append(Property("bisects", ((x, m), (p, q)), _expr(
                (1, [_b(x, p, m), *h(q)]), (-1, [_b(x, m, q), *h(p)]))))
    if extra == {"H": 2, "Q": 1} and len(pts) == 4:
        for (p, r), (s, t) in _line_pairs(pts, 2, rank):
            if {p, r} == {s, t}:
                continue
            out.append(Property("perpendicular", ((p, r), (s, t)), _expr(
                (1, [HForm(p), HForm(s), QForm(r, t)]), (-1, [HForm(p), HForm(t), QForm(r, s)]),
                (-1, [HForm(r), HForm(s), QForm(p, t)]), (1, [HForm(r), HForm(t), QForm(p, s)]))))
    if (dimension == 2 and extra == {"I": 2, "J": 2} and len(pts) == 8
            and all(m == 2 for x, m in support.items() if x not in extra) and len(set(pts)) == 4):
        a, b, c, d = _sorted(set(pts), rank)
        out.append(Property("concyclic", ((a, b, c, d),), _expr(
            (1, [_b(a, "I", c), _b(a, "J", d), _b(b, "I", d), _b(b, "J", c)]),
            (-1, [_b(a, "I", d), _b(a, "J", c), _b(b, "I", c), _b(b, "J", d)]))))
    return out


def _bisect_roles(pts: Sequence[str], rank) -> list[tuple[tuple[str, str], tuple[str, str]]]:
    """(line XM, segment PQ) for every split of four distinct points into two pairs."""
    return [split for a, b in _line_pairs(pts, 2, rank) for split in ((a, b), (b, a))]


def _harmonic(p: str, q: str, l1: tuple[str, str], l2: tuple[str, str]) -> Property:
    (x, y), (z, w) = l1, l2
    return Property("harmonic", ((p, q), l1, l2), _expr(
        (1, [_b(x, y, p), _b(z, w, q)]), (1, [_b(x, y, q), _b(z, w, p)])))


def with_facts(prop: Property, facts: Facts | None) -> Property:
    """Refine a reading with the hypotheses: harmonic with a midpoint -> parallel."""
    if facts is not None and prop.name == "bisects":
        line, seg = prop.args
        for m, a, b in facts.midpoints:
            if {a, b} == set(seg) and m in line:
                return Property("midpoint", ((m,), seg), prop.expression)
    if facts is None or prop.name != "harmonic":
        return prop
    (p, q), l1, l2 = prop.args
    for m, a, b in facts.midpoints:
        if {a, b} != {p, q}:
            continue
        for on, other in ((l1, l2), (l2, l1)):
            if m in on:
                return Property("parallel", (other, (p, q)), prop.expression)
    return prop


def read(candidates: Sequence[Property], matches: Callable[[BracketExpression], bool],
         facts: Facts | None = None) -> list[Property]:
    """The candidates whose expression ``matches`` (a congruence test), best first."""
    found = [with_facts(c, facts) for c in candidates if matches(c.expression)]
    found.sort(key=lambda c: PRIORITY.index(c.name))
    unique: dict[str, Property] = {}
    for c in found:
        unique.setdefault(str(c), c)
    return list(unique.values())


def interpret(relation: BracketExpression, dimension: int, facts: Facts | None = None,
              order: Sequence[str] | None = None, seed: int = 0,
              samples: int = 8) -> Property | None:
    """The best reading of ``relation`` (``None`` when no property of the table matches).

    Two expressions match when they are proportional as polynomials in the points'
    coordinates, tested on ``samples`` random points mod a 62-bit prime: a false match has
    probability below ``samples``-fold products of ``degree / p`` (negligible).
    """
    if not relation.terms or not relation.is_homogeneous:
        return None
    candidates = candidate_properties(relation.support, dimension, order)
    found = []
    if candidates:
        found = read(candidates, proportional_on_random_points(relation, dimension, seed, samples),
                     facts)
    return found[0] if found else ratio_reading(relation)


def ratio_reading(relation: BracketExpression) -> Property | None:
    """``ratio(T1, T2) = r`` for a binomial ``c1 |T1| h(U1) + c2 |T2| h(U2)`` whose other
    factors ``h`` are all ``H(x)`` or all ``|x I J|`` (= -2i H(x)).

    Dividing by the product of ``H`` over the support turns each term into the normalized
    area (volume) |T| / Π H(t) of its simplex, an affine invariant: the relation says
    area(T1) / area(T2) = -c2 / c1 (signed; 1 for equal areas).
    """
    if len(relation.terms) != 2:
        return None
    simplices = []
    kinds = set()
    for _, m in relation.terms:
        main = []
        for f in m.factors:
            if isinstance(f, HForm):
                kinds.add("H")
            elif isinstance(f, Bracket) and set(CIRCULAR) <= set(f.letters):
                kinds.add("IJ")
            elif isinstance(f, Bracket) and not set(f.letters) & set(CIRCULAR):
                main.append(f)
            else:
                return None
        if len(main) != 1:
            return None
        simplices.append(main[0].letters)
    if len(kinds) != 1:
        return None
    (c1, _), (c2, _) = relation.terms
    q = Fraction(-c2, c1)
    value = str(q.numerator) if q.denominator == 1 else f"{q.numerator}/{q.denominator}"
    return Property("ratio", tuple(simplices), relation, value)


def proportional_on_random_points(relation: BracketExpression, dimension: int, seed: int = 0,
                                  samples: int = 8) -> Callable[[BracketExpression], bool]:
    """A test ``other -> bool``: is ``other`` a non-zero multiple of ``relation`` (mod p)?"""
    p = PRIME_1_MOD_4
    i_unit = sqrt_minus_one(p)
    rng = random.Random(seed)
    names = sorted(relation.points)
    instances = [{n: tuple(rng.randrange(1, p) for _ in range(dimension + 1)) for n in names}
                 for _ in range(samples)]
    base = [relation.evaluate(pt, dimension, i_unit) % p for pt in instances]

    def matches(other: BracketExpression) -> bool:
        if other.points - relation.points:
            return False
        vals = [other.evaluate(pt, dimension, i_unit) % p for pt in instances]
        ref = next((k for k, b in enumerate(base) if b), None)
        if ref is None or not vals[ref]:
            return False
        # proportional iff every 2x2 minor with the reference sample vanishes
        return all((a * vals[ref] - base[ref] * c) % p == 0
                   for a, c in zip(base, vals, strict=True))

    return matches
