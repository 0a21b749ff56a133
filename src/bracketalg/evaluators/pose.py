"""Closed-form pose estimation from implicit polynomials (Civi's thesis, chapter 4).

The pose maps the model to the data: ``data = R(theta) diag(s1, s2) model + t``, with theta
counter-clockwise in radians.  The rotation comes from the leading forms only (they do not see
the translation); the estimating polynomials in ``k = tan(theta)`` and ``m = cot(theta)`` are
derived exactly by :mod:`bracketalg.evaluators.pose_derivation` and evaluated through the
generated code.  Each real root gives a candidate; the candidate whose rotated model leading
form best matches the data's (rotation-invariant inner product) is kept.  An even-degree
leading form cannot tell ``theta`` from ``theta + pi``: both are tried, the translation is
solved from the degree n-1 coefficients (linear in t) and polished by the weighted least squares
of all lower-degree coefficients, and the better match of the lower-degree part -- or of the data
points when they are given -- decides.

When the data are points, a Gauss-Newton refinement (``refine=True``) can polish the pose by
minimizing ``sum f_model(T^-1 d_i)^2``: 3L fits approximate the distance, so this is a
point-to-model-curve registration started from the closed form.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from bracketalg.errors import InputError
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    as_points,
    bombieri_weights,
    fit_implicit,
)
from bracketalg.evaluators.pose_derivation import (
    compile_derived,
    derive_nonuniform,
    derive_rotation,
)

GROUPS = ("euclidean", "similarity", "nonuniform")
ESTIMATORS = ("stationary", "elimination")
DEFAULT_DEGREE = 4
# Level-set offset for the fits made here: smoother than fit_implicit's default, and so more
# stable under occlusion (Table 4.1 protocol: mean error 0.69 -> 0.50 deg at 5% missing).
DEFAULT_FIT_C = 0.2
DEFAULT_STABILITY_THRESHOLD = 5.0  # rad per unit relative change: 1% moves theta ~3 deg
CANDIDATE_MATCH_RATIO = 0.5  # candidates tried against the points: match >= this * best
SCREEN_POINTS = 100  # data points used to tell candidates apart
REFINE_STEP_TOL = 1e-4  # refinement stops at steps of 0.006 deg / 0.01% of the radius
CONSTANT_TERM_WEIGHT = 0.01  # delta(0) of the thesis' weighted translation fit: least reliable


@dataclass(frozen=True, eq=False)
class Pose:
    """``data = R(angle) diag(scale) model + translation``; angle in [0, 2 pi).

    ``stability`` is ``|d theta / d(a, b)|`` for unit-norm leading forms (thesis section 4.3);
    ``reliable`` is False when it exceeds the threshold or the rotation is undefined (then
    ``angle`` is NaN and the translation is the one for angle 0).  ``half_turn_resolved`` is
    False when nothing distinguishes ``angle`` from ``angle + pi`` (a centrally symmetric
    model, e.g. a conic, given without points).
    """

    angle: float
    translation: np.ndarray
    scale: tuple[float, float]
    group: str
    stability: float
    reliable: bool
    half_turn_resolved: bool
    residual: float
    degree: int
    refined: bool = False
    candidates: tuple[float, ...] = field(default=())

    @property
    def degrees(self) -> float:
        return float(np.degrees(self.angle))

    def linear(self) -> np.ndarray:
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.array([[c, -s], [s, c]]) @ np.diag(self.scale)

    def apply(self, points) -> np.ndarray:
        """Map model points into the data frame."""
        return as_points(points) @ self.linear().T + self.translation

    def to_json(self) -> dict:
        return {
            "angle_rad": _finite_or_none(self.angle),
            "angle_deg": _finite_or_none(self.degrees),
            "translation": [_finite_or_none(v) for v in self.translation],
            "scale": [float(v) for v in self.scale],
            "group": self.group,
            "degree": self.degree,
            "stability": _finite_or_none(self.stability),
            "reliable": self.reliable,
            "half_turn_resolved": self.half_turn_resolved,
            "residual": _finite_or_none(self.residual),
            "refined": self.refined,
        }


def _finite_or_none(x: float):
    return float(x) if np.isfinite(x) else None


# --- generated evaluators ---------------------------------------------------------------------


@lru_cache(maxsize=None)
def _stationary_ev(n: int):
    """(a, b, k) -> coefficients of G in powers of k, tan then cot."""
    d = derive_rotation(n)
    return compile_derived(d.stationary + d.stationary_cot, d.ring.names)


@lru_cache(maxsize=None)
def _elimination_ev(n: int):
    """(a, b, k) -> D0, D1, D0~, D1~."""
    d = derive_rotation(n)
    return compile_derived(d.elimination + d.elimination_cot, d.ring.names)


@lru_cache(maxsize=None)
def _rotated_ev(n: int):
    """(a, b, k) -> P_i(a, k), then P~_i(a, k)."""
    d = derive_rotation(n)
    return compile_derived(d.rotated + d.rotated_cot, d.ring.names)


@lru_cache(maxsize=None)
def _gradient_ev(n: int):
    """(a, b, k) -> dG/da_i, dG/db_i, dG/dk for the tan equation, then for the cot one."""
    d = derive_rotation(n)
    kv = d.ring.zz.gens()[2 * n + 2]
    grads = []
    for coeffs in (d.stationary, d.stationary_cot):
        G = sum((c * kv**j for j, c in enumerate(coeffs)), d.ring.zz.from_dict({}))
        grads += [G.derivative(i) for i in range(2 * n + 3)]
    return compile_derived(tuple(grads), d.ring.names)


@lru_cache(maxsize=None)
def _nonuniform_evaluator(n: int):
    ring, tan_eq, mirror_eq = derive_nonuniform(n)
    return compile_derived(tan_eq + mirror_eq, ring.names), len(tan_eq)


def _row(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    return np.concatenate([a, b, [k]])[None, :]


def _norm(form: np.ndarray) -> float:
    return float(np.sqrt(np.sum(bombieri_weights(len(form) - 1) * form**2)))


def rotate_form(a: np.ndarray, theta: float) -> np.ndarray:
    """Coefficients of ``a(R(theta)^T x)`` through the generated ``P_i`` (tan) or ``P~_i``
    (cot) -- whichever is well conditioned at theta."""
    n = len(a) - 1
    ev = _rotated_ev(n)
    c, s = np.cos(theta), np.sin(theta)
    if abs(c) >= abs(s):
        return c**n * ev(_row(a, a, s / c))[0, : n + 1]
    return s**n * ev(_row(a, a, c / s))[0, n + 1 :]


def _real_roots(coeffs: np.ndarray) -> list[float]:
    """Real roots of ``sum_j coeffs[j] k^j`` (trailing zero leading coefficients dropped)."""
    c = np.trim_zeros(np.asarray(coeffs, dtype=float)[::-1], "f")
    scale = np.max(np.abs(coeffs)) if len(coeffs) else 0.0
    while len(c) > 1 and abs(c[0]) <= 1e-13 * scale:
        c = c[1:]
    if len(c) <= 1:
        return []
    roots = np.roots(c)
    return [float(r.real) for r in roots if abs(r.imag) <= 1e-7 * max(1.0, abs(r))]


def _match(a: np.ndarray, b: np.ndarray, theta: float) -> float:
    """``|<b, R a>| / (|a| |b|)``: 1 for a perfect match up to scale."""
    w = bombieri_weights(len(a) - 1)
    ra = rotate_form(a, theta)
    return abs(float(np.sum(w * ra * b))) / (_norm(a) * _norm(b))


def rotation_candidates(a: np.ndarray, b: np.ndarray, estimator: str = "stationary"):
    """Candidate angles (mod pi for even degree) from the tan and cot equations.

    Returns ``(candidates, degenerate)``; ``degenerate`` is True when the estimating
    equations vanish identically (e.g. a circle: the rotation is undefined).
    """
    n = len(a) - 1
    row = _row(a, b, 0.0)
    g = _stationary_ev(n)(row)[0]
    if np.max(np.abs(g)) <= 1e-10:
        return [], True
    thetas: list[float] = []
    if estimator == "stationary":
        # both equations have every stationary point as a root; each angle is taken from the
        # one that is well conditioned there (|k| <= 1 or |m| < 1), so each appears once
        thetas += [float(np.arctan(k)) for k in _real_roots(g[: n + 1]) if abs(k) <= 1 + 1e-6]
        thetas += [float(np.arctan2(1.0, m)) for m in _real_roots(g[n + 1 :]) if abs(m) < 1]
    elif estimator == "elimination":
        d0, d1, e0, e1 = _elimination_ev(n)(row)[0]
        if d1 != 0:
            thetas.append(float(np.arctan(-d0 / d1)))
        if e1 != 0:
            thetas.append(float(np.arctan2(1.0, -e0 / e1)))
    else:
        raise InputError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    return thetas, False


def rotation_stability(a: np.ndarray, b: np.ndarray, theta: float) -> float:
    """``|d theta / d(a, b)|`` for unit-norm forms, by implicit differentiation of G = 0."""
    n = len(a) - 1
    a = a / _norm(a)
    b = b / _norm(b)
    c, s = np.cos(theta), np.sin(theta)
    use_tan = abs(c) >= abs(s)
    k = s / c if use_tan else c / s
    grads = _gradient_ev(n)(_row(a, b, k))[0]
    m = 2 * n + 3
    grads = grads[:m] if use_tan else grads[m:]
    dG_dcoef, dG_dk = grads[: 2 * n + 2], grads[2 * n + 2]
    if dG_dk == 0:
        return float("inf")
    dk = -dG_dcoef / dG_dk
    dtheta = dk / (1 + k * k) * (1.0 if use_tan else -1.0)
    return float(np.linalg.norm(dtheta))


def _as_model(obj, degree: int, name: str, fit_options: dict):
    if isinstance(obj, ImplicitPolynomial):
        return obj, None
    pts = as_points(obj, name)
    if pts.shape[1] != 2:
        raise NotImplementedError("pose estimation is implemented for 2D curves only")
    return fit_implicit(pts, degree, name=name, **fit_options), pts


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
    H = np.einsum("mni,mnj->mij", J, J)
    g = np.einsum("mni,mn->mi", J, r)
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
    dist, _ = tree.query(_map_back(pts, Linv, t).reshape(-1, 2))
    return dist.reshape(len(t), -1).mean(axis=1)


def _point_residual(model: ImplicitPolynomial, pts: np.ndarray, Linv, t) -> np.ndarray:
    """For each candidate m, the RMS of the model polynomial at the mapped-back points."""
    values = model(_map_back(pts, Linv, t).reshape(-1, 2)).reshape(len(t), -1)
    return np.sqrt(np.mean(values**2, axis=1))


def estimate_pose(
    model,
    data,
    group: str = "euclidean",
    *,
    degree: int = DEFAULT_DEGREE,
    estimator: str = "stationary",
    refine: bool = False,
    model_points=None,
    data_points=None,
    refine_model: ImplicitPolynomial | None = None,
    refine_degree: int = 8,
    stability_threshold: float = DEFAULT_STABILITY_THRESHOLD,
    fit_options: dict | None = None,
) -> Pose:
    """Estimate the pose taking ``model`` to ``data`` (ImplicitPolynomials or 2D contours).

    Contours are fitted with :func:`fit_implicit` at ``degree`` (default 4, level-set offset
    ``c = DEFAULT_FIT_C`` unless ``fit_options`` say otherwise); ``model_points`` and
    ``data_points`` give the contours behind polynomials passed already fitted.
    ``estimator`` picks the rotation equation: ``"stationary"`` (least squares over all
    leading coefficients) or ``"elimination"`` (the thesis' Gaussian elimination closed form).
    ``group``: ``"euclidean"``; ``"similarity"`` (scale from the leading forms of 3L fits,
    which approximate the distance: ``|b| = s^(1-n) |a|``);
    ``"nonuniform"`` (scales along the model's axes, rotation from the degree-2n equation of
    :func:`~bracketalg.evaluators.pose_derivation.derive_nonuniform`).

    With data points, the candidates (both half turns of every stationary point matching at
    least half as well as the best) are told apart by the mean distance of the mapped-back
    data points to the model points (or to the model's zero set, through ``|f_model|``, when
    only the model polynomial is known), and the translation is registered on the model
    polynomial.
    Without points the translation comes from the degree n-1 coefficients (linear), polished by
    the thesis' weighted least squares over all lower-degree coefficients.  ``refine=True``
    polishes angle, translation and scales by Levenberg-Marquardt against ``refine_model``
    (default: a degree-``refine_degree`` 3L fit of the model points, or the model itself).
    """
    if group not in GROUPS:
        raise InputError(f"unknown group {group!r}; expected one of {GROUPS}")
    fit_options = {"c": DEFAULT_FIT_C} | dict(fit_options or {})
    model_p, model_pts = _as_model(model, degree, "model", fit_options)
    data_p, data_pts = _as_model(data, degree, "data", fit_options)
    if model_points is not None:
        model_pts = as_points(model_points, "model_points")
    if data_points is not None:
        data_pts = as_points(data_points, "data_points")
    if model_p.nvars != 2 or data_p.nvars != 2:
        raise NotImplementedError("pose estimation is implemented for 2D curves only")
    if model_p.degree != data_p.degree:
        raise InputError(
            f"model has degree {model_p.degree} and data degree {data_p.degree}: fit both "
            "with the same degree"
        )
    n = model_p.degree
    if n < 2:
        raise InputError("pose estimation needs implicit polynomials of degree >= 2")
    a, b = model_p.leading_form(), data_p.leading_form()
    if _norm(a) == 0 or _norm(b) == 0:
        raise InputError("a leading form is zero: the polynomial's degree is lower than stated")
    a, b = a / _norm(a), b / _norm(b)

    if group == "nonuniform":
        thetas, rho, degenerate = _nonuniform_rotation(a, b)
    else:
        thetas, degenerate = rotation_candidates(a, b, estimator)
        rho = 1.0
    degenerate = degenerate or not thetas
    if degenerate:
        # the rotation is undefined (e.g. a circle): report NaN, but still place the shape
        thetas, chosen = [0.0], [0.0]
    elif group == "nonuniform":
        chosen = [thetas[0]]
    elif data_pts is None:
        chosen = [max(thetas, key=lambda t: _match(a, b, t))]
    else:
        # near-symmetric leading forms have several good stationary points: keep those that
        # match at least half as well as the best and let the data points decide
        scores = {round(th % np.pi, 9): _match(a, b, th) for th in thetas}
        best = max(scores.values())
        chosen = [th for th, sc in scores.items() if sc >= CANDIDATE_MATCH_RATIO * best]

    scale = _scale_from_leading(model_p.leading_form(), data_p.leading_form(), group, rho)

    options = []
    if data_pts is not None:  # screening needs no more than ~100 points
        stride = max(1, len(data_pts) // SCREEN_POINTS)
        sample = data_pts[::stride]
        size = _rms_radius(sample)
        # a 3L fit scales like the distance: data_p = sigma * model o T^-1
        target = data_p(data_pts) / np.sqrt(scale[0] * scale[1])
        if model_pts is not None:
            from scipy.spatial import cKDTree

            tree = cKDTree(model_pts)
    angles = np.array([c + h for c in chosen for h in (0.0, np.pi)])
    Ls = _rotations(angles) * np.asarray(scale)[None, None, :]  # R diag(scale)
    if data_pts is None:
        for th, L in zip(angles, Ls, strict=True):
            t, mu, _ = _translation(model_p, data_p, L)
            t, score = _weighted_translation(model_p, data_p, L, t, mu)
            options.append((score, th % (2 * np.pi), t))
    else:  # screening: a rough translation tells the candidates apart
        ts = _register_translation(
            model_p, sample, Ls, model_pts, iterations=3, tol=1e-3, target=target[::stride],
            size=size,
        )
        Linvs = np.linalg.inv(Ls)
        scores = (
            # model-frame distances, back in data units (exact for similarities)
            _chamfer(tree, sample, Linvs, ts) * np.sqrt(scale[0] * scale[1])
            if model_pts is not None
            else _point_residual(model_p, sample, Linvs, ts)
        ) / size
        options = [(float(sc), th % (2 * np.pi), t)
                   for sc, th, t in zip(scores, angles, ts, strict=True)]
    options.sort(key=lambda o: o[0])
    (r0, th0, t0) = options[0]
    twin = next(o[0] for o in options if abs((o[1] - th0) % (2 * np.pi) - np.pi) < 1e-9)
    resolved = bool(twin - r0 > 1e-6 * twin + 1e-9)  # scores are relative: ties are noise
    angle, translation, residual = th0, t0, r0
    if data_pts is not None and not refine:  # the refinement re-estimates t itself
        translation = _register_translation(
            model_p, data_pts, _rotations(np.array([angle]))[0] * np.asarray(scale),
            start=t0, target=target, tol=1e-6,  # far below the occlusion's 1% bias
        )

    refined = False
    if refine and not degenerate:
        if data_pts is None:
            raise InputError("refine=True needs the data as points")
        field = refine_model
        if field is None:
            field = (
                fit_implicit(model_pts, refine_degree, **(fit_options | {"c": None}))
                if model_pts is not None
                else model_p
            )
        angle, translation, scale, residual = _refine(
            field, data_pts, angle, translation, scale, group, model_pts,
            tree=tree if model_pts is not None else None,
        )
        refined = True

    if degenerate:
        angle, stability, reliable, resolved = float("nan"), float("inf"), False, False
    elif group == "nonuniform":
        stability, reliable = float("nan"), True  # no stability analysis for this group
    else:
        stability = rotation_stability(a, b, angle)
        reliable = bool(np.isfinite(stability) and stability <= stability_threshold)
    return Pose(
        angle=float(angle % (2 * np.pi)),
        translation=np.asarray(translation, dtype=float),
        scale=(float(scale[0]), float(scale[1])),
        group=group,
        stability=stability,
        reliable=reliable,
        half_turn_resolved=bool(resolved),
        residual=float(residual),
        degree=n,
        refined=refined,
        candidates=tuple(float(t % (2 * np.pi)) for t in thetas),
    )


def _scale_from_leading(a: np.ndarray, b: np.ndarray, group: str, rho: float):
    """Axis scales from the leading forms of distance-normalized (3L) fits.

    A 3L fit approximates the distance, so under a similarity ``f_data ~ s f_model o T^-1``
    and ``|b| = s^(1-n) |a|``.  For ``diag(s1, s2)`` with ``rho = s1/s2`` and geometric mean
    ``sigma``, ``a o D^-1 = sigma^-n rho^(-n/2) (a_i rho^i)``, which gives sigma (exact only
    for similarities: the distance to a stretched curve is not the stretched distance).
    """
    if group == "euclidean":
        return (1.0, 1.0)
    n = len(a) - 1
    stretched = a * rho ** np.arange(n + 1)
    sigma = (_norm(b) * rho ** (n / 2) / _norm(stretched)) ** (1.0 / (1 - n))
    if group == "similarity":
        return (sigma, sigma)
    return (sigma * np.sqrt(rho), sigma / np.sqrt(rho))


def _nonuniform_rotation(a: np.ndarray, b: np.ndarray):
    """Rotation and axis-scale ratio rho = s1/s2 for data = R diag(s1, s2) model."""
    n = len(a) - 1
    ev, split = _nonuniform_evaluator(n)
    coeffs = ev(_row(a, b, 0.0))[0]
    if np.max(np.abs(coeffs)) <= 1e-12:
        return [], 1.0, True
    thetas = [float(np.arctan(k)) for k in _real_roots(coeffs[:split])]
    thetas += [float(np.arctan(k)) for k in _real_roots(coeffs[split:])]
    best = None
    w = bombieri_weights(n)
    idx = np.arange(n + 1)
    for th in thetas:
        q = rotate_form(b, -th)  # b(R x), proportional to a_i rho^i
        for rho in _rho_candidates(a, q):
            model = a * rho**idx
            mu = np.sum(w * q * model) / np.sum(w * model * model)
            err = np.sum(w * (q - mu * model) ** 2) / np.sum(w * q * q)
            if best is None or err < best[0]:
                best = (err, th, rho)
    if best is None:
        return [], 1.0, True
    return [best[1]], best[2], False


def _rho_candidates(a: np.ndarray, q: np.ndarray) -> list[float]:
    """Positive rho minimizing the scale-free mismatch of ``q`` and ``a_i rho^i``."""
    from scipy.optimize import minimize_scalar

    n = len(a) - 1
    w = bombieri_weights(n)
    idx = np.arange(n + 1)

    def err(log_rho: float) -> float:
        model = a * np.exp(log_rho * idx)
        mu = np.sum(w * q * model) / np.sum(w * model * model)
        return float(np.sum(w * (q - mu * model) ** 2) / np.sum(w * q * q))

    grid = np.linspace(-3, 3, 61)
    values = [err(g) for g in grid]
    out = []
    for i in range(1, len(grid) - 1):
        if values[i] <= values[i - 1] and values[i] <= values[i + 1]:
            res = minimize_scalar(err, bracket=(grid[i - 1], grid[i], grid[i + 1]))
            out.append(float(np.exp(res.x)))
    return out or [1.0]


def _refine(model, pts, theta, t, scale, group, model_pts=None, iterations: int = 8,
            tree=None):
    """Levenberg-Marquardt on ``r_i = f(D^-1 R^T (d_i - t)) - f(m_i)`` over the group's
    parameters, ``m_i`` the model point nearest to the mapped-back data point (``tree``: a
    KD-tree of ``model_pts``, built here when not given).

    Subtracting the field's own (non-zero) value on the model contour makes the exact pose a
    zero of the residual; without model points it is ``f`` alone.
    """
    if model_pts is not None:
        if tree is None:
            from scipy.spatial import cKDTree

            tree = cKDTree(model_pts)
        on_model = model(model_pts)
    nscale = {"euclidean": 0, "similarity": 1, "nonuniform": 2}[group]
    params = np.concatenate([[theta], t, np.log(scale[:nscale])])

    def unpack(p):
        if nscale == 0:
            return p[0], p[1:3], np.ones(2)
        if nscale == 1:
            return p[0], p[1:3], np.full(2, np.exp(p[3]))
        return p[0], p[1:3], np.exp(p[3:5])

    def residual_and_jacobian(p):
        th, tt, sc = unpack(p)
        c, s = np.cos(th), np.sin(th)
        Rt = np.array([[c, s], [-s, c]])
        dRt = np.array([[-s, c], [-c, -s]])
        q = pts - tt
        u = (q @ Rt.T) / sc
        r, g = model.value_and_gradient(u)
        if model_pts is not None:
            r = r - on_model[tree.query(u)[1]]
        cols = [np.sum(g * ((q @ dRt.T) / sc), axis=1)]
        dudt = -(Rt / sc[:, None])  # du/dt (2x2)
        cols += [g @ dudt[:, 0], g @ dudt[:, 1]]
        if nscale == 1:
            cols.append(-np.sum(g * u, axis=1))
        elif nscale == 2:
            cols += [-g[:, 0] * u[:, 0], -g[:, 1] * u[:, 1]]
        return r, np.stack(cols, axis=1)

    # The nearest-point residual is piecewise smooth: once the correspondences settle, steps
    # shrink to ~1e-4 and then wander at that level.  A step below REFINE_STEP_TOL (radians;
    # of the RMS radius for t; relative for scales) is taken without evaluating it, and ends.
    step_unit = np.r_[1.0, np.full(2, _rms_radius(pts)), np.ones(nscale)]
    lam = 1e-3
    r, J = residual_and_jacobian(params)
    cost = float(r @ r)
    for _ in range(iterations):
        H = J.T @ J
        step = np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-12), -J.T @ r)
        trial = params + step
        if np.max(np.abs(step) / step_unit) < REFINE_STEP_TOL:
            params = trial
            break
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
    th, tt, sc = unpack(params)
    return th, tt, tuple(sc), float(np.sqrt(cost / len(pts)))
