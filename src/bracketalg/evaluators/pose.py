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
from scipy.optimize import minimize_scalar

from bracketalg.errors import InputError
from bracketalg.evaluators._pose_verify import (
    EQUIVALENT_TOL,
    SCREEN_POINTS,
    _chamfer,
    _model_tree,
    _norm,
    _refine,
    _refine_affine,
    _register_translation,
    _rms_radius,
    _rotations,
    _Screen,
)
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    as_points,
    bombieri_weights,
    fit_implicit,
)
from bracketalg.evaluators.pose3d import estimate_pose_3d
from bracketalg.evaluators.pose_derivation import (
    compile_derived,
    derive_nonuniform,
    derive_rotation,
)

__all__ = [
    "GROUPS",
    "ESTIMATORS",
    "DEFAULT_DEGREE",
    "Pose",
    "rotate_form",
    "rotation_candidates",
    "closed_form_rotation",
    "rotation_stability",
    "estimate_pose",
]

GROUPS = ("euclidean", "similarity", "nonuniform", "affine")
ESTIMATORS = ("stationary", "elimination")
DEFAULT_DEGREE = 4
# Level-set offset for the fits made here: smoother than fit_implicit's default, and so more
# stable under occlusion (Table 4.1 protocol: mean error 0.69 -> 0.50 deg at 5% missing).
DEFAULT_FIT_C = 0.2
DEFAULT_STABILITY_THRESHOLD = 5.0  # rad per unit relative change: 1% moves theta ~3 deg
# ``reliable`` needs the runner-up candidate's data term this much worse than the chosen one's
# (relative gap) and the chosen one's mean data-to-model distance below this fraction of the
# data's RMS radius.
DEFAULT_MIN_MARGIN = 0.2
DEFAULT_MAX_RESIDUAL = 0.05
EQUIVALENT_SCORE_FACTOR = 2.0  # and an equivalent candidate's data term is this close to the best
DISTINCT_ANGLE = np.radians(2.0)  # candidates closer than this are the same pose
CANDIDATE_MATCH_RATIO = 0.5  # candidates tried against the points: match >= this * best
SWEEP_STEPS = 72  # fallback angles (every 5 deg) when no closed-form candidate fits
RETRY_CANDIDATES = 4  # refined too when the refined best still does not fit
REFINE_POINTS = 200  # data points the refinement uses (error 0.05 -> 0.06 deg, 40% faster)


@dataclass(frozen=True, eq=False)
class Pose:
    """``data = R(angle) diag(scale) model + translation``; angle in [0, 2 pi).

    For ``group="affine"`` the linear part is the general ``matrix`` (``linear()``), ``angle``
    is the rotation of its polar decomposition and ``scale`` its singular values.

    Verification: every candidate of the closed form (the roots of the orientation equation,
    both half turns) is scored by a data term -- with points, the mean distance of the
    mapped-back data points to the model points; without, the weighted residual of the
    lower-degree coefficients -- and the best is kept.  ``margin`` is the relative gap
    ``(r2 - r1) / r2`` between the chosen candidate's score ``r1`` and the runner-up's
    ``r2`` (candidates that are poses equivalent under a symmetry of the model are skipped and
    listed in ``equivalent`` as angles); ``residual`` is the chosen pose's data term (with
    points: mean distance of the data to the model, relative to the data's RMS radius).
    ``reliable`` is True when the rotation is defined, the margin is at least ``min_margin``,
    the residual at most ``max_residual`` (with points), and -- for an unrefined closed form of
    the Euclidean or similarity group -- ``stability`` (``|d theta / d(a, b)|`` for unit-norm
    leading forms, thesis section 4.3) is below its threshold.  A degenerate rotation (e.g. a
    circle) gives ``angle`` NaN and the translation for angle 0.  ``half_turn_resolved`` is
    False when nothing distinguishes ``angle`` from ``angle + pi``.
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
    margin: float = float("nan")
    equivalent: tuple[float, ...] = field(default=())
    matrix: np.ndarray | None = None

    @property
    def degrees(self) -> float:
        return float(np.degrees(self.angle))

    def linear(self) -> np.ndarray:
        if self.matrix is not None:
            return np.array(self.matrix, dtype=float)
        c, s = np.cos(self.angle), np.sin(self.angle)
        return np.array([[c, -s], [s, c]]) @ np.diag(self.scale)

    def apply(self, points) -> np.ndarray:
        """Map model points into the data frame."""
        return as_points(points) @ self.linear().T + self.translation

    def to_json(self) -> dict:
        out = {
            "angle_rad": _finite_or_none(self.angle),
            "angle_deg": _finite_or_none(self.degrees),
            "translation": [_finite_or_none(v) for v in self.translation],
            "scale": [float(v) for v in self.scale],
            "group": self.group,
            "degree": self.degree,
            "stability": _finite_or_none(self.stability),
            "reliable": self.reliable,
            "margin": _finite_or_none(self.margin),
            "half_turn_resolved": self.half_turn_resolved,
            "residual": _finite_or_none(self.residual),
            "refined": self.refined,
            "equivalent_deg": [float(np.degrees(a)) for a in self.equivalent],
        }
        if self.matrix is not None:
            out["matrix"] = [[float(v) for v in row] for row in self.matrix]
        return out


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
    """(a, b, k) -> dG/da_i, dG/db_i, dG/dk for the tan equation, then for the cot one.

    Unchecked: at a root of G the checked evaluator re-evaluates exactly (0.2 ms), and the
    stability it feeds is a sensitivity needed to a few digits."""
    d = derive_rotation(n)
    kv = d.ring.zz.gens()[2 * n + 2]
    grads = []
    for coeffs in (d.stationary, d.stationary_cot):
        G = sum((c * kv**j for j, c in enumerate(coeffs)), d.ring.zz.from_dict({}))
        grads += [G.derivative(i) for i in range(2 * n + 3)]
    return compile_derived(tuple(grads), d.ring.names, checked=False)


@lru_cache(maxsize=None)
def _nonuniform_evaluator(n: int):
    ring, tan_eq, mirror_eq = derive_nonuniform(n)
    return compile_derived(tan_eq + mirror_eq, ring.names), len(tan_eq)


def _row(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    return np.concatenate([a, b, [k]])[None, :]




def rotate_form(a: np.ndarray, theta: float) -> np.ndarray:
    """Coefficients of ``a(R(theta)^T x)`` through the generated ``P_i`` (tan) or ``P~_i``
    (cot) -- whichever is well conditioned at theta."""
    return _rotate_forms(a, np.array([theta]))[0]


def _rotate_forms(a: np.ndarray, thetas: np.ndarray) -> np.ndarray:
    """:func:`rotate_form` for several angles in one evaluation: shape (m, n + 1)."""
    n = len(a) - 1
    c, s = np.cos(thetas), np.sin(thetas)
    use_tan = np.abs(c) >= np.abs(s)
    k = np.where(use_tan, s / np.where(use_tan, c, 1.0), c / np.where(use_tan, 1.0, s))
    rows = np.empty((len(thetas), 2 * n + 3))
    rows[:, : n + 1] = a
    rows[:, n + 1 : 2 * n + 2] = a
    rows[:, -1] = k
    out = _rotated_ev(n)(rows)
    return np.where(use_tan[:, None], (c**n)[:, None] * out[:, : n + 1],
                    (s**n)[:, None] * out[:, n + 1 :])


def _trimmed(coeffs: np.ndarray) -> np.ndarray:
    """Highest degree first, without the (numerically) zero leading coefficients."""
    c = np.asarray(coeffs, dtype=float)[::-1]
    scale = float(np.max(np.abs(c))) if len(c) else 0.0
    top = np.flatnonzero(np.abs(c) > 1e-13 * scale)
    return c[top[0]:] if len(top) and scale > 0 else c[:1] * 0.0


def _real_roots_of(polys) -> list[list[float]]:
    """Real roots of each ``sum_j p[j] k^j`` (numerically zero leading coefficients dropped):
    the eigenvalues of the companion matrices (as ``np.roots``), in one batched call when the
    polynomials have the same degree and no root at zero (the estimating equations' tan and
    cot forms, usually)."""
    trimmed = [_trimmed(p) for p in polys]
    d = len(trimmed[0]) - 1
    if d >= 1 and all(len(c) == d + 1 and c[-1] != 0 for c in trimmed):
        comp = np.zeros((len(trimmed), d, d))
        comp[:, 0, :] = -np.stack(trimmed)[:, 1:] / np.stack([c[:1] for c in trimmed])
        comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        roots = np.linalg.eigvals(comp)
    else:
        roots = [np.roots(c) if len(c) > 1 else np.zeros(0) for c in trimmed]
    out = []
    for r in roots:
        real = np.abs(r.imag) <= 1e-7 * np.maximum(1.0, np.abs(r))
        out.append(r.real[real].tolist())
    return out


def _matches(a: np.ndarray, b: np.ndarray, thetas) -> np.ndarray:
    """``|<b, R a>| / (|a| |b|)`` for each angle: 1 for a perfect match up to scale."""
    w = bombieri_weights(len(a) - 1)
    ra = _rotate_forms(a, np.asarray(thetas, dtype=float))
    return np.abs(ra @ (w * b)) / (_norm(a) * _norm(b))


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
        tan_roots, cot_roots = _real_roots_of([g[: n + 1], g[n + 1 :]])
        thetas += [float(np.arctan(k)) for k in tan_roots if abs(k) <= 1 + 1e-6]
        thetas += [float(np.arctan2(1.0, m)) for m in cot_roots if abs(m) < 1]
    elif estimator == "elimination":
        d0, d1, e0, e1 = _elimination_ev(n)(row)[0]
        if d1 != 0:
            thetas.append(float(np.arctan(-d0 / d1)))
        if e1 != 0:
            thetas.append(float(np.arctan2(1.0, -e0 / e1)))
    else:
        raise InputError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    return thetas, False


def closed_form_rotation(a, b, estimator: str = "stationary") -> float:
    """The closed-form rotation (radians) taking leading form ``a`` to ``b``: the candidate
    that matches best (``theta`` and ``theta + pi`` are not told apart for even degree);
    NaN when the rotation is undefined.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([1.0, 0.0, 4.0])  # x^2 + 4 y^2
    >>> round(float(np.degrees(closed_form_rotation(a, rotate_form(a, 0.3)))), 6)
    17.188734
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    thetas, degenerate = rotation_candidates(a / _norm(a), b / _norm(b), estimator)
    if degenerate or not thetas:
        return float("nan")
    return thetas[int(np.argmax(_matches(a, b, thetas)))]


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
    min_margin: float = DEFAULT_MIN_MARGIN,
    max_residual: float = DEFAULT_MAX_RESIDUAL,
    fit_options: dict | None = None,
):
    """Estimate the pose taking ``model`` to ``data`` (ImplicitPolynomials or contours).

    Parameters
    ----------
    model, data : ImplicitPolynomial or array_like (N, 2)
        Fitted polynomials or ordered contours; contours are fitted with :func:`fit_implicit`
        at ``degree`` (level-set offset ``c = DEFAULT_FIT_C`` unless ``fit_options`` say
        otherwise).  3D point clouds or surfaces go to
        :func:`bracketalg.evaluators.pose3d.estimate_pose_3d` (``group`` euclidean or
        similarity) and return a :class:`~bracketalg.evaluators.pose3d.Pose3D`.
    group : {"euclidean", "similarity", "nonuniform", "affine"}
        ``"similarity"``: scale from the leading forms of 3L fits, which approximate the
        distance (``|b| = s^(1-n) |a|``); ``"nonuniform"``: scales along the model's axes,
        rotation from the degree-2n equation of
        :func:`~bracketalg.evaluators.pose_derivation.derive_nonuniform`; ``"affine"``: the
        full linear map, from the Euclidean closed form between the whitened contours (needs
        points), polished by ``refine``.
    estimator : {"stationary", "elimination"}
        Rotation equation: least squares over all leading coefficients, or the thesis'
        Gaussian-elimination closed form.
    refine : bool
        Polish the chosen candidate by Levenberg-Marquardt on the data points against
        ``refine_model`` (default: a degree-``refine_degree`` 3L fit of the model points, or
        the model itself).
    model_points, data_points : array_like, optional
        The contours behind polynomials passed already fitted.
    stability_threshold, min_margin, max_residual : float
        The thresholds of ``Pose.reliable`` (see :class:`Pose`).
    fit_options : dict, optional
        Passed to :func:`fit_implicit`.

    Returns
    -------
    Pose
        With ``margin``, ``residual``, ``equivalent`` and ``reliable`` from the verification
        of all candidates.

    Raises
    ------
    InputError
        Unknown group or estimator, degrees that differ or are below 2, a zero leading form,
        ``refine`` or ``group="affine"`` without data points.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    >>> model = np.c_[2 * np.cos(t) + 0.3 * np.cos(2 * t), np.sin(t)]
    >>> c, s = np.cos(0.5), np.sin(0.5)
    >>> data = model @ np.array([[c, -s], [s, c]]).T + [1.0, 2.0]
    >>> pose = estimate_pose(model, data)
    >>> round(pose.degrees, 4), pose.reliable, pose.margin > 0.5
    (28.6479, True, True)
    """
    if group not in GROUPS:
        raise InputError(f"unknown group {group!r}; expected one of {GROUPS}")
    if estimator not in ESTIMATORS:
        raise InputError(f"unknown estimator {estimator!r}; expected one of {ESTIMATORS}")
    if _dimension(model) == 3 or _dimension(data) == 3:
        if group not in ("euclidean", "similarity"):
            raise InputError(f"3D pose supports the groups euclidean and similarity, not {group!r}")
        return estimate_pose_3d(
            model, data, group, degree=degree, refine=refine, model_points=model_points,
            data_points=data_points, min_margin=min_margin, max_residual=max_residual,
            fit_options=fit_options,
        )
    fit_options = {"c": DEFAULT_FIT_C} | dict(fit_options or {})
    thresholds = (stability_threshold, min_margin, max_residual)
    if group == "affine":
        return _affine_pose(model, data, degree, estimator, refine, model_points, data_points,
                            refine_model, refine_degree, thresholds, fit_options)
    model_p, model_pts = _as_model(model, degree, "model", fit_options)
    data_p, data_pts = _as_model(data, degree, "data", fit_options)
    if model_points is not None:
        model_pts = as_points(model_points, "model_points")
    if data_points is not None:
        data_pts = as_points(data_points, "data_points")
    if model_p.nvars != 2 or data_p.nvars != 2:
        raise InputError("the model and the data must both be curves (2 variables)")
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
    if refine and data_pts is None:
        raise InputError("refine=True needs the data as points")

    thetas, rhos, degenerate = _closed_form_candidates(a, b, group, estimator,
                                                       data_pts is not None)
    scales = [_scale_from_leading(model_p.leading_form(), data_p.leading_form(), group, rho)
              for rho in rhos]
    angles = np.array([th + h for th in thetas for h in (0.0, np.pi)])
    cand_scales = np.array([sc for sc in scales for _h in (0, 1)])
    Ls = _rotations(angles) * cand_scales[:, None, :]  # R diag(scale)
    screen = _Screen(model_p, data_p, model_pts, data_pts)
    scores, ts = screen.score(Ls)
    swept = False
    if data_pts is not None and not degenerate and np.min(scores) > max_residual:
        # no closed-form candidate fits the data (the leading form of a badly occluded fit can
        # be far off): the points decide among SWEEP_STEPS angles as well
        sweep = np.arange(SWEEP_STEPS) * (2 * np.pi / SWEEP_STEPS)
        sweep_scale = np.broadcast_to(cand_scales[int(np.argmin(scores))], (SWEEP_STEPS, 2))
        more, more_t = screen.score(_rotations(sweep) * sweep_scale[:, None, :])
        angles, cand_scales = np.r_[angles, sweep], np.r_[cand_scales, sweep_scale]
        Ls = _rotations(angles) * cand_scales[:, None, :]
        scores, ts = np.r_[scores, more], np.r_[ts, more_t]
        swept = True
    order = np.argsort(scores, kind="stable")
    best = int(order[0])
    twin = next(int(i) for i in order if abs((angles[i] - angles[best]) % (2 * np.pi) - np.pi)
                < 1e-9 and _same_scale(cand_scales[i], cand_scales[best], 1e-5))
    resolved = bool(scores[twin] - scores[best] > 1e-6 * scores[twin] + 1e-9)
    # a swept neighbour one step away is the same basin, not a rival
    separation = 1.5 * (2 * np.pi / SWEEP_STEPS) if swept else DISTINCT_ANGLE
    margin, equivalent, runner = _verdict(screen, angles, Ls, ts, scores, order, separation)
    angle, scale, translation = float(angles[best]), tuple(cand_scales[best]), ts[best]
    residual = float(scores[best])

    refined = False
    if data_pts is not None and not degenerate:
        if refine:
            field_ = refine_model
            if field_ is None:
                field_ = (fit_implicit(model_pts, refine_degree, **(fit_options | {"c": None}))
                          if model_pts is not None else model_p)
            contenders = [best] if runner is None or margin >= min_margin else [best, runner]
            dense = data_pts[:: -(-len(data_pts) // REFINE_POINTS)]  # ceil: <= REFINE_POINTS

            def polish(i):
                th, tt, sc = _refine(field_, dense, float(angles[i]), ts[i],
                                     tuple(cand_scales[i]), group, model_pts, tree=screen.tree)
                L = _rotations(np.array([th]))[0] * np.asarray(sc)
                return screen.score_one(L, tt), th, tt, sc

            polished = [polish(i) for i in contenders]  # an ambiguous verdict is taken again
            if min(p[0] for p in polished) > max_residual:
                # still no fit: a local minimum; polish the next best screened candidates too
                extra = [i for i in map(int, order) if i not in contenders][:RETRY_CANDIDATES]
                polished += [polish(i) for i in extra]
            polished.sort(key=lambda o: o[0])
            residual, angle, translation, scale = polished[0]
            rivals = [p for p in polished[1:] if _angle_gap(p[1], angle) >= separation]
            if len(polished) > 1 and rivals:
                r2 = rivals[0][0]
                margin = (r2 - residual) / r2 if r2 > 0 else 0.0
            refined = True
        else:
            L = _rotations(np.array([angle]))[0] * np.asarray(scale)
            translation = _register_translation(
                model_p, data_pts, L, start=translation, target=screen.target(L), tol=1e-6,
            )  # tol: far below the occlusion's 1% bias
            residual = screen.score_one(L, translation)
    elif data_pts is not None:
        L = np.diag(scale)
        translation = _register_translation(model_p, data_pts, L, start=translation,
                                            target=screen.target(L), tol=1e-6)

    if degenerate:
        angle, stability, reliable, resolved = float("nan"), float("inf"), False, False
        margin, equivalent = float("nan"), ()
    else:
        stability = (rotation_stability(a, b, angle) if group in ("euclidean", "similarity")
                     else float("nan"))
        reliable = _is_reliable(stability, margin, residual, refined, data_pts is not None,
                                thresholds)
    return Pose(
        angle=float(angle % (2 * np.pi)),
        translation=np.asarray(translation, dtype=float),
        scale=(float(scale[0]), float(scale[1])),
        group=group,
        stability=stability,
        reliable=reliable,
        half_turn_resolved=bool(resolved),
        residual=residual,
        degree=n,
        refined=refined,
        candidates=tuple(float(t % (2 * np.pi)) for t in thetas),
        margin=margin,
        equivalent=tuple(float(a % (2 * np.pi)) for a in equivalent),
    )


def _same_scale(s1, s2, rtol: float) -> bool:
    """Whether two pairs of axis scales agree within ``rtol`` (and 1e-8 absolute)."""
    return abs(s1[0] - s2[0]) <= 1e-8 + rtol * abs(s2[0]) and (
        abs(s1[1] - s2[1]) <= 1e-8 + rtol * abs(s2[1]))


def _angle_gap(a: float, b: float) -> float:
    """``|a - b|`` on the circle, in [0, pi]."""
    return abs((a - b + np.pi) % (2 * np.pi) - np.pi)


def _dimension(obj) -> int:
    if isinstance(obj, ImplicitPolynomial):
        return obj.nvars
    return as_points(obj).shape[1]


def _is_reliable(stability, margin, residual, refined, with_points, thresholds) -> bool:
    stability_threshold, min_margin, max_residual = thresholds
    if not (np.isfinite(margin) and margin >= min_margin):
        return False
    if with_points and not residual <= max_residual:
        return False
    if not refined and np.isfinite(stability) and stability > stability_threshold:
        return False
    return not (not refined and np.isinf(stability))


def _closed_form_candidates(a, b, group, estimator, with_points):
    """Candidate angles (mod pi) and axis-scale ratios of the closed form, and whether the
    rotation is degenerate.  With points every candidate matching at least
    ``CANDIDATE_MATCH_RATIO`` as well as the best is kept (the points decide); without, the
    best match only."""
    if group == "nonuniform":
        found, degenerate = _nonuniform_rotation(a, b)
        if degenerate:
            return [0.0], [1.0], True
        kept = found[: 4 if with_points else 1]
        return [th for _e, th, _r in kept], [rho for _e, _th, rho in kept], False
    thetas, degenerate = rotation_candidates(a, b, estimator)
    if degenerate or not thetas:
        return [0.0], [1.0], True
    scores = dict(zip((round(th % np.pi, 9) for th in thetas), _matches(a, b, thetas).tolist(),
                      strict=True))
    if not with_points:
        best = max(scores, key=scores.get)
        return [best], [1.0], False
    top = max(scores.values())
    kept = [th for th, sc in scores.items() if sc >= CANDIDATE_MATCH_RATIO * top]
    return kept, [1.0] * len(kept), False


def _verdict(screen: _Screen, angles, Ls, ts, scores, order, separation=DISTINCT_ANGLE):
    """Margin to the runner-up, the equivalent candidates (symmetries of the model) and the
    runner-up's index (None when every other candidate is equivalent)."""
    best = int(order[0])
    equivalent = [float(angles[best])]
    col_norms = np.sqrt(np.sum(Ls**2, axis=1))  # the columns of R diag(s) have norms s
    for i in map(int, order[1:]):
        gap = _angle_gap(angles[i], angles[best])
        if gap < separation and _same_scale(col_norms[i], col_norms[best], 1e-3):
            continue
        close = scores[i] <= EQUIVALENT_SCORE_FACTOR * scores[best] + EQUIVALENT_TOL / 2
        if close and screen.is_symmetry(Ls[best], ts[best], Ls[i], ts[i]):
            if all(abs((angles[i] - e + np.pi) % (2 * np.pi) - np.pi) >= DISTINCT_ANGLE
                   for e in equivalent):
                equivalent.append(float(angles[i]))
            continue
        r1, r2 = float(scores[best]), float(scores[i])
        margin = (r2 - r1) / r2 if r2 > 0 else 0.0
        return margin, tuple(equivalent[1:]), i
    return 1.0, tuple(equivalent[1:]), None


def _affine_pose(model, data, degree, estimator, refine, model_points, data_points,
                 refine_model, refine_degree, thresholds, fit_options) -> Pose:
    """Full 2D affine pose: whiten both contours (mean and scatter matrix), take the Euclidean
    closed form and its verification between the whitened contours, compose, and -- with
    ``refine`` -- polish the six parameters by Levenberg-Marquardt on the data points."""
    model_pts = _points_of(model, model_points, "model")
    data_pts = _points_of(data, data_points, "data")
    (mm, Wm), (md, Wd) = _whitening(model_pts), _whitening(data_pts)
    inner = estimate_pose((model_pts - mm) @ Wm.T, (data_pts - md) @ Wd.T, "euclidean",
                          degree=degree, estimator=estimator, fit_options=fit_options,
                          min_margin=thresholds[1], max_residual=thresholds[2])
    Wd_inv = np.linalg.inv(Wd)
    angle = 0.0 if np.isnan(inner.angle) else inner.angle
    A = Wd_inv @ _rotations(np.array([angle]))[0] @ Wm
    t = md - A @ mm + Wd_inv @ inner.translation
    refined = False
    tree = _model_tree(model_pts)
    if refine:
        field_ = refine_model if refine_model is not None else fit_implicit(
            model_pts, refine_degree, **(fit_options | {"c": None}))
        A, t = _refine_affine(field_, data_pts, A, t, model_pts, tree)
        refined = True
    sample = data_pts[:: max(1, len(data_pts) // SCREEN_POINTS)]
    residual = float(_chamfer(tree, sample, np.linalg.inv(A)[None], t[None])[0]
                     * np.sqrt(abs(np.linalg.det(A))) / _rms_radius(sample))
    sv = np.linalg.svd(A, compute_uv=False)
    polar = _polar_angle(A)
    degenerate = np.isnan(inner.angle)
    reliable = (not degenerate) and _is_reliable(float("nan"), inner.margin, residual, refined,
                                                 True, thresholds)
    equivalent = tuple(_polar_angle(Wd_inv @ _rotations(np.array([e]))[0] @ Wm)
                       for e in inner.equivalent)
    return Pose(
        angle=float("nan") if degenerate else polar,
        translation=np.asarray(t, dtype=float), scale=(float(sv[0]), float(sv[1])),
        group="affine", stability=float("nan"), reliable=bool(reliable),
        half_turn_resolved=inner.half_turn_resolved, residual=residual, degree=inner.degree,
        refined=refined, candidates=inner.candidates, margin=inner.margin,
        equivalent=equivalent, matrix=A,
    )


def _polar_angle(A: np.ndarray) -> float:
    """Angle in [0, 2 pi) of the rotation ``U V^T`` of the polar decomposition of ``A``."""
    U, _sv, Vt = np.linalg.svd(A)
    Rp = U @ Vt
    return float(np.arctan2(Rp[1, 0], Rp[0, 0]) % (2 * np.pi))


def _points_of(obj, points, name: str) -> np.ndarray:
    if points is not None:
        return as_points(points, f"{name}_points")
    if isinstance(obj, ImplicitPolynomial):
        raise InputError(f"the affine pose needs the {name} contour: pass {name}_points")
    return as_points(obj, name)


def _whitening(pts: np.ndarray):
    """Mean and ``W = Lambda^(-1/2) Q^T``: ``W (x - mean)`` has identity scatter matrix."""
    mean = pts.mean(axis=0)
    evals, Q = np.linalg.eigh(np.cov((pts - mean).T, bias=True))
    if evals[0] <= 1e-12 * evals[-1]:
        raise InputError("the contour is (nearly) a line: its affine frame is undefined")
    return mean, (Q / np.sqrt(evals)).T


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
    """Candidates ``(mismatch, theta, rho)`` for data = R diag(s1, s2) model, rho = s1/s2,
    best first (the scale-free mismatch of ``b(R x)`` and ``a_i rho^i``), and whether the
    equations vanish identically."""
    n = len(a) - 1
    ev, split = _nonuniform_evaluator(n)
    coeffs = ev(_row(a, b, 0.0))[0]
    if np.max(np.abs(coeffs)) <= 1e-12:
        return [], True
    thetas = [float(np.arctan(k)) for roots in _real_roots_of([coeffs[:split], coeffs[split:]])
              for k in roots]
    found = []
    w = bombieri_weights(n)
    idx = np.arange(n + 1)
    for th in thetas:
        q = rotate_form(b, -th)  # b(R x), proportional to a_i rho^i
        for rho in _rho_candidates(a, q):
            model = a * rho**idx
            mu = np.sum(w * q * model) / np.sum(w * model * model)
            err = np.sum(w * (q - mu * model) ** 2) / np.sum(w * q * q)
            if all(abs((th - t2 + np.pi / 2) % np.pi - np.pi / 2) > 1e-6
                   or abs(rho - r2) > 1e-6 * rho for _e, t2, r2 in found):
                found.append((float(err), th, rho))
    found.sort()
    return found, not found


def _rho_candidates(a: np.ndarray, q: np.ndarray) -> list[float]:
    """Positive rho minimizing the scale-free mismatch of ``q`` and ``a_i rho^i``."""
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
