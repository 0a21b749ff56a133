"""Outputs of a scan analysis: ``bracketalg.scene/1`` JSON, a 3D ``.geo`` configuration and
``bracketalg.observations/1`` measured points for ``bracketalg adjust``.

``.geo`` mapping: planes → ``plane``; inner edges → ``line`` with ``on E P`` for its two
planes; vertices → ``point`` with ``on V P`` for its three planes; accepted relations →
``parallel``/``perpendicular`` constraints.  ``coplanar`` (two planes that are one) and
``collinear`` (two edges on one line) have no ``.geo`` constraint between planes or lines, so
they are written as comments.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from bracketalg.fileio import atomic_write_json, atomic_write_text
from bracketalg.scan.model import RelationKind, ScanScene

__all__ = ["SCENE_SCHEMA", "scene_json", "scene_geo", "scene_observations", "write_scene",
           "write_geo", "write_observations"]

SCENE_SCHEMA = "bracketalg.scene/1"


def _f(x, nd: int = 9):
    return np.round(np.asarray(x, dtype=float), nd).tolist()


def scene_json(scene: ScanScene) -> dict:
    """The ``bracketalg.scene/1`` document of ``scene``."""
    return {
        "schema": SCENE_SCHEMA,
        "source": scene.source,
        "points": scene.points,
        "sigma": scene.sigma,
        "method": scene.method.value,
        "alpha": scene.alpha,
        "planes": [{"name": p.name, "normal": _f(p.normal, 12), "offset": round(p.offset, 12),
                    "inliers": p.inliers, "rms": p.rms, "covariance": _f(p.covariance, 18)}
                   for p in scene.planes],
        "edges": [{"name": e.name, "planes": list(e.planes), "point": _f(e.point),
                   "direction": _f(e.direction, 12), "endpoints": [_f(x) for x in e.endpoints],
                   "convex": e.convex, "support": e.support, "rms": e.rms} for e in scene.edges],
        "vertices": [{"name": v.name, "planes": list(v.planes), "point": _f(v.point),
                      "covariance": _f(v.covariance, 18)} for v in scene.vertices],
        "objects": [{"name": o.name, "planes": o.planes, "edges": o.edges,
                     "links": [{"planes": [a, b], "rule": r} for a, b, r in o.links]}
                    for o in scene.objects],
        "relations": [{"kind": r.kind.value, "objects": list(r.objects), "statistic": r.statistic,
                       "dof": r.dof, "threshold": r.threshold} for r in scene.relations],
        "linked_split_faces": [{"plane": name, "regions": len(g)} for name, g in scene.merged],
        "seconds": scene.seconds,
    }


def scene_geo(scene: ScanScene) -> str:
    """A dimension-3 configuration of the planes, edges, vertices and relations."""
    lines = [f"# bracketalg scan of {scene.source}: {len(scene.planes)} planes, "
             f"{len(scene.edges)} edges, {len(scene.vertices)} vertices, "
             f"{len(scene.objects)} objects",
             f"# relations accepted by chi-square tests at alpha = {scene.alpha:g}",
             "dimension 3"]
    if scene.planes:
        lines.append("plane " + " ".join(p.name for p in scene.planes))
    if scene.edges:
        lines.append("line " + " ".join(e.name for e in scene.edges))
    if scene.vertices:
        lines.append("point " + " ".join(v.name for v in scene.vertices))
    for o in scene.objects:
        lines.append(f"# object {o.name}: {' '.join(o.planes)}")
    for e in scene.edges:
        kind = "convex" if e.convex else "concave"
        lines.append(f"on {e.name} {e.planes[0]}  # {kind} edge")
        lines.append(f"on {e.name} {e.planes[1]}")
    for v in scene.vertices:
        lines.extend(f"on {v.name} {p}" for p in v.planes)
    for r in scene.relations:
        a, b = r.objects
        stat = f"chi2 = {r.statistic:.3g} (dof {r.dof}, threshold {r.threshold:.3g})"
        if r.kind in (RelationKind.PARALLEL, RelationKind.PERPENDICULAR):
            lines.append(f"{r.kind.value} {a} {b}  # {stat}")
        else:
            lines.append(f"# {r.kind.value} {a} {b}: no .geo constraint for this; {stat}")
    return "\n".join(lines) + "\n"


def scene_observations(scene: ScanScene) -> dict:
    """``bracketalg.observations/1`` with the vertices as ``points3d`` and the fitted planes as
    ``planes3d`` (names as in the .geo)."""
    sig = [float(np.sqrt(np.trace(v.covariance) / 3)) for v in scene.vertices]
    return {
        "schema": "bracketalg.observations/1",
        "points3d": {v.name: _f(v.point) for v in scene.vertices},
        "sigma3d": float(np.median(sig)) if sig else scene.sigma,
        "sigma3d_per_point": {v.name: s for v, s in zip(scene.vertices, sig)},
        "planes3d": {p.name: _f(p.params, 12) for p in scene.planes},
        "sigma_plane": float(np.median([np.sqrt(np.trace(p.covariance) / 4)
                                        for p in scene.planes])) if scene.planes else 1e-3,
    }


def write_scene(scene: ScanScene, path: str | os.PathLike) -> Path:
    """Write :func:`scene_json` atomically."""
    return atomic_write_json(path, scene_json(scene))


def write_geo(scene: ScanScene, path: str | os.PathLike) -> Path:
    """Write :func:`scene_geo` atomically."""
    return atomic_write_text(path, scene_geo(scene))


def write_observations(scene: ScanScene, path: str | os.PathLike) -> Path:
    """Write :func:`scene_observations` atomically."""
    return atomic_write_json(path, scene_observations(scene))
