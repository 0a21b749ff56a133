"""Shape recognition in invariant space (Civi's thesis, sections 3.3-3.4), verified by
registration.

A shape (an ordered 2D contour; an open one is first closed by its chord, see
:func:`close_gap`) is fitted by implicit polynomials of the degrees of the chosen catalogs;
the catalogs' relative affine invariants ``I_k`` are evaluated by the generated evaluator and
turned into *absolute* features; each shape of the database becomes a cloud in
feature space under random affine maps (the thesis' SVD parametrisation), and a query is
classified by Mahalanobis distance to each cloud, by each cloud's minimum-volume enclosing
ellipsoid (Khachiyan's algorithm, section 3.4), or by nearest neighbours.  That lookup is the
fast *shortlist* stage: the best shapes are then registered onto the query (:func:`register`:
moment normalisation, a rotation search and robust two-sided point-to-line ICP over the
similarity or affine group), and the registration distance decides.

Features.  A relative invariant of degree ``d`` and weight ``w`` satisfies
``I(λ f∘g) = λ^d det(g)^(-w) I(f)``; with ``L = log|I|`` the vector of log-magnitudes, the
map ``L -> P L`` with ``P`` the orthogonal projector onto the complement of ``span{d, w}``
removes both factors, so ``r = sign(I) exp(P L)`` are absolute invariants (weight- and
rank-normalised ratios ``I_k / Π_j |I_j|^(a_kj)``; every monomial absolute invariant of the
catalog is a product of powers of them).  The feature is ``sign(r_k) |r_k|^gamma`` (``gamma``
compresses the dynamic range; the sign of ``f`` is fixed by the fit, outside positive; with
an odd weight the sign of ``I_k`` also records orientation, which random affine maps with
``det > 0`` keep).

Index files (``.npz``, read with ``allow_pickle=False``): arrays ``features`` (N, D),
``sample_class`` (N,), ``sample_shape`` (N,), ``classes`` (K,) unicode, ``shape_class`` (S,),
``polynomials`` (S, M) (the top-degree fit of each contour, for pictures), ``points`` (P, 2)
with ``point_offsets`` (S+1,) (the model contours of the registration stage), and ``meta``,
one JSON string with ``schema`` (:data:`SCHEMA`), the fit settings, the augmentation settings
and seed, the registration defaults (``group``, ``shortlist``), the feature names and the
embedded catalogs.
"""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.codegen import load_evaluator
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    _segment_intersections,
    as_points,
    contour_is_closed,
    fit_implicit,
)
from bracketalg.fileio import atomic_write_bytes
from bracketalg.invariants.catalog import Catalog, catalog_from_json, read_catalog

SCHEMA = "bracketalg.shape-index/2"
CLASSIFIERS = ("mahalanobis", "ellipsoid", "knn")
CATALOG_DIR = Path(__file__).resolve().parents[3] / "catalogs"
DEFAULT_CATALOGS = ("ternary4_affine.json",)  # a cubic fit as well adds cost, not recall
DEFAULT_SHORTLIST = 40  # shapes passed from the invariant stage to registration per query
DEFAULT_REFINE = 8  # of which the best aligned by the rotation search are screened by ICP
DEFAULT_DROP = 0.1  # augmented images lose up to this fraction of the boundary (occlusion)
FEATURE_CLIP = 1e6  # |feature| cap: a vanishing normaliser must not produce inf
FIT_POINTS = 200  # contour points fitted, evenly spread (a fit costs in proportion to them)


# --- random affine maps -----------------------------------------------------------------------


def _rotation(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def random_affine(
    n: int,
    seed: int | np.random.Generator = 0,
    stretch: tuple[float, float] = (0.5, 2.0),
    shift: float = 10.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random affine maps ``x -> R(θ) diag(λ1, λ2) R(φ) x + t`` (thesis section 3.3.3).

    θ, φ uniform in [0, 2π), λ1, λ2 uniform in ``stretch``, t uniform in [-shift, shift]^2.
    Returns ``A`` (n, 2, 2) and ``t`` (n, 2).
    """
    rng = np.random.default_rng(seed)
    theta, phi = rng.uniform(0, 2 * np.pi, (2, n))
    lam = rng.uniform(*stretch, (n, 2))
    A = _rotation(theta) @ (lam[:, :, None] * _rotation(phi))
    return A, rng.uniform(-shift, shift, (n, 2))


def random_similarity(
    n: int, seed: int | np.random.Generator = 0, scale: tuple[float, float] = (0.5, 2.0),
    shift: float = 10.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` random maps ``x -> s R(θ) x + t``: θ in [0, 2π), s in ``scale``,
    t in [-shift, shift]^2."""
    rng = np.random.default_rng(seed)
    theta = rng.uniform(0, 2 * np.pi, n)
    s = rng.uniform(*scale, n)
    return s[:, None, None] * _rotation(theta), rng.uniform(-shift, shift, (n, 2))


def drop_arc(points, fraction: float, seed: int | np.random.Generator = 0) -> np.ndarray:
    """The contour with a random contiguous ``fraction`` of its points removed, re-started at a
    random point (an open contour when ``fraction > 0``)."""
    pts = np.asarray(points, dtype=float)
    rng = np.random.default_rng(seed)
    start = int(rng.integers(len(pts)))
    rolled = np.roll(pts, -start, axis=0)
    keep = len(pts) - int(round(fraction * len(pts)))
    return rolled[:keep]


def close_gap(points) -> np.ndarray:
    """An open contour closed by its chord: points at the median spacing along the segment
    from the last point back to the first (nothing added to a closed contour).

    A missing arc of a boundary is replaced by the straight segment between its ends; segments
    map to segments under affine maps, so the closed contour of an affine image is the image
    of the closed contour (up to the number of points on the chord)."""
    pts = np.asarray(points, dtype=float)
    if len(pts) < 3:
        return pts
    step = float(np.median(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    gap = float(np.linalg.norm(pts[0] - pts[-1]))
    k = int(round(gap / step)) - 1 if step > 0 else 0
    if k < 1:
        return pts
    s = np.arange(1, k + 1)[:, None] / (k + 1)
    return np.vstack([pts, pts[-1] + s * (pts[0] - pts[-1])])


# --- features ---------------------------------------------------------------------------------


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
    import shutil

    if backend == "auto":
        return "c" if shutil.which("cc") else "numpy"
    return backend


def fit_shape(points, degree: int, method: str = "3l-whitened", check_simple: bool = True,
              ridge: float = 0.0, c: float | None = None) -> ImplicitPolynomial:
    """The implicit polynomial of ``degree`` fitted to a contour (affine-covariant by default);
    ``c`` is the 3L level-set offset (see :func:`~bracketalg.evaluators.fitting.fit_implicit`)."""
    return fit_implicit(points, degree, method=method, c=c, check_simple=check_simple,
                        ridge=ridge)


# --- classifiers ------------------------------------------------------------------------------


def khachiyan_ellipsoid(points, tol: float = 1e-4, max_iter: int = 20000
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-volume enclosing ellipsoid ``{x : (x - c)^T A (x - c) <= 1}`` of points (N, d).

    Khachiyan's barycentric coordinate ascent on the lifted points ``q = (x, 1)``, with the
    away steps of Todd and Yildirim: the weights ``u`` converge to the optimal design; it stops
    when every ``q^T X(u)^{-1} q`` lies within a factor ``1 + tol`` of ``d + 1`` (above, for all
    points; below, for the points of positive weight), which makes the ellipsoid optimal to
    within that factor.  The points must affinely span R^d.
    """
    P = np.asarray(points, dtype=float)
    n, d = P.shape
    if n <= d or np.linalg.matrix_rank(P - P.mean(axis=0)) < d:
        raise InputError(f"an enclosing ellipsoid in R^{d} needs points spanning it (got {n})")
    Q = np.hstack([P, np.ones((n, 1))])
    u = np.full(n, 1.0 / n)
    for _ in range(max_iter):
        m = np.einsum("ij,jk,ik->i", Q, np.linalg.inv(Q.T @ (u[:, None] * Q)), Q)
        up = int(np.argmax(m))
        support = np.flatnonzero(u > 0)
        down = int(support[np.argmin(m[support])])
        grow, shrink = m[up] / (d + 1) - 1, 1 - m[down] / (d + 1)
        if max(grow, shrink) <= tol:
            break
        j = up if grow >= shrink else down
        step = (m[j] - d - 1.0) / ((d + 1.0) * (m[j] - 1.0))
        if j == down:  # an away step may remove the point's weight, no more
            step = max(step, -u[j] / (1.0 - u[j]))
        u *= 1.0 - step
        u[j] += step
        u[j] = max(u[j], 0.0)
    c = u @ P
    S = P.T @ (u[:, None] * P) - np.outer(c, c)
    A = np.linalg.inv(S) / d
    # stopped within tol of the optimum: scale so that every point is enclosed
    A /= max(1.0, float(np.max(np.einsum("ij,jk,ik->i", P - c, A, P - c))))
    return c, A


def class_ellipsoid(points, floor: float, tol: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """An enclosing ellipsoid ``(c, A)`` of a possibly flat cloud: Khachiyan's ellipsoid in the
    cloud's affine hull (its significant principal axes), with semi-axes widened by ``floor``
    in every direction so that it has full dimension."""
    P = np.asarray(points, dtype=float)
    d = P.shape[1]
    mean = P.mean(axis=0)
    _, sv, Vt = np.linalg.svd(P - mean, full_matrices=False)
    r = int(np.sum(sv > max(floor, 1e-12) * np.sqrt(len(P)) * 1e-3)) if len(P) > 1 else 0
    r = min(r, len(P) - 1)
    S = floor**2 * np.eye(d)  # the shape matrix A^{-1}
    c = mean
    if r > 0:
        B = Vt[:r]
        cr, Ar = khachiyan_ellipsoid((P - mean) @ B.T, tol)
        c = mean + cr @ B
        # widen the semi-axes a_i to a_i + floor: (a + f)^2 <= 2 a^2 + 2 f^2 bounds it simply
        S = S + 2 * B.T @ np.linalg.inv(Ar) @ B + floor**2 * np.eye(d)
    return c, np.linalg.inv(S)


@dataclass(frozen=True)
class Decision:
    """A classification: the best class, its score (smaller is closer), the margin (second best
    score minus best) and the scores of the classes compared.

    ``stage`` is ``"invariants"`` (every class, scored in invariant space) or
    ``"registration"`` (the shortlisted classes, scored by the registration distance); then
    ``registration`` is the best one (query -> that shape) and ``shape`` its index."""

    label: str
    score: float
    margin: float
    scores: dict[str, float] = field(repr=False)
    stage: str = "invariants"
    registration: Registration | None = field(default=None, repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        out = {"label": self.label, "score": self.score,  # no second class: margin None
               "margin": self.margin if np.isfinite(self.margin) else None,
               "stage": self.stage, "scores": self.scores}
        if self.registration is not None:
            r = self.registration
            out["registration"] = {"shape": r.model, "linear": r.linear.tolist(),
                                   "translation": r.translation.tolist(),
                                   "distance": r.distance}
        return out


def _decision(classes: Sequence[str], scores: np.ndarray, **extra) -> Decision:
    order = np.argsort(scores, kind="stable")
    best = float(scores[order[0]])
    second = float(scores[order[1]]) if len(order) > 1 else float("inf")
    return Decision(classes[order[0]], best, second - best,
                    {c: float(s) for c, s in zip(classes, scores, strict=True)}, **extra)


# --- verification by registration -------------------------------------------------------------

GROUPS = ("affine", "similarity")
VERIFY_ANGLES = 36  # initial rotations tried in the normalised frames (10 degree steps)
VERIFY_SEARCH_POINTS = 16  # query points scored by the rotation search
VERIFY_STARTS = 2  # of which the best, and the best at least 40 degrees away, are refined
VERIFY_POINTS = 64  # query points used by the ICP iterations (half of them while screening)
VERIFY_MODEL_POINTS = 64  # model points matched back to the query (the two-sided fit)
VERIFY_SCREEN = 2  # ICP steps on every refined candidate and start, on half the points
VERIFY_FINAL = 3  # candidates, the best after screening, carried on to the full ICP
VERIFY_ITERATIONS = 6  # two-sided ICP (Gauss-Newton) steps at most on those
VERIFY_TOL = 1e-7  # an ICP step changing no map parameter by more than this is the last
VERIFY_TRIM = 0.9  # fraction of query->model pairs kept (outliers, noise)
VERIFY_COVERAGE = 0.8  # fraction of model->query pairs kept (a query may miss a boundary arc)
GRID = 128  # nearest-vertex grid per model (cells per side)
QUERY_GRID = 64  # the same for the query (model points matched back to it)
QUERY_POINTS = 200  # query points registered, evenly spread (its polyline and distance)
WINDOW = 2  # segments searched on each side of the grid's vertex


def polygon_moments(points) -> tuple[np.ndarray, np.ndarray]:
    """Centroid ``c`` and second central moments ``S = (1/A) ∫ (x - c)(x - c)^T dA`` of the
    region bounded by the closed polygon through ``points`` (Green's theorem).

    Region moments are affine covariant: the polygon of ``g(P) = A P + t`` has centroid
    ``A c + t`` and moments ``A S A^T``.  Raises :class:`InputError` for a polygon of zero area.
    """
    P = np.asarray(points, dtype=float)
    P = P - P.mean(axis=0)  # conditioning
    x, y = P[:, 0], P[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    if not abs(area) > 1e-12 * max(float(np.sum(P**2)), 1e-300):
        raise InputError("a contour of (numerically) zero area has no affine frame")
    cx = np.sum((x + xn) * cross) / (6 * area)
    cy = np.sum((y + yn) * cross) / (6 * area)
    ixx = np.sum((x * x + x * xn + xn * xn) * cross) / (12 * area)
    iyy = np.sum((y * y + y * yn + yn * yn) * cross) / (12 * area)
    ixy = np.sum((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cross) / (24 * area)
    S = np.array([[ixx - cx * cx, ixy - cx * cy], [ixy - cx * cy, iyy - cy * cy]])
    return np.array([cx, cy]) + np.asarray(points, dtype=float).mean(axis=0), S


def normalising_map(points, group: str = "affine") -> tuple[np.ndarray, np.ndarray]:
    """``(L, c)`` with ``x -> L (x - c)`` taking the region of a contour (closed by its chord) to
    centroid 0 and moments ``I`` (``affine``: ``L = S^(-1/2)``) or ``I/2`` on average
    (``similarity``: ``L = (tr S / 2)^(-1/2) I``).

    For ``g(x) = A x + t`` in the group (``det A > 0``), ``L_g A L^-1`` is a rotation: frames of
    congruent contours differ by a rotation only, up to the effect of a missing arc."""
    if group not in GROUPS:
        raise InputError(f"unknown registration group {group!r}; expected one of {GROUPS}")
    c, S = polygon_moments(close_gap(points))
    w, V = np.linalg.eigh(S)
    if not w.min() > 1e-12 * max(w.max(), 1e-300):
        raise InputError("a contour with degenerate second moments has no affine frame")
    if group == "affine":
        return (V / np.sqrt(w)) @ V.T, c
    return np.eye(2) / np.sqrt(w.mean()), c


@dataclass(frozen=True, eq=False)
class Registration:
    """A registration of a query contour onto model ``model``: ``x -> linear x + translation``
    maps the query into the model's coordinates, and ``distance`` is the registration distance
    of :func:`register` (query -> model, with the model's coverage checked), measured in the
    model's normalised frame (:func:`normalising_map`), so that it is invariant under the
    group."""

    model: int
    linear: np.ndarray
    translation: np.ndarray
    distance: float

    def apply(self, points) -> np.ndarray:
        return np.asarray(points, dtype=float) @ self.linear.T + self.translation


@dataclass(frozen=True, eq=False)
class ModelSet:
    """Contours prepared for registration in one group: each in its normalised frame, as a
    polyline (closed unless ``open`` names it) with a grid of nearest vertices, for closest
    points on many contours at once (:meth:`nearest`)."""

    group: str
    contours: tuple[np.ndarray, ...]
    open: frozenset[int] = frozenset()
    grid: int = GRID

    @cached_property
    def frames(self) -> tuple[np.ndarray, np.ndarray]:
        pairs = [normalising_map(p, self.group) for p in self.contours]
        return np.array([L for L, _ in pairs]), np.array([c for _, c in pairs])

    @cached_property
    def normalised(self) -> tuple[np.ndarray, ...]:
        L, c = self.frames
        return tuple((p - c[k]) @ L[k].T for k, p in enumerate(self.contours))

    @cached_property
    def _flat(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All normalised vertices ``V`` (P, 2) with their segments ``V[next] - V`` and squared
        lengths, and per vertex the global indices of the segments ``-WINDOW .. WINDOW - 1``
        steps along its (closed) contour (P, 2 WINDOW)."""
        sizes = np.array([len(p) for p in self.normalised])
        off = np.concatenate([[0], np.cumsum(sizes)])
        owner = np.repeat(np.arange(len(sizes)), sizes)
        local = np.arange(off[-1]) - off[owner]
        steps = np.arange(-WINDOW, WINDOW + 1)
        window = off[owner][:, None] + (local[:, None] + steps) % sizes[owner][:, None]
        V = np.vstack(self.normalised)
        seg = V[off[owner] + (local + 1) % sizes[owner]] - V
        for k in self.open:  # no closing segment: the last one shrinks to its vertex
            seg[off[k + 1] - 1] = 0.0
        return V, seg, np.maximum((seg**2).sum(1), 1e-300), np.ascontiguousarray(window[:, :-1])

    @cached_property
    def grids(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per model: origin (S, 2), cell size (S,) and the global index of a vertex nearest
        each cell (S, grid, grid), by the Euclidean distance transform of the rasterised
        vertices (exact up to the rasterisation, which the segment window of
        :meth:`nearest` absorbs)."""
        from scipy.ndimage import distance_transform_edt

        off = np.concatenate([[0], np.cumsum([len(p) for p in self.normalised])])
        origins, steps, cells = [], [], []
        for k, p in enumerate(self.normalised):
            r = 1.25 * float(np.abs(p).max())
            step = 2 * r / self.grid
            ij = np.clip(np.floor((p + r) / step).astype(int), 0, self.grid - 1)
            owner = np.full((self.grid, self.grid), -1, dtype=np.int64)
            owner[ij[:, 0], ij[:, 1]] = np.arange(len(p))
            _, (ii, jj) = distance_transform_edt(owner < 0, return_indices=True)
            cells.append((owner[ii, jj] + off[k]).astype(np.int32))
            origins.append((-r, -r))
            steps.append(step)
        return np.array(origins, dtype=float), np.array(steps), np.array(cells)

    @cached_property
    def subsets(self) -> np.ndarray:
        """``VERIFY_MODEL_POINTS`` vertices per model, evenly spread along it (S, m, 2)."""
        return np.array([p[_spread(len(p), VERIFY_MODEL_POINTS)] for p in self.normalised])

    def grid_vertex(self, X: np.ndarray, models: np.ndarray) -> np.ndarray:
        """The grid's vertex (global index) for points ``X`` (B, n, 2) of ``models`` (B,)."""
        origin, step, cells = self.grids
        ij = np.floor((X - origin[models][:, None]) / step[models][:, None, None]).astype(int)
        np.clip(ij, 0, self.grid - 1, out=ij)
        return cells[models[:, None], ij[..., 0], ij[..., 1]]

    def nearest(self, X: np.ndarray, models: np.ndarray, normals: bool = False) -> tuple:
        """Closest points to ``X`` (B, n, 2) on the polylines of ``models`` (B,), searched on
        the ``2 WINDOW`` segments around the grid's vertex.  Returns distances (B, n) and
        points (B, n, 2), and with ``normals`` the unit normals of their segments (B, n, 2).
        Runs the numba kernel where numba is installed, else the numpy one."""
        return self._nearest(X, models, _numba_nearest())[: 3 if normals else 2]

    def _nearest(self, X, models, kernel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        V, seg, seg2, window = self._flat
        origin, step, cells = self.grids
        args = (np.ascontiguousarray(X, dtype=float),
                np.ascontiguousarray(models, dtype=np.int64), origin, step, cells, V, seg, seg2,
                window)
        return (kernel or _nearest_numpy)(*args)


def _nearest_numpy(X, models, origin, step, cells, V, seg, seg2, window):
    """:meth:`ModelSet.nearest` in numpy: distances, closest points and segment normals."""
    ij = np.floor((X - origin[models][:, None]) / step[models][:, None, None]).astype(np.int64)
    np.clip(ij, 0, cells.shape[1] - 1, out=ij)
    w = window[cells[models[:, None], ij[..., 0], ij[..., 1]]]  # (B, n, 2 WINDOW) segments
    a, ab = V[w], seg[w]
    Y = X[..., None, :] - a
    s = np.clip((Y[..., 0] * ab[..., 0] + Y[..., 1] * ab[..., 1]) / seg2[w], 0.0, 1.0)
    E = Y - s[..., None] * ab
    d2 = E[..., 0] ** 2 + E[..., 1] ** 2
    j = np.argmin(d2, axis=-1)[..., None]
    C = np.take_along_axis(a + s[..., None] * ab, j[..., None], -2)[..., 0, :]
    t = np.take_along_axis(ab, j[..., None], -2)[..., 0, :]
    n = np.stack([-t[..., 1], t[..., 0]], -1)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)
    return np.sqrt(np.take_along_axis(d2, j, -1)[..., 0]), C, n


def _numba_kernels():
    """The module of numba kernels, or None where numba is not installed."""
    try:
        from bracketalg.evaluators import _recognize_kernels
    except ImportError:
        return None
    return _recognize_kernels


@lru_cache(maxsize=1)
def _numba_nearest():
    """:func:`_nearest_numpy` compiled by numba (cached on disk), or None without numba."""
    kernels = _numba_kernels()
    return None if kernels is None else kernels.nearest


def _trimmed_mean_square(d: np.ndarray, trim: float) -> np.ndarray:
    """Mean of the ``trim`` fraction of smallest squares along the last axis."""
    keep = max(1, int(np.ceil(trim * d.shape[-1])))
    return np.partition(d**2, keep - 1, axis=-1)[..., :keep].mean(axis=-1)


def fit_maps_to_lines(P: np.ndarray, C: np.ndarray, N: np.ndarray, weights: np.ndarray,
                      group: str, M0: np.ndarray, t0: np.ndarray, damping: float = 1e-6
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares maps ``x -> M x + t`` putting ``P[b, i]`` on the lines through
    ``C[b, i]`` with unit normals ``N[b, i]`` (point-to-line ICP, a Gauss-Newton step for the
    distance to a curve): minimise ``Σ w (N·(M P + t - C))^2 + μ |β - β0|^2`` over the group's
    parameters ``β`` (``affine``: M and t; ``similarity``: ``M = [[a, -b], [b, a]]`` and t),
    ``β0`` those of the current map ``(M0, t0)`` and ``μ = damping · tr H`` (Levenberg)."""
    nx, ny = N[..., 0], N[..., 1]
    px, py = P[..., 0], P[..., 1]
    if group == "similarity":
        J = np.stack([nx * px + ny * py, ny * px - nx * py, nx, ny], -1)
    else:
        J = np.stack([nx * px, nx * py, ny * px, ny * py, nx, ny], -1)
    y = nx * C[..., 0] + ny * C[..., 1]
    if group == "similarity":
        beta0 = np.stack([M0[:, 0, 0], M0[:, 1, 0], t0[:, 0], t0[:, 1]], -1)
    else:
        beta0 = np.concatenate([M0.reshape(-1, 4), t0], -1)
    Jw = J * weights[..., None]
    H = Jw.transpose(0, 2, 1) @ J
    mu = damping * np.trace(H, axis1=1, axis2=2)[:, None]
    H += mu[..., None] * np.eye(J.shape[-1])
    rhs = (Jw.transpose(0, 2, 1) @ y[..., None])[..., 0] + mu * beta0
    beta = np.linalg.solve(H, rhs[..., None])[..., 0]
    if group == "similarity":
        a, b = beta[:, 0], beta[:, 1]
        M = np.stack([np.stack([a, -b], -1), np.stack([b, a], -1)], -2)
        return M, beta[:, 2:]
    return beta[:, :4].reshape(-1, 2, 2), beta[:, 4:]


def _spread(n: int, m: int) -> np.ndarray:
    return np.linspace(0, n, min(m, n), endpoint=False).astype(int)


def register(query, models: ModelSet, candidates: Sequence[int], *,
             trim: float = VERIFY_TRIM, coverage: float = VERIFY_COVERAGE,
             iterations: int = VERIFY_ITERATIONS, starts: int = VERIFY_STARTS,
             refine: int | None = None, final: int | None = None) -> list[Registration]:
    """Register a query contour onto each candidate model (robust two-sided ICP), all
    candidates at once.

    Both are taken to their normalised frames (:func:`normalising_map`), where they differ by
    a rotation up to the effect of a missing arc; ``VERIFY_ANGLES`` rotations of
    ``VERIFY_SEARCH_POINTS`` query points are scored against every candidate, and the
    ``refine`` candidates best aligned (default all) go on with their ``starts`` best angles
    (at least 40 degrees apart).  ICP is Gauss-Newton over the group
    (:func:`fit_maps_to_lines`) on two sets of pairs: the ``trim`` fraction of query points
    closest to the model, each with the tangent line of its closest model point, and the
    ``coverage`` fraction of ``VERIFY_MODEL_POINTS`` model points closest to the query
    polyline, each with the (mapped) query tangent line at its closest query point.  The
    model side keeps the query from shrinking onto part of the model; ``coverage < 1`` lets
    the query miss an arc.  Point-to-line pairs converge to machine precision on exact data.

    Coarse to fine: ``VERIFY_SCREEN`` steps on half the points screen every start; each
    candidate keeps its best start, and the ``final`` candidates of smallest residual (default
    all) get up to ``iterations`` more steps on all ``VERIFY_POINTS`` (stopping at
    ``VERIFY_TOL``).  A registration's ``distance`` is the larger of the two trimmed RMS
    distances (all query points to the model; model points to the query), in the model's
    normalised frame: 0 for an exact image of a part of the model covering ``coverage`` of
    it.  The ``final`` registrations are returned, in candidate order."""
    cand = np.asarray(list(candidates), dtype=np.int64)
    if len(cand) == 0:
        return []
    pts = as_points(query)
    if len(pts) < 3:
        raise InputError("registration needs a contour of at least 3 points")
    pts = pts[_spread(len(pts), QUERY_POINTS)]
    mine = ModelSet(models.group, (pts,),
                    frozenset() if contour_is_closed(pts) else frozenset({0}), QUERY_GRID)
    (Lq,), (cq,) = mine.frames
    qn = mine.normalised[0]
    qs = qn[_spread(len(qn), VERIFY_POINTS)]
    # initial rotations, scored by the distance to the grid's vertex
    K = VERIFY_ANGLES
    R = _rotation(2 * np.pi * np.arange(K) / K)
    score = _rotation_scores(qn[_spread(len(qn), VERIFY_SEARCH_POINTS)], R, cand, models,
                             trim, _numba_rotation_scores())
    cand, score = _best(cand, score.min(axis=1), refine, score)
    picked = []
    for _ in range(starts):  # the best angles, each at least 40 degrees from those before
        best = np.argmin(score, axis=1)
        picked.append(best)
        gap = np.abs((np.arange(K)[None] - best[:, None] + K // 2) % K - K // 2)
        score = np.where(gap < K // 8, np.inf, score)
    S = len(picked)
    mods = np.repeat(cand, S)
    Ms = models.subsets[mods]
    kernel = _numba_icp()
    M, t, last = _icp(qs[::2], R[np.stack(picked, 1).ravel()], np.zeros((len(mods), 2)), mods,
                      Ms[:, ::2], models, mine, trim, coverage, VERIFY_SCREEN, kernel)
    # each candidate's best start by its screening residual; the best candidates go on
    pick = np.arange(len(cand)) * S + np.argmin(last.reshape(len(cand), S), axis=1)
    (keep,) = _best(np.arange(len(cand)), last[pick], final)
    cand, pick = cand[keep], pick[keep]
    M, t, _ = _icp(qs, M[pick], t[pick], cand, Ms[pick], models, mine, trim, coverage,
                   iterations, kernel, VERIFY_TOL)
    Ms = Ms[pick]
    d, _ = models.nearest(qn @ M.transpose(0, 2, 1) + t[:, None], cand)
    zero = np.zeros(len(cand), dtype=np.int64)
    _, Cq = mine.nearest((Ms - t[:, None]) @ np.linalg.inv(M).transpose(0, 2, 1), zero)
    r = np.linalg.norm(Cq @ M.transpose(0, 2, 1) + t[:, None] - Ms, axis=-1)
    dist = np.maximum(np.sqrt(_trimmed_mean_square(d, trim)),
                      np.sqrt(_trimmed_mean_square(r, coverage)))
    Lm, cm = models.frames
    Li = np.linalg.inv(Lm[cand])
    linear_n = M @ Lq
    linear = Li @ linear_n
    shift = cm[cand] + (Li @ (t - linear_n @ cq)[..., None])[..., 0]
    return [Registration(int(cand[b]), linear[b], shift[b], float(dist[b]))
            for b in range(len(cand))]


def _best(items: np.ndarray, cost: np.ndarray, size: int | None, *rows: np.ndarray) -> tuple:
    """The ``size`` items of smallest cost (all when ``size`` is None), in their order, with
    the matching entries of ``rows``."""
    if size is not None and size < len(items):
        keep = np.sort(np.argsort(cost, kind="stable")[:max(size, 1)])
        return (items[keep], *(r[keep] for r in rows))
    return (items, *rows)


def _rotation_scores(qa, R, cand, models: ModelSet, trim: float, kernel=None) -> np.ndarray:
    """Scores (C, K) of the rotations ``R`` (K, 2, 2) of the points ``qa`` onto each
    candidate: the ``trim`` mean of the squared distances to the grid's vertex."""
    V = models._flat[0]
    origin, step, cells = models.grids
    if kernel is not None:
        return kernel(np.ascontiguousarray(qa), np.ascontiguousarray(R), cand, origin, step,
                      cells, V, float(trim))
    K = len(R)
    X = np.broadcast_to((qa @ R.transpose(0, 2, 1))[None], (len(cand), K, len(qa), 2))
    X = X.reshape(-1, len(qa), 2)
    E = X - V[models.grid_vertex(X, np.repeat(cand, K))]
    return _trimmed_mean_square(np.sqrt((E**2).sum(-1)), trim).reshape(len(cand), K)


@lru_cache(maxsize=1)
def _numba_rotation_scores():
    """:func:`_rotation_scores` compiled by numba (cached on disk), or None without numba."""
    kernels = _numba_kernels()
    return None if kernels is None else kernels.rotation_scores


def _icp_numpy(qs, M, t, mods, Ms, models: ModelSet, mine: ModelSet, trim: float,
               coverage: float, iterations: int, tol: float = 0.0
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ICP steps of :func:`register` in numpy: the maps ``(M, t)`` after ``iterations``
    steps (a map stops early after a step changing none of its parameters by more than
    ``tol``) and the residual (the larger trimmed mean square) before each map's last step."""
    M, t = M.copy(), t.copy()
    last = np.full(len(mods), np.inf)
    active = np.arange(len(mods))
    for _ in range(iterations):
        if len(active) == 0:
            break
        Ma, ta, Msa = M[active], t[active], Ms[active]
        X = qs @ Ma.transpose(0, 2, 1) + ta[:, None]
        d, C, N = models.nearest(X, mods[active], normals=True)
        Minv = np.linalg.inv(Ma)
        zero = np.zeros(len(active), dtype=np.int64)
        _, Cq, Nq = mine.nearest((Msa - ta[:, None]) @ Minv.transpose(0, 2, 1), zero, True)
        r = np.linalg.norm(Cq @ Ma.transpose(0, 2, 1) + ta[:, None] - Msa, axis=-1)
        Nq = Nq @ Minv  # normals map by M^-T
        Nq /= np.maximum(np.linalg.norm(Nq, axis=-1, keepdims=True), 1e-300)
        last[active] = np.maximum(_trimmed_mean_square(d, trim),
                                  _trimmed_mean_square(r, coverage))
        # model -> query pairs: M c + t on the line through m along the mapped query tangent
        P = np.concatenate([np.broadcast_to(qs, X.shape), Cq], 1)
        Mn, tn = fit_maps_to_lines(P, np.concatenate([C, Msa], 1), np.concatenate([N, Nq], 1),
                                   np.concatenate([_kept(d, trim), _kept(r, coverage)], 1),
                                   models.group, Ma, ta)
        change = np.maximum(np.abs(Mn - Ma).max(axis=(1, 2)), np.abs(tn - ta).max(axis=1))
        M[active], t[active] = Mn, tn
        active = active[change > tol]
    return M, t, last


def _icp(qs, M, t, mods, Ms, models: ModelSet, mine: ModelSet, trim: float, coverage: float,
         iterations: int, kernel=None, tol: float = 0.0
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_icp_numpy`, by the numba kernel when ``kernel`` is given."""
    if kernel is None:
        return _icp_numpy(qs, M, t, mods, Ms, models, mine, trim, coverage, iterations, tol)
    V, seg, seg2, window = models._flat
    origin, step, cells = models.grids
    Vq, segq, seg2q, windowq = mine._flat
    originq, stepq, cellsq = mine.grids
    M, t = np.array(M, dtype=float), np.array(t, dtype=float)  # updated in place: copies
    last = kernel(np.ascontiguousarray(qs), M, t, np.ascontiguousarray(mods, dtype=np.int64),
                  np.ascontiguousarray(Ms), origin, step, cells, V, seg, seg2, window,
                  originq[0], stepq[0], cellsq[0], Vq, segq, seg2q, windowq,
                  float(trim), float(coverage), int(iterations), models.group == "affine",
                  1e-6, float(tol))
    return M, t, last


@lru_cache(maxsize=1)
def _numba_icp():
    """The ICP steps of :func:`_icp_numpy` compiled by numba (cached on disk; ``M`` and ``t``
    are updated in place), or None without numba."""
    kernels = _numba_kernels()
    return None if kernels is None else kernels.icp


def _kept(d: np.ndarray, fraction: float) -> np.ndarray:
    """Weights (0/1) keeping the ``fraction`` smallest entries of each row."""
    keep = max(1, int(np.ceil(fraction * d.shape[1])))
    return (d <= np.partition(d, keep - 1, axis=1)[:, keep - 1:keep]).astype(float)


# --- the index --------------------------------------------------------------------------------


def _as_catalog(catalog: Catalog | str | os.PathLike) -> Catalog:
    if isinstance(catalog, Catalog):
        return catalog
    path = Path(catalog)
    if not path.exists() and (CATALOG_DIR / path).exists():
        path = CATALOG_DIR / path
    return read_catalog(path)


@dataclass(frozen=True, eq=False)
class ShapeIndex:
    """A database of shapes indexed by absolute affine invariants.

    ``features[i]`` is the feature vector of sample ``i`` of class ``classes[sample_class[i]]``
    and of shape ``sample_shape[i]`` (each shape contributes its own features and those of its
    random affine images); ``polynomials[k]`` is the fit of shape ``k`` at the highest catalog
    degree, ``points[k]`` the contour (the model that queries are registered onto) and
    ``shape_class[k]`` its class.  ``settings`` records the fit method, feature exponent,
    augmentation, seed and the verification defaults (``group``, ``shortlist``).  Build with
    :meth:`build`.
    """

    catalogs: tuple[Catalog, ...]
    classes: tuple[str, ...]
    features: np.ndarray
    sample_class: np.ndarray
    sample_shape: np.ndarray
    polynomials: np.ndarray
    points: tuple[np.ndarray, ...]
    shape_class: np.ndarray
    settings: Mapping[str, Any]
    backend: str = "auto"

    def __post_init__(self) -> None:
        f = np.asarray(self.features, dtype=float)
        sc = np.asarray(self.sample_class, dtype=np.int64)
        if f.ndim != 2 or sc.shape != (len(f),) or len(f) == 0:
            raise SchemaError("shape index: features must be (N, D) with one class per row")
        if sc.min() < 0 or sc.max() >= len(self.classes) or len(set(self.classes)) != len(
                self.classes):
            raise SchemaError("shape index: sample classes must index distinct class names")
        if f.shape[1] != len(self.feature_names):
            raise SchemaError(f"shape index: {f.shape[1]} feature columns but the catalogs "
                              f"give {len(self.feature_names)}")
        shc = np.asarray(self.shape_class, dtype=np.int64)
        if shc.shape != (len(self.points),) or len(np.atleast_2d(self.polynomials)) != len(
                self.points) or (len(shc) and (shc.min() < 0 or shc.max() >= len(self.classes))):
            raise SchemaError("shape index: one class and one polynomial per indexed contour")
        ss = np.asarray(self.sample_shape, dtype=np.int64)
        if ss.shape != sc.shape or ss.min() < 0 or ss.max() >= len(shc) or np.any(
                shc[ss] != sc):
            raise SchemaError("shape index: each sample must name an indexed contour of its "
                              "class")
        if self.settings.get("group", "affine") not in GROUPS:
            raise SchemaError(f"shape index: unknown registration group "
                              f"{self.settings.get('group')!r}")
        object.__setattr__(self, "features", f)
        object.__setattr__(self, "sample_class", sc)
        object.__setattr__(self, "sample_shape", ss)
        object.__setattr__(self, "shape_class", shc)

    # -- features

    @cached_property
    def extractors(self) -> tuple[InvariantFeatures, ...]:
        gamma = float(self.settings.get("gamma", 0.5))
        return tuple(InvariantFeatures(c, gamma, self.backend) for c in self.catalogs)

    @property
    def feature_names(self) -> tuple[str, ...]:
        return tuple(n for e in self.extractors for n in e.names)

    def featurize(self, points, check_simple: bool = True) -> np.ndarray:
        """The feature vector (D,) of one contour."""
        return _features(_fits(points, self.extractors, self.settings, check_simple),
                         self.extractors)

    # -- building

    @classmethod
    def build(
        cls,
        shapes: Mapping[str, Any] | Sequence[tuple[str, Any]],
        catalogs: Sequence[Catalog | str | os.PathLike] = DEFAULT_CATALOGS,
        *,
        method: str = "3l-whitened",
        augment: int = 30,
        seed: int = 0,
        stretch: tuple[float, float] = (0.5, 2.0),
        drop: float = DEFAULT_DROP,
        max_angle: float = 90.0,
        gamma: float = 0.5,
        ridge: float = 0.0,
        shrink: float = 1.0,
        close: bool = True,
        c: float | None = None,
        group: str = "affine",
        shortlist: int = DEFAULT_SHORTLIST,
        refine: int = DEFAULT_REFINE,
        backend: str = "auto",
        executor=None,
        names: Sequence[str] | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> ShapeIndex:
        """Index labelled contours: ``shapes`` maps a class name to a contour (N, 2) (or is a
        sequence of (name, contour) pairs; repeated names pool their samples).

        Each contour contributes itself and ``augment`` random affine images (λ in
        ``stretch``; with ``drop > 0`` each image also loses a random arc of up to that
        fraction of its points).  As in the thesis, an image is discarded when its fit, mapped
        back, makes an angle above ``max_angle`` degrees with the original fit.  ``gamma`` is
        the feature exponent, ``ridge`` the fits' ridge and ``shrink`` the weight of the pooled
        covariance in each class' Mahalanobis metric; ``close`` closes open contours by their
        chord (:func:`close_gap`) before fitting, here and at query time; ``c`` is the 3L
        offset (default that of :func:`fit_implicit`).  ``group``, ``shortlist`` and ``refine`` are
        the defaults of :meth:`classify`'s registration stage.  ``executor``
        (a ``concurrent.futures.Executor``) fits the shapes in parallel; ``names`` (one per
        shape, e.g. its file) say which shape an error is about; ``progress(done, total)`` is
        called as each shape is fitted; ``backend`` picks
        the generated evaluator (``numpy``, ``numba``, ``c`` or ``auto``).
        """
        from bracketalg.parallel import SerialExecutor, map_unordered

        items = list(shapes.items()) if isinstance(shapes, Mapping) else list(shapes)
        if not items:
            raise InputError("no shapes to index")
        if augment < 0 or not 0 <= drop < 1 or not 0 < stretch[0] <= stretch[1]:
            raise InputError("need augment >= 0, 0 <= drop < 1 and 0 < stretch[0] <= stretch[1]")
        if group not in GROUPS or shortlist < 0 or refine < 1:
            raise InputError(f"need a group in {GROUPS}, shortlist >= 0 and refine >= 1")
        classes = tuple(dict.fromkeys(str(name) for name, _ in items))
        cats = tuple(_as_catalog(c) for c in catalogs)
        for cat in cats:
            if cat.group != "affine" or cat.form.get("nvars") != 3 or len(
                    cat.form["degrees"]) != 1:
                raise InputError("recognition uses affine catalogs of one ternary form (an "
                                 f"implicit curve); got a {cat.group} catalog of {cat.form}")
        settings = {"method": method, "augment": int(augment), "seed": int(seed),
                    "stretch": [float(s) for s in stretch], "drop": float(drop),
                    "max_angle": float(max_angle), "gamma": float(gamma), "ridge": float(ridge),
                    "shrink": float(shrink), "close": bool(close),
                    "c": None if c is None else float(c), "group": group,
                    "shortlist": int(shortlist), "refine": int(refine)}
        contours = [np.asarray(pts, dtype=float) for _, pts in items]
        work = partial(_augment_job, catalogs=tuple(cat.to_json_dict() for cat in cats),
                       settings=settings, backend=backend)
        if names is None or len(names) != len(items):
            names = [f"shape {k + 1} (class {name!r})" for k, (name, _) in enumerate(items)]
        jobs = [(pts, seed * 1_000_003 + k, names[k]) for k, pts in enumerate(contours)]
        done = {}
        for k, result in map_unordered(work, jobs, executor or SerialExecutor()):
            done[k] = result
            if progress is not None:
                progress(len(done), len(jobs))
        feats = [done[k][0] for k in range(len(items))]
        shape_class = np.array([classes.index(str(name)) for name, _ in items])
        sample_shape = np.concatenate([np.full(len(f), k) for k, f in enumerate(feats)])
        return cls(cats, classes, np.vstack(feats), shape_class[sample_shape], sample_shape,
                   np.array([done[k][1] for k in range(len(items))]),
                   tuple(contours), shape_class, settings, backend)

    # -- classification

    @cached_property
    def scale(self) -> np.ndarray:
        """Per-feature robust scale (median absolute deviation over all samples)."""
        med = np.median(self.features, axis=0)
        mad = np.median(np.abs(self.features - med), axis=0)
        return np.where(mad > 0, mad, 1.0)

    @cached_property
    def _gaussians(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per class: mean, inverse covariance and log-determinant (scaled features).

        A class covariance from n samples in d dimensions is noisy or singular (the cloud of
        an exactly covariant fit is a point), so it is shrunk towards the pooled within-class
        covariance W: ``(n S_c + ν W) / (n + ν)`` with ``ν = settings["shrink"]`` (default
        1: on glyphs the class' own spread matters more than the pooled one), plus a ridge."""
        Z = self.features / self.scale
        d = Z.shape[1]
        K = len(self.classes)
        counts = np.bincount(self.sample_class, minlength=K)
        means = np.zeros((K, d))
        np.add.at(means, self.sample_class, Z)
        means /= np.maximum(counts, 1)[:, None]
        R = Z - means[self.sample_class]
        W = R.T @ R / max(len(Z) - K, 1)
        total = np.cov(Z.T).reshape(d, d) if len(Z) > 1 else np.eye(d)
        floor = 1e-4 * max(float(np.trace(total)) / d, 1e-300)
        nu = float(self.settings.get("shrink", 1.0))
        invs, logdets = [], []
        for k in range(K):
            Rk = R[self.sample_class == k]
            S = (Rk.T @ Rk + nu * W) / (counts[k] + nu) + floor * np.eye(d)
            invs.append(np.linalg.inv(S))
            logdets.append(np.linalg.slogdet(S)[1])
        return np.array(means), np.array(invs), np.array(logdets)

    @cached_property
    def ellipsoids(self) -> tuple[np.ndarray, np.ndarray]:
        Z = self.features / self.scale
        # widen by the smallest axis of a typical (shrunk) class covariance ellipsoid
        floor = float(np.sqrt(np.median(1.0 / np.linalg.eigvalsh(self._gaussians[1]).max(1))))
        pairs = [class_ellipsoid(Z[self.sample_class == k], floor)
                 for k in range(len(self.classes))]
        return np.array([c for c, _ in pairs]), np.array([A for _, A in pairs])

    def scores(self, features, classifier: str = "ellipsoid", k: int = 1) -> np.ndarray:
        """Class scores (Q, K) of feature rows (Q, D): smaller is closer.

        ``mahalanobis``: distance to the class mean in the metric of the class covariance;
        ``ellipsoid``: ``sqrt((z - c)^T A (z - c))`` for the class' minimal enclosing ellipsoid
        (below 1 inside); ``knn``: mean distance to the ``k`` nearest samples of the class.
        """
        Z = np.atleast_2d(np.asarray(features, dtype=float)) / self.scale
        if classifier == "mahalanobis":
            means, invs, _ = self._gaussians
            D = Z[:, None, :] - means[None]
            return np.sqrt(np.einsum("qki,kij,qkj->qk", D, invs, D))
        if classifier == "ellipsoid":
            cs, As = self.ellipsoids
            D = Z[:, None, :] - cs[None]
            return np.sqrt(np.einsum("qki,kij,qkj->qk", D, As, D))
        if classifier == "knn":
            if k < 1:
                raise InputError(f"knn needs k >= 1, got {k}")
            X = self.features / self.scale
            dist = np.sqrt(((Z[:, None, :] - X[None]) ** 2).sum(-1))
            out = np.empty((len(Z), len(self.classes)))
            for c in range(len(self.classes)):
                dc = dist[:, self.sample_class == c]
                kk = min(k, dc.shape[1])
                out[:, c] = np.partition(dc, kk - 1, axis=1)[:, :kk].mean(axis=1)
            return out
        raise InputError(f"unknown classifier {classifier!r}; expected one of {CLASSIFIERS}")

    def shortlist(self, features, classifier: str = "ellipsoid", k: int = 1,
                  size: int | None = None) -> np.ndarray:
        """The ``size`` indexed shapes closest to one feature vector, closest first: by the
        invariant-space score of their class (``classifier``), ties (shapes of one class)
        broken by the distance to the shape's nearest sample; with ``knn``, by that distance
        alone."""
        size = int(self.settings.get("shortlist", DEFAULT_SHORTLIST) if size is None else size)
        z = np.atleast_2d(np.asarray(features, dtype=float))[0] / self.scale
        order, starts, Z = self._by_shape
        near = np.full(len(self.points), np.inf)
        near[self.sample_shape[order[starts]]] = np.minimum.reduceat(
            ((Z - z) ** 2).sum(1), starts)
        near = np.sqrt(near)
        if classifier == "knn":
            return np.argsort(near, kind="stable")[:size]
        by_class = self.scores(z * self.scale, classifier, k)[0][self.shape_class]
        return np.lexsort((near, by_class))[:size]

    @cached_property
    def _by_shape(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples grouped by shape: their order, the first of each group in it, and
        their scaled features in that order."""
        order = np.argsort(self.sample_shape, kind="stable")
        starts = np.flatnonzero(np.diff(self.sample_shape[order], prepend=-1))
        return order, starts, (self.features / self.scale)[order]

    def models(self, group: str) -> ModelSet:
        """The indexed contours prepared for registration in ``group`` (cached)."""
        if group not in GROUPS:
            raise InputError(f"unknown registration group {group!r}; expected one of {GROUPS}")
        cache = self._model_sets
        if group not in cache:
            cache[group] = ModelSet(group, self.points)
        return cache[group]

    @cached_property
    def _model_sets(self) -> dict[str, ModelSet]:
        return {}

    def classify(self, points, classifier: str = "ellipsoid", k: int = 1,
                 check_simple: bool = True, *, shortlist: int | None = None,
                 refine: int | None = None, group: str | None = None,
                 final: int = VERIFY_FINAL) -> Decision:
        """The class of one contour, with its margin.

        Two stages: the invariant-space ``classifier`` (:meth:`scores`) ranks the shapes, and
        the ``shortlist`` best (default ``settings["shortlist"]``; 0 stops after the first
        stage) are registered onto the query (:func:`register` over ``group``, default
        ``settings["group"]``, screening the ``refine`` best aligned by its rotation search,
        default ``settings["refine"]``, and refining the ``final`` best screened).  A class'
        score is then the mean of its ``k`` smallest registration distances (0 for an exact
        image of a part of the shape), and only the classes of the ``final`` shapes are
        compared."""
        return self.verify(points, self.featurize(points, check_simple), classifier, k,
                           shortlist=shortlist, refine=refine, group=group, final=final)

    def verify(self, points, features, classifier: str = "ellipsoid", k: int = 1, *,
               shortlist: int | None = None, refine: int | None = None,
               group: str | None = None, final: int = VERIFY_FINAL) -> Decision:
        """:meth:`classify` given the contour's features (:meth:`featurize`)."""
        size = int(self.settings.get("shortlist", DEFAULT_SHORTLIST) if shortlist is None
                   else shortlist)
        if size <= 0:
            return _decision(self.classes, self.scores(features, classifier, k)[0])
        refine = int(self.settings.get("refine", DEFAULT_REFINE) if refine is None else refine)
        cand = self.shortlist(features, classifier, k, size)
        regs = register(points, self.models(group or self.settings.get("group", "affine")),
                        cand, refine=refine, final=final)
        dist = np.array([r.distance for r in regs])
        cand = np.array([r.model for r in regs])
        owners = self.shape_class[cand]
        kept = list(dict.fromkeys(int(c) for c in owners))
        scores = np.array([np.mean(np.sort(dist[owners == c])[:max(k, 1)]) for c in kept])
        best = regs[int(np.argmin(dist))]
        return _decision([self.classes[c] for c in kept], scores, stage="registration",
                         registration=best)

    # -- files

    def save(self, path: str | os.PathLike) -> Path:
        """Write the index as ``.npz`` (see the module docstring), atomically."""
        import io

        meta = {"schema": SCHEMA, "settings": dict(self.settings),
                "feature_names": list(self.feature_names),
                "catalogs": [c.to_json_dict() for c in self.catalogs]}
        offsets = np.cumsum([0] + [len(p) for p in self.points])
        buf = io.BytesIO()
        np.savez_compressed(
            buf, meta=np.array(json.dumps(meta)), classes=np.array(self.classes, dtype=str),
            features=self.features, sample_class=self.sample_class,
            sample_shape=self.sample_shape,
            polynomials=np.asarray(self.polynomials, dtype=float),
            points=np.vstack(self.points) if self.points else np.zeros((0, 2)),
            point_offsets=offsets, shape_class=np.asarray(self.shape_class, dtype=np.int64))
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike, backend: str = "auto") -> ShapeIndex:
        """Read an index written by :meth:`save`; :class:`SchemaError` if it is not one."""
        path = Path(path)
        try:
            with path.open("rb") as handle:
                magic = handle.read(4)
        except FileNotFoundError:
            raise InputError(f"no shape index at {path}") from None
        except OSError as exc:
            raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
        if magic != b"PK\x03\x04":  # every .npz is a zip archive
            raise SchemaError(f"{path}: not a shape index (an .npz archive written by "
                              "`recognize build`)")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except ValueError:  # numpy's message advises allow_pickle=True: never for a user file
            raise SchemaError(f"{path}: not a shape index (it holds Python objects, which "
                              "are not loaded)") from None
        except (OSError, zipfile.BadZipFile, EOFError, zlib.error) as exc:
            raise SchemaError(f"{path}: not a readable shape index ({exc})") from None
        need = ("meta", "classes", "features", "sample_class", "sample_shape", "polynomials",
                "points", "point_offsets", "shape_class")
        missing = [k for k in need if k not in arrays]
        if missing:
            raise SchemaError(f"{path}: not a shape index (missing arrays {missing})")
        _check_index_arrays(arrays, path)
        try:
            meta = json.loads(str(arrays["meta"]))
        except (ValueError, RecursionError) as exc:
            raise SchemaError(f"{path}: corrupt index metadata ({exc})") from None
        if not isinstance(meta, dict) or meta.get("schema") != SCHEMA:
            found = meta.get("schema") if isinstance(meta, dict) else None
            raise SchemaError(f"{path}: unknown shape-index schema {found!r}; this version "
                              f"reads {SCHEMA!r} (rebuild it with `bracketalg recognize "
                              "build`)")
        if not isinstance(meta.get("catalogs", []), list) or not isinstance(
                meta.get("settings", {}), dict):
            raise SchemaError(f"{path}: corrupt index metadata")
        cats = tuple(catalog_from_json(c, f"{path}: embedded catalog")
                     for c in meta.get("catalogs", []))
        if not cats:
            raise SchemaError(f"{path}: the index embeds no catalog")
        off = arrays["point_offsets"].astype(np.int64)
        pts = arrays["points"]
        if off.ndim != 1 or off[0] != 0 or off[-1] != len(pts) or np.any(np.diff(off) < 0):
            raise SchemaError(f"{path}: inconsistent point offsets")
        index = cls(cats, tuple(str(c) for c in arrays["classes"]), arrays["features"],
                    arrays["sample_class"], arrays["sample_shape"], arrays["polynomials"],
                    tuple(pts[a:b] for a, b in zip(off[:-1], off[1:], strict=True)),
                    arrays["shape_class"], meta.get("settings", {}), backend)
        if list(index.feature_names) != meta.get("feature_names"):
            raise SchemaError(f"{path}: feature names do not match the embedded catalogs")
        return index

    def base_polynomial(self, k: int) -> ImplicitPolynomial:
        """The fit of shape ``k`` at the highest catalog degree."""
        return ImplicitPolynomial(2, max(e.degree for e in self.extractors), self.polynomials[k])


def _check_index_arrays(arrays: Mapping[str, np.ndarray], path: Path) -> None:
    """Shapes, kinds and ranges of an index's arrays (so that a damaged file is a
    :class:`SchemaError` here, not an IndexError in a query)."""
    def bad(what: str):
        raise SchemaError(f"{path}: not a consistent shape index ({what})")

    feats, polys, pts = arrays["features"], arrays["polynomials"], arrays["points"]
    ints = {k: arrays[k] for k in ("sample_class", "sample_shape", "shape_class",
                                   "point_offsets")}
    if any(a.ndim != 1 or a.dtype.kind not in "iu" for a in ints.values()):
        bad("integer arrays expected")
    if feats.ndim != 2 or feats.dtype.kind != "f" or polys.ndim != 2 or polys.dtype.kind != "f":
        bad("features and polynomials are float tables")
    if pts.ndim != 2 or pts.shape[1:] != (2,) or pts.dtype.kind != "f":
        bad("points are rows of x, y")
    if arrays["classes"].ndim != 1 or arrays["meta"].ndim != 0:
        bad("classes and metadata")
    nclass, nshape = len(arrays["classes"]), len(ints["shape_class"])
    if len(ints["sample_class"]) != len(feats) or len(ints["sample_shape"]) != len(feats):
        bad("one class and one shape per sample")
    if len(polys) != nshape or len(ints["point_offsets"]) != nshape + 1:
        bad("one polynomial and one contour per shape")
    for key, n in (("sample_class", nclass), ("shape_class", nclass), ("sample_shape", nshape)):
        if len(ints[key]) and (ints[key].min() < 0 or ints[key].max() >= n):
            bad(f"{key} out of range")
    if not (np.all(np.isfinite(feats)) and np.all(np.isfinite(polys))):
        bad("values that are not finite")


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


# matplotlib's bundled text fonts with a full set of distinct capitals
GLYPH_FONTS = ("DejaVu Sans", "DejaVu Sans Mono", "DejaVu Serif", "STIXGeneral", "cmr10",
               "cmss10", "cmtt10", "cmb10")


def glyph_shapes(fonts: Sequence[str] | None = None, chars: str = "ABCDEFGHIJKLMNOPQRSTUVWXYZ",
                 n_points: int = 400) -> dict[str, np.ndarray]:
    """Glyph outlines keyed ``"font/char"`` (all capitals of :data:`GLYPH_FONTS` by default)."""
    from bracketalg import datasets

    fonts = GLYPH_FONTS if fonts is None else tuple(fonts)
    glyphs = datasets.glyph_contours(chars, fonts=fonts, n_points=n_points)
    return {f"{font}/{ch}": pts for (font, ch), pts in glyphs.items()}


def dataset_shapes(name: str, fonts: Sequence[str] | None = None, per_class: int = 10
                   ) -> list[tuple[str, np.ndarray]]:
    """Labelled contours of a bundled dataset: ``glyphs`` (one class per outline),
    ``horse`` (one class) or ``animal-mnist`` (ten classes, ``per_class`` images each)."""
    from bracketalg import datasets

    if name == "glyphs":
        return list(glyph_shapes(fonts).items())
    if name == "horse":
        return [("horse", datasets.horse_contour(n_points=400))]
    if name == "animal-mnist":
        return datasets.animal_mnist(per_class=per_class, n_points=100)
    raise InputError(f"unknown dataset {name!r}; expected glyphs, horse or animal-mnist")


def directory_files(directory: str | os.PathLike) -> list[tuple[str, Path]]:
    """Labelled contour files: ``DIR/*.csv`` (class = file name) and ``DIR/CLASS/*.csv``
    (class = sub-directory name)."""
    root = Path(directory)
    if not root.is_dir():
        raise InputError(f"{root} is not a directory")
    out = [(f.stem, f) for f in sorted(root.glob("*.csv"))]
    out += [(f.parent.name, f) for f in sorted(root.glob("*/*.csv"))]
    if not out:
        raise InputError(f"{root} holds no CSV contours (DIR/*.csv or DIR/CLASS/*.csv)")
    return out


def affine_queries(index: ShapeIndex, per_shape: int = 5, seed: int = 1, drop: float = 0.0
                   ) -> list[tuple[str, np.ndarray]]:
    """Labelled test contours: fresh random affine images (thesis ranges) of every indexed
    shape, each re-started at a random point and missing an arc of ``drop`` of its points."""
    rng = np.random.default_rng(seed)
    out = []
    stretch = tuple(index.settings.get("stretch", (0.5, 2.0)))
    for k, pts in enumerate(index.points):
        A, t = random_affine(per_shape, rng, stretch)
        for i in range(per_shape):
            out.append((index.classes[int(index.shape_class[k])],
                        drop_arc(pts @ A[i].T + t[i], drop, rng)))
    return out


def confusion_matrix(index: ShapeIndex, queries: Sequence[tuple[str, np.ndarray]],
                     classifier: str = "ellipsoid", *, shortlist: int | None = None,
                     refine: int | None = None, group: str | None = None,
                     progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """Counts (K, K): row = true class, column = decided class (:meth:`ShapeIndex.classify`),
    over labelled query contours; ``progress(done, total)`` after each query."""
    pos = {c: i for i, c in enumerate(index.classes)}
    M = np.zeros((len(index.classes),) * 2, dtype=np.int64)
    for k, (label, pts) in enumerate(queries):
        decision = index.classify(pts, classifier, check_simple=False, shortlist=shortlist,
                                  refine=refine, group=group)
        M[pos[label], pos[decision.label]] += 1
        if progress is not None:
            progress(k + 1, len(queries))
    return M


__all__ = [
    "CLASSIFIERS", "DEFAULT_CATALOGS", "DEFAULT_DROP", "DEFAULT_REFINE", "DEFAULT_SHORTLIST",
    "GLYPH_FONTS", "GROUPS", "SCHEMA", "Decision", "InvariantFeatures", "ModelSet", "Registration",
    "ShapeIndex", "affine_queries", "class_ellipsoid", "close_gap", "confusion_matrix",
    "dataset_shapes", "directory_files", "drop_arc", "fit_maps_to_lines", "fit_shape",
    "glyph_shapes", "khachiyan_ellipsoid", "normalising_map", "polygon_moments",
    "random_affine", "random_similarity", "register", "resolve_backend",
]
