"""Symbolic derivation of the closed-form pose estimators (Civi's thesis, chapter 4).

For binary forms of degree n, the model's leading form ``a`` and the data's ``b`` (raw
coefficients, index i for ``x^(n-i) y^i``), a rotation by ``theta`` (counter-clockwise, model
to data) acts as ``b(x) = lambda * a(R(theta)^T x)``.  With ``k = tan(theta)``

    a(R^T x) = cos(theta)^n * a(x + k y, y - k x),

so the rotated coefficients are ``cos^n * P_i(a, k)`` with ``P_i`` integer polynomials of
degree n in k.  Everything below is computed exactly with python-flint, for any n:

* ``pairwise``: the scale-free equations ``b_i P_j - b_j P_i = 0``  (thesis (4.3));
* ``elimination``: the thesis' closed form -- the n equations against the first coefficient,
  with ``k^n ... k^2`` eliminated by Gaussian elimination (Cramer), give ``k = -D0 / D1``;
* ``stationary``: the least-squares equation.  The inner product
  ``<a, b> = sum_i a_i b_i / C(n, i)`` is rotation invariant, so minimizing
  ``min_lambda |b - lambda R a|^2`` maximizes ``<b, R a>^2 = cos^(2n) F(k)^2`` with
  ``F = sum_i w_i b_i P_i``; its stationary points are the roots of the degree-n polynomial
  ``G(k) = (1 + k^2) F'(k) - n k F(k)``;
* the cot variants (``m = cot(theta)``, ``a(R^T x) = sin^n a(m x + y, m y - x)``), which are
  well conditioned near 90 degrees where k is not;
* derivatives of k with respect to the coefficients (thesis section 4.3);
* ``nonuniform``: data ``= R(theta) diag(s1, s2) model``; then ``b(R x)`` is proportional to
  ``a_i rho^i`` (``rho = s1/s2``) and eliminating the scale and ``rho`` (a resultant) leaves one
  polynomial in k of degree 2n.

The numeric estimators evaluate these polynomials through :func:`compile_derived`, which hands
them to the code generator (:mod:`bracketalg.evaluators.codegen`): nothing is hand-written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from bracketalg.algebra.linalg import determinant
from bracketalg.algebra.polynomials import PolynomialRing


def coefficient_names(prefix: str, n: int) -> tuple[str, ...]:
    """``a40, a31, ..., a04`` (DESIGN.md's raw names; ``a_4_0`` style beyond degree 9)."""
    if n <= 9:
        return tuple(f"{prefix}{n - i}{i}" for i in range(n + 1))
    return tuple(f"{prefix}_{n - i}_{i}" for i in range(n + 1))


def bombieri_integer_weights(n: int) -> tuple[int, ...]:
    """Integer multiples ``L / C(n, i)`` of the rotation-invariant weights."""
    binoms = [math.comb(n, i) for i in range(n + 1)]
    lcm = 1
    for b in binoms:
        lcm = lcm * b // math.gcd(lcm, b)
    return tuple(lcm // b for b in binoms)


@dataclass(frozen=True)
class RotationDerivation:
    """The exact polynomials of the rotation estimators for leading forms of degree n.

    Variables of ``ring``: ``a...`` (model), ``b...`` (data), then ``k`` (tan or cot).
    Coefficient lists are indexed by the power of k.
    """

    degree: int
    ring: PolynomialRing
    rotated: tuple  # P_i(a, k), i = 0..n
    rotated_cot: tuple  # P~_i(a, m)
    pairwise: tuple  # b_i P_j - b_j P_i, i < j
    stationary: tuple  # coefficients of G(k) in powers of k (polynomials in a, b)
    stationary_cot: tuple

    @property
    def elimination(self) -> tuple:
        """(D0, D1) with k = -D0 / D1 (computed on first use: large for high degrees)."""
        return derive_elimination(self.degree)[0]

    @property
    def elimination_cot(self) -> tuple:
        return derive_elimination(self.degree)[1]

    @property
    def a_names(self) -> tuple[str, ...]:
        return self.ring.names[: self.degree + 1]

    @property
    def b_names(self) -> tuple[str, ...]:
        return self.ring.names[self.degree + 1 : 2 * self.degree + 2]


def _coefficients_in(poly, var_index: int, degree: int, ctx) -> list:
    """Split ``poly`` by powers of variable ``var_index``: list of polynomials, index = power."""
    parts: list[dict] = [dict() for _ in range(degree + 1)]
    for exps, coeff in poly.to_dict().items():
        e = list(exps)
        p = e[var_index]
        e[var_index] = 0
        parts[p][tuple(e)] = coeff
    return [ctx.from_dict(d) for d in parts]


def _substituted_form(n: int, ctx, coeffs, x_image, y_image, x, y) -> list:
    """Coefficients (index i for x^(n-i) y^i) of ``sum_i c_i X^(n-i) Y^i``."""
    total = ctx.from_dict({})
    for i, c in enumerate(coeffs):
        total += c * x_image ** (n - i) * y_image**i
    nv = ctx.nvars()
    xi, yi = nv - 2, nv - 1
    out = []
    for i in range(n + 1):
        part = {}
        for exps, coeff in total.to_dict().items():
            if exps[xi] == n - i and exps[yi] == i:
                e = list(exps)
                e[xi] = e[yi] = 0
                part[tuple(e)] = coeff
        out.append(ctx.from_dict(part))
    return out


def _elimination(pairwise_ref: list, k_index: int, n: int, ctx) -> tuple:
    """Cramer elimination of k^n..k^2 from n equations: returns (D0, D1), k = -D0/D1."""
    M = [_coefficients_in(e, k_index, n, ctx) for e in pairwise_ref]
    high = list(range(n, 1, -1))
    D0 = determinant([[row[j] for j in high] + [row[0]] for row in M])
    D1 = determinant([[row[j] for j in high] + [row[1]] for row in M])
    return D0, D1


@lru_cache(maxsize=None)
def derive_rotation(n: int) -> RotationDerivation:
    """Derive the rotation estimators for leading forms of degree ``n`` (exact, any n >= 1)."""
    if n < 1:
        raise ValueError("degree must be >= 1")
    a_names = coefficient_names("a", n)
    b_names = coefficient_names("b", n)
    ring = PolynomialRing(a_names + b_names + ("k",))
    work = PolynomialRing(a_names + b_names + ("k", "x", "y"))
    ctx = work.zz
    gens = ctx.gens()
    a, b = gens[: n + 1], gens[n + 1 : 2 * n + 2]
    k, x, y = gens[2 * n + 2 :]
    k_index = 2 * n + 2
    rotated_w = _substituted_form(n, ctx, a, x + k * y, y - k * x, x, y)
    rotated_cot_w = _substituted_form(n, ctx, a, k * x + y, k * y - x, x, y)
    w = bombieri_integer_weights(n)

    def stationary(P):
        F = sum((w[i] * b[i] * P[i] for i in range(n + 1)), ctx.from_dict({}))
        G = (1 + k**2) * F.derivative(k_index) - n * k * F
        return _coefficients_in(G, k_index, n + 1, ctx)[: n + 1]

    def pairs(P):
        return [b[i] * P[j] - b[j] * P[i] for i in range(n + 1) for j in range(i + 1, n + 1)]

    def to_ring(polys):
        return tuple(p.project_to_context(ring.zz) for p in polys)

    return RotationDerivation(
        degree=n,
        ring=ring,
        rotated=to_ring(rotated_w),
        rotated_cot=to_ring(rotated_cot_w),
        pairwise=to_ring(pairs(rotated_w)),
        stationary=to_ring(stationary(rotated_w)),
        stationary_cot=to_ring(stationary(rotated_cot_w)),
    )


@lru_cache(maxsize=None)
def derive_elimination(n: int) -> tuple[tuple, tuple]:
    """The thesis' closed form for tan and for cot: ``((D0, D1), (D0~, D1~))``, k = -D0/D1."""
    d = derive_rotation(n)
    ctx = d.ring.zz
    gens = ctx.gens()
    b, k_index = gens[n + 1 : 2 * n + 2], 2 * n + 2
    out = []
    for P in (d.rotated, d.rotated_cot):
        against_first = [b[0] * P[j] - b[j] * P[0] for j in range(1, n + 1)]
        out.append(_elimination(against_first, k_index, n, ctx))
    return out[0], out[1]


@lru_cache(maxsize=None)
def derive_nonuniform(n: int) -> tuple[PolynomialRing, tuple, tuple]:
    """Equation in k = tan(theta) for data ``= R(theta) diag(s1, s2) model`` (leading forms).

    ``b(R x) = cos^n Q_i(b, k)`` with ``Q_i = P_i(b, -k)`` must be proportional to
    ``a_i rho^i``.  The scale is eliminated against coefficient 0 and ``rho`` between the
    equations for coefficients 1 and 2 by a resultant; the primitive part freed of the
    spurious factors ``a_0``, ``Q_0`` is returned as coefficients in powers of k, for the
    triple (0, 1, 2) and for the mirrored triple (n, n-1, n-2).
    """
    if n < 2:
        raise ValueError("the non-uniform estimator needs degree >= 2")
    a_names = coefficient_names("a", n)
    b_names = coefficient_names("b", n)
    ring = PolynomialRing(a_names + b_names + ("k",))
    work = PolynomialRing(a_names + b_names + ("k", "rho", "x", "y"))
    ctx = work.zz
    gens = ctx.gens()
    a, b = gens[: n + 1], gens[n + 1 : 2 * n + 2]
    k, rho, x, y = gens[2 * n + 2 :]
    k_index, rho_index = 2 * n + 2, 2 * n + 3
    Q = _substituted_form(n, ctx, b, x - k * y, y + k * x, x, y)

    def equation(i0: int, i1: int, i2: int, p1: int, p2: int):
        # Q_i1 a_i0 = rho^p1 a_i1 Q_i0  and  Q_i2 a_i0 = rho^p2 a_i2 Q_i0
        e1 = Q[i1] * a[i0] - rho**p1 * a[i1] * Q[i0]
        e2 = Q[i2] * a[i0] - rho**p2 * a[i2] * Q[i0]
        res = e1.resultant(e2, rho_index)
        for spurious in (a[i0], Q[i0]):
            while True:
                g = res.gcd(spurious)
                if g.is_constant():
                    break
                res = res / g
        res = res.primitive()[1]
        deg = res.degrees()[k_index]
        return tuple(
            p.project_to_context(ring.zz) for p in _coefficients_in(res, k_index, deg, ctx)
        )

    # mirrored triple: rho^(i) relative to index n is rho^(i - n) -> use 1/rho, same powers
    return ring, equation(0, 1, 2, 1, 2), equation(n, n - 1, n - 2, 1, 2)


# --- numeric evaluation through the code generator -------------------------------------------


def default_backend() -> str:
    """``"c"`` when a C compiler is on PATH (about 10 us per call), else ``"numpy"``.

    The estimators evaluate a handful of rows at a time, where the vectorized numpy kernels
    pay their block setup (about 1 ms) on every call.
    """
    import shutil

    return "c" if shutil.which("cc") else "numpy"


def compile_derived(polys, variables: tuple[str, ...], backend: str | None = None,
                    checked: bool = True):
    """A vectorized evaluator ``(N, len(variables)) -> (N, len(polys))`` of flint polynomials,
    generated by :func:`bracketalg.evaluators.codegen.compile_polynomials`; ``checked=False``
    gives the raw float64 kernel (no exact re-evaluation where cancellation may cost digits:
    for values needed to a few digits only)."""
    from bracketalg.evaluators.codegen import compile_polynomials

    return compile_polynomials(list(polys), list(variables), backend=backend or default_backend(),
                               checked=checked)


__all__ = [
    "RotationDerivation", "bombieri_integer_weights", "coefficient_names", "compile_derived",
    "default_backend", "derive_elimination", "derive_nonuniform", "derive_rotation",
]
