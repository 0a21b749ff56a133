"""The deterministic grid test: an identity it certifies, a false goal of the same shape it
refuses, a smaller point set that would wrongly accept (the degree bound matters), bad
points skipped; and the proved degree bounds against the true degrees: of the uncancelled
numerator computed over Z by an independent evaluator of the same program, and of the
reduced numerator found by interpolation along random lines."""

import math
import random

import flint
import numpy as np
import pytest

from bracketalg.algebra.grid import GridRing, degree_bounds, grid_prime, grid_test
from bracketalg.algebra.multimodular import ModRing, prime
from bracketalg.errors import TooExpensiveError
from tests.algebra._interpolation import numerator_degree

CTX = flint.fmpz_mpoly_ctx.get(("x", "y", "z", "i"), "lex")
X, Y, Z, I = CTX.gens()
ONE = CTX.constant(1)
FREE = (0, 1, 2)


def _ident(r, sign=1):
    a, b = r.lift(X * X - 3 * Y, Y + 2), r.lift(5 * X * Z + 7, X - Z)
    c = r.lift(Z, ONE) + r.imaginary_unit()
    return [(a + b) * (a - b) * c - (a * a + sign * b * b) * c]


def test_identity_certified_false_goal_refused():
    t = grid_test(lambda r: _ident(r, -1), CTX, FREE, imaginary=3)
    assert t.zero
    assert t.points == math.prod(d + 1 for d in t.degrees)
    assert sum(p.bit_length() - 1 for p in t.primes) > t.bits
    f = grid_test(lambda r: _ident(r, +1), CTX, FREE, imaginary=3)
    assert not f.zero and len(f.primes) == 1
    # with the imaginary unit: (x + i)(x - i) = x^2 + 1, not x^2 - 1
    xi = lambda r: r.lift(X, ONE)  # noqa: E731
    assert grid_test(lambda r: [(xi(r) + r.imaginary_unit()) * (xi(r) - r.imaginary_unit())
                                - r.lift(X * X + 1, ONE)], CTX, FREE, imaginary=3).zero
    assert not grid_test(lambda r: [(xi(r) + r.imaginary_unit()) * (xi(r) - r.imaginary_unit())
                                    - r.lift(X * X - 1, ONE)], CTX, FREE, imaginary=3).zero


def test_a_smaller_point_set_would_wrongly_accept():
    # (x - 1)(x - 2)(x - 3)(y - 1): the Kronecker points u = 1, 2, ... put x = u, y = u^4
    f = (X - 1) * (X - 2) * (X - 3) * (Y - 1)
    prog = lambda r: [r.lift(f, ONE)]  # noqa: E731
    assert degree_bounds(prog, CTX, (0, 1))[0] == (3, 1)
    assert not grid_test(prog, CTX, (0, 1)).zero
    # degrees (2, 0): 3 points x = 1, 2, 3, all roots: a false "zero"
    assert grid_test(prog, CTX, (0, 1), degrees=(2, 0)).zero


def test_bad_points_are_skipped():
    # 1/(x - 2) - 1/(x - 2): x = u vanishes at u = 2 (a bad point), the rest is zero
    prog = lambda r: [r.lift(ONE, X - 2) * r.lift(X, ONE) - r.lift(X, X - 2)]  # noqa: E731
    t = grid_test(prog, CTX, (0,))
    assert t.zero and t.bad >= 1


def test_too_many_points_refused():
    prog = lambda r: [r.lift((X * Y * Z) ** 40, ONE)]  # noqa: E731
    with pytest.raises(TooExpensiveError):
        grid_test(prog, CTX, FREE, max_points=1000)


def _random_inputs(rng, gens=(X, Y, Z, I)):
    def rand_poly():
        f = CTX.constant(rng.randint(-9, 9))
        for _ in range(rng.randint(1, 4)):
            m = CTX.constant(rng.choice([-1, 1]) * rng.randint(1, 10 ** rng.randint(1, 4)))
            for _ in range(rng.randint(0, 3)):
                m = m * rng.choice(gens)
            f = f + m
        return f

    out = []
    for _ in range(3):
        d = rand_poly()
        while d == 0:
            d = rand_poly()
        out.append((rand_poly(), d))
    return out


def _program(inputs):
    def program(r):
        a, b, c = (r.lift(n, d) for n, d in inputs)
        return [(a + b) * (a - c) / (b + 3) - a * a * c + a / b - c]
    return program


class Pair:
    """The uncancelled integer fraction (N, D) of the same program over Z: the oracle."""

    def __init__(self, n, d):
        self.n, self.d = n, d

    @staticmethod
    def _red(f):
        return divmod(f, I * I + 1)[1] if f.degrees()[3] >= 2 else f

    def _lift(self, o):
        return o if isinstance(o, Pair) else Pair(CTX.constant(o), ONE)

    def __add__(self, o):
        o = self._lift(o)
        return Pair(self._red(self.n * o.d + o.n * self.d), self._red(self.d * o.d))

    __radd__ = __add__

    def __sub__(self, o):
        o = self._lift(o)
        return self + Pair(-o.n, o.d)

    def __mul__(self, o):
        o = self._lift(o)
        return Pair(self._red(self.n * o.n), self._red(self.d * o.d))

    def __truediv__(self, o):
        o = self._lift(o)
        return Pair(self._red(self.n * o.d), self._red(self.d * o.n))


@pytest.mark.parametrize("seed", range(5))
def test_degree_bounds_cover_the_true_degrees(seed):
    rng = random.Random(seed)
    inputs = _random_inputs(rng)
    program = _program(inputs)
    ring = GridRing(CTX, grid_prime(0), FREE, np.zeros((3, 0), dtype=np.int64), 3)
    (value,) = program(ring)
    # the oracle over Z: the same program's uncancelled numerator
    (truth,) = program(type("R", (), {"lift": staticmethod(Pair)})())
    degs = truth.n.degrees()
    for j in FREE:
        assert degs[j] <= value.bounds.gn[j]
    exps = np.array(truth.n.monoms(), dtype=np.int64).reshape(-1, 4)[:, :3]
    assert int(exps.sum(axis=1).max(initial=0)) <= value.bounds.tn
    # the same bounds as the multi-modular ring's (one propagation)
    (mod,) = program(ModRing(CTX, prime(0), 3))
    assert (mod.bounds.gn == value.bounds.gn).all() and mod.bounds.tn == value.bounds.tn


@pytest.mark.parametrize("seed", range(4))
def test_degree_bound_against_interpolation_along_a_line(seed):
    # the reduced numerator's degree along a random line; real inputs (the real part of a
    # complex fraction is no bounded-degree numerator: Re(N / D) = Re(N conj(D)) / |D|^2)
    rng = random.Random(100 + seed)
    program = _program(_random_inputs(rng, (X, Y, Z)))
    _, total, _ = degree_bounds(program, CTX, FREE, 3)
    p = grid_prime(seed)
    a = [rng.randrange(p) for _ in FREE]
    b = [rng.randrange(p) for _ in FREE]
    k = total + 4
    s = np.arange(1, 2 * k + 2, dtype=np.int64)
    pts = np.array([(a[j] + s * b[j]) % p for j in FREE])
    ring = GridRing(CTX, p, FREE, pts, 3)
    (v,) = program(ring)
    assert not ring.bad.any() and v.im is None
    assert numerator_degree(s.tolist(), v.re.tolist(), p, k) <= total
    # and along an axis line, the per-parameter bound
    degs, _, _ = degree_bounds(program, CTX, FREE, 3)
    for j in FREE:
        pts = np.array([s if i == j else np.full_like(s, a[i]) for i in FREE])
        ring = GridRing(CTX, p, FREE, pts, 3)
        (v,) = program(ring)
        assert numerator_degree(s.tolist(), v.re.tolist(), p, k) <= degs[j]
