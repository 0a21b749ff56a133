"""The observations file ``bracketalg.observations/1``: cameras, image points, 3D points.

.. code-block:: json

    {"schema": "bracketalg.observations/1",
     "cameras": [{"name": "c0", "K": [[f, 0, cx], [0, f, cy], [0, 0, 1]],
                  "R": [[...], [...], [...]], "t": [tx, ty, tz], "fixed": false}],
     "images":  [{"camera": "c0", "points": {"p1": [u, v], "p2": [u, v]}}],
     "points3d": {"p1": [x, y, z]}, "sigma": 1.0, "sigma3d": 0.01,
     "planes3d": {"H": [a, b, c, d]}, "sigma_plane": 0.001}

``x_cam = R X + t``, pixel = ``K x_cam`` dehomogenised.  Either ``images`` (with the cameras'
initial poses) or ``points3d`` or both; points may be missing from any image.  ``planes3d``
(optional) are measured planes ``a x + b y + c z + d = 0`` (stored with a unit normal), of
standard deviation ``sigma_plane`` (normal components, and offset in scene units).  Every error
names the file, line and column of the offending value (:class:`InputError`).
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from json.decoder import scanstring

import numpy as np

from bracketalg.errors import InputError, SchemaError, SourceLocation
from bracketalg.fileio import atomic_write_json

__all__ = [
    "SCHEMA",
    "Camera",
    "Image",
    "Observations",
    "observations_from_json",
    "observations_to_json",
    "read_observations",
    "write_observations",
]

SCHEMA = "bracketalg.observations/1"


@dataclass(frozen=True)
class Camera:
    """A calibrated pinhole camera: ``x_cam = R X + t``; ``fixed`` cameras are not adjusted."""

    name: str
    K: np.ndarray
    R: np.ndarray
    t: np.ndarray
    fixed: bool = False

    @property
    def centre(self) -> np.ndarray:
        """The optical centre ``C = -R^T t``."""
        return -self.R.T @ self.t

    def to_json(self) -> dict:
        return {"name": self.name, "K": self.K.tolist(), "R": self.R.tolist(),
                "t": self.t.tolist(), "fixed": self.fixed}


@dataclass(frozen=True)
class Image:
    """The points measured in one camera's image: name -> pixel ``(u, v)``."""

    camera: int
    points: dict[str, np.ndarray]


@dataclass(frozen=True)
class Observations:
    """Everything measured: cameras with their images, and 3D points."""

    cameras: tuple[Camera, ...] = ()
    images: tuple[Image, ...] = ()
    points3d: dict[str, np.ndarray] = field(default_factory=dict)
    sigma: float = 1.0
    sigma3d: float = 0.01
    source: str = "<observations>"
    planes3d: dict[str, np.ndarray] = field(default_factory=dict)
    sigma_plane: float = 1e-3

    @property
    def observed_points(self) -> list[str]:
        """Names of every point measured in an image or in 3D (first-seen order)."""
        names: dict[str, None] = {}
        for im in self.images:
            names.update(dict.fromkeys(im.points))
        names.update(dict.fromkeys(self.points3d))
        return list(names)

    def views(self, point: str) -> int:
        """How many images see ``point``."""
        return sum(point in im.points for im in self.images)


# ----------------------------------------------------------------------------- reading


class _Located:
    """A JSON parser that records the (line, column) of every value by its path."""

    _NUMBER = re.compile(r"-?(?:0|[1-9]\d*)(?:\.\d+)?(?:[eE][-+]?\d+)?")

    def __init__(self, text: str):
        self.text = text
        self.where: dict[tuple, tuple[int, int]] = {}
        self.starts = [0] + [m.end() for m in re.finditer("\n", text)]

    def position(self, offset: int) -> tuple[int, int]:
        lo, hi = 0, len(self.starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if self.starts[mid] <= offset:
                lo = mid
            else:
                hi = mid - 1
        return lo + 1, offset - self.starts[lo] + 1

    def _skip(self, i: int) -> int:
        while i < len(self.text) and self.text[i] in " \t\r\n":
            i += 1
        return i

    def value(self, i: int, path: tuple):
        i = self._skip(i)
        self.where[path] = self.position(i)
        c = self.text[i]
        if c == "{":
            i = self._skip(i + 1)
            if self.text[i] == "}":
                return i + 1
            while True:
                key, i = scanstring(self.text, self._skip(i) + 1)
                i = self._skip(i) + 1  # ':'
                i = self._skip(self.value(i, path + (key,)))
                if self.text[i] == "}":
                    return i + 1
                i += 1  # ','
        if c == "[":
            i = self._skip(i + 1)
            if self.text[i] == "]":
                return i + 1
            k = 0
            while True:
                i = self._skip(self.value(i, path + (k,)))
                k += 1
                if self.text[i] == "]":
                    return i + 1
                i += 1
        if c == '"':
            return scanstring(self.text, i + 1)[1]
        for word in ("true", "false", "null", "NaN", "Infinity", "-Infinity"):
            if self.text.startswith(word, i):
                return i + len(word)
        return self._NUMBER.match(self.text, i).end()


class _Reader:
    def __init__(self, data, source: str, text: str | None):
        self.data, self.source = data, source
        self.where: dict[tuple, tuple[int, int]] = {}
        if text is not None:
            loc = _Located(text)
            loc.value(0, ())
            self.where = loc.where

    def error(self, path: tuple, message: str) -> InputError:
        while path and path not in self.where:
            path = path[:-1]
        line, col = self.where.get(path, (1, 1))
        shown = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path) or "top"
        return InputError(f"{shown}: {message}", SourceLocation(self.source, line, col))

    def get(self, obj, key, path, kind, default=None, required=True):
        if not isinstance(obj, dict):
            raise self.error(path, "expected an object")
        if key not in obj:
            if required:
                raise self.error(path, f"missing key {key!r}")
            return default
        value = obj[key]
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise self.error(path + (key,), f"expected {_NAMES.get(kind, kind)}")
        return value

    def number(self, value, path) -> float:
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise self.error(path, "expected a finite number")
        return float(value)

    def array(self, value, shape: tuple[int, ...], path) -> np.ndarray:
        if len(shape) == 1:
            if not isinstance(value, list) or len(value) != shape[0]:
                raise self.error(path, f"expected a list of {shape[0]} numbers")
            return np.array([self.number(v, path + (k,)) for k, v in enumerate(value)])
        if not isinstance(value, list) or len(value) != shape[0]:
            raise self.error(path, f"expected a {shape[0]}x{shape[1]} matrix (list of rows)")
        return np.array([self.array(r, shape[1:], path + (k,)) for k, r in enumerate(value)])


_NAMES = {list: "a list", dict: "an object", str: "a string", bool: "true or false"}


def observations_from_json(data, source: str = "<observations>", text: str | None = None,
                           points: Mapping[str, str] | None = None) -> Observations:
    """Validate parsed JSON ``data`` as ``bracketalg.observations/1``.

    ``text`` (the file's text) gives the errors their line and column; ``points`` (name ->
    kind of the scene's objects) checks that every measured name is a point of the scene.
    """
    rd = _Reader(data, source, text)
    if not isinstance(data, dict):
        raise rd.error((), "expected a JSON object")
    schema = data.get("schema")
    if schema != SCHEMA:
        raise SchemaError(f"{source}: schema {schema!r} is not {SCHEMA!r}")
    cams, index = [], {}
    for k, c in enumerate(rd.get(data, "cameras", (), list, [], required=False)):
        path = ("cameras", k)
        name = rd.get(c, "name", path, str)
        if name in index:
            raise rd.error(path + ("name",), f"camera {name!r} defined twice")
        K = rd.array(rd.get(c, "K", path, list), (3, 3), path + ("K",))
        if abs(K[2, 2]) < 1e-300 or not np.allclose(K[2], [0, 0, K[2, 2]]):
            raise rd.error(path + ("K",), "the last row of K must be [0, 0, k33] with k33 != 0")
        K = K / K[2, 2]
        if abs(np.linalg.det(K)) < 1e-12:
            raise rd.error(path + ("K",), "K is singular")
        R = rd.array(rd.get(c, "R", path, list), (3, 3), path + ("R",))
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise rd.error(path + ("R",), "R is not a rotation (R R^T = I, det R = 1)")
        u, _, vt = np.linalg.svd(R)
        t = rd.array(rd.get(c, "t", path, list), (3,), path + ("t",))
        fixed = rd.get(c, "fixed", path, bool, False, required=False)
        index[name] = len(cams)
        cams.append(Camera(name, K, u @ vt, t, fixed))
    images = []
    for k, im in enumerate(rd.get(data, "images", (), list, [], required=False)):
        path = ("images", k)
        cam = rd.get(im, "camera", path, str)
        if cam not in index:
            raise rd.error(path + ("camera",), f"unknown camera {cam!r}")
        pts = rd.get(im, "points", path, dict)
        images.append(Image(index[cam], {
            name: rd.array(v, (2,), path + ("points", name)) for name, v in pts.items()
        }))
    p3 = rd.get(data, "points3d", (), dict, {}, required=False)
    points3d = {name: rd.array(v, (3,), ("points3d", name)) for name, v in p3.items()}
    sigma = rd.number(data.get("sigma", 1.0), ("sigma",))
    sigma3d = rd.number(data.get("sigma3d", 0.01), ("sigma3d",))
    if sigma <= 0:
        raise rd.error(("sigma",), "sigma must be positive")
    if sigma3d <= 0:
        raise rd.error(("sigma3d",), "sigma3d must be positive")
    if not images and not points3d:
        raise rd.error((), "no measurements: give 'images' or 'points3d'")
    planes3d = {}
    for name, v in rd.get(data, "planes3d", (), dict, {}, required=False).items():
        h = rd.array(v, (4,), ("planes3d", name))
        norm = float(np.linalg.norm(h[:3]))
        if norm < 1e-12:
            raise rd.error(("planes3d", name), "the plane's normal (a, b, c) is zero")
        planes3d[name] = h / norm
    sigma_plane = rd.number(data.get("sigma_plane", 1e-3), ("sigma_plane",))
    if sigma_plane <= 0:
        raise rd.error(("sigma_plane",), "sigma_plane must be positive")
    if points is not None:
        for k, im in enumerate(images):
            for name in im.points:
                _check_point(rd, points, name, ("images", k, "points", name))
        for name in points3d:
            _check_point(rd, points, name, ("points3d", name))
        for name in planes3d:
            _check_point(rd, points, name, ("planes3d", name), "plane")
    return Observations(tuple(cams), tuple(images), points3d, sigma, sigma3d, source,
                        planes3d, sigma_plane)


def _check_point(rd: _Reader, points: Mapping[str, str], name: str, path,
                 kind: str = "point") -> None:
    if name not in points:
        raise rd.error(path, f"{name!r} is not an object of the scene")
    if points[name] != kind:
        raise rd.error(path, f"{name!r} is a {points[name]}, not a {kind}")


def read_observations(path: str | os.PathLike[str],
                      points: Mapping[str, str] | None = None) -> Observations:
    """Read and validate a ``bracketalg.observations/1`` file (see the module docstring).

    Parameters
    ----------
    path
        The JSON file.
    points
        Optional map name -> kind of the scene's objects: measured names must be points.

    Returns
    -------
    Observations

    Raises
    ------
    InputError
        With file:line:column, for unreadable JSON or a value of the wrong shape.
    SchemaError
        When the file is not ``bracketalg.observations/1``.
    """
    source = str(path)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise InputError(f"{source}: cannot read: {exc.strerror}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}",
                         SourceLocation(source, exc.lineno, exc.colno)) from exc
    return observations_from_json(data, source, text, points)


def observations_to_json(obs: Observations) -> dict:
    """The JSON data of ``obs`` (the inverse of :func:`observations_from_json`)."""
    out: dict = {"schema": SCHEMA, "cameras": [c.to_json() for c in obs.cameras]}
    out["images"] = [
        {"camera": obs.cameras[im.camera].name,
         "points": {n: [float(x) for x in uv] for n, uv in im.points.items()}}
        for im in obs.images
    ]
    if obs.points3d:
        out["points3d"] = {n: [float(x) for x in v] for n, v in obs.points3d.items()}
    out["sigma"], out["sigma3d"] = obs.sigma, obs.sigma3d
    if obs.planes3d:
        out["planes3d"] = {n: [float(x) for x in h] for n, h in obs.planes3d.items()}
        out["sigma_plane"] = obs.sigma_plane
    return out


def write_observations(path: str | os.PathLike[str], obs: Observations) -> None:
    """Write ``obs`` as ``bracketalg.observations/1`` (atomically)."""
    atomic_write_json(path, observations_to_json(obs))
