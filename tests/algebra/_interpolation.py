"""An independent oracle for degrees: the reduced fraction of a univariate rational function
mod p from its values (Newton interpolation, then rational reconstruction by the extended
Euclidean algorithm on ``nmod_poly``)."""

from __future__ import annotations

import flint


def interpolate(xs: list[int], ys: list[int], p: int) -> flint.nmod_poly:
    """The polynomial of degree < len(xs) through the points (Newton's divided differences)."""
    n = len(xs)
    coef = [y % p for y in ys]
    for j in range(1, n):
        for i in range(n - 1, j - 1, -1):
            coef[i] = (coef[i] - coef[i - 1]) * pow(xs[i] - xs[i - j], -1, p) % p
    out = flint.nmod_poly([coef[-1]], p)
    for i in range(n - 2, -1, -1):
        out = out * flint.nmod_poly([-xs[i] % p, 1], p) + coef[i]
    return out


def reduced_fraction(xs: list[int], ys: list[int], p: int, k: int):
    """``(num, den)``, the reduced fraction with ``deg num, deg den <= k`` through the
    ``len(xs) >= 2k + 1`` points (unique when one exists: rational reconstruction)."""
    assert len(xs) >= 2 * k + 1
    m = flint.nmod_poly([1], p)
    for x in xs:
        m = m * flint.nmod_poly([-x % p, 1], p)
    r0, r1 = m, interpolate(xs, ys, p)
    t0, t1 = flint.nmod_poly([0], p), flint.nmod_poly([1], p)
    while r1.degree() > k:
        q = r0 // r1
        r0, r1 = r1, r0 - q * r1
        t0, t1 = t1, t0 - q * t1
    g = r1.gcd(t1)
    return r1 // g, t1 // g


def numerator_degree(xs: list[int], ys: list[int], p: int, k: int) -> int:
    """The degree of the reduced numerator (-1 for the zero function); asserts that the
    reconstruction reproduces every value (so ``k`` was large enough)."""
    num, den = reduced_fraction(xs, ys, p, k)
    for x, y in zip(xs, ys, strict=True):
        assert den(x) != 0 and num(x) == den(x) * y, "k too small for this function"
    return num.degree() if not num.is_zero() else -1
