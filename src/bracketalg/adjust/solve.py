"""Constrained bundle adjustment: ``adjust(config, observations, method=..., loss=...)``.

Three methods (Bondyfalat, Mourrain, Papadopoulo, section 2.1):

* ``PARAMETERIZATION`` (default): the unknowns are the free coordinates of the constructive
  order (:class:`~bracketalg.adjust.param.Parameterization`); every object follows from them,
  so the constraints hold at every iterate;
* ``PENALTY``: every object's chart coordinates are unknowns and the constraints' polynomials
  are residuals of weight ``1 / penalty_sigma``; ``consequences`` adds the bracket relations
  found by :func:`bracketalg.geometry.discover.discover` (the paper's suggestion, so that no
  primitive plays a central role);
* ``FREE``: points and cameras only (a plain bundle adjustment, the baseline).

Residuals: reprojections ``(pixel - observed) / sigma``, 3D points ``(X - measured) /
sigma3d``.  ``scipy.optimize.least_squares`` (trust region reflective) with the Jacobian
assembled sparse and analytic; the robust loss (``HUBER``, ``CAUCHY``, threshold ``f_scale``
in sigmas) applies to the measurements only, never to the constraints.  Gauge: without 3D
measurements the first adjusted camera is held and the largest coordinate of the second
camera's centre relative to it fixes the scale (a similarity, the cameras being calibrated).
"""

from __future__ import annotations

import enum
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import scipy.optimize
import scipy.sparse as sp

from bracketalg.adjust.cameras import project, triangulate
from bracketalg.adjust.frames import (
    Frame,
    choose_frame,
    fit_line,
    fit_plane,
    line_from_chart,
    line_to_chart,
    plane_from_chart,
    plane_to_chart,
)
from bracketalg.adjust.observations import Camera, Observations
from bracketalg.adjust.param import Parameterization
from bracketalg.adjust.relations import (
    BracketRelations,
    check_scene,
    constraint_jacobian,
    constraint_values,
)
from bracketalg.errors import InfeasibleError, InputError
from bracketalg.geometry.brackets import BracketExpression
from bracketalg.geometry.config import Configuration
from bracketalg.geometry.dof import ncoords
from bracketalg.geometry.planner import Plan, plan
from bracketalg.rotations import right_jacobian, rotation_exp

__all__ = ["Adjustment", "Loss", "Method", "Status", "adjust", "consequence_relations"]

#: Above this many unknowns the trust-region steps use LSMR on the sparse Jacobian.
DENSE_LIMIT = 3000
#: At most this many reweightings of the robust losses (IRLS).
MAX_REWEIGHTINGS = 60
#: The robust weights are settled when none moves by more than this.
WEIGHT_TOLERANCE = 1e-3
#: ``penalty``: the constraints hold when none of their polynomials (in the solver's frame of
#: unit scene size) exceeds this many penalty sigmas at the solution.
CONSTRAINT_SIGMAS = 100.0


class Method(enum.Enum):
    PARAMETERIZATION = "parameterization"
    PENALTY = "penalty"
    FREE = "free"


class Status(enum.Enum):
    CONVERGED = "converged"
    BUDGET_SPENT = "stopped: evaluation budget spent"
    CONSTRAINTS_UNMET = "stopped: the penalties left constraints unmet (a local minimum)"
    REWEIGHTINGS = "stopped: robust weights still moving after the last reweighting"


class Loss(enum.Enum):
    LINEAR = "linear"
    HUBER = "huber"
    CAUCHY = "cauchy"


@dataclass
class Adjustment:
    """The adjusted scene in the observations' frame, and how it was obtained.

    ``planes``: name -> ``(n, d)`` with ``n . x + d = 0``, ``|n| = 1``; ``lines``: name ->
    (point, unit direction).  ``residuals``: per image observation ``(camera, point, du, dv,
    weight)`` in pixels (``weight`` is the robust loss's, 1 without one); ``residuals3d``:
    ``(point, dx, dy, dz, weight)``.  ``cost``: half the sum of the squared residuals in
    sigmas, the measurements' weighted by the robust loss, the penalties' included (what the
    solver minimized; comparable between runs of one method and loss).
    """

    method: Method
    loss: Loss
    points: dict[str, np.ndarray]
    planes: dict[str, tuple[np.ndarray, float]]
    lines: dict[str, tuple[np.ndarray, np.ndarray]]
    cameras: list[Camera]
    initial_points: dict[str, np.ndarray]
    free_parameters: list[str]
    free_objects: dict[str, int]
    rms_reprojection_px: float | None
    rms_3d: float | None
    iterations: int
    evaluations: int
    seconds: float
    status: Status
    residuals: list[tuple] = field(default_factory=list)
    residuals3d: list[tuple] = field(default_factory=list)
    consequences: int = 0
    gauge: str = ""
    order: tuple[str, ...] = ()
    cost: float = 0.0


# ----------------------------------------------------------------------------- set-up


def consequence_relations(config: Configuration, degree: int = 1, seed: int = 0,
                          group: str = "projective") -> list[BracketExpression]:
    """The bracket relations of degree <= ``degree`` holding on the scene (stated ones and
    discovered theorems), by :func:`bracketalg.geometry.discover.discover` (probabilistic
    verification); ``adjust(..., consequences=...)`` accepts the list, so that one discovery
    serves many adjustments."""
    from bracketalg.geometry.discover import discover

    found = discover(config, degree, group=group, seed=seed, verification="none")
    return [r.relation for c in found.components for r in c.relations]


def _initial_points(obs: Observations, names: Sequence[str], robust: bool
                    ) -> dict[str, np.ndarray]:
    """Triangulated points (2 views or more; linear), else the 3D measurements.

    With ``robust`` and 3 views or more, the pair of views whose triangulation has the least
    median reprojection error over all the views is kept (least median of squares), and the
    views within ``max(20 sigma, 3 x`` that median``)`` of it are triangulated together."""
    Ks = [c.K for c in obs.cameras]
    Rs = [c.R for c in obs.cameras]
    Cs = [c.centre for c in obs.cameras]
    out = {}
    for name in names:
        seen = [(im.camera, im.points[name]) for im in obs.images if name in im.points]
        if robust and len(seen) >= 3:
            P = np.array([Ks[k] @ np.hstack([Rs[k], -(Rs[k] @ Cs[k])[:, None]])
                          for k, _ in seen])  # (m, 3, 4)
            uv = np.array([u for _, u in seen])
            rows = uv[:, :, None] * P[:, 2:3, :] - P[:, :2, :]  # (m, 2, 4): DLT rows
            rows /= np.linalg.norm(rows, axis=2, keepdims=True)
            best, best_med = None, np.inf
            for i, j in combinations(range(len(seen)), 2):
                h = np.linalg.svd(np.vstack([rows[i], rows[j]]))[2][-1]
                q = P @ h
                err = np.linalg.norm(q[:, :2] / q[:, 2:3] - uv, axis=1)
                med = float(np.median(err))
                if med < best_med:
                    best, best_med = err, med
            keep = best <= max(20 * obs.sigma, 3 * best_med)
            if keep.sum() >= 2:
                seen = [v for v, k in zip(seen, keep, strict=True) if k]
        if len(seen) >= 2:
            cams = [k for k, _ in seen]
            out[name] = triangulate([Ks[k] for k in cams], [Rs[k] for k in cams],
                                    [Cs[k] for k in cams], np.array([uv for _, uv in seen]),
                                    refine=False)  # the adjustment refines
        elif name in obs.points3d:
            out[name] = np.array(obs.points3d[name], dtype=float)
    return out


def _meet(cfg: Configuration, line: str, planes: dict[str, tuple]
          ) -> tuple[np.ndarray, np.ndarray] | None:
    """The line (point, unit direction) where the two least parallel of the known planes
    ``line`` lies on meet, or None when it lies on fewer than two of them or they are
    parallel."""
    hs = [c.args[1] for c in cfg.constraints
          if c.kind == "on" and c.args[0] == line and c.args[1] in planes]
    best, best_sine = None, 1e-6
    for a, b in combinations(dict.fromkeys(hs), 2):
        (n1, d1), (n2, d2) = planes[a], planes[b]
        u = np.cross(n1, n2)
        sine = float(np.linalg.norm(u))
        if sine > best_sine:
            best, best_sine = (n1, d1, n2, d2, u / sine), sine
    if best is None:
        return None
    n1, d1, n2, d2, u = best
    p = np.linalg.lstsq(np.array([n1, n2]), -np.array([d1, d2]), rcond=None)[0]
    return p - (p @ u) * u, u


def _generic_guesses(cfg: Configuration, chart0: dict[str, np.ndarray],
                     on: dict[str, list[str]], seed: int) -> list[str]:
    """Initial charts (in the solver's frame) of the planes and lines that neither
    measurements nor enough points determine: through the centre of their initial points
    (else of the scene) with a random direction (seeded), so that the constructive order
    starts from a generic realization -- a zero chart is the plane at infinity, on which
    the meet of two planes is singular.  Returns the names guessed."""
    rng = np.random.default_rng(seed)
    points = [v for n, v in chart0.items() if cfg.kind_of(n) == "point"]
    scene_centre = np.mean(points, axis=0)
    guessed = []
    for o in cfg.objects:
        if o.kind not in ("plane", "line") or o.name in chart0:
            continue
        near = [chart0[p] for p in on[o.name] if p in chart0]
        c = np.mean(near, axis=0) if near else scene_centre
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        if o.kind == "plane":
            chart0[o.name] = plane_to_chart(u, -float(u @ c))
        else:
            chart0[o.name] = line_to_chart(c, u)
        guessed.append(o.name)
    return guessed


def _initial_scene(cfg: Configuration, obs: Observations, init: dict[str, np.ndarray],
                   planes0: dict[str, tuple], lines0: dict[str, tuple], the_plan: Plan | None,
                   seed: int) -> tuple[Frame, dict[str, np.ndarray], Parameterization | None]:
    """The solver's frame for the initial points, planes and lines, every object's initial
    chart in it and (with a constructive order) the parameterization fitted to them."""
    on = _incidences(cfg)
    frame = choose_frame(np.array(list(init.values())), planes0, lines0, seed=seed)
    chart0: dict[str, np.ndarray] = {n: frame.to_frame(X) for n, X in init.items()}
    for n, (nv, d) in planes0.items():
        chart0[n] = plane_to_chart(*frame.plane_to_frame(nv, d))
    for n, (p, u) in lines0.items():
        chart0[n] = line_to_chart(*frame.line_to_frame(p, u))
    guessed = _generic_guesses(cfg, chart0, on, seed)
    if the_plan is None:
        return frame, chart0, None
    param = Parameterization(the_plan, chart0)
    targets = {n: chart0[n] for n in [*init, *obs.planes3d]}
    param.initial = _fit_to_points(param, targets)
    fitted = param.evaluate(param.initial)
    for o in cfg.objects:  # unmeasured objects start on the constrained fit
        if o.name not in chart0 or o.name in guessed:
            chart0[o.name] = fitted[o.name]
    return frame, chart0, param


def _incidences(cfg: Configuration) -> dict[str, list[str]]:
    """Object -> the points put on it by ``on`` constraints."""
    out: dict[str, list[str]] = {o.name: [] for o in cfg.objects}
    for c in cfg.constraints:
        if c.kind == "on" and cfg.kind_of(c.args[0]) == "point":
            out[c.args[1]].append(c.args[0])
    return out


class _Problem:
    """The unknowns, residuals and Jacobian of one adjustment, in the solver's frame."""

    def __init__(self, cfg: Configuration, obs: Observations, frame: Frame, method: Method,
                 param: Parameterization | None, chart0: dict[str, np.ndarray],
                 relations: BracketRelations | None, penalty_sigma: float, focal: bool):
        self.cfg, self.obs, self.frame, self.method = cfg, obs, frame, method
        self.param = param
        self.penalty_sigma = penalty_sigma
        self.relations = relations
        self.points = [o.name for o in cfg.objects if o.kind == "point"]
        if method is Method.FREE:
            self.objects = [n for n in self.points if n in chart0]
        else:
            self.objects = [o.name for o in cfg.objects]
        self.size = {n: ncoords(cfg.kind_of(n), 3) for n in self.objects}
        self.offset, pos = {}, 0
        for n in self.objects:
            self.offset[n] = pos
            pos += self.size[n]
        self.nscene = param.nparams if method is Method.PARAMETERIZATION else pos
        self.scene0 = (param.initial.copy() if method is Method.PARAMETERIZATION
                       else np.concatenate([chart0[n] for n in self.objects]))
        # cameras in the frame: x_cam = R0 (x_f - C0) / scale, projection scale-free
        used = sorted({im.camera for im in obs.images})
        self.cams = [(c.K, c.R @ frame.Q.T, frame.to_frame(c.centre)) for c in obs.cameras]
        self.focal = focal
        adjustable = [k for k in used if not obs.cameras[k].fixed]
        fixed_cams = [k for k in used if obs.cameras[k].fixed]
        self.cam_vars: dict[tuple[int, int], int] = {}  # (camera, 0..5 w,C; 6 focal) -> col
        col = self.nscene
        gauge_fixed: set[tuple[int, int]] = set()
        self.gauge = "none: the 3D measurements fix the frame"
        if len(obs.points3d) < 3 and adjustable:
            if not fixed_cams:
                c0 = adjustable[0]
                gauge_fixed |= {(c0, j) for j in range(6)}
                self.gauge = f"camera {obs.cameras[c0].name} held"
                ref = self.cams[c0][2]
            elif len(fixed_cams) == 1:
                ref = self.cams[fixed_cams[0]][2]
                self.gauge = f"camera {obs.cameras[fixed_cams[0]].name} fixed"
            else:
                ref = None
                self.gauge = "none: two fixed cameras"
            others = [k for k in adjustable if (k, 0) not in gauge_fixed]
            if ref is not None and others:
                c1 = others[0]
                j = int(np.argmax(np.abs(self.cams[c1][2] - ref)))
                gauge_fixed.add((c1, 3 + j))
                self.gauge += f"; scale by coordinate {'xyz'[j]} of {obs.cameras[c1].name}'s centre"
        for k in adjustable:
            for j in range(7 if focal else 6):
                if (k, j) not in gauge_fixed:
                    self.cam_vars[(k, j)] = col
                    col += 1
        self.nvars = col
        # observations
        self.obs2d = [(im.camera, name, np.asarray(uv, dtype=float))
                      for im in obs.images for name, uv in im.points.items()
                      if method is not Method.FREE or name in self.offset]
        self.obs3d = [(name, frame.to_frame(X)) for name, X in obs.points3d.items()
                      if method is not Method.FREE or name in self.offset]
        self.nrobust = 2 * len(self.obs2d) + 3 * len(self.obs3d)
        # measured planes (not in FREE): unit normal, and the offset at the centre
        self.centre = frame.to_frame(np.array(list(obs.points3d.values())).mean(axis=0)
                                     if obs.points3d else frame.origin)
        self.obs_planes = []
        if method is not Method.FREE:
            for name, h in obs.planes3d.items():
                n, d = frame.plane_to_frame(h[:3], float(h[3]))
                if d < 0:  # the chart's orientation: d = 1 / |h| > 0
                    n, d = -n, -d
                self.obs_planes.append((name, n, n @ self.centre + d))
        self.sqrt_w = np.ones(self.nrobust)  # robust weights of the measurements (IRLS)

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([self.scene0, np.zeros(self.nvars - self.nscene)])

    def camera(self, x: np.ndarray, k: int):
        K, R0, C0 = self.cams[k]
        v = np.zeros(7)
        for j in range(7):
            col = self.cam_vars.get((k, j))
            if col is not None:
                v[j] = x[col]
        K = K.copy()
        if self.focal:
            K[0, 0] *= np.exp(v[6])
            K[1, 1] *= np.exp(v[6])
        return K, rotation_exp(v[:3]) @ R0, C0 + v[3:6], v[:3]

    def charts(self, x: np.ndarray, jac: bool):
        """Object chart values (and, with ``jac``, d chart / d scene unknowns as a function
        object -> dense or identity block)."""
        scene = x[: self.nscene]
        if self.method is Method.PARAMETERIZATION:
            if jac:
                values, dY = self.param.jacobian(scene)
                return values, dY
            return self.param.evaluate(scene), None
        values = {n: scene[self.offset[n]: self.offset[n] + self.size[n]] for n in self.objects}
        return values, None

    def _point_cols(self, name: str, dY):
        """(columns, 3 x ncols block) of a point's coordinates in the unknowns."""
        if self.method is Method.PARAMETERIZATION:
            o = self.param.offset[name]
            return np.arange(self.nscene), dY[o:o + 3]
        o = self.offset[name]
        return np.arange(o, o + 3), np.eye(3)

    def residuals(self, x: np.ndarray, jac: bool = False):
        values, dY = self.charts(x, jac)
        res, rows, cols, vals = [], [], [], []
        sig = self.obs.sigma
        by_cam: dict[int, list[int]] = {}
        for i, (k, _, _) in enumerate(self.obs2d):
            by_cam.setdefault(k, []).append(i)
        res2d = np.zeros((len(self.obs2d), 2))
        for k, idx in by_cam.items():
            K, R, C, w = self.camera(x, k)
            X = np.array([values[self.obs2d[i][1]] for i in idx])
            if not jac:
                pix = project(K, R, C, X)
            else:
                pix, dX, dR, dC = project(K, R, C, X, jacobians=True)
                dW = dR @ right_jacobian(w).T
                idx_a = np.array(idx)
                rr = np.stack([2 * idx_a, 2 * idx_a + 1], axis=1)  # (m, 2)
                if self.method is Method.PARAMETERIZATION:
                    o = np.array([self.param.offset[self.obs2d[i][1]] for i in idx])
                    blocks = dY[o[:, None] + np.arange(3)]  # (m, 3, P)
                    d = np.einsum("mij,mjp->mip", dX, blocks) / sig
                    pc = np.broadcast_to(np.arange(self.nscene), d.shape)
                else:
                    o = np.array([self.offset[self.obs2d[i][1]] for i in idx])
                    d = dX / sig
                    pc = np.broadcast_to((o[:, None] + np.arange(3))[:, None, :], d.shape)
                rows.append(np.broadcast_to(rr[:, :, None], d.shape).reshape(-1))
                cols.append(pc.reshape(-1))
                vals.append(d.reshape(-1))
                srcs = [dW[:, :, j] for j in range(3)] + [dC[:, :, j] for j in range(3)]
                srcs.append(pix - K[:2, 2])  # focal: d pixel / d log f
                for j, src in enumerate(srcs[: 7 if self.focal else 6]):
                    col = self.cam_vars.get((k, j))
                    if col is not None:
                        rows.append(rr.reshape(-1))
                        cols.append(np.full(rr.size, col))
                        vals.append(src.reshape(-1) / sig)
            res2d[idx] = (pix - np.array([self.obs2d[i][2] for i in idx])) / sig
        res.append(res2d.reshape(-1))
        r = 2 * len(self.obs2d)
        s3 = self.obs.sigma3d * self.frame.scale
        for i, (name, m) in enumerate(self.obs3d):
            res.append((values[name] - m) / s3)
            if jac:
                pc, block = self._point_cols(name, dY)
                rows.append(np.repeat(np.arange(r + 3 * i, r + 3 * i + 3), len(pc)))
                cols.append(np.tile(pc, 3))
                vals.append((block / s3).reshape(-1))
        r += 3 * len(self.obs3d)
        sp_ = self.obs.sigma_plane
        for name, n_m, v_m in self.obs_planes:
            h = values[name]
            s = float(np.linalg.norm(h))
            n = h / s
            v = (h @ self.centre + 1.0) / s
            res.append(np.append(n - n_m, (v - v_m) / self.frame.scale) / sp_)
            if jac:
                dn = (np.eye(3) - np.outer(n, n)) / s
                dv = self.centre / s - v * h / s ** 2
                block = np.vstack([dn, dv / self.frame.scale]) / sp_
                if self.method is Method.PARAMETERIZATION:
                    o = self.param.offset[name]
                    block, pc = block @ dY[o:o + 3], np.arange(self.nscene)
                else:
                    o = self.offset[name]
                    pc = np.arange(o, o + 3)
                rows.append(np.repeat(np.arange(r, r + 4), len(pc)))
                cols.append(np.tile(pc, 4))
                vals.append(block.reshape(-1))
            r += 4
        if self.method is Method.PENALTY:
            w = 1.0 / self.penalty_sigma
            for c in self.cfg.constraints:
                if not jac:
                    g = constraint_values(self.cfg, c, values)
                    res.append(w * g)
                    r += len(g)
                    continue
                g, J = constraint_jacobian(self.cfg, c, values)
                res.append(w * g)
                if jac:
                    args = list(dict.fromkeys(c.args))
                    cc = np.concatenate([np.arange(self.offset[a], self.offset[a] + self.size[a])
                                         for a in args])
                    rows.append(np.repeat(np.arange(r, r + len(g)), len(cc)))
                    cols.append(np.tile(cc, len(g)))
                    vals.append(w * J.reshape(-1))
                r += len(g)
            if self.relations is not None:
                X = np.array([values[p] for p in self.relations.points])
                g, (rr, cc, vv) = self.relations.evaluate(X)
                res.append(w * g)
                if jac:
                    pts = np.array([self.offset[p] for p in self.relations.points])
                    rows.append(rr + r)
                    cols.append(pts[cc // 3] + cc % 3)
                    vals.append(w * vv)
                r += len(g)
        f = np.concatenate(res)
        f[: self.nrobust] *= self.sqrt_w
        if not jac:
            return f
        J = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(len(f), self.nvars))
        scale = np.ones(len(f))
        scale[: self.nrobust] = self.sqrt_w
        return f, sp.diags(scale) @ J


def _observation_weights(kind: Loss, f: np.ndarray, n2d: int, n3d: int,
                         f_scale: float) -> np.ndarray:
    """The robust weight of each measurement residual, one per observation (an image point's
    two residuals, a 3D point's three, together): Huber ``min(1, c / |r|)``, Cauchy
    ``1 / (1 + |r|^2 / c^2)`` with ``|r|`` in sigmas."""
    if kind is Loss.LINEAR:
        return np.ones(2 * n2d + 3 * n3d)
    parts = []
    for r, dim in ((f[: 2 * n2d].reshape(-1, 2), 2),
                   (f[2 * n2d: 2 * n2d + 3 * n3d].reshape(-1, 3), 3)):
        z = (r ** 2).sum(axis=1) / f_scale ** 2
        if kind is Loss.HUBER:
            w = 1.0 / np.sqrt(np.maximum(z, 1.0))
        else:
            w = 1.0 / (1.0 + z)
        parts.append(np.repeat(w, dim))
    return np.concatenate(parts)


def adjust(
    config: Configuration,
    observations: Observations,
    method: Method | str = Method.PARAMETERIZATION,
    loss: Loss | str = Loss.LINEAR,
    *,
    consequences: bool | Sequence[BracketExpression] = False,
    consequence_degree: int = 1,
    penalty_sigma: float = 1e-5,
    f_scale: float = 2.0,
    focal: bool = False,
    seed: int = 0,
    scene_plan: Plan | None = None,
    max_evaluations: int = 400,
) -> Adjustment:
    """Fit a constrained 3D scene to images and/or 3D measurements.

    Parameters
    ----------
    config
        The scene (3D points, lines, planes and their constraints).
    observations
        Cameras with initial poses, image points, 3D points
        (:class:`~bracketalg.adjust.observations.Observations`).
    method
        ``"parameterization"`` (constraints hold by construction), ``"penalty"`` or
        ``"free"``.
    loss
        ``"linear"``, ``"huber"`` or ``"cauchy"``, on the measurements only; ``f_scale`` is
        its threshold in sigmas.
    consequences
        Penalty method only: ``True`` adds the relations of degree <= ``consequence_degree``
        found by discovery (:func:`consequence_relations`); a list gives them directly.
    penalty_sigma
        The constraints' residuals are divided by it (frame of unit scene size).
    focal
        Also adjust one focal length per camera (``K[0,0]``, ``K[1,1]`` scaled together).
    seed
        Seed of the planner and of the choice of frame.
    scene_plan
        A constructive order to use (default: ``plan(config, seed=seed)``).
    max_evaluations
        Budget of residual evaluations of the solver.

    Returns
    -------
    Adjustment

    Raises
    ------
    InputError
        For a 2D scene, unsupported objects or constraints, names that are not points of
        the scene, fewer than 3 measured points, consequences outside the penalty method.
    InfeasibleError
        When the constructive order has no non-degenerate numeric realization here.

    Examples
    --------
    >>> from bracketalg.adjust.simulate import simulate
    >>> from bracketalg.geometry.config import Configuration
    >>> cfg = Configuration.build(3, [(f"p{i}", "point") for i in range(4)] + [("H", "plane")],
    ...                           [("on", f"p{i}", "H") for i in range(4)])
    >>> obs, truth = simulate(cfg, cameras=4, noise=0.0, seed=1)
    >>> result = adjust(cfg, obs)
    >>> result.rms_reprojection_px < 1e-6
    True
    """
    start = time.perf_counter()
    try:
        method, loss = Method(method), Loss(loss)
    except ValueError as exc:
        raise InputError(f"{exc}: methods are {', '.join(m.value for m in Method)}; losses "
                         f"{', '.join(x.value for x in Loss)}") from None
    if consequences is not False and method is not Method.PENALTY:
        raise InputError("consequences are penalties: they need the penalty method")
    cfg = config.normalized
    check_scene(cfg)
    kinds = cfg.kinds
    for name in observations.observed_points:
        if kinds.get(name) != "point":
            raise InputError(f"{name!r} is measured but is not a point of the scene")
    points = [o.name for o in cfg.objects if o.kind == "point"]
    init = _initial_points(observations, points, robust=loss is not Loss.LINEAR)
    if len(init) < 3:
        raise InputError("fewer than 3 points are measured in 2 images or in 3D")
    # fitted planes and lines, the frame
    on = _incidences(cfg)
    planes0, lines0 = {}, {}
    for name, h in observations.planes3d.items():
        if kinds.get(name) != "plane":
            raise InputError(f"{name!r} is measured as a plane but is not a plane of the scene")
        planes0[name] = (h[:3], float(h[3]))
    for o in cfg.objects:
        pts = np.array([init[p] for p in on[o.name] if p in init]).reshape(-1, 3)
        if o.kind == "plane" and len(pts) >= 3 and o.name not in planes0:
            planes0[o.name] = fit_plane(pts)
        elif o.kind == "line" and len(pts) >= 2:
            lines0[o.name] = fit_line(pts)
    for o in cfg.objects:  # lines with fewer than 2 points: the meet of their planes
        if o.kind == "line" and o.name not in lines0:
            meet = _meet(cfg, o.name, planes0)
            if meet is not None:
                lines0[o.name] = meet
    the_plan = None
    if method is not Method.FREE:
        the_plan = scene_plan if scene_plan is not None else plan(config, seed=seed)
    frame, chart0, param = _initial_scene(cfg, observations, init, planes0, lines0, the_plan,
                                          seed)
    order = the_plan.order if the_plan is not None else ()
    relations = None
    if method is Method.PENALTY and consequences is not False:
        rels = (consequence_relations(config, consequence_degree, seed)
                if consequences is True else list(consequences))
        if rels:
            relations = BracketRelations(rels, points)
    problem = _Problem(cfg, observations, frame, method, param, chart0, relations,
                       penalty_sigma, focal)
    x0 = problem.x0
    solver = "exact" if problem.nvars <= DENSE_LIMIT else "lsmr"

    def jac(x):  # assembled sparse; dense for the exact trust-region solver
        J = problem.residuals(x, True)[1]
        return J.toarray() if solver == "exact" else J

    if method is Method.PENALTY:  # continuation: the weights of the constraints grow
        schedule = [max(penalty_sigma, 10.0 ** -k) for k in range(2, 12)]
        schedule = sorted(set(schedule), reverse=True)
    else:
        schedule = [penalty_sigma]
    nfev = njev = 0
    scale = None
    status = Status.BUDGET_SPENT
    for sigma in schedule:
        problem.penalty_sigma = sigma
        x0, scale, used, jevs, status = _irls(problem, x0, jac, solver, loss, f_scale, scale,
                                              max(1, max_evaluations - nfev))
        nfev, njev = nfev + used, njev + jevs
    problem.sqrt_w = np.ones(problem.nrobust)
    if method is Method.PENALTY and status is Status.CONVERGED:
        values, _ = problem.charts(x0, False)
        worst = max((float(np.abs(constraint_values(cfg, c, values)).max(initial=0.0))
                     for c in cfg.constraints), default=0.0)
        if worst > CONSTRAINT_SIGMAS * penalty_sigma:
            status = Status.CONSTRAINTS_UNMET
    result = _result(problem, x0, loss, f_scale, init, frame)
    result.method, result.iterations, result.evaluations = method, int(njev), int(nfev)
    result.status = status
    result.consequences = relations.count if relations is not None else 0
    result.order = order
    result.seconds = time.perf_counter() - start
    return result


def _irls(problem: _Problem, x0, jac, solver, loss: Loss, f_scale: float, scale,
          budget: int):
    """Iteratively reweighted least squares from ``x0``: the robust scale starts at ``scale``
    (None: 3 x the median residual, so that the initial pose errors are not taken for wrong
    matches) and is halved at each reweighting down to ``f_scale``; the weights are settled
    when none moves by :data:`WEIGHT_TOLERANCE`.  Returns ``(x, scale, evaluations,
    jacobians, Status)``."""
    n2d, n3d = len(problem.obs2d), len(problem.obs3d)
    problem.sqrt_w = np.ones(problem.nrobust)
    f0 = problem.residuals(x0)
    if scale is None:
        norms = np.concatenate([
            np.hypot(*f0[: 2 * n2d].reshape(-1, 2).T),
            np.linalg.norm(f0[2 * n2d: problem.nrobust].reshape(-1, 3), axis=1)])
        scale = max(f_scale, 3.0 * float(np.median(norms))) if len(norms) else f_scale
    weights = _observation_weights(loss, f0, n2d, n3d, scale)
    settled = loss is Loss.LINEAR
    nfev = njev = status = 0
    for _ in range(MAX_REWEIGHTINGS):
        problem.sqrt_w = np.sqrt(weights)
        tol = 1e-12 if settled else 1e-5  # loose while the weights move
        sol = scipy.optimize.least_squares(
            problem.residuals, x0, jac=jac, method="trf", tr_solver=solver, x_scale="jac",
            max_nfev=max(1, budget - nfev), xtol=tol, ftol=tol, gtol=1e-10,
        )
        x0, nfev, njev, status = sol.x, nfev + sol.nfev, njev + (sol.njev or 0), sol.status
        if settled or nfev >= budget:
            break
        problem.sqrt_w = np.ones(problem.nrobust)
        scale = max(f_scale, scale / 2)
        new = _observation_weights(loss, problem.residuals(x0), n2d, n3d, scale)
        settled = scale == f_scale and float(np.abs(new - weights).max()) < WEIGHT_TOLERANCE
        weights = new
    else:
        return x0, scale, nfev, njev, Status.REWEIGHTINGS
    done = settled and status > 0  # the last solve had settled weights and converged
    return x0, scale, nfev, njev, Status.CONVERGED if done else Status.BUDGET_SPENT


def _fit_to_points(param: Parameterization, targets: dict[str, np.ndarray]) -> np.ndarray:
    """Parameters whose objects are nearest (least squares on the chart coordinates) to
    ``targets`` (the initial points and the measured planes): the constrained scene closest
    to the initial reconstruction."""
    names = [n for n in targets if n in param.offset]
    goal = np.concatenate([targets[n] for n in names])
    rows = np.concatenate([np.arange(param.offset[n], param.offset[n] + len(targets[n]))
                           for n in names])

    def fun(t):
        v = param.evaluate(t)
        return np.concatenate([v[n] for n in names]) - goal

    def jac(t):
        return param.jacobian(t)[1][rows]

    sol = scipy.optimize.least_squares(fun, param.initial, jac=jac, method="trf",
                                       x_scale="jac", max_nfev=100, xtol=1e-6, ftol=1e-6)
    if not np.all(np.isfinite(sol.x)):  # pragma: no cover - defensive
        raise InfeasibleError("the constrained scene could not be fitted to the measurements")
    return sol.x


def _result(problem: _Problem, x, loss: Loss, f_scale: float, init, frame: Frame) -> Adjustment:
    values, _ = problem.charts(x, False)
    cfg, obs = problem.cfg, problem.obs
    points = {n: frame.from_frame(values[n]) for n in problem.points if n in values}
    planes, lines = {}, {}
    on = _incidences(cfg)
    for o in cfg.objects:
        if o.auxiliary:
            continue
        if o.kind == "plane":
            if o.name in values:
                planes[o.name] = frame.plane_from_frame(*plane_from_chart(values[o.name]))
            else:
                pts = np.array([points[p] for p in on[o.name] if p in points]).reshape(-1, 3)
                if len(pts) >= 3:
                    planes[o.name] = fit_plane(pts)
                elif o.name in obs.planes3d:
                    planes[o.name] = (obs.planes3d[o.name][:3], float(obs.planes3d[o.name][3]))
        elif o.kind == "line":
            if o.name in values:
                p, u = frame.line_from_frame(*line_from_chart(values[o.name]))
                lines[o.name] = (p - (p @ u) * u, u)
            else:
                pts = np.array([points[p] for p in on[o.name] if p in points]).reshape(-1, 3)
                if len(pts) >= 2:
                    lines[o.name] = fit_line(pts)
    for o in cfg.objects:
        if o.kind == "line" and not o.auxiliary and o.name not in lines:
            meet = _meet(cfg, o.name, planes)
            if meet is not None:
                lines[o.name] = meet
    cams = list(obs.cameras)
    for k in {im.camera for im in obs.images}:
        K, R, C, _ = problem.camera(x, k)
        Rw = R @ frame.Q
        Cw = frame.from_frame(C)
        cams[k] = Camera(obs.cameras[k].name, K, Rw, -Rw @ Cw, obs.cameras[k].fixed)
    f = problem.residuals(x)
    weights = _observation_weights(loss, f, len(problem.obs2d), len(problem.obs3d), f_scale)
    res2d, res3d = [], []
    for i, (k, name, _) in enumerate(problem.obs2d):
        du, dv = f[2 * i: 2 * i + 2] * obs.sigma
        res2d.append((obs.cameras[k].name, name, float(du), float(dv),
                      float(min(weights[2 * i], weights[2 * i + 1]))))
    base = 2 * len(problem.obs2d)
    for i, (name, _) in enumerate(problem.obs3d):
        d = points[name] - obs.points3d[name]
        w = weights[base + 3 * i]
        res3d.append((name, *map(float, d), float(w)))
    n = problem.nrobust
    cost = 0.5 * float(weights @ f[:n] ** 2 + f[n:] @ f[n:])
    rms2 = (float(np.sqrt(np.mean([r[2] ** 2 + r[3] ** 2 for r in res2d]))) if res2d else None)
    rms3 = (float(np.sqrt(np.mean([r[1] ** 2 + r[2] ** 2 + r[3] ** 2 for r in res3d])))
            if res3d else None)
    param = problem.param
    use_param = problem.method is Method.PARAMETERIZATION
    return Adjustment(
        method=problem.method, loss=loss, points=points, planes=planes, lines=lines,
        cameras=cams, initial_points=dict(init),
        free_parameters=param.free_parameters if use_param else [],
        free_objects=param.free_objects if use_param else {},
        rms_reprojection_px=rms2, rms_3d=rms3, iterations=0, evaluations=0, seconds=0.0,
        status=Status.BUDGET_SPENT, residuals=res2d, residuals3d=res3d, gauge=problem.gauge,
        cost=cost,
    )
