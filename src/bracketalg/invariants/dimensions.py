"""Exact dimensions of the SL_k invariants of forms, by the Weyl character formula.

A monomial in the raw coefficients of forms in k variables has a torus weight: the sum of the
exponent vectors ``e`` of its coefficients ``a_e`` (a vector in Z^k).  The degree-d part of the
coefficient ring is a GL_k representation whose weight multiplicities ``m(μ)`` are these
monomial counts, and the multiplicity of the one-dimensional representation det^w -- the space
of the (relative) invariants of weight w -- is given by Brauer's form of the Weyl character
formula,

    dim = Σ_{σ ∈ S_k} sgn(σ) · m(λ + δ − σ(δ)),      λ = (w, …, w),  δ = (k−1, …, 1, 0).

For binary forms this is Cayley–Sylvester, ``m(w, w) − m(w+1, w−1)``.  The counts are exact
integers (a dynamic programme over the coefficients, vectorised with numpy), so the dimension
is exact and costs nothing like a kernel computation; the symbolic method uses it to know when
a basis is complete.  Only the projective group (SL_k, reductive) has such a formula; the
affine and Euclidean groups are left to the kernel method.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import permutations

import numpy as np

from bracketalg.errors import InputError
from bracketalg.invariants.forms import Form, FormSystem
from bracketalg.invariants.tableaux import multidegrees

__all__ = ["weight_multiplicities", "invariant_dimension", "invariant_dimensions"]


def _permutation_sign(perm: Sequence[int]) -> int:
    sign, seen = 1, [False] * len(perm)
    for i in range(len(perm)):
        if seen[i]:
            continue
        j, length = i, 0
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        sign *= -1 if length % 2 == 0 else 1
    return sign


def weight_multiplicities(form: Form, degree: int) -> np.ndarray:
    """Counts of the degree-``degree`` monomials in the coefficients of ``form`` by torus
    weight: entry ``[E_1, …, E_{k−1}]`` counts those whose exponent vectors sum to
    ``(E_1, …, E_{k−1}, n·degree − ΣE_i)``.

    >>> weight_multiplicities(Form(2, 2), 2).tolist()   # a0², a0a1, a0a2 + a1², a1a2, a2²
    [1, 1, 2, 1, 1]
    """
    if degree < 0:
        raise InputError(f"degree must be non-negative, got {degree}")
    k, n = form.nvars, form.degree
    top = n * degree
    shape = (degree + 1,) + (top + 1,) * (k - 1)
    total = 1
    for i in range(1, degree + 1):  # the number of monomials bounds every count
        total = total * (len(form.exponents) + i - 1) // i
    dtype = np.int64 if total < 2**62 else object
    counts = np.zeros(shape, dtype=dtype)
    counts[(0,) * k] = 1
    for e in form.exponents:
        shift = e[: k - 1]
        # multiply by 1/(1 − t·z^e): new[t, E] = old[t, E] + new[t − 1, E − e]
        for t in range(1, degree + 1):
            src = (t - 1,) + tuple(slice(0, top + 1 - s) for s in shift)
            dst = (t,) + tuple(slice(s, top + 1) for s in shift)
            counts[dst] += counts[src]
    return counts[degree]


def _joint_multiplicities(system: FormSystem, degrees: Sequence[int]) -> np.ndarray:
    """Weight multiplicities of the monomials of multidegree ``degrees`` (one per form): the
    convolution of the forms' counts."""
    out = None
    for form, d in zip(system.forms, degrees, strict=True):
        counts = weight_multiplicities(form, int(d))
        if out is None:
            out = counts
            continue
        shape = tuple(a + b - 1 for a, b in zip(out.shape, counts.shape, strict=True))
        new = np.zeros(shape, dtype=object)
        for idx in zip(*np.nonzero(counts)):
            where = tuple(slice(i, i + s) for i, s in zip(idx, out.shape, strict=True))
            new[where] += out.astype(object) * int(counts[idx])
        out = new
    assert out is not None
    return out


def invariant_dimension(system: FormSystem, degree: int) -> int:
    """The dimension of the SL_k invariants of total degree ``degree`` in the coefficients
    (joint forms: summed over the splits of the degree among the forms).

    >>> s = FormSystem.of("binary", [5])
    >>> [invariant_dimension(s, d) for d in (4, 8, 12, 16, 18)]
    [1, 2, 3, 4, 1]
    >>> [invariant_dimension(FormSystem.of("ternary", [3]), d) for d in range(1, 7)]
    [0, 0, 0, 1, 0, 1]
    """
    if degree < 0:
        raise InputError(f"degree must be non-negative, got {degree}")
    k = system.nvars
    delta = tuple(range(k - 1, -1, -1))
    perms = [(p, _permutation_sign(p)) for p in permutations(range(k))]
    dim = 0
    for degs in multidegrees(system, degree):
        total = sum(f.degree * d for f, d in zip(system.forms, degs, strict=True))
        if total % k:
            continue
        w = total // k
        counts = _joint_multiplicities(system, degs)
        for perm, sign in perms:
            mu = [w + delta[i] - delta[perm[i]] for i in range(k)]
            if min(mu) < 0 or any(m >= s for m, s in zip(mu, counts.shape, strict=False)):
                continue
            dim += sign * int(counts[tuple(mu[: k - 1])])
    return dim


def invariant_dimensions(system: FormSystem, max_degree: int) -> dict[int, int]:
    """:func:`invariant_dimension` for the degrees 1..max_degree.

    >>> invariant_dimensions(FormSystem.of("binary", [4]), 6)
    {1: 0, 2: 1, 3: 1, 4: 1, 5: 1, 6: 2}
    """
    return {d: invariant_dimension(system, d) for d in range(1, max_degree + 1)}
