"""The 2D pose's data terms and least squares (private to :mod:`bracketalg.evaluators.pose`).

* without points: the translation from the degree n-1 coefficients and the thesis' weighted
  least squares of all lower-degree coefficients (section 4.2.2);
* with points: the batched Gauss-Newton registration of the translation on the model IP, the
  mean distance of the mapped-back data to the model points (:class:`_Screen`, which scores
  the candidates and tests whether two poses differ by a symmetry of the model);
* the Levenberg-Marquardt refinements (the group's parameters; the six of the affine map);
* the model side, prepared once per model: the nearest model point (:class:`_NearestGrid`,
  exact, where numba is installed; else a KD-tree) and the refinement field on the model.

Where numba is installed the hot loops (registration, chamfer scores, the whole rigid
refinement) run as the kernels of :mod:`bracketalg.evaluators._poly_kernels`; the numpy forms
here are the fallback and the kernels' tested reference.
"""

from __future__ import annotations

from functools import lru_cache
from math import factorial

import numpy as np
from scipy.spatial import cKDTree

from bracketalg.evaluators.fitting import ImplicitPolynomial, bombieri_weights, numba_kernels

SCREEN_POINTS = 100  # data points used to tell candidates apart
EQUIVALENT_TOL = 0.02  # a model symmetry maps the model onto itself within this (of its radius)
REFINE_STEP_TOL = 1e-4  # refinement stops at steps of 0.006 deg / 0.01% of the radius
CONSTANT_TERM_WEIGHT = 0.01  # delta(0) of the thesis' weighted translation fit: least reliable

MODEL_CACHE_SIZE = 32  # prepared models kept (the model side is the same across estimates)
GRID_CELLS_PER_POINT = 8  # nearest-point grid: cells per model point (~15 listed per cell)
GRID_PAD = 0.5  # the grid covers the model's bounding box widened by this of its extent
GRID_MAX_POINTS = 20_000  # beyond, the grid's build costs more than the KD-tree saves


def _model_tree(model_pts: np.ndarray):
    """Nearest model points: ``query(q) -> (distances, indices)`` as a KD-tree's, built once
    per distinct model (keyed by their bytes: a table of estimates against one model builds
    it once).  A :class:`_NearestGrid` for plane curves where numba is installed, else a
    ``cKDTree``."""
    pts = np.ascontiguousarray(model_pts, dtype=float)
    return _tree_of(pts.tobytes(), pts.shape)


@lru_cache(maxsize=MODEL_CACHE_SIZE)
def _tree_of(raw: bytes, shape: tuple[int, ...]):
    pts = np.frombuffer(raw).reshape(shape)
    kernels = numba_kernels()
    if kernels is not None and shape[1] == 2 and 2 <= shape[0] <= GRID_MAX_POINTS:
        return _NearestGrid(pts, kernels)
    return cKDTree(pts)


# the kernels' grid arguments where there is no model to look up (no offset)
_NO_GRID = (np.zeros((1, 2)), np.zeros(2), 1.0, 1, 1, np.zeros(2, dtype=np.int64),
            np.zeros(0, dtype=np.int64))


class _NearestGrid:
    """Exact nearest model point in the plane through a uniform grid (the KD-tree's answer,
    without its per-call overhead, which dominates the pose's many queries of 100-200 points).

    Each cell lists the model points within ``d_c + 2 r`` of its centre ``c``, ``d_c`` the
    distance from ``c`` to the nearest model point and ``r`` the half diagonal: for a query
    ``q`` in the cell, ``|q - p*| <= |q - p_c| <= d_c + r`` for its nearest point ``p*``, so
    ``|c - p*| <= d_c + 2 r`` and ``p*`` is listed.  Queries outside the grid are compared
    with every model point.
    """

    def __init__(self, pts: np.ndarray, kernels):
        self.pts, self._kernels = pts, kernels
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = GRID_PAD * float(np.max(hi - lo))
        box = hi - lo + 2 * pad
        h = float(np.sqrt(box[0] * box[1] / (GRID_CELLS_PER_POINT * len(pts))))
        self.origin = lo - pad
        self.h = h if h > 0 else 1.0
        self.nx, self.ny = (int(v) for v in np.maximum(np.ceil(box / self.h), 1))
        ii, jj = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="ij")
        centres = self.origin + self.h * (np.c_[ii.ravel(), jj.ravel()] + 0.5)
        d_c, _ = cKDTree(pts).query(centres)
        reach = (d_c + np.sqrt(2.0) * self.h) * (1 + 1e-9) + 1e-12 * self.h  # d_c + 2 r
        self.start, self.members = kernels.grid_members(pts, centres, reach)

    @property
    def arrays(self) -> tuple:
        """The grid as the kernels take it: model, origin, h, nx, ny, start, members."""
        return (self.pts, self.origin, self.h, self.nx, self.ny, self.start, self.members)

    def chamfer(self, pts: np.ndarray, Linv: np.ndarray, t: np.ndarray) -> np.ndarray:
        """:func:`_chamfer` in one kernel pass."""
        return self._kernels.grid_chamfer(*self.arrays, np.ascontiguousarray(pts, float),
                                          np.ascontiguousarray(Linv, float),
                                          np.ascontiguousarray(t, float))

    def query(self, q):
        q = np.ascontiguousarray(q, dtype=float).reshape(-1, 2)
        return self._kernels.grid_nearest(*self.arrays, q)


def _values_on(model: ImplicitPolynomial, model_pts: np.ndarray) -> np.ndarray:
    """``model`` at the model points, computed once per (polynomial, points) pair."""
    pts = np.ascontiguousarray(model_pts, dtype=float)
    coef = np.ascontiguousarray(model.values, dtype=float)
    return _values_of(model.nvars, model.degree, coef.tobytes(), pts.tobytes(), pts.shape)


@lru_cache(maxsize=MODEL_CACHE_SIZE)
def _values_of(nvars: int, degree: int, coef: bytes, raw: bytes, shape) -> np.ndarray:
    f = ImplicitPolynomial(nvars, degree, np.frombuffer(coef).copy())
    out = f(np.frombuffer(raw).reshape(shape))
    out.flags.writeable = False
    return out


def _norm(form: np.ndarray) -> float:
    return float(np.sqrt(np.sum(bombieri_weights(len(form) - 1) * form**2)))


def _translation(model: ImplicitPolynomial, data: ImplicitPolynomial, L: np.ndarray):
    """Translation from the degree n-1 coefficients, with the residual of that fit.

    With ``g0 = model o L^-1``, the data polynomial is ``mu g0(x - t)``, whose degree n-1 part
    is ``mu (g0_{n-1} - t . grad g0_n)``: linear in t once mu comes from the leading forms.
    """
    n = model.degree
    g0 = model.transformed(L, np.zeros(2))
    lead0 = g0.leading_form()
    w = bombieri_weights(n)
    mu = float(np.sum(w * data.leading_form() * lead0) / np.sum(w * lead0 * lead0))
    gx = g0.derivative(0).form(n - 1)
    gy = g0.derivative(1).form(n - 1)
    rhs = g0.form(n - 1) - data.form(n - 1) / mu
    A = np.stack([gx, gy], axis=1)
    t, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    wl = bombieri_weights(n - 1)
    resid = A @ t - rhs
    rel = float(np.sqrt(np.sum(wl * resid**2) / max(np.sum(wl * rhs**2), 1e-300)))
    return t, mu, rel


def _weighted_translation(model, data, L, t0, mu, iterations: int = 6):
    """The thesis' weighted least squares of the lower-degree coefficients (section 4.2.2).

    Minimizes ``sum_d delta(d) |b_d - mu c_d(t)|^2 / |b_d|^2`` over degrees d < n, where
    ``c(t)`` are the coefficients of ``model o T^-1``: each degree's residual is relative (the
    blocks scale differently with units) and the constant term, which collects every
    translation error, gets ``delta(0) = CONSTANT_TERM_WEIGHT``.  Gauss-Newton from ``t0``;
    returns t and the norm of the weighted residual.
    """
    n = model.degree
    g0 = model.transformed(L, np.zeros(2))
    blocks = [d for d in range(n) if np.any(data.form(d))]
    if not blocks:  # nothing below the leading form: no translation to see
        return np.asarray(t0, dtype=float), 0.0
    weights = {d: (CONSTANT_TERM_WEIGHT if d == 0 else 1.0) for d in blocks}

    def residual(t):
        c = g0.compose(np.eye(2), -np.asarray(t))
        return np.concatenate([
            np.sqrt(weights[d] * bombieri_weights(d)) * (data.form(d) - mu * c.form(d))
            / _norm(data.form(d))
            for d in blocks
        ])

    t = np.asarray(t0, dtype=float)
    h = 1e-6 * (1.0 + np.max(np.abs(t)))
    for _ in range(iterations):
        r = residual(t)
        J = np.stack([(residual(t + h * e) - residual(t - h * e)) / (2 * h) for e in np.eye(2)],
                     axis=1)
        step, *_ = np.linalg.lstsq(J, -r, rcond=None)
        t = t + step
        if np.max(np.abs(step)) < 1e-12 * (1.0 + np.max(np.abs(t))):
            break
    return t, float(np.linalg.norm(residual(t)))


def _register_translation(
    model, pts, L, model_pts=None, iterations: int = 8, start=None, tol: float = 1e-9,
    target=None, size=None,
) -> np.ndarray:
    """Translation minimizing ``sum (f_model(L^-1 (d_i - t)) - target_i)^2`` (Gauss-Newton).

    ``target`` is the data polynomial at its own points (over the scale): 3L fits are not
    zero on their data, and matching the two fields there, rather than driving the model's
    to zero, removes the bias this leaves in t.  Starts from the difference of the centroids.
    ``L`` may be a stack ``(m, 2, 2)`` of candidate linear parts: the m problems are solved
    together (one polynomial evaluation per iteration for all) and ``(m, 2)`` is returned.
    ``size`` (default: the points' RMS radius) sets the convergence tolerance.
    """
    L = np.asarray(L, dtype=float)
    single = L.ndim == 2
    Linv = np.linalg.inv(L.reshape(-1, 2, 2))
    size = _rms_radius(pts) if size is None else size
    if start is None:
        start = pts.mean(axis=0) - (
            L.reshape(-1, 2, 2) @ model_pts.mean(axis=0) if model_pts is not None else 0
        )
    t = np.array(np.broadcast_to(start, (len(Linv), 2)), dtype=float)
    kernels = numba_kernels()
    if kernels is not None and model.nvars == 2:
        tgt = np.zeros((len(Linv), len(pts))) if target is None else np.ascontiguousarray(
            np.broadcast_to(target, (len(Linv), len(pts))), dtype=float)
        t = kernels.register_translations(
            model.coefficient_grid, np.ascontiguousarray(pts, dtype=float),
            np.ascontiguousarray(Linv), t, tgt, iterations, tol * size)
        return t[0] if single else t
    for _ in range(iterations):
        u = _map_back(pts, Linv, t)
        r, g = model.value_and_gradient(u.reshape(-1, 2))
        r = r.reshape(len(Linv), -1)
        if target is not None:
            r = r - target
        J = -np.matmul(g.reshape(len(Linv), -1, 2), Linv)  # d r / d t
        step = _gauss_newton_step_2(J, r)
        t += step
        if np.max(np.abs(step)) < tol * size:
            break
    return t[0] if single else t


def _map_back(pts: np.ndarray, Linv: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``L_m^-1 (d_i - t_m)`` for each candidate m: shape (m, N, 2)."""
    return np.matmul(pts[None, :, :] - t[:, None, :], np.transpose(Linv, (0, 2, 1)))


def _gauss_newton_step_2(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The steps ``-(J_m^T J_m)^-1 J_m^T r_m`` for m problems in two unknowns, by Cramer's
    rule (``np.linalg.solve`` on 2x2 systems costs more in set-up than in arithmetic); zero
    where ``J^T J`` is numerically singular (a flat field: no gradient at the points)."""
    Jt = np.transpose(J, (0, 2, 1))
    H = Jt @ J  # batched matmul: einsum's set-up costs more on these small stacks
    g = (Jt @ r[:, :, None])[:, :, 0]
    det = H[:, 0, 0] * H[:, 1, 1] - H[:, 0, 1] * H[:, 1, 0]
    ok = np.isfinite(det) & (np.abs(det) > 1e-14 * np.abs(H[:, 0, 0] * H[:, 1, 1]))
    det = np.where(ok, det, 1.0)
    step = np.stack([H[:, 0, 1] * g[:, 1] - H[:, 1, 1] * g[:, 0],
                     H[:, 1, 0] * g[:, 0] - H[:, 0, 0] * g[:, 1]], axis=1) / det[:, None]
    return np.where(ok[:, None], step, 0.0)


def _rotations(angles: np.ndarray) -> np.ndarray:
    """The rotation matrices ``R(theta)``, shape (m, 2, 2)."""
    c, s = np.cos(angles), np.sin(angles)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def _rms_radius(pts: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))))


def _chamfer(tree, pts: np.ndarray, Linv: np.ndarray, t: np.ndarray) -> np.ndarray:
    """For each candidate m, the mean distance in the model frame from the data points mapped
    back by ``L_m^-1 (d - t_m)`` to the nearest model point (``tree``: a KD-tree of the model
    points, built once for all candidates)."""
    if isinstance(tree, _NearestGrid):
        return tree.chamfer(pts, Linv, t)
    dist, _ = tree.query(_map_back(pts, Linv, t).reshape(-1, 2))
    return dist.reshape(len(t), -1).mean(axis=1)


def _point_residual(model: ImplicitPolynomial, pts: np.ndarray, Linv, t) -> np.ndarray:
    """For each candidate m, the RMS of the model polynomial at the mapped-back points."""
    values = model(_map_back(pts, Linv, t).reshape(-1, 2)).reshape(len(t), -1)
    return np.sqrt(np.mean(values**2, axis=1))


class _Screen:
    """The data term that tells candidates apart, on about ``SCREEN_POINTS`` data points.

    With data points: the mean distance, in the model frame and back in data units, of the
    mapped-back data points to the model points (a KD-tree built once), or the RMS of the
    model polynomial there when only the polynomial is known; relative to the data's RMS
    radius.  The translation of each candidate is registered on the model polynomial first
    (a few batched Gauss-Newton steps).  Without points: the thesis' weighted least squares
    of the lower-degree coefficients.
    """

    def __init__(self, model_p, data_p, model_pts, data_pts):
        self.model_p, self.data_p = model_p, data_p
        self.model_pts, self.data_pts = model_pts, data_pts
        self.tree = None
        if model_pts is not None:
            self.tree = _model_tree(model_pts)
            stride = max(1, len(model_pts) // (4 * SCREEN_POINTS))
            self.model_sample = model_pts[::stride]
            self.model_size = _rms_radius(model_pts)
        if data_pts is not None:
            stride = max(1, len(data_pts) // SCREEN_POINTS)
            self.sample = data_pts[::stride]
            self.size = _rms_radius(self.sample)
            self.sample_values = data_p(self.sample)

    def target(self, L: np.ndarray) -> np.ndarray:
        """The data polynomial at all its points over the scale (a 3L fit scales like the
        distance: ``data_p = sigma * model o T^-1``)."""
        return self.data_p(self.data_pts) / np.sqrt(abs(np.linalg.det(L)))

    def score(self, Ls: np.ndarray):
        if self.data_pts is None:
            out = []
            for L in Ls:
                t, mu, _ = _translation(self.model_p, self.data_p, L)
                out.append(_weighted_translation(self.model_p, self.data_p, L, t, mu))
            return np.array([o[1] for o in out]), np.array([o[0] for o in out])
        dets = np.sqrt(np.abs(np.linalg.det(Ls)))
        target = self.sample_values[None, :] / dets[:, None]
        ts = _register_translation(self.model_p, self.sample, Ls, self.model_pts, iterations=3,
                                   tol=1e-3, target=target, size=self.size)
        return self._data_term(Ls, ts), ts

    def _data_term(self, Ls, ts):
        Linvs = np.linalg.inv(Ls)
        if self.tree is not None:  # model-frame distances, back in data units
            d = _chamfer(self.tree, self.sample, Linvs, ts) * np.sqrt(np.abs(np.linalg.det(Ls)))
        else:
            d = _point_residual(self.model_p, self.sample, Linvs, ts)
        return d / self.size

    def score_one(self, L, t) -> float:
        return float(self._data_term(L[None], np.asarray(t)[None])[0])

    def is_symmetry(self, L1, t1, L2, t2) -> bool:
        """Whether ``x -> L1^-1 (L2 x + t2 - t1)`` maps the model onto itself (the two poses
        are equivalent under a symmetry of the model)."""
        S = np.linalg.solve(L1, L2)
        c = np.linalg.solve(L1, t2 - t1)
        if self.tree is not None:
            d, _ = self.tree.query(self.model_sample @ S.T + c)
            return bool(np.mean(d) <= EQUIVALENT_TOL * self.model_size)
        f = self.model_p
        g = f.compose(S, c)  # f o S: equal to f (up to scale) for a symmetry
        w = np.asarray([1.0 / _multinomial(e) for e in f.exponents])
        fv, gv = f.values * np.sqrt(w), g.values * np.sqrt(w)
        gap = min(np.linalg.norm(fv / np.linalg.norm(fv) - sgn * gv / np.linalg.norm(gv))
                  for sgn in (1.0, -1.0))
        return bool(gap <= EQUIVALENT_TOL)


def _multinomial(e) -> float:
    out = factorial(sum(e))
    for k in e:
        out //= factorial(k)
    return float(out)


def _refine(model, pts, theta, t, scale, group, model_pts=None, iterations: int = 8,
            tree=None):
    """Levenberg-Marquardt on ``r_i = f(D^-1 R^T (d_i - t)) - f(m_i)`` over the group's
    parameters, ``m_i`` the model point nearest to the mapped-back data point (``tree``: a
    KD-tree of ``model_pts``, built here when not given).  Returns angle, t and scales.

    Subtracting the field's own (non-zero) value on the model contour makes the exact pose a
    zero of the residual; without model points it is ``f`` alone.
    """
    nscale = {"euclidean": 0, "similarity": 1, "nonuniform": 2}[group]
    params = np.concatenate([[theta], t, np.log(scale[:nscale])])

    def unpack(p):
        if nscale == 0:
            return p[0], p[1:3], np.ones(2)
        if nscale == 1:
            return p[0], p[1:3], np.full(2, np.exp(p[3]))
        return p[0], p[1:3], np.exp(p[3:5])

    step_unit = np.r_[1.0, np.full(2, _rms_radius(pts)), np.ones(nscale)]
    if model_pts is not None and tree is None:
        tree = _model_tree(model_pts)
    kernels = numba_kernels() if model.nvars == 2 else None
    if kernels is not None and (model_pts is None or isinstance(tree, _NearestGrid)):
        on_model = (np.zeros(0) if model_pts is None
                    else np.ascontiguousarray(_values_on(model, model_pts)))
        grid = _NO_GRID if model_pts is None else tree.arrays
        params = kernels.refine_pose(model.coefficient_grid, np.ascontiguousarray(pts, float),
                                     params, nscale, step_unit, iterations, REFINE_STEP_TOL,
                                     on_model, *grid)
        th, tt, sc = unpack(params)
        return float(th), tt, tuple(float(v) for v in sc)
    offset = _field_offset(model, model_pts, tree)

    def residual_and_jacobian(p):
        th, tt, sc = unpack(p)
        c, s = np.cos(th), np.sin(th)
        Rt = np.array([[c, s], [-s, c]])
        dRt = np.array([[-s, c], [-c, -s]])
        q = pts - tt
        u = (q @ Rt.T) / sc
        r, g = model.value_and_gradient(u)
        r = r - offset(u)
        cols = [np.sum(g * ((q @ dRt.T) / sc), axis=1)]
        dudt = -(Rt / sc[:, None])  # du/dt (2x2)
        cols += [g @ dudt[:, 0], g @ dudt[:, 1]]
        if nscale == 1:
            cols.append(-np.sum(g * u, axis=1))
        elif nscale == 2:
            cols += [-g[:, 0] * u[:, 0], -g[:, 1] * u[:, 1]]
        return r, np.stack(cols, axis=1)

    params = _levenberg_marquardt(residual_and_jacobian, params, step_unit, iterations)
    th, tt, sc = unpack(params)
    return th, tt, tuple(sc)


def _refine_affine(model, pts, A, t, model_pts=None, tree=None, iterations: int = 10):
    """Levenberg-Marquardt over the six parameters of the inverse map ``u = B d + c``
    (``B = A^-1``, ``c = -B t``; the residual ``f(u) - f(m_i)`` is linear in them through u).
    Returns ``(A, t)``."""
    offset = _field_offset(model, model_pts, tree)
    B = np.linalg.inv(A)
    params = np.r_[B.ravel(), -B @ t]

    def residual_and_jacobian(p):
        u = pts @ p[:4].reshape(2, 2).T + p[4:]
        r, g = model.value_and_gradient(u)
        r = r - offset(u)
        J = np.stack([g[:, 0] * pts[:, 0], g[:, 0] * pts[:, 1], g[:, 1] * pts[:, 0],
                      g[:, 1] * pts[:, 1], g[:, 0], g[:, 1]], axis=1)
        return r, J

    size = _rms_radius(pts)
    # steps in B relative to |B|, in c relative to the model's size (|B| times the data's)
    nb = np.linalg.norm(B)
    step_unit = np.r_[np.full(4, nb), np.full(2, nb * size)]
    params = _levenberg_marquardt(residual_and_jacobian, params, step_unit, iterations)
    B = params[:4].reshape(2, 2)
    A = np.linalg.inv(B)
    return A, -A @ params[4:]


def _field_offset(model, model_pts, tree):
    """``u -> f(m(u))``, the field on the model point nearest to u (0 without points)."""
    if model_pts is None:
        return lambda u: 0.0
    if tree is None:
        tree = _model_tree(model_pts)
    on_model = _values_on(model, model_pts)
    return lambda u: on_model[tree.query(u)[1]]


def _levenberg_marquardt(residual_and_jacobian, params, step_unit, iterations: int):
    """Minimize ``|r(p)|^2``.  The nearest-point residual is piecewise smooth: once the
    correspondences settle, steps shrink to ~1e-4 and then wander at that level, so a step
    below ``REFINE_STEP_TOL`` (in ``step_unit``) is taken without evaluating it, and ends."""
    lam = 1e-3
    r, J = residual_and_jacobian(params)
    cost = float(r @ r)
    for _ in range(iterations):
        H = J.T @ J
        step = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-12), -J.T @ r)
        trial = params + step
        if np.max(np.abs(step) / step_unit) < REFINE_STEP_TOL:
            return trial
        r2, J2 = residual_and_jacobian(trial)
        cost2 = float(r2 @ r2)
        if cost2 < cost:
            done = cost - cost2 < 1e-8 * cost  # Gauss-Newton has converged
            params, r, J, cost = trial, r2, J2, cost2
            lam = max(lam / 10, 1e-9)
            if done:
                break
        else:
            lam *= 10
    return params
