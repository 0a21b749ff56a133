"""What an adjustment writes: ``bracketalg.adjusted/1`` JSON, PLY points, OBJ faces, and a
wireframe picture before/after (as the paper's figures 4 and 7).

Constraint residuals are geometric, in the scene's units (distances) or dimensionless
(sines and cosines of angles between unit vectors): a point on a plane ``|n . X + d|``, on a
line ``|(X - p) x u|``, parallel directions ``|u1 x u2|``, perpendicular ones ``|u1 . u2|``.
"""

from __future__ import annotations

import os

import numpy as np

from bracketalg.adjust.frames import fit_plane
from bracketalg.adjust.solve import Adjustment
from bracketalg.errors import InputError
from bracketalg.fileio import atomic_write_json, atomic_write_text
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.pictures import new_figure, save_png

__all__ = [
    "ADJUSTED_SCHEMA",
    "adjusted_to_json",
    "constraint_residual",
    "max_constraint_residual",
    "plot_wireframes",
    "write_adjusted",
    "write_obj",
    "write_ply",
]

ADJUSTED_SCHEMA = "bracketalg.adjusted/1"


def constraint_residual(config: Configuration, c: Constraint, result: Adjustment) -> float:
    """The geometric residual of one constraint at the adjusted objects (0 when it holds).

    Raises
    ------
    InputError
        For a constraint of a kind the adjustment does not model (circles, distances).
    """
    kinds = tuple(config.kind_of(a) for a in c.args)

    def direction(name):
        return result.lines[name][1] if config.kind_of(name) == "line" else result.planes[name][0]

    if c.kind == "on":
        x, y = c.args
        if kinds == ("point", "plane"):
            n, d = result.planes[y]
            return abs(float(n @ result.points[x] + d))
        if kinds == ("point", "line"):
            p, u = result.lines[y]
            return float(np.linalg.norm(np.cross(result.points[x] - p, u)))
        if kinds == ("line", "plane"):
            p, u = result.lines[x]
            n, d = result.planes[y]
            return max(abs(float(n @ u)), abs(float(n @ p + d)))
    if c.kind in ("parallel", "perpendicular") and len(c.args) == 2:
        u, v = direction(c.args[0]), direction(c.args[1])
        mixed = kinds[0] != kinds[1]  # a line and a plane: parallel means u . n = 0
        if (c.kind == "parallel") != mixed:
            return float(np.linalg.norm(np.cross(u, v)))
        return abs(float(u @ v))
    if c.kind == "midpoint":
        m, a, b = (result.points[x] for x in c.args)
        return float(np.linalg.norm(m - (a + b) / 2))
    raise InputError(f"{c}: not a constraint the adjustment models")


def max_constraint_residual(config: Configuration, result: Adjustment) -> float:
    """The largest :func:`constraint_residual` over the (normalized) constraints whose
    objects the adjustment gives (the ``free`` method leaves out planes and lines that
    neither points nor measurements determine)."""
    cfg = config.normalized
    known = result.points.keys() | result.planes.keys() | result.lines.keys()
    return max((constraint_residual(cfg, c, result) for c in cfg.constraints
                if known.issuperset(c.args)), default=0.0)


def adjusted_to_json(config: Configuration, result: Adjustment) -> dict:
    """The ``bracketalg.adjusted/1`` data of an adjustment (named objects only)."""
    cfg = config.normalized
    aux = {o.name for o in cfg.objects if o.auxiliary}
    return {
        "schema": ADJUSTED_SCHEMA,
        "method": result.method.value,
        "loss": result.loss.value,
        "points": {n: v.tolist() for n, v in result.points.items() if n not in aux},
        "planes": {n: [*nv.tolist(), d] for n, (nv, d) in result.planes.items() if n not in aux},
        "lines": {n: {"point": p.tolist(), "direction": u.tolist()}
                  for n, (p, u) in result.lines.items() if n not in aux},
        "cameras": [c.to_json() for c in result.cameras],
        "free_parameters": result.free_parameters,
        "free_objects": result.free_objects,
        "order": list(result.order),
        "gauge": result.gauge,
        "rms_reprojection_px": result.rms_reprojection_px,
        "rms_3d": result.rms_3d,
        "max_constraint_residual": max_constraint_residual(cfg, result),
        "consequences": result.consequences,
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "cost": result.cost,
        "status": result.status.value,
        "seconds": round(result.seconds, 4),
        "residuals": [{"camera": c, "point": p, "du": du, "dv": dv, "weight": w}
                      for c, p, du, dv, w in result.residuals],
        "residuals3d": [{"point": p, "dx": dx, "dy": dy, "dz": dz, "weight": w}
                        for p, dx, dy, dz, w in result.residuals3d],
    }


def write_adjusted(path: str | os.PathLike[str], config: Configuration,
                   result: Adjustment) -> None:
    """Write ``bracketalg.adjusted/1`` JSON atomically."""
    atomic_write_json(path, adjusted_to_json(config, result))


def write_ply(path: str | os.PathLike[str], result: Adjustment) -> None:
    """The adjusted points as an ASCII PLY file (one comment line names them in order)."""
    names = list(result.points)
    head = ["ply", "format ascii 1.0", f"comment points {' '.join(names)}",
            f"element vertex {len(names)}", "property double x", "property double y",
            "property double z", "end_header"]
    body = [" ".join(f"{x:.12g}" for x in result.points[n]) for n in names]
    atomic_write_text(path, "\n".join(head + body) + "\n")


def _faces(config: Configuration, points: dict[str, np.ndarray],
           planes: dict[str, tuple]) -> dict[str, list[str]]:
    """Plane -> its points (>= 3) in angular order around their centroid, in the plane."""
    cfg = config.normalized
    on: dict[str, list[str]] = {}
    for c in cfg.constraints:
        if (c.kind == "on" and cfg.kind_of(c.args[1]) == "plane" and c.args[0] in points
                and c.args[1] in planes):
            on.setdefault(c.args[1], [])
            if c.args[0] not in on[c.args[1]]:
                on[c.args[1]].append(c.args[0])
    faces = {}
    for h, names in on.items():
        if len(names) < 3:
            continue
        n = planes[h][0]
        X = np.array([points[p] for p in names])
        centre = X.mean(axis=0)
        e1 = np.linalg.svd((X - centre))[2][0]
        e2 = np.cross(n, e1)
        ang = np.arctan2((X - centre) @ e2, (X - centre) @ e1)
        faces[h] = [names[i] for i in np.argsort(ang)]
    return faces


def write_obj(path: str | os.PathLike[str], config: Configuration, result: Adjustment) -> None:
    """The planar faces (planes with >= 3 points, vertices in angular order) as OBJ."""
    names = list(result.points)
    index = {n: i + 1 for i, n in enumerate(names)}
    lines = [f"# bracketalg adjust: {result.method.value}"]
    lines += [f"v {' '.join(f'{x:.12g}' for x in result.points[n])}" for n in names]
    for h, face in _faces(config, result.points, result.planes).items():
        lines.append(f"g {h}")
        lines.append("f " + " ".join(str(index[p]) for p in face))
    atomic_write_text(path, "\n".join(lines) + "\n")


def _edges(config: Configuration, points, planes) -> list[tuple[str, str]]:
    cfg = config.normalized
    edges = []
    for face in _faces(config, points, planes).values():
        edges += list(zip(face, face[1:] + face[:1], strict=True))
    for o in cfg.objects:
        if o.kind == "line":
            on = [c.args[0] for c in cfg.constraints
                  if c.kind == "on" and c.args[1] == o.name and c.args[0] in points]
            if len(on) >= 2:
                X = np.array([points[p] for p in on])
                t = (X - X[0]) @ np.linalg.svd(X - X.mean(axis=0))[2][0]
                edges.append((on[int(np.argmin(t))], on[int(np.argmax(t))]))
    return edges


def plot_wireframes(path: str | os.PathLike[str], config: Configuration,
                    result: Adjustment) -> None:
    """Wireframes before (the initial reconstruction, planes fitted to its points) and after
    the adjustment: a top view (along the direction of least spread) and an oblique view."""
    before = result.initial_points
    cfg = config.normalized
    planes0 = {}
    for h in result.planes:
        on = [c.args[0] for c in cfg.constraints
              if c.kind == "on" and c.args[1] == h and c.args[0] in before]
        if len(on) >= 3:
            planes0[h] = fit_plane(np.array([before[p] for p in on]))
    X = np.array(list(result.points.values()))
    axes = np.linalg.svd(X - X.mean(axis=0))[2]
    oblique = np.array([axes[0], (axes[1] + axes[2]) / np.sqrt(2)])
    plt, fig = new_figure(figsize=(10, 9))
    for row, (proj, view) in enumerate([(axes[:2], "top"), (oblique, "oblique")]):
        for col, (pts, pl, title) in enumerate([(before, planes0, "before"),
                                                (result.points, result.planes, "after")]):
            ax = fig.add_subplot(2, 2, 2 * row + col + 1)
            for a, b in _edges(config, pts, pl):
                seg = np.array([pts[a], pts[b]]) @ proj.T
                ax.plot(seg[:, 0], seg[:, 1], "-", color="tab:blue", lw=1)
            P = np.array(list(pts.values())) @ proj.T
            ax.plot(P[:, 0], P[:, 1], "o", ms=3, color="black")
            ax.set_aspect("equal")
            ax.set_title(f"{title} ({view} view, {result.method.value if col else 'initial'})")
            ax.set_xticks([])
            ax.set_yticks([])
    save_png(plt, fig, path)
