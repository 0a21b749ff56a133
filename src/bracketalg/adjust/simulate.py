"""Synthetic data: a realized scene, cameras around it, noisy observations and the truth.

The scene is a random float64 realization along the constructive order (random free
parameters, :class:`~bracketalg.adjust.param.Parameterization`), retried until its points are
well spread, then scaled to ``size``.  Cameras (f = 1000 px, 1280 x 960) look at it from a
ring ``2.5`` radii away; each point is kept in an image with probability ``visibility``
(at least two views), the pixels get Gaussian noise, a fraction ``outliers`` of them are
wrong matches (another point's pixel), and the initial poses are perturbed by
``rotation_deg`` degrees and ``translation`` (a fraction of the distance to the scene).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from bracketalg.adjust.cameras import project
from bracketalg.adjust.frames import line_from_chart, plane_from_chart
from bracketalg.adjust.observations import Camera, Image, Observations
from bracketalg.adjust.param import Parameterization
from bracketalg.errors import InfeasibleError
from bracketalg.fileio import atomic_write_json
from bracketalg.geometry.config import Configuration
from bracketalg.geometry.dof import ncoords
from bracketalg.geometry.planner import Plan, plan
from bracketalg.rotations import rotation_exp

__all__ = ["TRUTH_SCHEMA", "Truth", "realize_scene", "simulate", "write_truth"]

TRUTH_SCHEMA = "bracketalg.truth/1"
WIDTH, HEIGHT, FOCAL = 1280, 960, 1000.0


@dataclass
class Truth:
    """The true scene and cameras of simulated observations (world frame)."""

    points: dict[str, np.ndarray]
    planes: dict[str, tuple[np.ndarray, float]]
    lines: dict[str, tuple[np.ndarray, np.ndarray]]
    cameras: list[Camera]
    outliers: list[tuple[str, str]] = field(default_factory=list)

    def to_json(self) -> dict:
        return {
            "schema": TRUTH_SCHEMA,
            "points": {n: v.tolist() for n, v in self.points.items()},
            "planes": {n: [*nv.tolist(), d] for n, (nv, d) in self.planes.items()},
            "lines": {n: {"point": p.tolist(), "direction": u.tolist()}
                      for n, (p, u) in self.lines.items()},
            "cameras": [c.to_json() for c in self.cameras],
            "outliers": [list(o) for o in self.outliers],
        }


def write_truth(path: str | os.PathLike[str], truth: Truth) -> None:
    """Write the truth file (``bracketalg.truth/1``) atomically."""
    atomic_write_json(path, truth.to_json())


def _spread(X: np.ndarray) -> float:
    """Worse for clustered or far-flung points: max radius / median radius, or the
    median radius over the smallest distance between two points."""
    r = np.linalg.norm(X - X.mean(axis=0), axis=1)
    med = float(np.median(r)) or 1e-300
    d = np.linalg.norm(X[:, None] - X[None], axis=2)
    d[np.diag_indices(len(X))] = np.inf
    return max(float(r.max()) / med, 0.3 * med / float(d.min()))


def realize_scene(config: Configuration, seed: int = 0, size: float = 10.0,
                  scene_plan: Plan | None = None, tries: int = 200):
    """A random well-spread realization: ``(points, planes, lines)`` (see :class:`Truth`).

    Examples
    --------
    >>> from bracketalg.geometry.config import Configuration
    >>> cfg = Configuration.build(3, [("a", "point"), ("b", "point"), ("l", "line")],
    ...                           [("on", "a", "l"), ("on", "b", "l")])
    >>> pts, planes, lines = realize_scene(cfg, seed=0)
    >>> p, u = lines["l"]
    >>> bool(np.linalg.norm(np.cross(pts["a"] - p, u)) < 1e-9)
    True
    """
    the_plan = scene_plan if scene_plan is not None else plan(config, seed=seed)
    cfg = the_plan.config
    rng = np.random.default_rng(seed)
    best, best_score = None, np.inf
    for _ in range(tries):
        guess = {o.name: rng.uniform(-1, 1, size=ncoords(o.kind, 3)) for o in cfg.objects}
        guess.update({o.name: rng.uniform(0.3, 1, size=3) * rng.choice([-1, 1], size=3)
                      for o in cfg.objects if o.kind == "plane"})
        try:
            scene = Parameterization(the_plan, guess)
            values = scene.evaluate(scene.initial)
        except InfeasibleError:
            continue
        X = np.array([values[o.name] for o in cfg.objects if o.kind == "point"])
        if not np.all(np.isfinite(X)):
            continue
        score = _spread(X)
        if score < best_score:
            best, best_score = values, score
        if score < 3.0:
            break
    if best is None:
        raise InfeasibleError("no numeric realization of the scene was found")
    X = np.array([best[o.name] for o in cfg.objects if o.kind == "point"])
    centre = X.mean(axis=0)
    s = size / float(np.sqrt(((X - centre) ** 2).sum(axis=1).mean()))
    points, planes, lines = {}, {}, {}
    for o in cfg.objects:
        v = best[o.name]
        if o.auxiliary:
            continue
        if o.kind == "point":
            points[o.name] = s * (v - centre)
        elif o.kind == "plane":
            n, d = plane_from_chart(v)
            planes[o.name] = (n, s * (d + float(n @ centre)))
        else:
            p, u = line_from_chart(v)
            q = s * (p - centre)
            lines[o.name] = (q - (q @ u) * u, u)
    return points, planes, lines


def _look_at(C: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    z = target - C
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    return np.array([x, np.cross(z, x), z])


def simulate(config: Configuration, *, cameras: int = 8, noise: float = 1.0, seed: int = 0,
             outliers: float = 0.0, rotation_deg: float = 0.5, translation: float = 0.01,
             visibility: float = 0.9, images: bool = True, points3d_noise: float | None = None,
             size: float = 10.0, scene_plan: Plan | None = None) -> tuple[Observations, Truth]:
    """Simulated observations of a realization of ``config`` and the truth.

    Parameters
    ----------
    config
        The scene.
    cameras, noise, outliers
        Number of cameras; pixel noise (standard deviation, px); fraction of wrong matches.
    rotation_deg, translation
        Perturbation of the initial poses: a rotation of this angle about a random axis, a
        centre moved by this fraction of its distance to the scene.
    visibility
        Probability that a point is measured in an image (each point keeps two views).
    images, points3d_noise
        Whether to write images; 3D points with noise ``points3d_noise`` times the scene's
        RMS radius (``None``: none).
    size
        RMS radius of the scene.

    Returns
    -------
    (Observations, Truth)

    Examples
    --------
    >>> from bracketalg.geometry.config import Configuration
    >>> cfg = Configuration.build(3, [(f"p{i}", "point") for i in range(4)] + [("H", "plane")],
    ...                           [("on", f"p{i}", "H") for i in range(4)])
    >>> obs, truth = simulate(cfg, cameras=3, noise=0.0)
    >>> len(obs.cameras), sorted(truth.points)
    (3, ['p0', 'p1', 'p2', 'p3'])
    """
    rng = np.random.default_rng(seed + 7919)
    points, planes, lines = realize_scene(config, seed=seed, size=size, scene_plan=scene_plan)
    names = list(points)
    X = np.array([points[n] for n in names])
    radius = float(np.linalg.norm(X, axis=1).max())
    up = rng.normal(size=3)
    up /= np.linalg.norm(up)
    a = np.cross(up, rng.normal(size=3))
    a /= np.linalg.norm(a)
    b = np.cross(up, a)
    K = np.array([[FOCAL, 0, WIDTH / 2], [0, FOCAL, HEIGHT / 2], [0, 0, 1]])
    true_cams, init_cams, ims = [], [], []
    for k in range(cameras):
        phi = 2 * np.pi * (k + rng.uniform(-0.15, 0.15)) / cameras
        elev = np.radians(rng.uniform(20, 40))
        C = 2.5 * radius * (np.cos(elev) * (np.cos(phi) * a + np.sin(phi) * b) + np.sin(elev) * up)
        R = _look_at(C, np.zeros(3), up)
        true_cams.append(Camera(f"c{k}", K, R, -R @ C))
        axis = rng.normal(size=3)
        R0 = rotation_exp(np.radians(rotation_deg) * axis / np.linalg.norm(axis)) @ R
        dc = rng.normal(size=3)
        C0 = C + translation * np.linalg.norm(C) * dc / np.linalg.norm(dc)
        init_cams.append(Camera(f"c{k}", K, R0, -R0 @ C0))
    seen = np.zeros((cameras, len(names)), dtype=bool)
    pix = np.zeros((cameras, len(names), 2))
    for k, cam in enumerate(true_cams):
        pix[k] = project(K, cam.R, cam.centre, X)
        depth = (X - cam.centre) @ cam.R[2]
        inside = (pix[k, :, 0] >= 0) & (pix[k, :, 0] < WIDTH) & (pix[k, :, 1] >= 0) \
            & (pix[k, :, 1] < HEIGHT) & (depth > 0)
        seen[k] = inside & (rng.uniform(size=len(names)) < visibility)
    for j in range(len(names)):  # every point in two images at least (when inside)
        while seen[:, j].sum() < 2:
            seen[rng.integers(cameras), j] = True
    truth = Truth(points, planes, lines, true_cams)
    if images:
        for k in range(cameras):
            obs_k = {}
            for j in np.flatnonzero(seen[k]):
                uv = pix[k, j] + rng.normal(scale=noise, size=2) if noise else pix[k, j].copy()
                if outliers and rng.uniform() < outliers:
                    other = rng.choice([i for i in range(len(names)) if i != j])
                    uv = pix[k, other] + (rng.normal(scale=noise, size=2) if noise else 0)
                    truth.outliers.append((f"c{k}", names[j]))
                obs_k[names[j]] = uv
            ims.append(Image(k, obs_k))
    p3 = {}
    sigma3d = 0.01
    if points3d_noise is not None:
        rms = float(np.sqrt((X ** 2).sum(axis=1).mean()))
        sigma3d = points3d_noise * rms if points3d_noise > 0 else 1e-6 * rms
        p3 = {n: points[n] + rng.normal(scale=points3d_noise * rms, size=3) for n in names}
    obs = Observations(tuple(init_cams) if images else (), tuple(ims), p3,
                       sigma=noise if noise > 0 else 1.0, sigma3d=sigma3d, source="<simulated>")
    return obs, truth
