"""Grassmann–Cayley expressions and their expansion into brackets with ``H`` and ``Q``.

In the Grassmann–Cayley algebra of a space of rank n (n = 3 for the plane, 4 for space) a
point is a vector (step 1), the *join* ``a b`` of k points is the extensor of their span
(step k: a line, a plane) and the *meet* ``A ∧ B`` of extensors of steps k, l with
k + l >= n is their intersection (step k + l - n).  An extensor of step n is a scalar, the
bracket.  The affine and Euclidean structures enter as hyperplanes (covectors, step n - 1):

* :class:`Infinity` -- ``H``, the line (plane) at infinity: ``P ∧ H = H(P)``;
* :class:`Polar` -- ``Q(P)``, the hyperplane ``x -> Q(x, P)`` (the polar of P with respect
  to the absolute quadric, a plane through the coordinate origin);

and as two metric scalars: :class:`Metric` ``Q(u, v)`` on two points (in space) and
:class:`LineMetric` ``Q*(l, m)``, the dual metric on two planar lines through the circular
points ``I``, ``J``: ``|l I| |m J| + |l J| |m I|`` (Laguerre).  In the plane with ``I``,
``J`` the line at infinity is the join ``I J``.

:func:`expand` turns a scalar expression into a :class:`~bracketalg.geometry.brackets.
BracketExpression` by the classical rules (Sturmfels, *Algorithms in Invariant Theory*,
3.3; Hongbo Li, *Invariant Algebras and Geometric Reasoning*, 2.3): the shuffle formula for
the meet of two joins,

    (a1 ... ak) ∧ (b1 ... bl) = Σ_S sign(S, S') |a_S b1 ... bl| a_S'      (|S| = n - l),

and its Laplace analogue for the meet of a join with hyperplanes φ1 ∧ ... ∧ φm,
``Σ_S sign(S, S') det(φ_i(a_j))_{j in S} a_S'`` (|S| = m).  :func:`exact_ratio` compares two
bracket expressions exactly, as polynomials in generic homogeneous coordinates (flint): by the
first fundamental theorem this is equality modulo the Grassmann–Plücker (and Cramer) identities.

>>> e = Bracketed(Join((Meet((line("A", "B"), line("C", "D"))), Point("E"), Point("F"))))
>>> str(e)
'[(A B ∧ C D) E F]'
>>> str(expand(e, 2))
'|A C D| |B E F| - |A E F| |B C D|'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from itertools import combinations, permutations
from typing import Union

import flint

from bracketalg.geometry.brackets import (
    CIRCULAR,
    Bracket,
    BracketExpression,
    Factor,
    HForm,
    Monomial,
    QForm,
    canonical_factors,
)

__all__ = [
    "Point", "Join", "Meet", "Infinity", "Polar", "Midpoint", "Harmonic",
    "Bracketed", "Metric", "LineMetric",
    "CayleyProduct", "Node", "Scalar", "UnsupportedExpression", "line", "expand", "exact_ratio",
    "leaf_letters",
]


class UnsupportedExpression(ValueError):
    """A Grassmann–Cayley expression outside what :func:`expand` handles (a meet of too small
    steps, a join with a hyperplane, a metric on a non-point)."""


@dataclass(frozen=True)
class Point:
    """A point (a leaf; ``I``, ``J`` are the circular points in the plane)."""

    name: str

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Join:
    """The join (span) of its parts."""

    parts: tuple

    def __str__(self) -> str:
        return " ".join(_inner(p) for p in self.parts)


@dataclass(frozen=True)
class Meet:
    """The meet (intersection) of its parts, left to right."""

    parts: tuple

    def __str__(self) -> str:
        return " ∧ ".join(_inner(p, meet=True) for p in self.parts)


@dataclass(frozen=True)
class Infinity:
    """``H``: the hyperplane at infinity (a covector, step n - 1)."""

    def __str__(self) -> str:
        return "H"


@dataclass(frozen=True)
class Polar:
    """``Q(P)``: the hyperplane ``x -> Q(x, P)`` (a covector, step n - 1)."""

    point: str

    def __str__(self) -> str:
        return f"Q({self.point})"


@dataclass(frozen=True)
class Midpoint:
    """The midpoint of two points, ``H(b) a + H(a) b`` (affine Grassmann–Cayley algebra,
    Li 2008, 2.6); with ``circular`` the line at infinity is ``I J``: ``|b I J| a + |a I J| b``."""

    first: str
    second: str
    circular: bool = False

    def __str__(self) -> str:
        return f"mid({self.first}, {self.second})"


@dataclass(frozen=True)
class Harmonic:
    """The harmonic conjugate of ``l ∩ p q`` with respect to p, q: ``|l q| p + |l p| q``
    (``l`` a planar line, a join of two points)."""

    first: str
    second: str
    line: object

    def __str__(self) -> str:
        return f"harm({self.first}, {self.second}; {self.line})"


@dataclass(frozen=True)
class Bracketed:
    """A scalar: a join of total step n, or a meet of total step 0, written ``[...]``."""

    node: object

    def __str__(self) -> str:
        return f"[{self.node}]"


@dataclass(frozen=True)
class Metric:
    """``Q(u, v)``: the metric on two points (step 1 each)."""

    first: object
    second: object

    def __str__(self) -> str:
        return f"Q({self.first}, {self.second})"


@dataclass(frozen=True)
class LineMetric:
    """``Q*(l, m)``: the dual metric on two planar lines, ``|l I| |m J| + |l J| |m I|``."""

    first: object
    second: object

    def __str__(self) -> str:
        return f"Q*({self.first}, {self.second})"


Node = Union[Point, Join, Meet, Infinity, Polar, Midpoint, Harmonic]
Scalar = Union[Bracketed, Metric, LineMetric]


@dataclass(frozen=True)
class CayleyProduct:
    """A product of scalar Grassmann–Cayley factors."""

    factors: tuple

    def __str__(self) -> str:
        return " ".join(str(f) for f in self.factors)


def _inner(node, meet: bool = False) -> str:
    text = str(node)
    if isinstance(node, Meet) or (meet and isinstance(node, Join) and len(node.parts) > 1
                                  and any(not isinstance(p, Point) for p in node.parts)):
        return f"({text})"
    if isinstance(node, Join) and any(isinstance(p, Meet) for p in node.parts):
        return f"({text})"
    return text


def line(a: str, b: str) -> Join:
    """The join of two named points."""
    return Join((Point(a), Point(b)))


def leaf_letters(expr) -> list[str]:
    """The letters of an expression with multiplicity, as in a bracket monomial's support
    (``H`` for :class:`Infinity`, ``Q`` and the point for :class:`Polar` and :class:`Metric`,
    ``I``, ``J`` for :class:`LineMetric`)."""
    if isinstance(expr, Point):
        return [expr.name]
    if isinstance(expr, Infinity):
        return ["H"]
    if isinstance(expr, Polar):
        return ["Q", expr.point]
    if isinstance(expr, Midpoint):
        return [expr.first, expr.second, *(CIRCULAR if expr.circular else ("H",))]
    if isinstance(expr, Harmonic):
        return [expr.first, expr.second, *leaf_letters(expr.line)]
    if isinstance(expr, (Join, Meet)):
        return [x for p in expr.parts for x in leaf_letters(p)]
    if isinstance(expr, Bracketed):
        return leaf_letters(expr.node)
    if isinstance(expr, Metric):
        return ["Q", *leaf_letters(expr.first), *leaf_letters(expr.second)]
    if isinstance(expr, LineMetric):
        return ["I", "J", *leaf_letters(expr.first), *leaf_letters(expr.second)]
    if isinstance(expr, CayleyProduct):
        return [x for f in expr.factors for x in leaf_letters(f)]
    raise TypeError(f"not a Grassmann–Cayley expression: {expr!r}")


# -- expansion ------------------------------------------------------------------------------
# A polynomial is {canonical factor tuple: int}; an extensor combination maps a key to a
# polynomial: ("J", letters) for the join of the letters (step len(letters); () is the
# scalar 1) or ("D", forms) for the meet of hyperplanes (step n - len(forms)); a form is
# ("H",) or ("Q", point).

Poly = dict
_ONE: tuple = ()


def _pmul(a: Poly, b: Poly) -> Poly:
    out: Poly = {}
    for fa, ca in a.items():
        for fb, cb in b.items():
            sign, fs = canonical_factors(fa + fb)
            if sign:
                out[fs] = out.get(fs, 0) + sign * ca * cb
    return {k: v for k, v in out.items() if v}


def _padd(into: Poly, a: Poly, scale: int = 1) -> None:
    for k, v in a.items():
        into[k] = into.get(k, 0) + scale * v
        if not into[k]:
            del into[k]


def _factor_poly(factor: Factor, coefficient: int = 1) -> Poly:
    sign, fs = canonical_factors((factor,))
    return {fs: sign * coefficient} if sign else {}


def _ext_add(into: dict, key, poly: Poly, scale: int = 1) -> None:
    cur = into.setdefault(key, {})
    _padd(cur, poly, scale)
    if not cur:
        del into[key]


def _perm_sign(seq: Sequence[int]) -> int:
    sign, seen = 1, list(seq)
    for i in range(len(seen)):
        for j in range(i + 1, len(seen)):
            if seen[i] > seen[j]:
                sign = -sign
    return sign


def _step(key, n: int) -> int:
    return len(key[1]) if key[0] == "J" else n - len(key[1])


class _Expander:
    def __init__(self, n: int, circular: bool):
        self.n, self.circular = n, circular

    def node(self, node) -> dict:
        if isinstance(node, Point):
            return {("J", (node.name,)): {_ONE: 1}}
        if isinstance(node, Infinity):
            if self.circular:  # the line at infinity of the Euclidean plane is I J
                return {("J", CIRCULAR): {_ONE: 1}}
            return {("D", (("H",),)): {_ONE: 1}}
        if isinstance(node, Polar):
            return {("D", (("Q", node.point),)): {_ONE: 1}}
        if isinstance(node, Midpoint):
            a, b = node.first, node.second
            if a == b or {a, b} & set(CIRCULAR):
                raise UnsupportedExpression(f"{node}: two distinct real points needed")
            if node.circular:
                def weight(x: str) -> Poly:
                    return _factor_poly(Bracket((x, *CIRCULAR)))
            else:
                def weight(x: str) -> Poly:
                    return _factor_poly(HForm(x))
            return {("J", (a,)): weight(b), ("J", (b,)): weight(a)}
        if isinstance(node, Harmonic):
            ln = self.node(node.line)
            out: dict = {}
            for mine, other in ((node.first, node.second), (node.second, node.first)):
                weight = self.join(ln, {("J", (other,)): {_ONE: 1}})
                if any(k != ("J", ()) for k in weight):
                    raise UnsupportedExpression(f"{node}: the line must be planar")
                for poly in weight.values():
                    _ext_add(out, ("J", (mine,)), poly)
            return out
        if isinstance(node, Join):
            acc = self.node(node.parts[0])
            for part in node.parts[1:]:
                acc = self.join(acc, self.node(part))
            return acc
        if isinstance(node, Meet):
            acc = self.node(node.parts[0])
            for part in node.parts[1:]:
                acc = self.meet(acc, self.node(part))
            return acc
        raise UnsupportedExpression(f"{node} is not an extensor expression")

    def join(self, a: dict, b: dict) -> dict:
        out: dict = {}
        for ka, pa in a.items():
            for kb, pb in b.items():
                if ka[0] != "J" or kb[0] != "J":
                    raise UnsupportedExpression("a join with a hyperplane")
                letters = ka[1] + kb[1]
                if len(letters) > self.n:
                    raise UnsupportedExpression(f"a join of step {len(letters)} > {self.n}")
                if len(set(letters)) < len(letters):
                    continue
                prod = _pmul(pa, pb)
                if len(letters) == self.n:
                    _ext_add(out, ("J", ()), _pmul(prod, _factor_poly(Bracket(letters))))
                else:
                    _ext_add(out, ("J", letters), prod)
        return out

    def meet(self, a: dict, b: dict) -> dict:
        out: dict = {}
        n = self.n
        for ka, pa in a.items():
            for kb, pb in b.items():
                sa, sb = _step(ka, n), _step(kb, n)
                if sa + sb < n:
                    raise UnsupportedExpression(f"a meet of steps {sa} and {sb} < {n}")
                coeff = _pmul(pa, pb)
                if ka[0] == "J" and kb[0] == "J":
                    self._shuffle(out, ka[1], kb[1], coeff)
                elif ka[0] == "J":
                    self._laplace(out, ka[1], kb[1], coeff, 1)
                elif kb[0] == "J":
                    sign = -1 if ((n - sa) * (n - sb)) % 2 else 1
                    self._laplace(out, kb[1], ka[1], coeff, sign)
                else:
                    forms = ka[1] + kb[1]
                    if len(forms) >= n:
                        raise UnsupportedExpression("a meet of n hyperplanes")
                    _ext_add(out, ("D", forms), coeff)
        return out

    def _shuffle(self, out: dict, a: tuple, b: tuple, coeff: Poly) -> None:
        k, size = len(a), self.n - len(b)
        for s in combinations(range(k), size):
            rest = tuple(j for j in range(k) if j not in s)
            sign = _perm_sign(s + rest)
            letters = tuple(a[j] for j in s) + b
            if len(set(letters)) < len(letters):
                continue
            term = _pmul(coeff, _factor_poly(Bracket(letters), sign))
            if term:
                _ext_add(out, ("J", tuple(a[j] for j in rest)), term)

    def _laplace(self, out: dict, a: tuple, forms: tuple, coeff: Poly, sign0: int) -> None:
        k, m = len(a), len(forms)
        for s in combinations(range(k), m):
            rest = tuple(j for j in range(k) if j not in s)
            sign = sign0 * _perm_sign(s + rest)
            det: Poly = {}
            for perm in permutations(range(m)):
                term: Poly = {_ONE: _perm_sign(perm) * sign}
                for i, j in enumerate(perm):
                    term = _pmul(term, self._form(forms[i], a[s[j]]))
                _padd(det, term)
            term = _pmul(coeff, det)
            if term:
                _ext_add(out, ("J", tuple(a[j] for j in rest)), term)

    @staticmethod
    def _form(form: tuple, letter: str) -> Poly:
        if letter in CIRCULAR:
            raise UnsupportedExpression("H or Q applied to a circular point")
        return _factor_poly(HForm(letter) if form[0] == "H" else QForm(letter, form[1]))

    def scalar(self, expr) -> Poly:
        if isinstance(expr, CayleyProduct):
            acc: Poly = {_ONE: 1}
            for f in expr.factors:
                acc = _pmul(acc, self.scalar(f))
            return acc
        if isinstance(expr, Bracketed):
            comb = self.node(expr.node)
            if any(k != ("J", ()) for k in comb):
                raise UnsupportedExpression(f"{expr} is not a scalar")
            return comb.get(("J", ()), {})
        if isinstance(expr, Metric):
            u, v = self.node(expr.first), self.node(expr.second)
            out: Poly = {}
            for ku, pu in u.items():
                for kv, pv in v.items():
                    if ku[0] != "J" or kv[0] != "J" or len(ku[1]) != 1 or len(kv[1]) != 1:
                        raise UnsupportedExpression(f"Q of a non-point in {expr}")
                    _padd(out, _pmul(_pmul(pu, pv), _factor_poly(QForm(ku[1][0], kv[1][0]))))
            return out
        if isinstance(expr, LineMetric):
            lines = []
            for side in (expr.first, expr.second):
                comb = self.node(side)
                if any(k[0] != "J" or len(k[1]) != self.n - 1 for k in comb):
                    raise UnsupportedExpression(f"Q* of a non-line in {expr}")
                lines.append(comb)
            out = {}
            for (ka, pa), (kb, pb) in ((x, y) for x in lines[0].items() for y in lines[1].items()):
                base = _pmul(pa, pb)
                for i, j in (("I", "J"), ("J", "I")):
                    _padd(out, _pmul(base, _pmul(_factor_poly(Bracket(ka[1] + (i,))),
                                                 _factor_poly(Bracket(kb[1] + (j,))))))
            return out
        raise UnsupportedExpression(f"{expr} is not a scalar expression")


def expand(expr, dimension: int) -> BracketExpression:
    """The bracket expression (brackets, ``H(P)``, ``Q(P, R)``) of a scalar expression.

    Parameters
    ----------
    expr : Bracketed, Metric, LineMetric or CayleyProduct
        The Grassmann–Cayley expression.
    dimension : int
        2 (plane, rank 3) or 3 (space, rank 4).  In the plane, :class:`Infinity` is the line
        ``I J`` when the expression uses the circular points, else the covector ``H``.

    Returns
    -------
    BracketExpression
        The expansion, canonical (letters sorted in brackets, like terms merged).

    Raises
    ------
    UnsupportedExpression
        For a meet of too small steps, a join with a hyperplane, or a non-scalar.

    Examples
    --------
    >>> str(expand(Metric(Meet((line("A", "B"), Infinity())),
    ...                   Meet((line("C", "D"), Infinity()))), 3))
    'H(A) H(C) Q(B, D) - H(A) H(D) Q(B, C) - H(B) H(C) Q(A, D) + H(B) H(D) Q(A, C)'
    """
    if dimension not in (2, 3):
        raise ValueError(f"dimension must be 2 or 3, not {dimension}")
    circular = dimension == 2 and bool(set(CIRCULAR) & set(leaf_letters(expr)))
    poly = _Expander(dimension + 1, circular).scalar(expr)
    terms = tuple((c, Monomial(fs)) for fs, c in poly.items() if c)
    return BracketExpression(terms).canonical()


# -- exact comparison -----------------------------------------------------------------------

def exact_ratio(a: BracketExpression, b: BracketExpression, dimension: int) -> Fraction | None:
    """``c`` with ``a = c b`` as polynomials in generic homogeneous coordinates, or ``None``.

    Every point gets ``dimension + 1`` independent variables (so the test is modulo exactly
    the identities of the bracket ring: Grassmann–Plücker, Cramer); with ``I``, ``J`` the
    comparison is in QQ[coordinates, i] / (i^2 + 1).  Exact (flint ``fmpq_mpoly``).

    Examples
    --------
    >>> from bracketalg.geometry.brackets import parse_bracket_expression as p
    >>> exact_ratio(p("|A B C| |A D E| - |A B D| |A C E|"), p("|A B E| |A C D|"), 2)
    Fraction(-1, 1)
    """
    if not a.terms or not b.terms:
        return None
    names = sorted(a.points | b.points)
    if set(a.points) != set(b.points):
        return None
    k = dimension + 1
    variables = [f"x{j}_{i}" for j in range(len(names)) for i in range(k)] + ["i"]
    ctx = flint.fmpq_mpoly_ctx.get(tuple(variables), "degrevlex")
    gens = ctx.gens()
    coords: Mapping = {n: gens[j * k:(j + 1) * k] for j, n in enumerate(names)}
    i_unit = gens[-1]
    circular = bool(set(CIRCULAR) & (a.letters | b.letters))
    pa = a.evaluate(coords, dimension, i_unit if circular else None)
    pb = b.evaluate(coords, dimension, i_unit if circular else None)
    if circular:
        pa, pb = pa % (i_unit * i_unit + 1), pb % (i_unit * i_unit + 1)
    if pa == 0 or pb == 0:
        return None
    ca, cb = pa.coeffs()[0], pb.coeffs()[0]
    if pa * cb != pb * ca:
        return None
    q = flint.fmpq(ca) / flint.fmpq(cb)
    return Fraction(int(q.p), int(q.q))
