"""Exact arithmetic in a tower of algebraic extensions given by a triangular set.

A :class:`Tower` is a triangular set ``q_1(u_1), q_2(u_1, u_2), ...`` over ``Q(t)`` (``t``
the free parameters, ``u_i`` the algebraic variables, ``q_i`` of degree ``r_i`` in ``u_i``
with leading coefficient ``a_i`` in the earlier variables): Wu's characteristic-set view.
Elements are fractions ``num / den`` of ``fmpz_mpoly`` (:class:`Fraction`), kept *reduced*
(degree below ``r_i`` in each ``u_i``, by pseudo-division; the factors ``a_i^k`` it introduces
multiply numerator and denominator alike, so the value on the variety is unchanged where the
``a_i`` do not vanish) and free of common factors (gcd).

On the variety of the triangular set (off the zeros of the leading coefficients and of the
denominators), a fraction whose reduced numerator is the zero polynomial is zero: a proof
that holds on *every* component at once.  When the tower is a field (each ``q_i`` irreducible
over the previous level), the multilinear monomials in the ``u_i`` are a basis, so a non-zero
reduced numerator is a non-zero element; otherwise a non-zero one is inconclusive.

:func:`substitute` evaluates a polynomial at fractions (the values of its variables), with a
common denominator per group of variables sharing one (the coordinates of a point).

>>> import flint
>>> ctx = flint.fmpz_mpoly_ctx.get(("t", "u"), "lex")
>>> t, u = ctx.gens()
>>> tower = Tower(ctx, [(1, u * u - t)])        # u = sqrt(t)
>>> x = tower.normal(Fraction(u + 1, t))          # x = (sqrt(t) + 1) / t
>>> y = tower.normal(substitute(u * u * u, {1: x}, tower))  # x^3 ... not zero
>>> tower.normal(Fraction(u * u - t, ctx.constant(1))).num == 0
True
>>> y.num == 0
False
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import flint

from bracketalg.algebra.polynomials import pseudo_division
from bracketalg.errors import TooExpensiveError

__all__ = ["Element", "Fraction", "Tower", "divide", "substitute"]


@dataclass(frozen=True)
class Fraction:
    """``num / den``, two ``fmpz_mpoly`` of one context (``den`` non-zero)."""

    num: object
    den: object

    @classmethod
    def of(cls, poly) -> Fraction:
        """``poly / 1``."""
        return cls(poly, poly.context().constant(1))

    def cancel(self) -> Fraction:
        """Without the gcd of numerator and denominator (polynomial and integer content), the
        denominator's leading coefficient positive."""
        num, den = self.num, self.den
        if num == 0:
            return Fraction(num, den.context().constant(1))
        g = num.gcd(den)  # flint's gcd includes the integer content, with a positive sign
        if not g.is_one():
            num, den = num / g, den / g
        if den.leading_coefficient() < 0:
            num, den = -num, -den
        return Fraction(num, den)


class Tower:
    """A triangular set: ``relations`` ``(index, q)``, each ``q`` a polynomial of degree at
    least one in variable ``index`` (the algebraic variable) and in earlier ones, bottom
    first.  :meth:`normal` reduces a fraction modulo the set; ``max_terms`` bounds the size
    of what it builds (:class:`~bracketalg.errors.TooExpensiveError`)."""

    def __init__(self, ctx, relations: Sequence[tuple[int, object]] = (), max_terms: int = 400_000):
        self.ctx = ctx
        self.relations: list[tuple[int, object]] = []
        self.max_terms = max_terms
        self.used: set[int] = set()
        for index, q in relations:
            self.add(index, q)

    def add(self, index: int, q) -> None:
        """Adjoin a root of ``q`` (reduced by the relations below it) in variable ``index``."""
        q = self.reduce_poly(q, skip=index)[0]
        if q.degrees()[index] < 1:
            raise ValueError("a relation must involve its variable")
        self.relations.append((index, q.primitive()[1] if hasattr(q, "primitive") else q))

    @property
    def variables(self) -> tuple[int, ...]:
        return tuple(i for i, _ in self.relations)

    def reduce_poly(self, poly, skip: int | None = None):
        """``(r, factors)``: ``prod a_i^k_i poly = r`` modulo the relations, ``r`` reduced;
        ``factors`` the product of the leading-coefficient powers (``1`` when none)."""
        factor = self.ctx.constant(1)
        for index, q in reversed(self.relations):
            if index == skip or poly == 0 or poly.degrees()[index] < q.degrees()[index]:
                continue
            poly, lc_power = pseudo_division(poly, q, index)
            self.used.add(index)
            factor = factor * lc_power
            if len(poly) > self.max_terms:
                raise TooExpensiveError(
                    f"a reduction in the tower exceeds {self.max_terms} terms",
                    estimate=len(poly), limit=self.max_terms, parameter="max_terms")
        return poly, factor

    def normal(self, f: Fraction, cancelled: bool = False) -> Fraction:
        """``f`` with numerator and denominator reduced modulo the relations (both multiplied
        by the same leading-coefficient powers) and cancelled (``cancelled``: ``f`` is, and
        the relations do not change it: no gcd then)."""
        if len(f.num) > self.max_terms or len(f.den) > self.max_terms:
            raise TooExpensiveError(
                f"a value in the tower exceeds {self.max_terms} terms",
                estimate=max(len(f.num), len(f.den)), limit=self.max_terms, parameter="max_terms")
        num, a = self.reduce_poly(f.num)
        den, b = self.reduce_poly(f.den)
        if cancelled and a.is_one() and b.is_one():
            if num == 0:
                return Fraction(num, self.ctx.constant(1))
            out = Fraction(num, den)
            return out if den.leading_coefficient() > 0 else Fraction(-num, -den)
        if not a.is_constant() or a != 1:
            den = den * a
        if not b.is_constant() or b != 1:
            num = num * b
        if (not a.is_constant() and any(a.degrees()[i] for i in self.variables)) or (
                not b.is_constant() and any(b.degrees()[i] for i in self.variables)):
            num, _ = self.reduce_poly(num)
            den, _ = self.reduce_poly(den)
        return Fraction(num, den).cancel()


def substitute(poly, values: Mapping[int, Fraction], tower: Tower | None = None) -> Fraction:
    """``poly`` with variable ``i`` replaced by ``values[i]`` (the others stay), as a reduced
    fraction.  The variables sharing one denominator (equal polynomials) get one common power
    of it: ``b^E poly(a / b)`` with ``E`` the largest degree of a term in them.

    Raises :class:`~bracketalg.errors.TooExpensiveError` past the tower's ``max_terms``.
    """
    ctx = poly.context()
    one = ctx.constant(1)
    if poly.is_constant():
        return Fraction(poly, one)
    support = [i for i, d in enumerate(poly.degrees()) if d > 0 and i in values]
    if not support:
        return Fraction(poly, one)
    dens: list = []
    group: dict[int, int] = {}
    for i in support:
        d = values[i].den
        for k, other in enumerate(dens):
            if other == d:
                group[i] = k
                break
        else:
            group[i] = len(dens)
            dens.append(d)
    terms = poly.to_dict()
    top = [0] * len(dens)
    for exps in terms:
        size = [0] * len(dens)
        for i in support:
            size[group[i]] += exps[i]
        top = [max(a, b) for a, b in zip(top, size, strict=True)]
    powers: dict[tuple[int, int], object] = {}

    def power(base, key, e):
        if e == 0:
            return one
        if (key, e) not in powers:
            powers[(key, e)] = base**e
        return powers[(key, e)]

    limit = tower.max_terms if tower is not None else 400_000
    rest_vars = [i for i in range(ctx.nvars()) if i not in support]
    gens = ctx.gens()
    num = ctx.constant(0)
    for exps, c in terms.items():
        term = one * c
        size = [0] * len(dens)
        for i in support:
            e = exps[i]
            size[group[i]] += e
            if e:
                term = term * power(values[i].num, ("n", i), e)
        for k, d in enumerate(dens):
            if top[k] - size[k]:
                term = term * power(d, ("d", k), top[k] - size[k])
        for i in rest_vars:
            if exps[i]:
                term = term * gens[i] ** exps[i]
        num = num + term
        if len(num) > limit:
            raise TooExpensiveError(f"a substitution exceeds {limit} terms", estimate=len(num),
                                    limit=limit, parameter="max_terms")
    # cancel against each group's denominator separately (cheaper than one gcd with the
    # product): the numerators ``values[i].num`` are prime to their denominators already
    den = one
    for k, d in enumerate(dens):
        e = top[k]
        while e and num != 0 and not d.is_constant():
            g = num.gcd(d)
            if g.is_constant():
                break
            num, d_left = num / g, d / g
            den, e = den * d_left, e - 1
            while e and num != 0:  # the rest of this power: divide while g divides
                q, r = divmod(num, g)
                if r != 0:
                    break
                num, den, e = q, den * d_left, e - 1
        if e:
            den = den * power(d, ("d", k), e)
    out = Fraction(num, den)
    return tower.normal(out) if tower is not None else out.cancel()


def divide(a: Fraction, b: Fraction, tower: Tower | None = None) -> Fraction:
    """``a / b`` for cancelled fractions: the gcds of the numerators and of the denominators
    taken separately (smaller than one of the products)."""
    if b.num == 0:
        raise ZeroDivisionError("division by a zero fraction")
    g1, g2 = a.num.gcd(b.num), a.den.gcd(b.den)
    out = Fraction((a.num / g1) * (b.den / g2), (a.den / g2) * (b.num / g1))
    if tower is None:
        return out.cancel() if out.den.leading_coefficient() < 0 else out
    return tower.normal(out, cancelled=True)


class Element:
    """An element of a :class:`Tower`'s fraction field (a reduced, cancelled
    :class:`Fraction`) with ring operations, so that formulas written for numbers (brackets,
    determinants) evaluate structurally: each bracket is cancelled before the products, much
    smaller than the expanded polynomial substituted at once.  ``rules``: the names of what
    the value rests on (merged by every operation).  Division is by a non-zero element
    (``ZeroDivisionError`` otherwise).

    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("t", "u"), "lex")
    >>> t, u = ctx.gens()
    >>> tower = Tower(ctx, [(1, u * u - t)])
    >>> x = Element(tower, Fraction.of(u))
    >>> (x * x - Element(tower, Fraction.of(t))) == 0, (x + 1) * (x - 1) == t - 1
    (True, True)
    """

    __slots__ = ("rules", "tower", "value")

    def __init__(self, tower: Tower, value: Fraction, rules: frozenset = frozenset()):
        self.tower, self.value, self.rules = tower, value, rules

    def _lift(self, other) -> Element:
        if isinstance(other, Element):
            return other
        if isinstance(other, flint.fmpq):  # a rational: num / den
            ctx = self.tower.ctx
            return Element(self.tower, Fraction(ctx.constant(other.p), ctx.constant(other.q)))
        return Element(self.tower, Fraction.of(self.tower.ctx.constant(0) + other))

    def __add__(self, other) -> Element:
        o = self._lift(other)
        a, b = self.value, o.value
        if a.num == 0:
            return Element(self.tower, b, self.rules | o.rules)
        if b.num == 0:
            return Element(self.tower, a, self.rules | o.rules)
        g = a.den.gcd(b.den)
        num = a.num * (b.den / g) + b.num * (a.den / g)
        den = a.den * (b.den / g)
        if num != 0 and not g.is_one():
            h = num.gcd(g)
            if not h.is_one():
                num, den = num / h, den / h
        return Element(self.tower, self.tower.normal(Fraction(num, den), cancelled=True),
                       self.rules | o.rules)

    __radd__ = __add__

    def __neg__(self) -> Element:
        return Element(self.tower, Fraction(-self.value.num, self.value.den), self.rules)

    def __sub__(self, other) -> Element:
        return self + (-self._lift(other))

    def __rsub__(self, other) -> Element:
        return self._lift(other) - self

    def __mul__(self, other) -> Element:
        o = self._lift(other)
        a, b = self.value, o.value
        g1, g2 = a.num.gcd(b.den), b.num.gcd(a.den)
        out = Fraction((a.num / g1) * (b.num / g2), (a.den / g2) * (b.den / g1))
        return Element(self.tower, self.tower.normal(out, cancelled=True), self.rules | o.rules)

    __rmul__ = __mul__

    def __truediv__(self, other) -> Element:
        o = self._lift(other)
        return Element(self.tower, divide(self.value, o.value, self.tower), self.rules | o.rules)

    def __pow__(self, e: int) -> Element:
        v = self.value  # a cancelled fraction's powers are cancelled
        return Element(self.tower, self.tower.normal(Fraction(v.num**e, v.den**e), cancelled=True),
                       self.rules)

    def __eq__(self, other) -> bool:
        d = self - other
        return d.value.num == 0

    def __ne__(self, other) -> bool:
        return not self == other

    __hash__ = None  # type: ignore[assignment]

