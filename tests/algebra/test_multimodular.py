"""The multi-modular zero test: an identity it certifies, a false one of the same shape it
refuses, and its bound against the true coefficients of the uncancelled numerator (computed
over Z by an independent evaluator of the same program)."""

import random

import flint
import pytest

from bracketalg.algebra.multimodular import ModRing, UnluckyPrime, norm_bits, prime, zero_test

CTX = flint.fmpz_mpoly_ctx.get(("x", "y", "z", "i"), "lex")
X, Y, Z, I = CTX.gens()
ONE = CTX.constant(1)


class Pair:
    """The uncancelled integer fraction (N, D) of the same program: the oracle."""

    def __init__(self, n, d):
        self.n, self.d = n, d

    def _red(self, f):
        return divmod(f, I * I + 1)[1] if f.degrees()[3] >= 2 else f

    def __add__(self, o):
        return Pair(self._red(self.n * o.d + o.n * self.d), self._red(self.d * o.d))

    def __sub__(self, o):
        return self + Pair(-o.n, o.d)

    def __mul__(self, o):
        return Pair(self._red(self.n * o.n), self._red(self.d * o.d))

    def __truediv__(self, o):
        return Pair(self._red(self.n * o.d), self._red(self.d * o.n))


def _program(lift, inputs):
    a, b, c = (lift(n, d) for n, d in inputs)
    return [(a + b) * (a - b) / c - (a * a - b * b) / c, a * b * c + a / b - c]


def test_identity_certified_and_false_goal_refused():
    a, b = (X * X - 3 * Y, Y + 2), (5 * X * Z + 7, X - Z)
    t = zero_test(lambda r: [(r.lift(*a) + r.lift(*b)) * (r.lift(*a) - r.lift(*b))
                             - (r.lift(*a) * r.lift(*a) - r.lift(*b) * r.lift(*b))], CTX,
                  imaginary=3)
    assert t.zero and len(t.primes) >= 1
    assert sum(p.bit_length() - 1 for p in t.primes) > t.bits
    # the same shape, one sign changed: not an identity, refused at the first prime
    f = zero_test(lambda r: [(r.lift(*a) + r.lift(*b)) * (r.lift(*a) - r.lift(*b))
                             - (r.lift(*a) * r.lift(*a) + r.lift(*b) * r.lift(*b))], CTX,
                  imaginary=3)
    assert not f.zero and len(f.primes) == 1
    # with the imaginary unit: (x + i)(x - i) = x^2 + 1, and not x^2 - 1
    assert zero_test(lambda r: [(r.lift(X, ONE) + r.imaginary_unit())
                                * (r.lift(X, ONE) - r.imaginary_unit()) - r.lift(X * X + 1, ONE)],
                     CTX, imaginary=3).zero
    assert not zero_test(lambda r: [(r.lift(X, ONE) + r.imaginary_unit())
                                    * (r.lift(X, ONE) - r.imaginary_unit())
                                    - r.lift(X * X - 1, ONE)], CTX, imaginary=3).zero


def test_a_multiple_of_one_prime_is_not_taken_for_zero():
    # the value p0 * x is zero modulo the first prime only: the bound asks for more primes
    p0 = prime(0)
    t = zero_test(lambda r: [r.lift(p0 * X, ONE)], CTX)
    assert not t.zero and len(t.primes) == 2


@pytest.mark.parametrize("seed", range(6))
def test_bound_covers_true_coefficients(seed):
    rng = random.Random(seed)

    def rand_poly():
        gens = (X, Y, Z, I)
        f = CTX.constant(rng.randint(-9, 9))
        for _ in range(rng.randint(1, 4)):
            m = CTX.constant(rng.choice([-1, 1]) * rng.randint(1, 10 ** rng.randint(1, 6)))
            for _ in range(rng.randint(0, 3)):
                m = m * rng.choice(gens)
            f = f + m
        return f

    inputs = []
    for _ in range(3):
        d = rand_poly()
        while d == 0:
            d = rand_poly()
        inputs.append((rand_poly(), d))
    truth = _program(lambda n, d: Pair(n, d), inputs)
    ring = ModRing(CTX, prime(0), imaginary=3)
    try:
        images = _program(lambda n, d: ring.lift(n, d), inputs)
    except UnluckyPrime:
        pytest.skip("a divisor vanished (a zero random divisor)")
    for t, v in zip(truth, images, strict=True):
        top = max((abs(int(c)) for c in t.n.coeffs()), default=0)
        assert top <= 2 ** v.bn
        assert norm_bits(t.d) <= v.bd
        # and the image is the image of the oracle's fraction
        n_img, d_img = ring.image(t.n), ring.image(t.d)
        assert ring.reduce(v.num * d_img) == ring.reduce(n_img * v.den)


def test_substitute_bound_and_image():
    # a rule polynomial evaluated at fractions sharing one denominator (one tag)
    ring = ModRing(CTX, prime(1), imaginary=3)
    den = X * X + Y + 3
    a = ring.lift(X * Y - 2, den)
    b = ring.lift(5 * Z + X, den)
    a.tag = b.tag = "point"
    poly = 7 * X ** 2 * Y - 3 * Y ** 2 + 11 * X + 1  # x -> a, y -> b (z stays)
    value, powers = ring.substitute(poly, {0: a, 1: b})
    assert powers["point"][0] == 3
    # the oracle: den^3 poly(a / den, b / den) over Z
    an, bn = X * Y - 2, 5 * Z + X
    num = 7 * an ** 2 * bn - 3 * bn ** 2 * den + 11 * an * den ** 2 + den ** 3
    assert max(abs(int(c)) for c in num.coeffs()) <= 2 ** value.bn
    assert ring.reduce(value.num * ring.image(den ** 3)) == ring.reduce(ring.image(num) * value.den)
