"""3D pose between fitted surfaces and point clouds (Civi's thesis, chapter 5).

The pose maps the model to the data: ``data = s R model + t`` with ``R`` a rotation.

Closed-form candidates.  The leading form ``F(x) = T . x^n`` of a surface's implicit
polynomial is a symmetric tensor; contracting all but one index, ``M = T_(i...) T_(j...)``,
gives a symmetric 3x3 matrix that rotates as ``M -> R M R^T`` (and does not see the
translation).  A 3L fit approximates the distance, so the data's leading form is that of the
rotated model up to a factor, and ``R = V_d D V_m^T`` for the eigenvector frames ``V`` of the
two ``M``, ``D`` one of the four sign matrices of determinant ``det(V_d V_m)`` (the frames'
sign ambiguity).  With points, the same is done with the scatter matrices (robust where the
leading form is nearly isotropic, as for a torus).  An axis along which two eigenvalues
coincide leaves the rotation about it open: it is sampled every 45 degrees.  The scale of a
similarity comes from the leading forms' rotation-invariant norms (``|b| = s^(1-n) |a|``) and
the translation from the degree n-1 coefficients (linear in t) or, with points, from the
centroids.

Verification.  Every candidate is polished by a few batched Gauss-Newton steps on the signed
distances ``n_i . (u_i - m_i)`` of the data mapped back, ``u_i = R^T (d_i - t) / s``, to the
tangent plane at the nearest model point ``m_i`` (normal ``n_i``), on a subsample, the points
farther than ``OVERLAP_FACTOR`` times the median distance left out (partial overlap).  The
score is the trimmed mean of those distances.  The best candidate is refined on the data
points; candidates whose pose differs from it by a symmetry of the model (the relative map
takes the model onto itself) and whose score is close to the best are reported as
``equivalent``; the margin is the relative gap to the best non-equivalent candidate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from itertools import product
from math import factorial

import numpy as np
from scipy.spatial import cKDTree

from bracketalg.errors import InputError
from bracketalg.evaluators.fitting import (
    ImplicitPolynomial,
    as_points,
    fit_implicit,
    monomial_exponents,
    surface_normals,
)
from bracketalg.rotations import rotation_exp

__all__ = [
    "GROUPS_3D",
    "Pose3D",
    "SurfaceModel",
    "estimate_pose_3d",
    "form_covariant",
    "prepare_surface_model",
    "rotation_angle",
]

GROUPS_3D = ("euclidean", "similarity")
DEFAULT_DEGREE_3D = 4
DEFAULT_FIT_C_3D = 0.1  # level-set offset of the 3L fits made here (of the RMS radius)
FRAME_GAP = 0.08  # relative eigenvalue gap below which an eigenvector axis is ambiguous
ISOTROPIC_GAP = 0.02  # all gaps below this: the covariant says nothing about the rotation
AXIS_STEPS = 8  # samples of the rotation about an ambiguous axis
SCREEN_POINTS_3D = 200
SCREEN_ITERATIONS = 4
REFINE_ITERATIONS = 8
OVERLAP_FACTOR = 3.0  # points farther than this times the median distance are not matched
# a model symmetry moves the model points off the model's surface by at most this many times
# the sampling floor (two samplings of one surface: 2-5 times; rotations that are not
# symmetries of the test shapes: 13 times or more)
EQUIVALENT_NOISE_FACTOR = 8.0
AXIS_CORRECTION = np.radians(3.0)
EQUIVALENT_SCORE_FACTOR = 2.0  # and its data term within this factor of the best one's
DISTINCT_ROTATION = np.radians(2.0)
EQUIVALENT_SEPARATION = np.radians(10.0)  # equivalent poses closer than this are one
DEFAULT_MIN_MARGIN_3D = 0.2
DEFAULT_MAX_RESIDUAL_3D = 0.05


@dataclass(frozen=True, eq=False)
class Pose3D:
    """``data = scale * rotation @ model + translation``.

    ``residual`` is the trimmed mean distance of the mapped-back data points to the model
    points, relative to the data's RMS radius (without points: the relative mismatch of the
    polynomials' coefficients); ``margin`` the relative gap ``(r2 - r1) / r2`` to the best
    candidate that is not equivalent; ``equivalent`` the rotations of the other poses that
    map the model to the data as well, by a symmetry of the model; ``symmetry_axis`` (data
    frame) is set when the model is symmetric under every rotation about it (then the
    rotation about it is arbitrary).  ``reliable``: margin >= the minimum and residual <= the
    maximum (or a continuous symmetry that explains the missing margin).
    """

    rotation: np.ndarray
    translation: np.ndarray
    scale: float
    group: str
    residual: float
    margin: float
    reliable: bool
    refined: bool
    degree: int
    equivalent: tuple[np.ndarray, ...] = field(default=())
    symmetry_axis: np.ndarray | None = None
    candidates: int = 0

    @property
    def angle_degrees(self) -> float:
        """The rotation angle (about its axis), in degrees."""
        return float(np.degrees(rotation_angle(self.rotation)))

    def apply(self, points) -> np.ndarray:
        """Map model points into the data frame."""
        return self.scale * as_points(points) @ self.rotation.T + self.translation

    def to_json(self) -> dict:
        return {
            "rotation": self.rotation.tolist(),
            "angle_deg": self.angle_degrees,
            "translation": self.translation.tolist(),
            "scale": float(self.scale),
            "group": self.group,
            "degree": self.degree,
            "residual": float(self.residual),
            "margin": float(self.margin) if np.isfinite(self.margin) else None,
            "reliable": self.reliable,
            "refined": self.refined,
            "equivalent": [r.tolist() for r in self.equivalent],
            "symmetry_axis": None if self.symmetry_axis is None else self.symmetry_axis.tolist(),
        }


def rotation_angle(R: np.ndarray) -> float:
    """The angle in [0, pi] of the rotation matrix ``R``."""
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


# --- covariants of the leading form -----------------------------------------------------------


@lru_cache(maxsize=None)
def _tensor_layout(n: int) -> tuple[np.ndarray, np.ndarray]:
    """For the 3^n index tuples of an order-n tensor in 3 variables: the index of the
    monomial of their exponent in the leading form, and ``1 / multinomial``."""
    lead = [e for e in monomial_exponents(3, n) if sum(e) == n]
    where = {e: i for i, e in enumerate(lead)}
    idx, w = [], []
    for tup in product(range(3), repeat=n):
        e = tuple(tup.count(v) for v in range(3))
        idx.append(where[e])
        w.append(factorial(e[0]) * factorial(e[1]) * factorial(e[2]) / factorial(n))
    return np.asarray(idx), np.asarray(w)


def form_covariant(poly: ImplicitPolynomial) -> np.ndarray:
    """``M_ij = sum T_(i k...) T_(j k...)`` of the leading form's symmetric tensor ``T``.

    ``M`` is symmetric positive semidefinite and rotates with the surface: for
    ``g(x) = f(R^T x)``, ``M_g = R M_f R^T``; its trace is the rotation-invariant norm
    ``sum_e a_e^2 / multinomial(e)`` of the leading form.

    Examples
    --------
    >>> import numpy as np
    >>> from bracketalg.evaluators.fitting import ImplicitPolynomial
    >>> ellipsoid = ImplicitPolynomial.from_coefficients(
    ...     {(2, 0, 0): 1.0, (0, 2, 0): 4.0, (0, 0, 2): 9.0, (0, 0, 0): -1.0})
    >>> np.diag(form_covariant(ellipsoid)).round(6).tolist()
    [1.0, 16.0, 81.0]
    """
    n = poly.degree
    idx, w = _tensor_layout(n)
    T = (poly.leading_form()[idx] * w).reshape(3, -1)
    return T @ T.T


def _form_norm(poly: ImplicitPolynomial) -> float:
    return float(np.sqrt(np.trace(form_covariant(poly))))


# --- candidates --------------------------------------------------------------------------------


_SIGNS = [np.diag(s) for s in product((1.0, -1.0), repeat=3)]


def _frame_rotations(M_model: np.ndarray, M_data: np.ndarray) -> list[np.ndarray]:
    """Rotations taking the model's eigenvector frame of ``M_model`` to the data's: the four
    sign choices, and samples about an axis whose other two eigenvalues coincide.  Nothing
    when all three coincide (an isotropic covariant)."""
    lm, Vm = np.linalg.eigh(M_model)
    ld, Vd = np.linalg.eigh(M_data)
    scale = max(abs(lm[-1]), 1e-300)
    gaps = np.diff(lm) / scale
    if np.all(gaps < ISOTROPIC_GAP):
        return []
    out = []
    for D in _SIGNS:
        R = Vd @ D @ Vm.T
        if np.linalg.det(R) > 0:
            out.append(R)
    if np.any(gaps < FRAME_GAP):  # one distinct axis: sample the rotation about it
        axis = 2 if gaps[0] < gaps[1] else 0
        spins = [_axis_rotation(Vm[:, axis], a)
                 for a in np.linspace(0, 2 * np.pi, AXIS_STEPS, endpoint=False)[1:]]
        out += [R @ S for R in out[:2] for S in spins]
    return out


def _axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` about ``axis`` (any length)."""
    return rotation_exp(axis / np.linalg.norm(axis) * angle)


def _dedupe(rotations: list[np.ndarray]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for R in rotations:
        if all(rotation_angle(R.T @ Q) > DISTINCT_ROTATION for Q in out):
            out.append(R)
    return out


def _similarity_scale(model_p, data_p, group: str) -> float:
    """A 3L fit scales like the distance: ``|b| = s^(1-n) |a|``."""
    if group == "euclidean":
        return 1.0
    n = model_p.degree
    return float((_form_norm(data_p) / _form_norm(model_p)) ** (1.0 / (1 - n)))


def _translation_from_coefficients(model_p, data_p, R, s) -> np.ndarray:
    """With ``g0 = model o (sR)^-1``, the data's degree n-1 part is
    ``mu (g0_{n-1} - t . grad g0_n)``: linear in t once mu comes from the leading forms."""
    n = model_p.degree
    g0 = model_p.transformed(s * R, np.zeros(3))
    lead0 = g0.leading_form()
    mu = float(np.dot(data_p.leading_form(), lead0) / np.dot(lead0, lead0))
    A = np.stack([g0.derivative(v).form(n - 1) for v in range(3)], axis=1)
    rhs = g0.form(n - 1) - data_p.form(n - 1) / mu
    t, *_ = np.linalg.lstsq(A, rhs, rcond=None)
    return t


# --- verification and refinement ---------------------------------------------------------------


class _Matcher:
    """The data term -- the distance of mapped-back data points to the tangent plane of the
    nearest model point -- and its batched Gauss-Newton steps for candidate poses."""

    def __init__(self, model_pts):
        self.tree = cKDTree(model_pts)
        self.model_pts = model_pts
        self.normals = surface_normals(model_pts)
        self.size = _rms_radius(model_pts)
        # the sampling floor of the data term: each model point's distance to the tangent
        # plane of its nearest other model point (what two samplings of one surface differ by)
        _, idx = self.tree.query(model_pts, k=2)
        j = idx[:, 1]
        self.noise = float(np.mean(np.abs(np.einsum(
            "ni,ni->n", model_pts - model_pts[j], self.normals[j]))))

    def surface_distance(self, u: np.ndarray) -> np.ndarray:
        """Distance of each point u (model frame) to the tangent plane of the nearest model
        point: the distance to the sampled surface, not to its samples."""
        _, near = self.tree.query(u)
        return np.abs(np.einsum("ni,ni->n", u - self.model_pts[near], self.normals[near]))

    def distances(self, pts, R, t, s):
        """Distances (model frame, times s: data units) of the mapped-back points, (m, N)."""
        u = _map_back(pts, R, t, s)
        return self.surface_distance(u.reshape(-1, 3)).reshape(len(R), -1) * s[:, None]

    def score(self, pts, R, t, s):
        """Trimmed mean distance (points beyond OVERLAP_FACTOR x median left out)."""
        d = self.distances(pts, R, t, s)
        keep = d <= OVERLAP_FACTOR * np.median(d, axis=1, keepdims=True)
        return np.sum(d * keep, axis=1) / np.maximum(np.sum(keep, axis=1), 1)

    def refine(self, pts, R, t, s, similarity: bool, iterations: int):
        """Batched Gauss-Newton on the signed point-to-plane distances ``n_i . (u_i - m_i)``
        over the rotation (multiplicative update), translation and log-scale; the points
        that look outside the overlap (distance > OVERLAP_FACTOR x median) get weight 0.
        (The model's degree-2 or 4 fit as the field, ``f(u) - f(m)``, is biased where its
        gradient is not the surface normal: 0.66 deg mean error against 0.06 for a quadric
        on the test mesh.)"""
        m, N = len(R), len(pts)
        R, t, s = R.copy(), t.copy(), s.copy()
        npar = 7 if similarity else 6
        cost = None
        for _ in range(iterations):
            u = _map_back(pts, R, t, s)  # (m, N, 3)
            flat = u.reshape(-1, 3)
            _, near = self.tree.query(flat)
            nrm = self.normals[near]
            signed = np.einsum("ni,ni->n", flat - self.model_pts[near], nrm).reshape(m, N)
            d = np.abs(signed)
            w = (d <= OVERLAP_FACTOR * np.median(d, axis=1, keepdims=True)).astype(float)
            r, g = signed * w, nrm.reshape(m, N, 3) * w[:, :, None]
            v = u  # R^T q / s
            cols = [np.cross(g, v)]  # d r / d omega (R <- R exp([omega]x))
            cols.append(-np.matmul(g, np.transpose(R, (0, 2, 1))) / s[:, None, None])  # dr/dt
            if similarity:
                cols.append(-np.sum(g * v, axis=2)[:, :, None])
            J = np.concatenate(cols, axis=2)  # (m, N, npar)
            new_cost = np.sum(r * r, axis=1)
            if cost is not None:
                worse = new_cost > cost * (1 + 1e-9)
                if np.all(worse):
                    break
            cost = new_cost
            Jt = np.transpose(J, (0, 2, 1))
            H = np.matmul(Jt, J) + 1e-9 * np.eye(npar)[None]
            step = -np.linalg.solve(H, np.matmul(Jt, r[:, :, None]))[:, :, 0]
            R = R @ rotation_exp(step[:, :3])
            t = t + step[:, 3:6]
            if similarity:
                s = s * np.exp(step[:, 6])
            if np.max(np.abs(step[:, :3])) < 1e-5:  # 0.0006 deg
                break
        return R, t, s

    def is_symmetry(self, model_sample, R1, t1, s1, R2, t2, s2) -> bool:
        """Whether ``x -> (s1 R1)^-1 (s2 R2 x + t2 - t1)`` maps the model onto itself."""
        S = (s2 / s1) * R1.T @ R2
        c = R1.T @ (t2 - t1) / s1
        return self.self_map_correction(model_sample @ S.T + c) is not None

    def self_map_correction(self, moved: np.ndarray):
        """For model points moved by a rigid map: the correction rotation ``R`` after a few
        Gauss-Newton steps (which absorb the estimation error of the map) when it is below
        ``AXIS_CORRECTION`` and the data term is then within the sampling floor -- the map is
        a symmetry of the model -- else None.  (A candidate that is merely an unconverged
        copy of the best pose is pulled back by more.)"""
        R, t, s = self.refine(moved, np.eye(3)[None], np.zeros((1, 3)), np.ones(1), False,
                              SCREEN_ITERATIONS)
        if (rotation_angle(R[0]) > AXIS_CORRECTION
                or self.score(moved, R, t, s)[0] > EQUIVALENT_NOISE_FACTOR * self.noise):
            return None
        return R[0]


def _map_back(pts, R, t, s):
    """``R_m^T (d - t_m) / s_m`` for each candidate m: shape (m, N, 3)."""
    q = pts[None, :, :] - t[:, None, :]
    return np.matmul(q, R) / s[:, None, None]


def _rms_radius(pts: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((pts - pts.mean(axis=0)) ** 2, axis=1))))


MAX_FIT_POINTS = 400  # the data's fit (candidates only) uses at most this many points
MAX_REFINE_POINTS = 800


@dataclass(frozen=True, eq=False)
class SurfaceModel:
    """A model prepared once for many pose estimates: its implicit polynomial, points, and
    the matcher (KD-tree and normals) built from them."""

    polynomial: ImplicitPolynomial
    points: np.ndarray
    matcher: _Matcher = field(repr=False)
    scatter: np.ndarray = field(repr=False)
    covariant: np.ndarray = field(repr=False)
    axis: np.ndarray | None = field(repr=False)


def prepare_surface_model(points, degree: int = DEFAULT_DEGREE_3D, *, polynomial=None,
                          fit_options: dict | None = None) -> SurfaceModel:
    """Fit (unless ``polynomial`` is given) and index a model point cloud for
    :func:`estimate_pose_3d`.

    Examples
    --------
    >>> import numpy as np
    >>> u = np.random.default_rng(0).normal(size=(500, 3))
    >>> model = prepare_surface_model(u / np.linalg.norm(u, axis=1, keepdims=True), 2)
    >>> model.polynomial.degree, model.axis is not None  # a sphere: every axis is symmetric
    (2, True)
    """
    pts = as_points(points, "model points")
    if pts.shape[1] != 3:
        raise InputError(f"model points: a 3D pose needs (N, 3) points, got shape {pts.shape}")
    options = {"c": DEFAULT_FIT_C_3D} | dict(fit_options or {})
    poly = fit_implicit(pts, degree, **options) if polynomial is None else polynomial
    if not isinstance(poly, ImplicitPolynomial) or poly.nvars != 3:
        raise InputError("model polynomial: a 3D pose needs a surface (3 variables)")
    matcher = _Matcher(pts)
    sample = pts[:: max(1, len(pts) // (2 * SCREEN_POINTS_3D))]
    return SurfaceModel(poly, pts, matcher, np.cov(pts.T), form_covariant(poly),
                        _continuous_axis(matcher, pts, sample))


def _as_surface(obj, degree: int, name: str, fit_options: dict):
    if isinstance(obj, ImplicitPolynomial):
        if obj.nvars != 3:
            raise InputError(f"{name}: a 3D pose needs a surface (3 variables)")
        return obj, None
    pts = as_points(obj, name)
    if pts.shape[1] != 3:
        raise InputError(f"{name}: a 3D pose needs (N, 3) points, got shape {pts.shape}")
    sub = pts[:: max(1, len(pts) // MAX_FIT_POINTS)]
    return fit_implicit(sub, degree, **fit_options), pts


def estimate_pose_3d(
    model,
    data,
    group: str = "euclidean",
    *,
    degree: int = DEFAULT_DEGREE_3D,
    refine: bool = True,
    model_points=None,
    data_points=None,
    min_margin: float = DEFAULT_MIN_MARGIN_3D,
    max_residual: float = DEFAULT_MAX_RESIDUAL_3D,
    fit_options: dict | None = None,
) -> Pose3D:
    """Rotation, translation (and scale) taking a model surface to the data.

    Parameters
    ----------
    model : SurfaceModel, ImplicitPolynomial or array_like (N, 3)
        A prepared model (:func:`prepare_surface_model`: the fast path for many estimates),
        a quaternary implicit polynomial (3L fit) or an unordered point cloud.
    data : ImplicitPolynomial or array_like (N, 3)
        Fitted at ``degree`` (2 or 4 are the thesis' choices; at most ``MAX_FIT_POINTS``
        points are used for the fit).  The data may cover part of the model.
    group : {"euclidean", "similarity"}
    refine : bool
        Polish the verified candidate on the data points (needs points).
    model_points, data_points : array_like, optional
        The points behind polynomials passed already fitted.  Without them the candidates are
        verified on the polynomials' coefficients only.
    min_margin, max_residual : float
        Thresholds of ``Pose3D.reliable``.
    fit_options : dict, optional
        Passed to :func:`fit_implicit` (default level-set offset ``DEFAULT_FIT_C_3D``).

    Returns
    -------
    Pose3D

    Raises
    ------
    InputError
        Unknown group, polynomials of different degrees or degree < 2, 2D input.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u = rng.normal(size=(800, 3))
    >>> u /= np.linalg.norm(u, axis=1, keepdims=True)
    >>> model = u * [3.0, 2.0, 1.0]
    >>> R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> pose = estimate_pose_3d(model, model @ R.T + [1.0, 2.0, 3.0], degree=2)
    >>> len(pose.equivalent), pose.reliable  # an ellipsoid: four equivalent poses
    (3, True)
    >>> bool(np.allclose(pose.translation, [1.0, 2.0, 3.0], atol=1e-3))
    True
    """
    if group not in GROUPS_3D:
        raise InputError(f"unknown 3D group {group!r}; expected one of {GROUPS_3D}")
    fit_options = {"c": DEFAULT_FIT_C_3D} | dict(fit_options or {})
    prepared = model if isinstance(model, SurfaceModel) else None
    if prepared is not None:
        model_p, model_pts = prepared.polynomial, prepared.points
        degree = model_p.degree
    else:
        model_p, model_pts = _as_surface(model, degree, "model", fit_options)
        if model_points is not None:
            model_pts = as_points(model_points, "model_points")
    data_p, data_pts = _as_surface(data, degree, "data", fit_options)
    if data_points is not None:
        data_pts = as_points(data_points, "data_points")
    if model_p.degree != data_p.degree:
        raise InputError(f"model has degree {model_p.degree} and data degree {data_p.degree}: "
                         "fit both with the same degree")
    n = model_p.degree
    if n < 2:
        raise InputError("3D pose estimation needs implicit polynomials of degree >= 2")
    if _form_norm(model_p) == 0 or _form_norm(data_p) == 0:
        raise InputError("a leading form is zero: the polynomial's degree is lower than stated")
    if prepared is None and model_pts is not None:
        prepared = prepare_surface_model(model_pts, polynomial=model_p)

    covariant = prepared.covariant if prepared is not None else form_covariant(model_p)
    rotations = _frame_rotations(covariant, form_covariant(data_p))
    if prepared is not None and data_pts is not None:
        rotations += _frame_rotations(prepared.scatter, np.cov(data_pts.T))
    rotations = _dedupe(rotations) or [np.eye(3)]
    s0 = _similarity_scale(model_p, data_p, group)
    if prepared is None or data_pts is None:
        return _pose_from_coefficients(model_p, data_p, rotations, s0, group, min_margin)

    similarity = group == "similarity"
    matcher = prepared.matcher
    R = np.stack(rotations)
    s = np.full(len(R), s0)
    t = data_pts.mean(axis=0)[None] - s[:, None] * (R @ model_pts.mean(axis=0))
    sample = data_pts[:: max(1, len(data_pts) // SCREEN_POINTS_3D)]
    R, t, s = matcher.refine(sample, R, t, s, similarity, SCREEN_ITERATIONS)
    size = _rms_radius(data_pts)
    scores = matcher.score(sample, R, t, s) / size
    order = np.argsort(scores)
    best = int(order[0])
    Rb, tb, sb = R[best:best + 1], t[best:best + 1], s[best:best + 1]
    refined = False
    dense = data_pts[:: max(1, len(data_pts) // MAX_REFINE_POINTS)]
    if refine:
        Rb, tb, sb = matcher.refine(dense, Rb, tb, sb, similarity, REFINE_ITERATIONS)
        refined = True
    residual = float(matcher.score(dense, Rb, tb, sb)[0] / size)
    model_sample = model_pts[:: max(1, len(model_pts) // SCREEN_POINTS_3D)]
    axis = prepared.axis
    equivalent, margin = [], 1.0
    for i in map(int, order[1:]):
        # a copy of the best pose or of a found equivalent (the same basin) is neither
        if any(_same_rotation(R[i], Q, axis, EQUIVALENT_SEPARATION) for Q in (Rb[0], *equivalent)):
            continue
        floor = 0.5 * EQUIVALENT_NOISE_FACTOR * matcher.noise * s[i] / size
        if (scores[i] <= EQUIVALENT_SCORE_FACTOR * scores[best] + floor
                and matcher.is_symmetry(model_sample, Rb[0], tb[0], sb[0], R[i], t[i], s[i])):
            equivalent.append(R[i])
            continue
        margin = float((scores[i] - scores[best]) / scores[i]) if scores[i] > 0 else 0.0
        break
    reliable = bool(margin >= min_margin and residual <= max_residual)
    return Pose3D(
        rotation=Rb[0], translation=tb[0], scale=float(sb[0]), group=group, residual=residual,
        margin=margin, reliable=reliable, refined=refined, degree=n,
        equivalent=tuple(equivalent),
        symmetry_axis=None if axis is None else Rb[0] @ axis, candidates=len(rotations),
    )


def _same_rotation(R1, R2, axis, tol: float = DISTINCT_ROTATION) -> bool:
    """Whether two rotations agree within ``tol``, modulo the rotations about the model's
    continuous symmetry ``axis`` (model frame) when there is one."""
    D = R1.T @ R2
    if axis is None:
        return rotation_angle(D) < tol
    return float(np.dot(D @ axis, axis)) > np.cos(tol)


def _continuous_axis(matcher: _Matcher, model_pts, model_sample):
    """The model-frame axis (through the centroid) about which every rotation maps the model
    onto itself, or None.  A symmetry axis is an eigenvector of the scatter matrix; each is
    tested at two angles: the model sample rotated about it must come back onto the model
    with a correction below ``AXIS_CORRECTION`` (a few Gauss-Newton steps absorb the
    sampling error of the eigenvector) and a data term within the sampling floor.  The axis
    returned is that of the corrected self-map (the eigenvector's error removed)."""
    _lam, V = np.linalg.eigh(np.cov(model_pts.T))
    c = model_pts.mean(axis=0)
    for axis in V.T:
        maps = []
        for angle in (0.7, 2.1):
            Q = _axis_rotation(axis, angle)
            correction = matcher.self_map_correction((model_sample - c) @ Q.T + c)
            if correction is None:
                break
            maps.append(correction.T @ Q)  # x -> R^T (Q x + ...) maps the model onto itself
        else:
            M = maps[-1]  # the larger angle conditions the axis best
            refined = np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
            refined /= np.linalg.norm(refined)
            return refined if refined @ axis > 0 else -refined
    return None


def _pose_from_coefficients(model_p, data_p, rotations, s, group, min_margin) -> Pose3D:
    """Without points: each candidate's translation from the degree n-1 coefficients, scored
    by the relative mismatch of the coefficient vectors of ``model o T^-1`` and the data."""
    results = []
    b = data_p.values / np.linalg.norm(data_p.values)
    for R in rotations:
        t = _translation_from_coefficients(model_p, data_p, R, s)
        g = model_p.transformed(s * R, t).values
        g = g / np.linalg.norm(g)
        results.append((float(min(np.linalg.norm(b - g), np.linalg.norm(b + g))), R, t))
    results.sort(key=lambda r: r[0])
    r1, Rb, tb = results[0]
    equivalent, margin = [], 1.0
    for r2, R, _t in results[1:]:
        if rotation_angle(R.T @ Rb) < DISTINCT_ROTATION:
            continue
        if r2 <= max(EQUIVALENT_SCORE_FACTOR * r1, 1e-6):
            equivalent.append(R)
            continue
        margin = (r2 - r1) / r2
        break
    return Pose3D(
        rotation=Rb, translation=tb, scale=float(s), group=group, residual=r1, margin=margin,
        reliable=bool(margin >= min_margin and r1 <= DEFAULT_MAX_RESIDUAL_3D), refined=False,
        degree=model_p.degree, equivalent=tuple(equivalent), candidates=len(rotations),
    )
