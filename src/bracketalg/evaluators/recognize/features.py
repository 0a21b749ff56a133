"""Absolute affine features of implicit polynomial fits (Civi's thesis, section 3.3).

A relative invariant of degree ``d`` and weight ``w`` satisfies
``I(λ f∘g) = λ^d det(g)^(-w) I(f)``; with ``L = log|I|`` the vector of log-magnitudes, the
map ``L -> P L`` with ``P`` the orthogonal projector onto the complement of ``span{d, w}``
removes both factors, so ``r = sign(I) exp(P L)`` are absolute invariants (weight- and
rank-normalised ratios ``I_k / Π_j |I_j|^(a_kj)``; every monomial absolute invariant of the
catalog is a product of powers of them).  The feature is ``sign(r_k) |r_k|^gamma`` (``gamma``
compresses the dynamic range; the sign of ``f`` is fixed by the fit, outside positive; with
an odd weight the sign of ``I_k`` also records orientation, which random affine maps with
``det > 0`` keep).  The invariants are evaluated by the generated evaluator of the catalog
(:mod:`bracketalg.evaluators.codegen`).
"""

from __future__ import annotations

import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from bracketalg.errors import InputError
from bracketalg.evaluators.codegen import load_evaluator
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    _segment_intersections,
    as_points,
    fit_implicit,
)
from bracketalg.evaluators.recognize.augment import _spread, close_gap, drop_arc, random_affine
from bracketalg.invariants.catalog import Catalog, catalog_from_json

FEATURE_CLIP = 1e6  # |feature| cap: a vanishing normaliser must not produce inf
FIT_POINTS = 200  # contour points fitted, evenly spread (a fit costs in proportion to them)


@dataclass(frozen=True, eq=False)
class InvariantFeatures:
    """Absolute features of one catalog's relative invariants (see the module docstring)."""

    catalog: Catalog
    gamma: float = 0.5
    backend: str = "auto"

    @cached_property
    def evaluator(self):
        return load_evaluator(self.catalog, backend=resolve_backend(self.backend))

    @property
    def degree(self) -> int:
        return int(max(self.catalog.form["degrees"]))

    @cached_property
    def projector(self) -> np.ndarray:
        """``P``: orthogonal projector onto the complement of span{degrees, weights}."""
        inv = {i.id: i for i in self.catalog.invariants}
        M = np.array([[inv[k].degree for k in self.evaluator.INVARIANTS],
                      [inv[k].weight for k in self.evaluator.INVARIANTS]], dtype=float)
        return np.eye(M.shape[1]) - np.linalg.pinv(M) @ M

    @property
    def names(self) -> tuple[str, ...]:
        stem = f"t{''.join(map(str, self.catalog.form['degrees']))}"
        return tuple(f"{stem}:{k}" for k in self.evaluator.INVARIANTS)

    def coefficients(self, polys: Sequence[ImplicitPolynomial]) -> np.ndarray:
        return np.array([p.coefficient_vector(self.evaluator.COEFFICIENTS) for p in polys])

    def __call__(self, C: np.ndarray) -> np.ndarray:
        """Features of coefficient rows ``C`` (N, len(COEFFICIENTS)) -> (N, len(INVARIANTS))."""
        values = self.evaluator.evaluate(np.atleast_2d(C))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            logs = np.log(np.abs(values))
            tiny = np.log(np.finfo(float).tiny)
            logs = np.where(np.isfinite(logs), logs, tiny)  # an exact zero: the smallest scale
            r = np.exp(np.clip(self.gamma * (logs @ self.projector.T), -700, np.log(FEATURE_CLIP)))
        return np.sign(values) * r


def resolve_backend(backend: str) -> str:
    """``auto``: the C evaluator where a C compiler is found (one query is one row, where the
    numpy evaluator's per-operation overhead dominates), else numpy."""
    if backend == "auto":
        return "c" if shutil.which("cc") else "numpy"
    return backend


def fit_shape(points, degree: int, method: str = "3l-whitened", check_simple: bool = True,
              ridge: float = 0.0, c: float | None = None) -> ImplicitPolynomial:
    """The implicit polynomial of ``degree`` fitted to a contour (affine-covariant by default);
    ``c`` is the 3L level-set offset (see :func:`~bracketalg.evaluators.fitting.fit_implicit`)."""
    return fit_implicit(points, degree, method=method, c=c, check_simple=check_simple,
                        ridge=ridge)



def _fits(points, extractors: Sequence[InvariantFeatures], settings: Mapping[str, Any],
          check_simple: bool = True) -> dict[int, ImplicitPolynomial]:
    method, ridge = settings.get("method", "3l-whitened"), float(settings.get("ridge", 0.0))
    points = as_points(points)
    points = points[_spread(len(points), FIT_POINTS)]
    if settings.get("close", False):
        if check_simple:  # the data must be simple; the closing chord may cross a concavity
            crossings = _segment_intersections(as_points(points), closed=False)
            if crossings:
                raise InputError(f"contour crosses itself ({crossings} segment crossings): "
                                 "pass an ordered, simple contour")
        points, check_simple = close_gap(points), False
    c = settings.get("c")
    return {e.degree: fit_shape(points, e.degree, method, check_simple, ridge, c)
            for e in extractors}


def _features(fits: Mapping[int, ImplicitPolynomial],
              extractors: Sequence[InvariantFeatures]) -> np.ndarray:
    return np.concatenate([e(e.coefficients([fits[e.degree]]))[0] for e in extractors])


def _augment_job(job: tuple[np.ndarray, int, str], catalogs: Sequence[Mapping[str, Any]],
                 settings: Mapping[str, Any], backend: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_augmented_features` on plain data (picklable, for process executors); an
    error names the shape (``job[2]``: its file, or its number and class)."""
    extractors = tuple(InvariantFeatures(catalog_from_json(c), settings["gamma"], backend)
                       for c in catalogs)
    try:
        return _augmented_features(job[0], extractors, settings, job[1])
    except InputError as exc:
        raise InputError(f"{job[2]}: {exc}") from None


def _augmented_features(pts: np.ndarray, extractors: Sequence[InvariantFeatures],
                        settings: Mapping[str, Any], seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Features of a contour and of its kept random affine images, and its top-degree fit."""
    s = settings
    top = max(e.degree for e in extractors)
    base = _fits(pts, extractors, s)
    rows = [_features(base, extractors)]
    n = s["augment"]
    rng = np.random.default_rng(seed)
    A, t = random_affine(n, rng, tuple(s["stretch"]))
    cos_min = np.cos(np.radians(s["max_angle"]))
    ref = base[top].values / np.linalg.norm(base[top].values)
    for i in range(n):
        img = pts @ A[i].T + t[i]
        if s["drop"] > 0:
            img = drop_arc(img, rng.uniform(0, s["drop"]), rng)
        try:
            fits = _fits(img, extractors, s, check_simple=False)
        except InputError:
            continue  # a degenerate image (too few distinct points left)
        back = fits[top].compose(A[i], t[i]).values  # in the frame of the original
        if abs(back @ ref) / np.linalg.norm(back) < cos_min:
            continue
        rows.append(_features(fits, extractors))
    return np.array(rows), base[top].values



__all__ = ["FEATURE_CLIP", "FIT_POINTS", "InvariantFeatures", "fit_shape", "resolve_backend"]
