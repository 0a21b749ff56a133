"""Verification by registration: moment normalisation, a rotation search and robust two-sided
point-to-line ICP of a query contour onto many model contours at once, over the similarity or
the affine group (numba kernels in :mod:`bracketalg.evaluators.recognize.kernels` where numba
is installed, numpy otherwise)."""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from bracketalg.errors import InputError
from bracketalg.evaluators.fitting import as_points, contour_is_closed
from bracketalg.evaluators.recognize.augment import _rotation, _spread, close_gap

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
    try:  # loaded on first use: numba is optional and slow to import (kernels imports no
        # project module, so this is no cycle)
        return importlib.import_module("bracketalg.evaluators.recognize.kernels")
    except ImportError:
        return None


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
    it.  The ``final`` registrations are returned, in candidate order.

    Parameters
    ----------
    query : array (N, 2)
        The query contour.
    models : ModelSet
        The model contours, prepared for one group.
    candidates : sequence of int
        Indices of the models to register onto.
    trim, coverage, iterations, starts, refine, final
        See above.

    Returns
    -------
    list of Registration
        Query -> model maps with their registration distances.

    Raises
    ------
    InputError
        For a query of fewer than 3 points or with degenerate moments.

    Examples
    --------
    >>> import numpy as np
    >>> u = np.linspace(0, 2 * np.pi, 150, endpoint=False)
    >>> bean = np.stack([np.cos(u) + 0.4 * np.cos(2 * u), np.sin(u)], 1)
    >>> A, t = np.array([[1.1, 0.4], [-0.3, 0.9]]), np.array([2.0, -1.0])
    >>> (reg,) = register(bean @ A.T + t, ModelSet("affine", (bean,)), [0])
    >>> bool(reg.distance < 1e-6), np.allclose(reg.linear @ A, np.eye(2), atol=1e-5)
    (True, True)
    """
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


__all__ = ["GROUPS", "ModelSet", "Registration", "fit_maps_to_lines", "normalising_map",
           "polygon_moments", "register"]
