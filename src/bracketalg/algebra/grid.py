"""A deterministic zero test of rational functions: evaluation at enough points modulo
primes, from proved degree and coefficient bounds (Hong's "proving by example").

The values are those of :mod:`bracketalg.algebra.multimodular`'s straight-line programs (the
same ``program(ring)`` runs on a :class:`GridRing`): fractions ``N / D`` of integer
polynomials in free parameters ``t_1..t_k`` (and ``i``, ``i^2 + 1 = 0``), uncancelled, whose
:class:`~bracketalg.algebra.multimodular.Bounds` give ``deg_{t_j} N <= d_j`` and
``||N||_1 <= 2**b``.  Instead of the images in ``GF(p)(t)[i]`` (polynomial arithmetic), the
program is evaluated at points of ``GF(p)^k``, vectorised over the points (numpy, primes
below ``2**31`` so that products fit in ``int64``).

**Why it is a proof.**  Let ``M = prod_j (d_j + 1)`` and ``e_1 = 1``,
``e_{j+1} = e_j (d_j + 1)`` (Kronecker's substitution).  The map ``t^a -> u^(sum a_j e_j)``
is injective on the monomials with ``a_j <= d_j`` (mixed radix), so
``K(u) = N(u^e_1, ..., u^e_k)`` is zero in ``GF(p)[u]`` iff ``N`` is zero modulo ``p``; its
degree is at most ``M - 1``.  A point ``u`` is *good* when no input denominator and no divisor
of the program vanishes there; by induction over the program the uncancelled ``D`` is then
non-zero there (it is a product of powers of input denominators and of divisors'
uncancelled numerators, each ``value * D' != 0``), and the computed value is ``N / D`` there.
Zero at ``M`` distinct good points ``u`` of ``GF(p)`` means ``K`` has ``M`` roots: ``K = 0``,
``N = 0 mod p``.  For primes whose product exceeds ``2**b >= ||N||_inf`` it follows that
``N = 0`` over ``Z`` (each coefficient is a multiple of the product and smaller than it).
Conversely a non-zero value at one good point shows ``N != 0``.  Bad points are skipped (at
most ``deg K(D)`` of them when ``D``'s Kronecker image is not zero; the test gives up after
``max_bad`` of them at one prime: :class:`~bracketalg.algebra.multimodular.UnluckyPrime`).
With ``i`` the values lie in ``GF(p)[i] = GF(p^2)`` (``p = 3 mod 4``); ``N = N_0 + i N_1``
vanishes at a point iff both parts do, so the argument holds for each.

A smaller point set proves nothing: ``(t - 1) (t - 2) ... (t - d)`` vanishes at ``d`` points.

>>> import flint
>>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y", "i"), "lex")
>>> x, y, i = ctx.gens()
>>> def program(r):
...     a, b = r.lift(x, ctx.constant(1)), r.lift(y, x + 1)      # x and y / (x + 1)
...     return [(a + b) ** 2 - a * a - 2 * a * b - b * b]
>>> t = grid_test(program, ctx, free=(0, 1), imaginary=2)
>>> t.zero, t.degrees, t.points
(True, (7, 2), 24)
>>> grid_test(lambda r: [program(r)[0] + r.lift(ctx.constant(1), x + 1)], ctx, (0, 1)).zero
False
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import flint
import numpy as np

from bracketalg.algebra.multimodular import (
    Bounds,
    UnluckyPrime,
    prime,
    shared_bounds,
    substitute_bounds,
)
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import TooExpensiveError

__all__ = [
    "GRID_BITS",
    "GridRing",
    "GridTest",
    "GridValue",
    "degree_bounds",
    "grid_prime",
    "grid_test",
]

#: the primes of the grid test: below 2**31 (products of two residues fit numpy's int64)
GRID_BITS = 31


def grid_prime(k: int) -> int:
    """The ``k``-th prime of the grid test (:func:`~bracketalg.algebra.multimodular.prime`
    below ``2**GRID_BITS``)."""
    return prime(k, GRID_BITS)


def _powmod(base: np.ndarray, e: int, p: int) -> np.ndarray:
    out = np.ones_like(base)
    while e:
        if e & 1:
            out = out * base % p
        e >>= 1
        if e:
            base = base * base % p
    return out


class GridRing:
    """Values of a program at points modulo ``p`` (below ``2**31``, ``3 mod 4``):
    ``points[j]`` the vector of values of the context's variable ``free[j]`` (the others but
    ``imaginary`` must not occur); :attr:`bad` marks the points where a denominator or a
    divisor vanished; ``algebraic``: values in ``GF(p^2)`` of other variables (see
    :attr:`algebraic`).  The same interface as
    :class:`~bracketalg.algebra.multimodular.ModRing` (``lift``, ``constant``,
    ``imaginary_unit``, ``variable``, ``substitute``, ``shared``)."""

    def __init__(self, ctx, p: int, free: Sequence[int], points: np.ndarray,
                 imaginary: int | None = None, algebraic: Mapping | None = None):
        if p % 4 != 3 or p >= 1 << 31:
            raise ValueError("the prime must be 3 mod 4 and below 2**31")
        self.zctx, self.p, self.imag = ctx, p, imaginary
        self.points = {v: np.asarray(points[j], dtype=np.int64) % p for j, v in enumerate(free)}
        self.size = int(points.shape[1]) if points.ndim == 2 else 0
        self.bad = np.zeros(self.size, dtype=bool)
        self._n = ctx.nvars()
        #: variable index -> (real, imaginary parts) of its values in GF(p^2) at the points
        #: (the roots of an algebraic variable's relation chosen by the caller)
        self.algebraic = dict(algebraic or {})

    def _const(self, c: int) -> np.ndarray:
        return np.full(self.size, c % self.p, dtype=np.int64)

    def evaluate(self, poly, values: Mapping[int, GridValue] | None = None) -> GridValue:
        """``poly`` (``fmpz_mpoly``) at the points, ``values`` for some of its variables (the
        free ones at their points, ``i`` as the unit); the bounds are not tracked here."""
        values = values or {}
        out = GridValue(self, self._const(0), None, Bounds.constant(self._n))
        cache: dict = {}
        for exps, c in poly.to_dict().items():
            term = GridValue(self, self._const(int(c)), None, out.bounds)
            for j, e in enumerate(exps):
                if not e:
                    continue
                if (j, e) not in cache:
                    if j in values:
                        base = values[j]
                    elif j == self.imag:
                        base = self.imaginary_unit()
                    else:
                        base = GridValue(self, self._at(j), None, out.bounds)
                    cache[(j, e)] = base ** e
                term = term._times(cache[(j, e)])
            out = out._plus(term)
        return out

    def lift(self, num, den, bits: tuple[int, int] | None = None) -> GridValue:
        """The value ``num / den`` of ``fmpz_mpoly`` at the points (bad where ``den`` is 0)."""
        v = self.evaluate(num)._over(self.evaluate(den))
        v.bounds = Bounds.of(num, den, self.imag, bits)
        return v

    def constant(self, c) -> GridValue:
        """A rational constant (an integer, ``fmpz``, ``fmpq`` or ``fractions.Fraction``)."""
        if isinstance(c, (int, flint.fmpz)):
            a, b = int(c), 1
        else:
            a, b = int(c.numerator), int(c.denominator)
        if b % self.p == 0:
            raise UnluckyPrime(f"a constant's denominator vanishes modulo {self.p}")
        v = GridValue(self, self._const(a * pow(b, -1, self.p)), None,
                      Bounds.constant(self._n, abs(a).bit_length(), b.bit_length()))
        return v

    def imaginary_unit(self) -> GridValue:
        if self.imag is None:
            raise ValueError("the ring has no imaginary unit")
        return GridValue(self, self._const(0), self._const(1), Bounds.constant(self._n))

    def variable(self, i: int, total: int = 1) -> GridValue:
        """The free parameter ``i`` at the points (``total``: its total degree, 0 for an
        algebraic symbol that is not a free parameter)."""
        b = Bounds.constant(self._n)
        b.gn = b.gn.copy()
        b.gn[i], b.tn = 1, total
        if i in self.algebraic:
            re, im = self.algebraic[i]
            return GridValue(self, np.asarray(re, dtype=np.int64) % self.p,
                             None if im is None else np.asarray(im, dtype=np.int64) % self.p, b)
        return GridValue(self, self._at(i), None, b)

    def _at(self, i: int) -> np.ndarray:
        """The values of variable ``i`` at the points (any variable when there are none: a
        run for the bounds only)."""
        if i in self.points:
            return self.points[i]
        if self.size == 0:
            return self._const(0)
        raise ValueError(f"variable {self.zctx.names()[i]} has no value")

    def substitute(self, poly, values: Mapping[int, GridValue]) -> tuple[GridValue, dict]:
        """``poly`` at ``values``, with the bounds of
        :func:`~bracketalg.algebra.multimodular.substitute_bounds`."""
        bounds, powers, _, _ = substitute_bounds(poly, values, self.imag)
        v = self.evaluate(poly, values)
        v.bounds = bounds
        return v, powers

    def shared(self, q: GridValue, q_pow: dict, parts: list, tag) -> list[GridValue]:
        """A rule's values ``P_j / Q`` over one uncancelled denominator (see
        :func:`~bracketalg.algebra.multimodular.shared_bounds`)."""
        _, bounds = shared_bounds(q, q_pow, parts)
        out = []
        for (a, _), b in zip(parts, bounds, strict=True):
            x = a._over(q)
            x.bounds, x.tag = b, tag
            out.append(x)
        return out


class GridValue:
    """A value at the points of a :class:`GridRing`: real and imaginary parts (``im`` None:
    real), with the :class:`~bracketalg.algebra.multimodular.Bounds` of its uncancelled
    fraction."""

    __slots__ = ("bounds", "im", "re", "ring", "tag")

    def __init__(self, ring: GridRing, re, im, bounds: Bounds, tag=None):
        self.ring, self.re, self.im, self.bounds, self.tag = ring, re, im, bounds, tag

    @property
    def bn(self) -> int:
        return self.bounds.bn

    @property
    def bd(self) -> int:
        return self.bounds.bd

    def _lift(self, other) -> GridValue:
        return other if isinstance(other, GridValue) else self.ring.constant(other)

    def _plus(self, o: GridValue) -> GridValue:
        p = self.ring.p
        im = (o.im if self.im is None else self.im if o.im is None
              else (self.im + o.im) % p)
        return GridValue(self.ring, (self.re + o.re) % p, im, self.bounds)

    def _times(self, o: GridValue) -> GridValue:
        p, a, b, c, d = self.ring.p, self.re, self.im, o.re, o.im
        if b is None and d is None:
            return GridValue(self.ring, a * c % p, None, self.bounds)
        if b is None:
            return GridValue(self.ring, a * c % p, a * d % p, self.bounds)
        if d is None:
            return GridValue(self.ring, a * c % p, b * c % p, self.bounds)
        return GridValue(self.ring, (a * c % p - b * d % p) % p, (a * d % p + b * c % p) % p,
                         self.bounds)

    def _inverse(self) -> GridValue:
        """``1 / self``, where it is non-zero; the zero points are marked bad (and get 1)."""
        r, p = self.ring, self.ring.p
        a, b = self.re, self.im
        if r.size == 0:  # a run for the bounds only
            return self
        norm = a if b is None else (a * a % p + b * b % p) % p  # a^2 + b^2 = 0 iff a = b = 0
        zero = norm == 0
        if zero.any():
            r.bad |= zero
            norm = np.where(zero, 1, norm)
        inv = _powmod(norm, p - 2, p)
        if b is None:
            return GridValue(r, inv, None, self.bounds)
        return GridValue(r, a * inv % p, (p - b) % p * inv % p, self.bounds)

    def _over(self, o: GridValue) -> GridValue:
        return self._times(o._inverse())

    def __add__(self, other) -> GridValue:
        o = self._lift(other)
        v = self._plus(o)
        v.bounds = self.bounds + o.bounds
        return v

    __radd__ = __add__

    def __neg__(self) -> GridValue:
        p = self.ring.p
        return GridValue(self.ring, (p - self.re) % p,
                         None if self.im is None else (p - self.im) % p, self.bounds)

    def __sub__(self, other) -> GridValue:
        return self + (-self._lift(other))

    def __rsub__(self, other) -> GridValue:
        return self._lift(other) - self

    def __mul__(self, other) -> GridValue:
        o = self._lift(other)
        v = self._times(o)
        v.bounds = self.bounds * o.bounds
        return v

    __rmul__ = __mul__

    def __truediv__(self, other) -> GridValue:
        o = self._lift(other)
        v = self._over(o)
        v.bounds = self.bounds / o.bounds
        return v

    def __pow__(self, e: int) -> GridValue:
        if e < 0:
            raise ValueError("negative power")
        out = GridValue(self.ring, self.ring._const(1), None,
                        Bounds.constant(self.ring._n))
        base = self
        while e:
            if e & 1:
                out = out * base
            e >>= 1
            if e:
                base = base * base
        return out

    def nonzero(self) -> np.ndarray:
        """The points where the value is not zero."""
        out = self.re != 0
        return out if self.im is None else out | (self.im != 0)

    __hash__ = None  # type: ignore[assignment]


@dataclass(frozen=True)
class GridTest:
    """The verdict of :func:`grid_test`: ``zero`` (every value proved zero) or not (a value is
    non-zero at a good point: it is not zero); ``degrees``: the proved bounds ``d_j`` per free
    parameter, ``points``: ``M = prod (d_j + 1)`` good points per prime, ``bits``: the bound
    ``b`` (``||N||_1 <= 2**b``), ``primes`` used, ``bad``: points skipped."""

    zero: bool
    degrees: tuple[int, ...]
    points: int
    bits: int
    primes: tuple[int, ...]
    bad: int = 0

    def describe(self) -> str:
        if not self.zero:
            return f"a non-zero value at a point modulo {self.primes[-1]}"
        return (f"zero at {self.points} points (Kronecker substitution, degrees <= "
                f"{list(self.degrees)} in the free parameters) modulo {len(self.primes)} primes "
                f"of 31 bits whose product exceeds 2^{self.bits} >= the uncancelled "
                "numerator's coefficients")


def degree_bounds(program: Callable, ctx, free: Sequence[int], imaginary: int | None = None
                  ) -> tuple[tuple[int, ...], int, int]:
    """``(d_j per free parameter, total degree, bits)``: the proved bounds of the uncancelled
    numerators of the program's values (the maxima over the values), from a run at no point.

    Raises ``ValueError`` when a value depends on a variable that is neither free nor
    ``imaginary``."""
    ring = GridRing(ctx, grid_prime(0), free, np.zeros((len(free), 0), dtype=np.int64),
                    imaginary)
    values = [v if isinstance(v, GridValue) else ring.constant(v) for v in program(ring)]
    n = ctx.nvars()
    top = np.zeros(n, dtype=np.int64)
    for v in values:
        top = np.maximum(top, v.bounds.gn)
    others = [j for j in range(n) if j not in free and j != imaginary and top[j] > 0]
    if others:
        raise ValueError(f"the values depend on {[ctx.names()[j] for j in others]}, not free")
    return (tuple(int(top[j]) for j in free), max((v.bounds.tn for v in values), default=0),
            max((v.bounds.bn for v in values), default=0))


def grid_test(program: Callable[[GridRing], Sequence], ctx, free: Sequence[int],
              imaginary: int | None = None, deadline: Deadline = NEVER,
              max_points: int = 1 << 24, max_evaluations: int | None = None,
              chunk: int = 1 << 15, max_bad: int = 1 << 12,
              degrees: Sequence[int] | None = None) -> GridTest:
    """Decide whether every value that ``program`` computes is zero, by evaluation at
    ``M = prod (d_j + 1)`` good points modulo primes whose product exceeds the coefficient
    bound (see the module).

    Parameters
    ----------
    program : callable
        ``program(ring)``: the values, built from the ring's ``lift`` / ``constant`` /
        ``imaginary_unit`` / ``variable`` / ``substitute`` / ``shared`` by ring operations;
        run once for the bounds, then once per chunk of points and prime.
    ctx : fmpz_mpoly_ctx
        The context of the inputs.
    free : sequence of int
        The indices of the free parameters (every other variable but ``imaginary`` must be
        absent from the values).
    imaginary : int, optional
        The index of ``i`` (``i^2 + 1 = 0``) in ``ctx``.
    deadline : Deadline
        Checked between chunks; after the first chunk the whole test's time is estimated and
        :class:`~bracketalg.errors.TooExpensiveError` raised when it exceeds what is left.
    max_points : int
        :class:`~bracketalg.errors.TooExpensiveError` when ``M`` exceeds it.
    max_evaluations : int, optional
        The same when ``M`` times the number of primes the bound asks for exceeds it.
    chunk : int
        Points evaluated at once.
    max_bad : int
        :class:`~bracketalg.algebra.multimodular.UnluckyPrime` after this many bad points at one
        prime.
    degrees : sequence of int, optional
        Override the proved degree bounds (for tests that show what a smaller point set
        would conclude: a verdict with other degrees than the proved ones is no proof).

    Returns
    -------
    GridTest

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("t",), "lex")
    >>> t, = ctx.gens()
    >>> prog = lambda r: [r.lift((t - 1) * (t - 2) * (t - 3), ctx.constant(1))]
    >>> grid_test(prog, ctx, (0,)).zero   # the true degree 3: 4 points refute it
    False
    >>> grid_test(prog, ctx, (0,), degrees=(2,)).zero   # 3 points (1, 2, 3): wrongly zero
    True
    """
    proved, _, bits = degree_bounds(program, ctx, free, imaginary)
    degs = tuple(proved if degrees is None else degrees)
    m = math.prod(d + 1 for d in degs)
    if m > max_points:
        raise TooExpensiveError(f"the grid test needs {m} points (more than {max_points})",
                                estimate=m, limit=max_points, parameter="max_points")
    primes = -(-(bits + 1) // (grid_prime(0).bit_length() - 1))
    if max_evaluations is not None and m * primes > max_evaluations:
        raise TooExpensiveError(
            f"the grid test needs {m} points at {primes} primes (more than {max_evaluations} "
            "evaluations)", estimate=m * primes, limit=max_evaluations,
            parameter="max_evaluations")
    exps, e = [], 1
    for d in degs:
        exps.append(e)
        e *= d + 1
    used: list[int] = []
    bad_total, k = 0, 0
    per_prime = None
    while sum(p.bit_length() - 1 for p in used) <= bits:
        p = grid_prime(k)
        k += 1
        t0 = time.perf_counter()
        good, u0, bad = 0, 1, 0
        while good < m:
            if u0 >= p:
                raise UnluckyPrime(f"too few good points modulo {p}")
            u = np.arange(u0, min(u0 + min(chunk, m - good), p), dtype=np.int64)
            u0 += len(u)
            pts = np.array([_powmod(u, ej, p) for ej in exps]).reshape(len(exps), len(u))
            ring = GridRing(ctx, p, free, pts, imaginary)
            values = [v if isinstance(v, GridValue) else ring.constant(v)
                      for v in program(ring)]
            ok = ~ring.bad
            nb = int(len(u) - ok.sum())
            bad += nb
            if bad > max_bad:
                raise UnluckyPrime(f"more than {max_bad} bad points modulo {p}")
            if any((v.nonzero() & ok).any() for v in values):
                used.append(p)
                return GridTest(False, degs, m, bits, tuple(used), bad_total + bad)
            good += int(ok.sum())
            deadline.check()
            if per_prime is None:
                rounds = -(-m // chunk)
                estimate = (time.perf_counter() - t0) * rounds * primes
                if estimate > deadline.remaining():
                    raise TooExpensiveError(
                        f"the grid test needs {m} points at {primes} primes (about "
                        f"{estimate:.1f} s)", estimate=estimate, limit=deadline.remaining(),
                        parameter="seconds")
                per_prime = estimate
        used.append(p)
        bad_total += bad
    return GridTest(True, degs, m, bits, tuple(used), bad_total)
