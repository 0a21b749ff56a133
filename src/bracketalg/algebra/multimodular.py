"""Exact zero tests of rational functions by images modulo several primes, with a proved bound.

A value built by ring operations and divisions (a *straight-line program*) from inputs that
are fractions ``num / den`` of integer polynomials is a fraction ``N / D`` of integer
polynomials when no cancellation is made: ``(a/b) + (c/d) = (ad + cb) / (bd)``,
``(a/b)(c/d) = (ac) / (bd)``, ``(a/b) / (c/d) = (ad) / (bc)``.  :class:`ModValue` carries, for
that uncancelled fraction, integers ``bn``, ``bd`` with ``||N||_1 <= 2**bn`` and
``||D||_1 <= 2**bd`` (``||f g||_1 <= ||f||_1 ||g||_1``, ``||f + g||_1 <= ||f||_1 + ||g||_1``;
integers, so no rounding), and the *image* of the value in the field
``K_p = GF(p)(t)[i] / (i^2 + 1)`` (``p = 3 mod 4``, so ``i^2 + 1`` is irreducible and ``K_p``
is a field), as a fraction of ``nmod_mpoly`` that *is* cancelled (gcds mod p keep it small).

**Why a zero image modulo enough primes is a proof.**  Reduction mod p is a ring map
``Z[t][i]/(i^2+1) -> GF(p)[t][i]/(i^2+1)`` (a domain for ``p = 3 mod 4``).  By induction over
the program, as long as every input denominator and every divisor has a non-zero image
(checked: :class:`UnluckyPrime` otherwise), the uncancelled denominator ``D`` has a non-zero
image and the computed image ``n_p / d_p`` equals ``N mod p / D mod p`` in ``K_p``: so
``n_p = 0`` iff ``p`` divides every coefficient of ``N``.  If that holds for primes whose
product exceeds ``2**bn >= ||N||_inf``, every coefficient of ``N`` is a multiple of that
product and smaller than it in absolute value: ``N = 0``, the value is zero in ``Q(t)(i)``.
Conversely a non-zero image at one prime shows ``N != 0``: the value is not zero.

The denominators are fractions whose ``den`` is non-zero as a polynomial over ``Z``; so is
``D``: the zero verdict is about the rational function, under the non-vanishing of the
inputs' denominators (the caller's non-degeneracy conditions).

>>> import flint
>>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y", "i"), "lex")
>>> x, y, i = ctx.gens()
>>> ring = ModRing(ctx, prime(0), imaginary=2)
>>> a, b = ring.lift(x, ctx.constant(1)), ring.lift(y, x + 1)   # x and y / (x + 1)
>>> e = (a + b) * (a - b) - (a * a - b * b)
>>> e.is_zero(), ((a + ring.imaginary_unit()) ** 2 - (a * a - 1)).is_zero()
(True, False)
>>> zero_test(lambda r: [(r.lift(x, ctx.constant(1)) + r.lift(y, x + 1)) ** 2
...                      - r.lift(x * x, ctx.constant(1))
...                      - 2 * r.lift(x * y, x + 1) - r.lift(y * y, (x + 1) ** 2)], ctx).zero
True
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

import flint
import numpy as np

from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import TooExpensiveError

__all__ = [
    "Bounds",
    "ModRing",
    "ModValue",
    "UnluckyPrime",
    "ZeroTest",
    "norm_bits",
    "prime",
    "shared_bounds",
    "substitute_bounds",
    "zero_test",
]

_PRIMES: dict[int, list[int]] = {}  # bits -> the primes found so far, descending


def prime(k: int, bits: int = 62) -> int:
    """The ``k``-th prime below ``2**bits`` that is ``3 mod 4`` (descending; primality proved
    by flint's ``fmpz.is_prime``): -1 is not a square mod such a prime, so GF(p)[i]/(i^2 + 1)
    is the field GF(p^2).

    >>> prime(0, 31), prime(1, 31)
    (2147483647, 2147483587)
    """
    found = _PRIMES.setdefault(bits, [])
    c = found[-1] - 4 if found else (1 << bits) - 1  # 2**bits - 1 = 3 mod 4
    while len(found) <= k:
        if flint.fmpz(c).is_prime():
            found.append(c)
        c -= 4
    return found[k]


def norm_bits(poly) -> int:
    """The least ``b`` with ``||poly||_1 <= 2**b`` (0 for the zero polynomial)."""
    total = sum(abs(int(c)) for c in poly.coeffs())
    return max(total - 1, 0).bit_length() if total else 0


class UnluckyPrime(Exception):
    """An input denominator or a divisor vanishes modulo the prime: try another one."""


class Bounds:
    """Proved bounds of an uncancelled integer fraction ``N / D`` (see the module): bits
    ``bn``, ``bd`` with ``||N||_1 <= 2**bn``, ``||D||_1 <= 2**bd``; per variable of the
    context, degrees ``gn[j] >= deg_j N``, ``gd[j] >= deg_j D`` (numpy vectors; the imaginary
    unit counts as a constant: its degree stays 0, the reduction modulo ``i^2 + 1`` changes no
    other degree); total degrees ``tn >= deg N``, ``td >= deg D`` in the other variables.

    The rules are those of the fractions: ``a/b + c/d = (ad + cb) / (bd)``:
    ``deg_j(ad + cb) <= max(deg_j a + deg_j d, deg_j c + deg_j b)``, ``deg_j(bd) = deg_j b +
    deg_j d`` (a product's degree is at most the sum in any grading); likewise for ``*``
    and ``/``.  So the degree bounds hold for the same ``N`` whose coefficients ``bn`` bounds.
    """

    __slots__ = ("bd", "bn", "gd", "gn", "td", "tn")

    def __init__(self, bn: int, bd: int, gn, gd, tn: int, td: int):
        self.bn, self.bd, self.gn, self.gd, self.tn, self.td = bn, bd, gn, gd, tn, td

    @classmethod
    def constant(cls, nvars: int, bn: int = 0, bd: int = 0) -> Bounds:
        z = np.zeros(nvars, dtype=np.int64)
        return cls(bn, bd, z, z, 0, 0)

    @classmethod
    def of(cls, num, den, imaginary: int | None, bits: tuple[int, int] | None = None) -> Bounds:
        """The bounds of the fraction ``num / den`` of ``fmpz_mpoly`` (taken as it is)."""
        bn, bd = bits if bits is not None else (norm_bits(num), norm_bits(den))
        gn, tn = _degrees(num, imaginary)
        gd, td = _degrees(den, imaginary)
        return cls(bn, bd, gn, gd, tn, td)

    def __add__(self, o: Bounds) -> Bounds:
        return Bounds(max(self.bn + o.bd, o.bn + self.bd) + 1, self.bd + o.bd,
                      np.maximum(self.gn + o.gd, o.gn + self.gd), self.gd + o.gd,
                      max(self.tn + o.td, o.tn + self.td), self.td + o.td)

    def __mul__(self, o: Bounds) -> Bounds:
        return Bounds(self.bn + o.bn, self.bd + o.bd, self.gn + o.gn, self.gd + o.gd,
                      self.tn + o.tn, self.td + o.td)

    def __truediv__(self, o: Bounds) -> Bounds:
        return Bounds(self.bn + o.bd, self.bd + o.bn, self.gn + o.gd, self.gd + o.gn,
                      self.tn + o.td, self.td + o.tn)

    def __repr__(self) -> str:
        return (f"Bounds(bits {self.bn}/{self.bd}, degrees {self.gn.tolist()}/"
                f"{self.gd.tolist()}, total {self.tn}/{self.td})")


def _degrees(poly, imaginary: int | None) -> tuple[np.ndarray, int]:
    """Per-variable and total degrees of ``poly``, the imaginary unit's counted as 0."""
    n = poly.context().nvars()
    if poly == 0:
        return np.zeros(n, dtype=np.int64), 0
    exps = np.array(poly.monoms(), dtype=np.int64).reshape(-1, n)
    if imaginary is not None:
        exps[:, imaginary] = 0
    return exps.max(axis=0), int(exps.sum(axis=1).max())


def substitute_bounds(poly, values: Mapping, imaginary: int | None):
    """The bounds of the uncancelled fraction ``b^E poly(a / b)`` of
    :meth:`ModRing.substitute` (``values``: variable index -> a value with ``bounds`` and
    ``tag``), with the support, the terms, and per tag ``(E, bd, gd, td)``.

    ``||num||_1 <= sum_terms |c| prod 2^(bn_i e_i) prod 2^(bd_k (E_k - size_k))`` with
    ``E_k`` the largest degree of a term in the variables of group ``k``; the degrees the
    same way: per term, ``sum_i e_i gn_i + sum_k (E_k - size_k) gd_k`` plus the exponents of
    the variables that stay; the denominator ``prod_k b_k^E_k``."""
    n = poly.context().nvars()
    terms = poly.to_dict()
    support = [i for i, d in enumerate(poly.degrees()) if d > 0 and i in values]
    if not support:
        return Bounds.of(poly, poly.context().constant(1), imaginary), {}, support, terms
    keys = np.array(list(terms), dtype=np.int64).reshape(-1, n)
    exps = keys[:, support]
    rest = keys.copy()
    rest[:, support] = 0
    if imaginary is not None:
        rest[:, imaginary] = 0
    cbits = np.array([abs(int(c)).bit_length() for c in terms.values()], dtype=np.int64)
    vals = [values[i] for i in support]
    groups: dict = {}
    for k, v in enumerate(vals):
        groups.setdefault(v.tag if v.tag is not None else ("own", support[k]), []).append(k)
    bits = cbits + exps @ np.array([v.bounds.bn for v in vals], dtype=np.int64)
    degs = rest + exps @ np.array([v.bounds.gn for v in vals], dtype=np.int64)
    tot = rest.sum(axis=1) + exps @ np.array([v.bounds.tn for v in vals], dtype=np.int64)
    powers, bd, gd, td = {}, 0, np.zeros(n, dtype=np.int64), 0
    for key, cols in groups.items():
        size = exps[:, cols].sum(axis=1)
        top = int(size.max())
        b = vals[cols[0]].bounds  # the group's shared denominator
        bits = bits + b.bd * (top - size)
        degs = degs + np.outer(top - size, b.gd)
        tot = tot + b.td * (top - size)
        bd, gd, td = bd + b.bd * top, gd + b.gd * top, td + b.td * top
        powers[key] = (top, b.bd, b.gd, b.td)
    bn = int(bits.max()) + max(len(terms) - 1, 0).bit_length()
    return Bounds(bn, bd, degs.max(axis=0), gd, int(tot.max()), td), powers, support, terms


def shared_bounds(q, q_pow: dict, parts: list) -> tuple[Bounds, list[Bounds]]:
    """The bounds of a rule's values ``x_j = P_j / Q`` over one uncancelled denominator:
    ``q`` and ``parts`` (``(value, powers)`` of :meth:`ModRing.substitute` for ``Q`` and each
    ``P_j``) give ``x_j = (num_j prod b_k^(M_k - E_kj)) / (num_Q prod b_k^(M_k - E_kQ))``, ``M_k``
    the largest power of group ``k``'s denominator ``b_k`` over them.  Returns the
    denominator's bounds (as a :class:`Bounds` whose numerator part is unused) and each
    ``x_j``'s."""
    keys = set(q_pow).union(*(pw for _, pw in parts))
    width = {k: (q_pow.get(k) or next(pw[k] for _, pw in parts if k in pw))[1:] for k in keys}
    top = {k: max([q_pow.get(k, (0,))[0]] + [pw.get(k, (0,))[0] for _, pw in parts])
           for k in keys}

    def grown(b: Bounds, pw: dict) -> tuple[int, np.ndarray, int]:
        bits, degs, tot = b.bn, b.gn, b.tn
        for k in keys:
            e = top[k] - pw.get(k, (0,))[0]
            bits, degs, tot = bits + e * width[k][0], degs + e * width[k][1], tot + e * width[k][2]
        return bits, degs, tot

    bd, gd, td = grown(q.bounds, q_pow)
    out = []
    for a, pw in parts:
        bn, gn, tn = grown(a.bounds, pw)
        out.append(Bounds(bn, bd, gn, gd, tn, td))
    return Bounds(0, bd, gd * 0, gd, 0, td), out


class ModRing:
    """Images modulo ``p`` of fractions of ``ctx`` (an ``fmpz_mpoly_ctx``); ``imaginary``: the
    index of the variable ``i`` with ``i^2 + 1 = 0`` (None: no such variable)."""

    def __init__(self, ctx, p: int, imaginary: int | None = None):
        if p % 4 != 3:
            raise ValueError("the prime must be 3 mod 4 (i^2 + 1 irreducible)")
        self.p, self.zctx = p, ctx
        self.ctx = flint.nmod_mpoly_ctx.get(ctx.names(), modulus=p, ordering=ctx.ordering())
        self.one = self.ctx.constant(1)
        self.imag = imaginary
        if imaginary is not None:
            g = self.ctx.gens()[imaginary]
            self._rel = g * g + 1

    def image(self, poly):
        """``poly`` (an ``fmpz_mpoly``) modulo ``p`` (and ``i^2 + 1``)."""
        p = self.p  # coefficients reduced here: from_dict keeps the zero ones (a false non-zero)
        terms = {k: r for k, c in poly.to_dict().items() if (r := int(c) % p)}
        return self.reduce(self.ctx.from_dict(terms))

    def reduce(self, f):
        """``f`` modulo ``i^2 + 1`` (the remainder of the division by it: degree < 2 in ``i``,
        whatever the monomial order, since ``i^2`` is the leading monomial)."""
        if self.imag is None or f.degrees()[self.imag] < 2:
            return f
        return divmod(f, self._rel)[1]

    def lift(self, num, den, bits: tuple[int, int] | None = None) -> ModValue:
        """The value ``num / den`` (``fmpz_mpoly``; ``den`` non-zero), with its bounds
        (``bits``: precomputed ``(norm_bits(num), norm_bits(den))``)."""
        n, d = self.image(num), self.image(den)
        if d == 0:
            raise UnluckyPrime(f"a denominator vanishes modulo {self.p}")
        return ModValue(self, n, d, Bounds.of(num, den, self.imag, bits))._cancelled().monic()

    def variable(self, i: int, total: int = 1) -> ModValue:
        """The variable ``i`` of the context itself (a free parameter)."""
        b = Bounds.constant(self.zctx.nvars())
        b.gn = b.gn.copy()
        b.gn[i], b.tn = 1, total
        return ModValue(self, self.ctx.gens()[i], self.one, b)

    def shared(self, q: ModValue, q_pow: dict, parts: list, tag) -> list[ModValue]:
        """A rule's values ``P_j / Q`` (``q``, ``parts``: :meth:`substitute`'s results) over one
        uncancelled denominator, tagged ``tag`` (see :func:`shared_bounds`)."""
        if q.num == 0:
            raise UnluckyPrime(f"a rule's denominator vanishes modulo {self.p}")
        _, bounds = shared_bounds(q, q_pow, parts)
        out = []
        for (a, _), b in zip(parts, bounds, strict=True):
            x = a / q  # the image; its bounds are the shared denominator's
            out.append(ModValue(self, x.num, x.den, b, tag=tag).monic())
        return out

    def substitute(self, poly, values: Mapping[int, ModValue]) -> tuple[ModValue, dict]:
        """``poly`` (an ``fmpz_mpoly`` of the integer context) at ``values`` (variable index ->
        value; the other variables stay), and, per tag, the power ``E`` of the shared
        denominator in the uncancelled fraction ``b^E poly(a / b)`` whose bounds it carries
        (with that denominator's bounds: ``tag -> (E, bd, gd, td)``; see
        :func:`substitute_bounds`; values without a tag each a group of their own); the image
        mod p is computed with a common denominator per group of equal image denominators and
        cancelled."""
        bounds, powers, support, terms = substitute_bounds(poly, values, self.imag)
        if not support:
            return ModValue(self, self.image(poly), self.one, bounds), {}
        num, den = self._evaluate(terms, support, [values[i] for i in support])
        return ModValue(self, num, den, bounds), powers

    def _evaluate(self, terms: dict, support: list[int], vals: list[ModValue]):
        """The image ``(num, den)`` of ``sum c prod x^e`` at the values: a common power of
        each distinct image denominator, then the gcd cancelled."""
        one, ctx, p = self.one, self.ctx, self.p
        dens: list = []
        group = []
        for v in vals:
            for k, d in enumerate(dens):
                if d == v.den:
                    group.append(k)
                    break
            else:
                group.append(len(dens))
                dens.append(v.den)
        keys = list(terms)
        top = [0] * len(dens)
        for exps in keys:
            size = [0] * len(dens)
            for k, i in enumerate(support):
                size[group[k]] += exps[i]
            top = [max(a, b) for a, b in zip(top, size, strict=True)]
        cache: dict = {}

        def power(key, base, e):
            if e == 0:
                return one
            if (key, e) not in cache:
                cache[(key, e)] = self.reduce(base ** e)
            return cache[(key, e)]

        gens = ctx.gens()
        rest = [i for i in range(ctx.nvars()) if i not in support]
        num = ctx.constant(0)
        for exps in keys:
            term = ctx.constant(int(terms[exps]) % p)
            size = [0] * len(dens)
            for k, i in enumerate(support):
                e = exps[i]
                if e:
                    size[group[k]] += e
                    term = term * power(("n", k), vals[k].num, e)
            for k, d in enumerate(dens):
                if top[k] - size[k]:
                    term = term * power(("d", k), d, top[k] - size[k])
            for i in rest:
                if exps[i]:
                    term = term * gens[i] ** exps[i]
            num = num + self.reduce(term)
        num = self.reduce(num)
        if num == 0:
            return num, one
        # cancel against each group's denominator separately (much cheaper than one gcd with
        # their product): the values' numerators are prime to their own denominators
        den = one
        for k, d in enumerate(dens):
            e = top[k]
            while e and not d.is_constant():
                g = num.gcd(d)
                if g.is_constant():
                    break
                num, d_left = num / g, d / g
                den, e = den * d_left, e - 1
                while e:  # the rest of this power: divide while g divides
                    q, r = divmod(num, g)
                    if r != 0:
                        break
                    num, den, e = q, den * d_left, e - 1
            if e:
                den = den * power(("d", k), d, e)
        return num, self.reduce(den)

    def constant(self, c) -> ModValue:
        """A rational constant (an integer, ``fmpz``, ``fmpq`` or ``fractions.Fraction``)."""
        if isinstance(c, (int, flint.fmpz)):
            a, b = int(c), 1
        elif isinstance(c, (flint.fmpq, Fraction)):
            a, b = int(c.numerator), int(c.denominator)
        else:
            raise TypeError(f"not a rational constant: {c!r}")
        if b % self.p == 0:
            raise UnluckyPrime(f"a constant's denominator vanishes modulo {self.p}")
        return ModValue(self, self.ctx.constant(a % self.p), self.ctx.constant(b % self.p),
                        Bounds.constant(self.zctx.nvars(), abs(a).bit_length(), b.bit_length()))

    def imaginary_unit(self) -> ModValue:
        if self.imag is None:
            raise ValueError("the ring has no imaginary unit")
        return ModValue(self, self.ctx.gens()[self.imag], self.one,
                        Bounds.constant(self.zctx.nvars()))


class ModValue:
    """The image mod p of a value, with the bit bounds of its uncancelled integer fraction
    (see the module).  Ring operations with other values of the same :class:`ModRing` and
    with integers; division by a value whose image is non-zero (:class:`UnluckyPrime`
    otherwise)."""

    __slots__ = ("bounds", "den", "num", "ring", "tag")

    def __init__(self, ring: ModRing, num, den, bounds: Bounds, tag=None):
        self.ring, self.num, self.den, self.bounds = ring, num, den, bounds
        #: values with one ``tag`` share their uncancelled integer denominator (None: their
        #: own); :meth:`ModRing.substitute` takes a common power of it
        self.tag = tag

    @property
    def bn(self) -> int:
        """The bit bound of the uncancelled numerator: ``||N||_1 <= 2**bn``."""
        return self.bounds.bn

    @property
    def bd(self) -> int:
        """The bit bound of the uncancelled denominator."""
        return self.bounds.bd

    def _cancelled(self) -> ModValue:
        num, den = self.num, self.den
        if num == 0:
            return ModValue(self.ring, num, self.ring.one, self.bounds)
        if not den.is_constant():
            g = num.gcd(den)
            if not g.is_one():
                num, den = num / g, den / g
        return ModValue(self.ring, num, den, self.bounds)

    def _lift(self, other) -> ModValue:
        if isinstance(other, ModValue):
            return other
        return self.ring.constant(other)

    def __add__(self, other) -> ModValue:
        o = self._lift(other)
        bounds = self.bounds + o.bounds
        a, b = self, o
        if a.num == 0 or b.num == 0:  # the image is the other one's; the bounds are the sum's
            v = b if a.num == 0 else a
            return ModValue(self.ring, v.num, v.den, bounds)
        if a.den == b.den:
            num, den = a.num + b.num, a.den
        else:
            g = a.den.gcd(b.den)
            num = a.num * (b.den / g) + b.num * (a.den / g)
            den = a.den * (b.den / g)
            if num != 0 and not g.is_one():
                h = num.gcd(g)
                if not h.is_one():
                    num, den = num / h, den / h
        return ModValue(self.ring, num, den, bounds)

    __radd__ = __add__

    def __neg__(self) -> ModValue:
        return ModValue(self.ring, -self.num, self.den, self.bounds)

    def __sub__(self, other) -> ModValue:
        return self + (-self._lift(other))

    def __rsub__(self, other) -> ModValue:
        return self._lift(other) - self

    def __mul__(self, other) -> ModValue:
        o = self._lift(other)
        r = self.ring
        bounds = self.bounds * o.bounds
        if self.num == 0 or o.num == 0:
            return ModValue(r, r.ctx.constant(0), r.one, bounds)
        num, den = _cross(self.num, o.num, self.den, o.den)
        return ModValue(r, r.reduce(num), r.reduce(den), bounds)

    __rmul__ = __mul__

    def __truediv__(self, other) -> ModValue:
        o = self._lift(other)
        if o.num == 0:
            raise UnluckyPrime(f"a divisor vanishes modulo {self.ring.p}")
        r = self.ring
        num, den = _cross(self.num, o.den, self.den, o.num)
        return ModValue(r, r.reduce(num), r.reduce(den), self.bounds / o.bounds)

    def __pow__(self, e: int) -> ModValue:
        if e < 0:
            raise ValueError("negative power")
        out = self.ring.constant(1)
        base = self
        while e:
            if e & 1:
                out = out * base
            e >>= 1
            if e:
                base = base * base
        return out

    def monic(self) -> ModValue:
        """The same value with a monic denominator (equal denominators then compare equal:
        :meth:`ModRing.substitute` groups the values by them)."""
        lc = int(self.den.leading_coefficient())
        if lc == 1:
            return self
        inv = pow(lc, -1, self.ring.p)
        return ModValue(self.ring, self.num * inv, self.den * inv, self.bounds, self.tag)

    def is_zero(self) -> bool:
        """Whether the image is zero (mod this prime only)."""
        return self.num == 0

    __hash__ = None  # type: ignore[assignment]


def _cross(a, b, c, d):
    """``(a b, c d)`` for the product of ``a / c`` and ``b / d`` (each cancelled), with the
    cross gcds ``gcd(a, d)``, ``gcd(b, c)`` divided out first (smaller than one gcd of the
    products)."""
    if not d.is_constant():
        g = a.gcd(d)
        if not g.is_one():
            a, d = a / g, d / g
    if not c.is_constant():
        g = b.gcd(c)
        if not g.is_one():
            b, c = b / g, c / g
    return a * b, c * d


@dataclass(frozen=True)
class ZeroTest:
    """The verdict of :func:`zero_test` on each value: ``zero`` (all proved zero) or not (a
    value has a non-zero image: it is not zero); ``primes`` used, ``bits``: the largest
    bound ``bn`` (``||N||_1 <= 2**bits``), ``unlucky``: primes skipped."""

    zero: bool
    primes: tuple[int, ...]
    bits: int
    unlucky: tuple[int, ...] = ()

    def describe(self) -> str:
        if not self.zero:
            return f"a non-zero image modulo {self.primes[-1]}"
        return (f"zero modulo {len(self.primes)} primes of 62 bits whose product exceeds "
                f"2^{self.bits} >= the uncancelled numerator's coefficients")


def zero_test(program: Callable[[ModRing], Sequence[ModValue]], ctx, imaginary: int | None = None,
              deadline: Deadline = NEVER, max_primes: int = 400, max_unlucky: int = 3,
              budget: bool = False) -> ZeroTest:
    """Decide whether every value that ``program`` computes is zero, by its images modulo
    primes (:func:`prime`) until their product exceeds every value's bound (see the module).

    Parameters
    ----------
    program : callable
        ``program(ring)``: the values, built from ``ring.lift`` / ``ring.constant`` /
        ``ring.imaginary_unit`` by ring operations; run once per prime (the same program).
    ctx : fmpz_mpoly_ctx
        The context of the inputs.
    imaginary : int, optional
        The index of ``i`` (``i^2 + 1 = 0``) in ``ctx``.
    deadline : Deadline
        Checked between primes (:class:`~bracketalg.errors.DeadlineExceeded`).
    max_primes : int
        At most this many primes: :class:`~bracketalg.errors.TooExpensiveError` as soon as
        the bound asks for more.
    max_unlucky : int
        :class:`UnluckyPrime` is raised after this many unlucky primes (a denominator that
        vanishes at every prime is zero over ``Z``).
    budget : bool
        After the first prime, estimate the time of the primes still needed (the first one's
        time each) and raise :class:`~bracketalg.errors.TooExpensiveError` when it exceeds
        what ``deadline`` leaves.

    Returns
    -------
    ZeroTest

    Raises
    ------
    UnluckyPrime
        After ``max_unlucky`` primes at which a denominator or divisor vanished.
    TooExpensiveError
        The bound asks for more than ``max_primes`` primes, or (``budget``) the primes still
        needed do not fit in the deadline.

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x",), "lex")
    >>> x, = ctx.gens()
    >>> big = 3 ** 200 * x
    >>> t = zero_test(lambda r: [r.lift(big, ctx.constant(1)) * 2 - r.lift(2 * big,
    ...                           ctx.constant(1))], ctx)
    >>> t.zero, len(t.primes) >= 6
    (True, True)
    >>> zero_test(lambda r: [r.lift(big + 1, ctx.constant(1)) - r.lift(big, ctx.constant(1))
    ...                      - 1 + r.lift(x ** 0 * 0 + 1, ctx.constant(1)) - 1], ctx).zero
    True
    """
    used: list[int] = []
    unlucky: list[int] = []
    k = 0
    need = None
    while need is None or sum(p.bit_length() - 1 for p in used) <= need:
        if need is not None and need // (prime(0).bit_length() - 1) + 1 > max_primes:
            raise TooExpensiveError(
                f"the multi-modular test needs more than {max_primes} primes (a bound of "
                f"2^{need})", estimate=need, limit=max_primes, parameter="max_primes")
        p = prime(k)
        k += 1
        t0 = time.perf_counter()
        try:
            values = program(ModRing(ctx, p, imaginary))
        except UnluckyPrime:
            unlucky.append(p)
            if len(unlucky) >= max_unlucky:
                raise
            continue
        used.append(p)
        bits = max((v.bn for v in values), default=0)
        need = bits if need is None else max(need, bits)
        if any(not v.is_zero() for v in values):
            return ZeroTest(False, tuple(used), need, tuple(unlucky))
        deadline.check()
        if budget and len(used) == 1:
            left = -(-(need + 1 - (p.bit_length() - 1)) // (p.bit_length() - 1))
            estimate = left * (time.perf_counter() - t0)
            if estimate > deadline.remaining():
                raise TooExpensiveError(
                    f"the multi-modular test needs {left} more primes (about {estimate:.1f} s)",
                    estimate=estimate, limit=deadline.remaining(), parameter="seconds")
    return ZeroTest(True, tuple(used), need or 0, tuple(unlucky))
