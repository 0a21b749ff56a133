"""Shape recognition in invariant space (Civi's thesis, sections 3.3-3.4).

A shape (an ordered 2D contour; an open one is first closed by its chord, see
:func:`close_gap`) is fitted by implicit polynomials of the degrees of the chosen catalogs;
the catalogs' relative affine invariants ``I_k`` are evaluated by the generated evaluator and
turned into *absolute* features; each shape of the database becomes a cloud in
feature space under random affine maps (the thesis' SVD parametrisation), and a query is
classified by Mahalanobis distance to each cloud, by each cloud's minimum-volume enclosing
ellipsoid (Khachiyan's algorithm, section 3.4), or by nearest neighbours.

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
``sample_class`` (N,), ``classes`` (K,) unicode, ``shape_class`` (S,), ``polynomials`` (S, M)
(the top-degree fit of each contour, for pictures), ``points`` (P, 2) with ``point_offsets``
(S+1,), and ``meta``, one JSON string with
``schema`` (:data:`SCHEMA`), the fit settings, the augmentation settings and seed, the feature
names and the embedded catalogs.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from pathlib import Path
from typing import Any

import numpy as np

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.codegen import load_evaluator
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    _segment_intersections,
    as_points,
    fit_implicit,
)
from bracketalg.fileio import atomic_write_bytes
from bracketalg.invariants.catalog import Catalog, catalog_from_json, read_catalog

SCHEMA = "bracketalg.shape-index/1"
CLASSIFIERS = ("mahalanobis", "ellipsoid", "knn")
CATALOG_DIR = Path(__file__).resolve().parents[3] / "catalogs"
DEFAULT_CATALOGS = ("ternary4_affine.json", "ternary3_affine.json")
DEFAULT_DROP = 0.1  # augmented images lose up to this fraction of the boundary (occlusion)
FEATURE_CLIP = 1e6  # |feature| cap: a vanishing normaliser must not produce inf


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
    score minus best) and every class' score."""

    label: str
    score: float
    margin: float
    scores: dict[str, float] = field(repr=False)

    def to_json_dict(self) -> dict[str, Any]:
        return {"label": self.label, "score": self.score, "margin": self.margin,
                "scores": self.scores}


def _decision(classes: Sequence[str], scores: np.ndarray) -> Decision:
    order = np.argsort(scores, kind="stable")
    best = float(scores[order[0]])
    second = float(scores[order[1]]) if len(order) > 1 else float("inf")
    return Decision(classes[order[0]], best, second - best,
                    {c: float(s) for c, s in zip(classes, scores, strict=True)})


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
    (each shape contributes its own features and those of its random affine images);
    ``polynomials[k]`` is the fit of shape ``k`` at the highest catalog degree, ``points[k]``
    the contour and ``shape_class[k]`` its class (for pictures).  ``settings`` records the fit
    method, feature exponent, augmentation and seed.  Build with :meth:`build`.
    """

    catalogs: tuple[Catalog, ...]
    classes: tuple[str, ...]
    features: np.ndarray
    sample_class: np.ndarray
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
        object.__setattr__(self, "features", f)
        object.__setattr__(self, "sample_class", sc)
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
        backend: str = "auto",
        executor=None,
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
        offset (default that of :func:`fit_implicit`).  ``executor``
        (a ``concurrent.futures.Executor``) fits the shapes in parallel; ``backend`` picks
        the generated evaluator (``numpy``, ``numba``, ``c`` or ``auto``).
        """
        from bracketalg.parallel import SerialExecutor, map_unordered

        items = list(shapes.items()) if isinstance(shapes, Mapping) else list(shapes)
        if not items:
            raise InputError("no shapes to index")
        if augment < 0 or not 0 <= drop < 1 or not 0 < stretch[0] <= stretch[1]:
            raise InputError("need augment >= 0, 0 <= drop < 1 and 0 < stretch[0] <= stretch[1]")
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
                    "c": None if c is None else float(c)}
        contours = [np.asarray(pts, dtype=float) for _, pts in items]
        work = partial(_augment_job, catalogs=tuple(cat.to_json_dict() for cat in cats),
                       settings=settings, backend=backend)
        jobs = [(pts, seed * 1_000_003 + k) for k, pts in enumerate(contours)]
        done = dict(map_unordered(work, jobs, executor or SerialExecutor()))
        feats, labels = [], []
        for k, (name, _) in enumerate(items):
            feats.append(done[k][0])
            labels.append(np.full(len(done[k][0]), classes.index(str(name))))
        shape_class = np.array([classes.index(str(name)) for name, _ in items])
        return cls(cats, classes, np.vstack(feats), np.concatenate(labels),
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

    def classify(self, points, classifier: str = "ellipsoid", k: int = 1,
                 check_simple: bool = True) -> Decision:
        """The class of one contour, with its margin."""
        feats = self.featurize(points, check_simple)
        return _decision(self.classes, self.scores(feats, classifier, k)[0])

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
            polynomials=np.asarray(self.polynomials, dtype=float),
            points=np.vstack(self.points) if self.points else np.zeros((0, 2)),
            point_offsets=offsets, shape_class=np.asarray(self.shape_class, dtype=np.int64))
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike, backend: str = "auto") -> ShapeIndex:
        """Read an index written by :meth:`save`; :class:`SchemaError` if it is not one."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except FileNotFoundError:
            raise InputError(f"no shape index at {path}") from None
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
            raise SchemaError(f"{path}: not a readable shape index ({exc})") from None
        need = ("meta", "classes", "features", "sample_class", "polynomials", "points",
                "point_offsets", "shape_class")
        missing = [k for k in need if k not in arrays]
        if missing:
            raise SchemaError(f"{path}: not a shape index (missing arrays {missing})")
        try:
            meta = json.loads(str(arrays["meta"]))
        except json.JSONDecodeError as exc:
            raise SchemaError(f"{path}: corrupt index metadata ({exc})") from None
        if not isinstance(meta, dict) or meta.get("schema") != SCHEMA:
            found = meta.get("schema") if isinstance(meta, dict) else None
            raise SchemaError(f"{path}: unknown shape-index schema {found!r}; this version "
                              f"reads {SCHEMA!r}")
        cats = tuple(catalog_from_json(c, f"{path}: embedded catalog")
                     for c in meta.get("catalogs", []))
        if not cats:
            raise SchemaError(f"{path}: the index embeds no catalog")
        off = arrays["point_offsets"].astype(np.int64)
        pts = arrays["points"]
        if off.ndim != 1 or off[0] != 0 or off[-1] != len(pts) or np.any(np.diff(off) < 0):
            raise SchemaError(f"{path}: inconsistent point offsets")
        index = cls(cats, tuple(str(c) for c in arrays["classes"]), arrays["features"],
                    arrays["sample_class"], arrays["polynomials"],
                    tuple(pts[a:b] for a, b in zip(off[:-1], off[1:], strict=True)),
                    arrays["shape_class"], meta.get("settings", {}), backend)
        if list(index.feature_names) != meta.get("feature_names"):
            raise SchemaError(f"{path}: feature names do not match the embedded catalogs")
        return index

    def base_polynomial(self, k: int) -> ImplicitPolynomial:
        """The fit of shape ``k`` at the highest catalog degree."""
        return ImplicitPolynomial(2, max(e.degree for e in self.extractors), self.polynomials[k])


def _fits(points, extractors: Sequence[InvariantFeatures], settings: Mapping[str, Any],
          check_simple: bool = True) -> dict[int, ImplicitPolynomial]:
    method, ridge = settings.get("method", "3l-whitened"), float(settings.get("ridge", 0.0))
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


def _augment_job(job: tuple[np.ndarray, int], catalogs: Sequence[Mapping[str, Any]],
                 settings: Mapping[str, Any], backend: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_augmented_features` on plain data (picklable, for process executors)."""
    extractors = tuple(InvariantFeatures(catalog_from_json(c), settings["gamma"], backend)
                       for c in catalogs)
    return _augmented_features(job[0], extractors, settings, job[1])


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


def directory_shapes(directory: str | os.PathLike) -> list[tuple[str, np.ndarray]]:
    """Labelled contours of ``DIR/*.csv`` (class = file name) and ``DIR/CLASS/*.csv``
    (class = sub-directory name)."""
    from bracketalg.datasets import read_points

    root = Path(directory)
    if not root.is_dir():
        raise InputError(f"{root} is not a directory")
    out = [(f.stem, read_points(f)) for f in sorted(root.glob("*.csv"))]
    out += [(f.parent.name, read_points(f)) for f in sorted(root.glob("*/*.csv"))]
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
                     classifier: str = "ellipsoid") -> np.ndarray:
    """Counts (K, K): row = true class, column = decided class, over labelled query contours."""
    pos = {c: i for i, c in enumerate(index.classes)}
    M = np.zeros((len(index.classes),) * 2, dtype=np.int64)
    for label, pts in queries:
        M[pos[label], pos[index.classify(pts, classifier, check_simple=False).label]] += 1
    return M


__all__ = [
    "CLASSIFIERS", "DEFAULT_CATALOGS", "DEFAULT_DROP", "GLYPH_FONTS", "SCHEMA", "Decision",
    "InvariantFeatures", "ShapeIndex", "affine_queries", "class_ellipsoid", "close_gap",
    "confusion_matrix", "dataset_shapes", "directory_shapes", "drop_arc", "fit_shape",
    "glyph_shapes", "khachiyan_ellipsoid", "random_affine", "random_similarity",
    "resolve_backend",
]
