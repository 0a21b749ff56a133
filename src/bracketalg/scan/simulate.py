"""Simulated laser range scans of polyhedral scenes (ray casting on the report's grid).

A scene file (``bracketalg.polyhedra/1``, JSON) gives objects made of convex parts; the
sensor is at the origin, azimuth 0 along +x, elevation 0 horizontal::

    {"schema": "bracketalg.polyhedra/1",
     "grid": {"elevation": [-20, 10, 300], "azimuth": [-20, 20, 400]},   # degrees, count
     "noise": {"sigma": 0.002, "relative": 0.0, "dropout": 0.0, "max_range": 50, "seed": 0},
     "objects": [{"name": "box", "parts": [
         {"box": {"center": [5, 0, -0.75], "size": [0.6, 0.4, 0.5], "yaw": 20}},
         {"prism": {"base": [[x, y], ...], "z": [z0, z1]}},
         {"wedge": {"center": [...], "size": [...], "yaw": 0}},   # top slopes along local x
         {"vertices": [[x, y, z], ...]}]}]}                        # convex hull

A non-convex object (an L-block) is a union of convex parts; its coplanar part faces are one
true plane.  Each ray meets the nearest part (occlusion); range noise is Gaussian with
standard deviation ``sigma + relative * range``; ``dropout`` is the probability of a lost
return.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from bracketalg.errors import InputError, SchemaError, SourceLocation
from bracketalg.fileio import atomic_write_json
from bracketalg.scan.io import spherical_points, write_range_image
from bracketalg.scan.model import RangeScan

__all__ = [
    "SCHEMA",
    "Part",
    "PolyScene",
    "parse_polyhedra",
    "read_polyhedra",
    "simulate",
    "cast",
    "truth_json",
    "write_simulation",
]

SCHEMA = "bracketalg.polyhedra/1"
_PLANE_TOL = 1e-7


@dataclass
class Part:
    """A convex part: its halfspaces ``A x + b <= 0`` (unit rows) and the true plane of each."""

    obj: int
    normals: np.ndarray  # F × 3, outward
    offsets: np.ndarray  # F
    plane_ids: np.ndarray  # F, index into PolyScene.planes
    vertices: np.ndarray


@dataclass
class PolyScene:
    """A parsed polyhedra scene: parts, true planes (outward normal, offset, object), grid."""

    objects: list[str]
    parts: list[Part]
    planes: list[tuple[np.ndarray, float, int]]
    elevation: np.ndarray
    azimuth: np.ndarray
    sigma: float
    relative: float
    dropout: float
    max_range: float
    seed: int

    def inside(self, x: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Mask of the points (N × 3) inside some part (by ``margin`` at least)."""
        x = np.atleast_2d(x)
        out = np.zeros(len(x), dtype=bool)
        for part in self.parts:
            out |= np.all(x @ part.normals.T + part.offsets <= -margin, axis=1)
        return out


def _num(value, what: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise SchemaError(f"{where}: {what} must be a finite number, got {value!r}")
    return float(value)


def _vec(value, n: int, what: str, where: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != n:
        raise SchemaError(f"{where}: {what} must be a list of {n} numbers, got {value!r}")
    return np.array([_num(v, what, where) for v in value])


def _yaw(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _part_vertices(spec, where: str) -> np.ndarray:
    if not isinstance(spec, dict) or len(spec) != 1:
        raise SchemaError(f"{where}: a part is one of {{'box': ...}}, 'wedge', 'prism', 'vertices'")
    (kind, body), = spec.items()
    if kind in ("box", "wedge"):
        if not isinstance(body, dict):
            raise SchemaError(f"{where}: {kind} needs center, size (and yaw)")
        c = _vec(body.get("center"), 3, "center", where)
        size = _vec(body.get("size"), 3, "size", where)
        if np.any(size <= 0):
            raise SchemaError(f"{where}: {kind} size must be positive, got {size.tolist()}")
        h = size / 2
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        local = corners * h
        if kind == "wedge":  # the top falls from full height at -x to the bottom at +x
            local = local[~((local[:, 0] > 0) & (local[:, 2] > 0))]
        return local @ _yaw(_num(body.get("yaw", 0), "yaw", where)).T + c
    if kind == "prism":
        if not isinstance(body, dict) or not isinstance(body.get("base"), list):
            raise SchemaError(f"{where}: prism needs 'base' (list of [x, y]) and 'z' [z0, z1]")
        base = np.array([_vec(b, 2, "base point", where) for b in body["base"]])
        z = _vec(body.get("z"), 2, "z", where)
        if z[1] <= z[0]:
            raise SchemaError(f"{where}: prism z must be [bottom, top] with bottom < top")
        return np.vstack([np.c_[base, np.full(len(base), z[0])],
                          np.c_[base, np.full(len(base), z[1])]])
    if kind == "vertices":
        if not isinstance(body, list):
            raise SchemaError(f"{where}: 'vertices' must be a list of [x, y, z]")
        return np.array([_vec(v, 3, "vertex", where) for v in body])
    raise SchemaError(f"{where}: unknown part {kind!r} (expected box, wedge, prism, vertices)")


def _halfspaces(vertices: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError) as exc:
        raise SchemaError(f"{where}: the part is not a solid (flat or too few vertices)") from exc
    eq = hull.equations
    keep: list[np.ndarray] = []
    for row in eq:
        if not any(np.allclose(row, k, atol=1e-9) for k in keep):
            keep.append(row)
    eq = np.array(keep)
    return eq[:, :3], eq[:, 3]


def parse_polyhedra(data, source: str = "<scene>") -> PolyScene:
    """Build a :class:`PolyScene` from the decoded JSON of a ``bracketalg.polyhedra/1`` file.

    Raises
    ------
    SchemaError
        Wrong schema, missing or malformed fields (the message names the object and part).

    Examples
    --------
    >>> s = parse_polyhedra({"schema": "bracketalg.polyhedra/1", "objects": [
    ...     {"name": "b", "parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1]}}]}]})
    >>> len(s.planes), s.objects
    (6, ['b'])
    """
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        got = data.get("schema") if isinstance(data, dict) else type(data).__name__
        raise SchemaError(f"{source}: expected schema {SCHEMA!r}, got {got!r}")
    grid = data.get("grid", {})
    el = grid.get("elevation", [-20, 10, 300])
    az = grid.get("azimuth", [-20, 20, 400])
    axes = []
    for name, spec in (("elevation", el), ("azimuth", az)):
        lo, hi, n = _vec(spec, 3, f"grid.{name}", source)
        if n < 2 or n != int(n) or hi <= lo or lo < -90 or hi > 90 + 270 * (name == "azimuth"):
            raise SchemaError(f"{source}: grid.{name} must be [min_deg, max_deg, count >= 2]")
        axes.append(np.radians(np.linspace(lo, hi, int(n))))
    noise = data.get("noise", {})
    sigma = _num(noise.get("sigma", 0.002), "noise.sigma", source)
    relative = _num(noise.get("relative", 0.0), "noise.relative", source)
    dropout = _num(noise.get("dropout", 0.0), "noise.dropout", source)
    max_range = _num(noise.get("max_range", 50.0), "noise.max_range", source)
    seed = noise.get("seed", 0)
    if sigma < 0 or relative < 0 or not 0 <= dropout < 1 or max_range <= 0:
        raise SchemaError(f"{source}: noise needs sigma, relative >= 0, 0 <= dropout < 1")
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise SchemaError(f"{source}: noise.seed must be an integer")
    objs = data.get("objects")
    if not isinstance(objs, list) or not objs:
        raise SchemaError(f"{source}: 'objects' must be a non-empty list")
    names: list[str] = []
    parts: list[Part] = []
    planes: list[tuple[np.ndarray, float, int]] = []
    for oi, obj in enumerate(objs):
        if not isinstance(obj, dict) or not isinstance(obj.get("parts"), list) or not obj["parts"]:
            raise SchemaError(f"{source}: objects[{oi}] needs a non-empty 'parts' list")
        name = obj.get("name", f"object{oi + 1}")
        if not isinstance(name, str) or name in names:
            raise SchemaError(f"{source}: objects[{oi}] has a bad or repeated name {name!r}")
        names.append(name)
        for pi, spec in enumerate(obj["parts"]):
            where = f"{source}: object {name!r} part {pi}"
            verts = _part_vertices(spec, where)
            normals, offsets = _halfspaces(verts, where)
            ids = []
            for n, d in zip(normals, offsets):
                for k, (m, e, o) in enumerate(planes):
                    if o == oi and np.allclose(n, m, atol=_PLANE_TOL) and abs(d - e) < _PLANE_TOL:
                        ids.append(k)
                        break
                else:
                    planes.append((n, float(d), oi))
                    ids.append(len(planes) - 1)
            parts.append(Part(oi, normals, offsets, np.array(ids), verts))
            if np.all(offsets < 0):
                raise SchemaError(f"{where}: the sensor (the origin) is inside this part")
    return PolyScene(names, parts, planes, axes[0], axes[1], sigma, relative, dropout,
                     max_range, seed)


def read_polyhedra(path: str | os.PathLike) -> PolyScene:
    """Read a ``bracketalg.polyhedra/1`` file (see the module docstring)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror})") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(exc.msg, SourceLocation(str(p), exc.lineno, exc.colno)) from None
    return parse_polyhedra(data, str(p))


def cast(scene: PolyScene, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ranges (inf: no hit) and true plane index (-1) of unit rays from the origin."""
    best = np.full(len(directions), np.inf)
    label = np.full(len(directions), -1, dtype=np.int64)
    for part in scene.parts:
        den = directions @ part.normals.T  # R × F
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -part.offsets[None, :] / den
        enter = np.where(den < 0, t, -np.inf)
        leave = np.where(den > 0, t, np.inf)
        parallel_out = (den == 0) & (part.offsets[None, :] > 0)
        t_in = enter.max(axis=1)
        t_out = leave.min(axis=1)
        hit = (t_in <= t_out) & (t_in > 0) & ~parallel_out.any(axis=1) & (t_in < best)
        best[hit] = t_in[hit]
        label[hit] = part.plane_ids[enter[hit].argmax(axis=1)]
    return best, label


def simulate(scene: PolyScene) -> tuple[np.ndarray, np.ndarray, RangeScan]:
    """Ray-cast ``scene`` on its grid with its noise.

    Returns
    -------
    (range, truth_plane, scan)
        The H × W noisy range image (NaN: no return), the true plane index per reading
        (-1: none) and the :class:`RangeScan` of it.

    Examples
    --------
    >>> s = parse_polyhedra({"schema": "bracketalg.polyhedra/1",
    ...     "grid": {"elevation": [-5, 5, 11], "azimuth": [-5, 5, 11]}, "noise": {"sigma": 0},
    ...     "objects": [{"parts": [{"box": {"center": [5, 0, 0], "size": [1, 4, 4]}}]}]})
    >>> r, lab, scan = simulate(s)
    >>> round(float(r[5, 5]), 12), (s.planes[lab[5, 5]][0].round(12) + 0.0).tolist()
    (4.5, [-1.0, 0.0, 0.0])
    """
    el, az = scene.elevation, scene.azimuth
    dirs = spherical_points(np.ones((len(el), len(az))), el, az).reshape(-1, 3)
    t, label = cast(scene, dirs)
    rng = np.random.default_rng(scene.seed)
    noisy = t + rng.standard_normal(t.shape) * (scene.sigma + scene.relative * np.where(
        np.isfinite(t), t, 0.0))
    lost = (rng.random(t.shape) < scene.dropout) | ~np.isfinite(t) | (t > scene.max_range)
    noisy[lost] = np.nan
    label[lost] = -1
    noisy = np.where(noisy > 0, noisy, np.nan).reshape(len(el), len(az))
    label = label.reshape(len(el), len(az))
    scan = RangeScan(spherical_points(noisy, el, az), True, el, az, "<simulated>", label)
    return noisy, label, scan


def truth_json(scene: PolyScene, label: np.ndarray) -> dict:
    """The truth beside a simulated scan: planes (outward normal, offset, object, returns)."""
    counts = np.bincount(label[label >= 0], minlength=len(scene.planes))
    return {
        "schema": "bracketalg.scan-truth/1",
        "objects": scene.objects,
        "planes": [
            {"index": k, "normal": n.tolist(), "offset": d, "object": scene.objects[o],
             "returns": int(counts[k])}
            for k, (n, d, o) in enumerate(scene.planes)
        ],
        "sigma": scene.sigma,
        "seed": scene.seed,
    }


def write_simulation(scene: PolyScene, path: str | os.PathLike) -> tuple[Path, Path]:
    """Simulate and write ``SCAN.npz`` (with ``truth_plane``) and ``SCAN.truth.json``."""
    rng, label, _ = simulate(scene)
    out = write_range_image(path, rng, scene.elevation, scene.azimuth, truth_plane=label)
    truth = Path(path).with_suffix(".truth.json")
    atomic_write_json(truth, truth_json(scene, label))
    return out, truth
