"""The shape index: a database of labelled contours in invariant space, its classifiers and
registration stage, its ``.npz`` files, and the bundled shape sets.

Index files (``.npz``, read with ``allow_pickle=False``): arrays ``features`` (N, D),
``sample_class`` (N,), ``sample_shape`` (N,), ``classes`` (K,) unicode, ``shape_class`` (S,),
``polynomials`` (S, M) (the top-degree fit of each contour, for pictures), ``points`` (P, 2)
with ``point_offsets`` (S+1,) (the model contours of the registration stage), and ``meta``,
one JSON string with ``schema`` (:data:`SCHEMA`), the fit settings, the augmentation settings
and seed, the registration defaults (``group``, ``shortlist``), the feature names and the
embedded catalogs.
"""

from __future__ import annotations

import io
import json
import os
import zipfile
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from bracketalg import datasets
from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.fitting import ImplicitPolynomial
from bracketalg.evaluators.recognize.augment import drop_arc, random_affine
from bracketalg.evaluators.recognize.classify import Decision, _decision, class_ellipsoid
from bracketalg.evaluators.recognize.features import (
    InvariantFeatures,
    _augment_job,
    _features,
    _fits,
)
from bracketalg.evaluators.recognize.register import (
    GROUPS,
    VERIFY_FINAL,
    ModelSet,
    register,
)
from bracketalg.fileio import atomic_write_bytes
from bracketalg.invariants.catalog import Catalog, catalog_from_json, read_catalog
from bracketalg.parallel import SerialExecutor, map_unordered

SCHEMA = "bracketalg.shape-index/2"
CLASSIFIERS = ("mahalanobis", "ellipsoid", "knn")
CATALOG_DIR = Path(__file__).resolve().parents[4] / "catalogs"
DEFAULT_CATALOGS = ("ternary4_affine.json",)  # a cubic fit as well adds cost, not recall
DEFAULT_SHORTLIST = 40  # shapes passed from the invariant stage to registration per query
DEFAULT_REFINE = 8  # of which the best aligned by the rotation search are screened by ICP
DEFAULT_DROP = 0.1  # augmented images lose up to this fraction of the boundary (occlusion)


def _shape_job(shared: Mapping[str, Any], job: tuple[np.ndarray, int, str]):
    """One shape's features (:func:`_augment_job`) with the shared catalogs and settings."""
    return _augment_job(job, **shared)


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

        Parameters
        ----------
        shapes : mapping or sequence of (name, contour)
            Labelled ordered contours (N, 2).
        catalogs : sequence of Catalog or path
            Affine catalogs of one ternary form (default ``ternary4_affine.json``).
        method, augment, seed, stretch, drop, max_angle, gamma, ridge, shrink, close, c
            Fitting, augmentation and feature settings (see above).
        group, shortlist, refine
            Defaults of the registration stage of :meth:`classify`.
        backend, executor
            Evaluator backend and parallel executor.
        names, progress
            What error messages call each shape, and a ``progress(done, total)`` callback.

        Returns
        -------
        ShapeIndex

        Raises
        ------
        InputError
            For no shapes, bad settings or catalogs that are not affine ternary ones.

        Examples
        --------
        >>> import numpy as np
        >>> u = np.linspace(0, 2 * np.pi, 120, endpoint=False)
        >>> shapes = {"ellipse": np.stack([2 * np.cos(u), np.sin(u)], 1),
        ...           "bean": np.stack([np.cos(u) + 0.4 * np.cos(2 * u), np.sin(u)], 1)}
        >>> index = ShapeIndex.build(shapes, augment=3, seed=1)
        >>> index.classes, index.features.shape[1]
        (('ellipse', 'bean'), 8)
        """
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
        # the catalogs and settings are sent to each worker once, not with every shape
        shared = {"catalogs": tuple(cat.to_json_dict() for cat in cats), "settings": settings,
                  "backend": backend}
        if names is None or len(names) != len(items):
            names = [f"shape {k + 1} (class {name!r})" for k, (name, _) in enumerate(items)]
        jobs = [(pts, seed * 1_000_003 + k, names[k]) for k, pts in enumerate(contours)]
        done = {}
        for k, result in map_unordered(_shape_job, jobs, executor or SerialExecutor(),
                                       shared=shared):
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
        compared.

        Parameters
        ----------
        points : array (N, 2)
            The query contour (ordered; open contours are closed by their chord when the index
            was built with ``close``).
        classifier : {"mahalanobis", "ellipsoid", "knn"}
            The invariant-space score (``k``: neighbours of ``knn``, and registrations averaged
            per class).
        check_simple : bool
            Reject self-intersecting contours.
        shortlist, refine, group, final
            The registration stage (see above).

        Returns
        -------
        Decision
            Label, score, margin, scores and the best registration.

        Raises
        ------
        InputError
            For an unknown classifier or group, or a contour that cannot be fitted.

        Examples
        --------
        >>> import numpy as np
        >>> u = np.linspace(0, 2 * np.pi, 120, endpoint=False)
        >>> shapes = {"ellipse": np.stack([2 * np.cos(u), np.sin(u)], 1),
        ...           "bean": np.stack([np.cos(u) + 0.4 * np.cos(2 * u), np.sin(u)], 1)}
        >>> index = ShapeIndex.build(shapes, augment=3, seed=1)
        >>> A = np.array([[1.2, 0.3], [-0.2, 0.8]])
        >>> index.classify(shapes["bean"] @ A.T + [5.0, 1.0], shortlist=2).label
        'bean'
        """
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


# matplotlib's bundled text fonts with a full set of distinct capitals
GLYPH_FONTS = ("DejaVu Sans", "DejaVu Sans Mono", "DejaVu Serif", "STIXGeneral", "cmr10",
               "cmss10", "cmtt10", "cmb10")


def glyph_shapes(fonts: Sequence[str] | None = None, chars: str = "ABCDEFGHIJKLMNOPQRSTUVWXYZ",
                 n_points: int = 400) -> dict[str, np.ndarray]:
    """Glyph outlines keyed ``"font/char"`` (all capitals of :data:`GLYPH_FONTS` by default)."""
    fonts = GLYPH_FONTS if fonts is None else tuple(fonts)
    glyphs = datasets.glyph_contours(chars, fonts=fonts, n_points=n_points)
    return {f"{font}/{ch}": pts for (font, ch), pts in glyphs.items()}


def dataset_shapes(name: str, fonts: Sequence[str] | None = None, per_class: int = 10
                   ) -> list[tuple[str, np.ndarray]]:
    """Labelled contours of a bundled dataset: ``glyphs`` (one class per outline),
    ``horse`` (one class) or ``animal-mnist`` (ten classes, ``per_class`` images each)."""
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
    "CATALOG_DIR", "CLASSIFIERS", "DEFAULT_CATALOGS", "DEFAULT_DROP", "DEFAULT_REFINE",
    "DEFAULT_SHORTLIST", "GLYPH_FONTS", "SCHEMA", "ShapeIndex", "affine_queries",
    "confusion_matrix", "dataset_shapes", "directory_files", "glyph_shapes",
]
