"""Bracket symbols evaluated numerically at any form: a Waring decomposition, then the
tensor network of :mod:`bracketalg.invariants.waring` in complex floating point.

The big generators of a generator table are stored by symbol (their polynomials have up to
~10⁶ terms).  To evaluate such a generator at a given form f -- raw coefficients a_e, not a
sum of powers -- f is first written as ``f = Σ_{j=1}^{r} (v_j · x)^n`` with complex vectors
v_j, r the generic Waring rank (:func:`~bracketalg.invariants.waring.generic_rank`): a
generic form has such a decomposition (Alexander–Hirschowitz), found here by a damped
Gauss–Newton iteration with minimum-norm steps (``numpy.linalg.lstsq``) from seeded random
starts, on the system ``multinomial(e) · Σ_j v_j^e = a_e`` of the form's coefficient count
N in r·k complex unknowns.  Then the symbol's umbral image is the network of one r-index per
letter and one ``det(v_{j1}, …, v_{jk})`` tensor per bracket, contracted letter by letter
(weights 1), times ``Π n!^d`` -- the same quantity as
:func:`~bracketalg.invariants.waring.waring_value` and the tables' stored values, so that
``evaluate_symbol(...) = scale × polynomial(f)`` for an expanded generator.

Accuracy: the decomposition's residual is checked (relative ``tol``); the value inherits
its conditioning (tested against expanded polynomials and ``I(f∘g) = det(g)^w I(f)``).
Forms on the exceptional loci (no rank-r decomposition, e.g. a binary form with a root of
high multiplicity) make the iteration fail with :class:`DecompositionError`.
"""

from __future__ import annotations

from collections.abc import Sequence
from math import factorial

import numpy as np

from bracketalg.errors import BracketalgError, InputError
from bracketalg.invariants.forms import Form, multinomial
from bracketalg.invariants.groups import Bracket
from bracketalg.invariants.waring import (
    check_projective,
    contract_network,
    det_tensor,
    generic_rank,
    network_order,
)

__all__ = ["DecompositionError", "waring_decomposition", "evaluate_symbol"]


class DecompositionError(BracketalgError):
    """No Waring decomposition of the requested rank was found for a form."""


def waring_decomposition(form: Form, coefficients: Sequence[complex], *, rank: int | None = None,
                         seed: int = 0, tries: int = 20, tol: float = 1e-11,
                         max_iter: int = 200) -> np.ndarray:
    """Complex vectors ``v`` (rank × k) with ``Σ_j (v_j · x)^n = f``.

    Parameters
    ----------
    form
        The form's degree and number of variables.
    coefficients
        The raw coefficients of f, in the order of ``form.exponents``.
    rank
        The number of terms (default: the generic rank).
    seed, tries, max_iter
        The random starts (complex Gaussian) and the iterations per start.
    tol
        The relative residual ``‖Σ_j (v_j·x)^n − f‖ / ‖f‖`` to reach.

    Returns
    -------
    numpy.ndarray
        Complex array of shape (rank, k).

    Raises
    ------
    InputError
        For the zero form or a wrong number of coefficients.
    DecompositionError
        When no start converges.

    Examples
    --------
    >>> v = waring_decomposition(Form(2, 3), [1, 0, 0, 1])   # x^3 + y^3
    >>> bool(np.allclose(sorted(np.abs(v).ravel()), [0, 0, 1, 1], atol=1e-8))
    True
    """
    exps = np.array(form.exponents, dtype=np.int64)
    a = np.asarray(coefficients, dtype=complex)
    if a.shape != (len(exps),):
        raise InputError(f"a form of degree {form.degree} in {form.nvars} variables has "
                         f"{len(exps)} coefficients, got {a.size}")
    size = float(np.linalg.norm(a))
    if size == 0:
        raise InputError("the zero form has no Waring decomposition")
    a = a / size
    r, k, n = generic_rank(form) if rank is None else rank, form.nvars, form.degree
    mult = np.array([multinomial(tuple(e)) for e in exps], dtype=float)
    rng = np.random.default_rng(seed)

    def residual(v):
        return mult * np.prod(v[:, None, :] ** exps[None, :, :], axis=2).sum(axis=0) - a

    def jacobian(v):
        jac = np.empty((len(exps), r, k), dtype=complex)
        for i in range(k):
            lowered = exps.copy()
            lowered[:, i] = np.maximum(lowered[:, i] - 1, 0)
            jac[:, :, i] = (mult * exps[:, i])[:, None] * np.prod(
                v[:, None, :] ** lowered[None, :, :], axis=2).T
        return jac.reshape(len(exps), r * k)

    for _ in range(tries):
        v = (rng.standard_normal((r, k)) + 1j * rng.standard_normal((r, k))) / np.sqrt(2 * r)
        res = residual(v)
        err = float(np.linalg.norm(res))
        for _ in range(max_iter):
            if err < tol:
                return v * complex(size) ** (1 / n)
            step = np.linalg.lstsq(jacobian(v), -res, rcond=None)[0].reshape(r, k)
            t = 1.0
            while t > 1e-4:
                trial = v + t * step
                new = residual(trial)
                if np.linalg.norm(new) < err:
                    v, res, err = trial, new, float(np.linalg.norm(new))
                    break
                t /= 2
            else:
                break  # no descent from here: another start
        if err < tol:
            return v * complex(size) ** (1 / n)
    raise DecompositionError(f"no Waring decomposition of rank {r} found in {tries} starts "
                             f"(relative residual {err:.1e}); the form may be special")


def evaluate_symbol(monomial: Sequence[Bracket], nletters: int, form: Form,
                    coefficients: Sequence[complex], *, seed: int = 0) -> complex:
    """``Π n!^d`` times the umbral image of a bracket monomial of one form (projective
    brackets), at the form with raw ``coefficients`` (order of ``form.exponents``), in
    complex floating point -- the normalisation of the tables' exact values.

    Raises
    ------
    InputError
        For brackets that are not projective, or a bad coefficient vector.
    DecompositionError
        When the form has no decomposition of the generic rank (:func:`waring_decomposition`).

    Examples
    --------
    >>> disc = (Bracket("det", (0, 1)),) * 2          # [ab]^2 of a binary quadric
    >>> round(evaluate_symbol(disc, 2, Form(2, 2), [1, 0, -1]).real, 9)   # x^2 - y^2
    -8.0
    """
    check_projective(monomial, form.nvars)
    v = waring_decomposition(form, coefficients, seed=seed)
    tensor = det_tensor(v)[None]
    weights = np.ones((1, v.shape[0]), dtype=complex)
    value = contract_network(tuple(monomial), network_order(tuple(monomial), nletters, v.shape[0]),
                      tensor, weights)
    return complex(value[0]) * float(factorial(form.degree)) ** nletters
