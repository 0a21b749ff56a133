"""Readers of range scans: ``.npz`` range images or organised grids, ``.npy``/``.xyz``/``.ply``
clouds.  Every problem is an :class:`~bracketalg.errors.InputError` naming the file (and, in
text files, the line and column).

A range image ``.npz`` holds ``range`` (H × W metres, NaN where there is no return),
``elevation`` (H) and ``azimuth`` (W) in radians; the sensor is at the origin and a reading
is ``r (cos el cos az, cos el sin az, sin el)``.  An organised grid ``.npz`` holds ``points``
(H × W × 3).  A simulated scan may also hold ``truth_plane`` (H × W, ints).
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from bracketalg.errors import InputError, SchemaError, SourceLocation
from bracketalg.fileio import atomic_write_bytes
from bracketalg.scan.model import RangeScan

__all__ = ["read_scan", "spherical_points", "write_range_image"]


def spherical_points(rng: np.ndarray, elevation: np.ndarray, azimuth: np.ndarray) -> np.ndarray:
    """H × W × 3 points of a range image (sensor at the origin).

    Examples
    --------
    >>> p = spherical_points(np.array([[2.0]]), np.array([0.0]), np.array([np.pi / 2]))
    >>> np.round(p[0, 0], 12).tolist()
    [0.0, 2.0, 0.0]
    """
    el = np.asarray(elevation, dtype=np.float64)[:, None]
    az = np.asarray(azimuth, dtype=np.float64)[None, :]
    dirs = np.stack(
        np.broadcast_arrays(np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)), axis=2
    )
    return np.asarray(rng, dtype=np.float64)[:, :, None] * dirs


def write_range_image(path: str | os.PathLike, rng, elevation, azimuth, **extra) -> Path:
    """Write a range image ``.npz`` atomically (``extra`` arrays are stored beside)."""
    buf = io.BytesIO()
    np.savez_compressed(buf, range=rng, elevation=elevation, azimuth=azimuth, **extra)
    return atomic_write_bytes(path, buf.getvalue())


def read_scan(path: str | os.PathLike) -> RangeScan:
    """Read a scan by its extension (``.npz``, ``.npy``, ``.xyz``/``.txt``, ``.ply``).

    Parameters
    ----------
    path : str or PathLike
        The scan file.

    Returns
    -------
    RangeScan

    Raises
    ------
    InputError
        Missing file, unknown extension, wrong array shapes, unreadable numbers (located).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    ext = p.suffix.lower()
    readers = {".npz": _read_npz, ".npy": _read_npy, ".xyz": _read_xyz, ".txt": _read_xyz}
    if ext == ".ply":
        return _read_ply(p)
    if ext not in readers:
        raise InputError(f"{p}: unknown scan format {ext!r} (expected .npz, .npy, .xyz, .ply)")
    return readers[ext](p)


def _read_npz(p: Path) -> RangeScan:
    try:
        data = np.load(p, allow_pickle=False)
        arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise SchemaError(f"{p}: not a readable .npz archive ({exc})") from exc
    truth = arrays.get("truth_plane")
    if "range" in arrays:
        for key in ("elevation", "azimuth"):
            if key not in arrays:
                raise SchemaError(f"{p}: a range image needs {key!r} beside 'range'")
        rng, el, az = arrays["range"], arrays["elevation"], arrays["azimuth"]
        if rng.ndim != 2 or el.shape != (rng.shape[0],) or az.shape != (rng.shape[1],):
            raise SchemaError(
                f"{p}: 'range' must be H x W with 'elevation' (H) and 'azimuth' (W); got "
                f"{rng.shape}, {el.shape}, {az.shape}"
            )
        if not np.issubdtype(rng.dtype, np.number):
            raise SchemaError(f"{p}: 'range' must be numeric, got {rng.dtype}")
        rng = rng.astype(np.float64)
        if np.any(rng[np.isfinite(rng)] <= 0):
            raise SchemaError(f"{p}: 'range' has non-positive readings (use NaN for no return)")
        pts = spherical_points(rng, el, az)
        scan = RangeScan(pts, True, el.astype(float), az.astype(float), str(p))
    elif "points" in arrays:
        pts = arrays["points"]
        if pts.ndim != 3 or pts.shape[2] != 3 or not np.issubdtype(pts.dtype, np.number):
            raise SchemaError(f"{p}: 'points' must be a numeric H x W x 3 grid, got {pts.shape}")
        scan = RangeScan(pts.astype(np.float64), True, source=str(p))
    else:
        raise SchemaError(f"{p}: expected 'range' (+ 'elevation', 'azimuth') or 'points' arrays")
    if truth is not None and truth.shape == scan.shape:
        scan.truth_plane = truth.astype(np.int64)
    return scan


def _cloud(p: Path, pts: np.ndarray) -> RangeScan:
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise SchemaError(f"{p}: a point cloud must be N x 3, got {pts.shape}")
    if len(pts) < 3:
        raise InputError(f"{p}: a point cloud needs at least 3 points, got {len(pts)}")
    return RangeScan(pts.astype(np.float64)[:, None, :], False, source=str(p))


def _read_npy(p: Path) -> RangeScan:
    try:
        pts = np.load(p, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise SchemaError(f"{p}: not a readable .npy array ({exc})") from exc
    if not np.issubdtype(pts.dtype, np.number):
        raise SchemaError(f"{p}: expected numbers, got {pts.dtype}")
    return _cloud(p, pts)


def _read_xyz(p: Path) -> RangeScan:
    rows = []
    with open(p, encoding="utf-8", errors="replace") as handle:
        for lineno, line in enumerate(handle, 1):
            text = line.split("#", 1)[0]
            fields = text.replace(",", " ").split()
            if not fields:
                continue
            if len(fields) < 3:
                col = len(line) - len(line.lstrip()) + 1
                raise InputError(
                    f"expected x y z, got {len(fields)} number(s)",
                    SourceLocation(str(p), lineno, col),
                )
            values = []
            pos = 0
            for f in fields[:3]:
                pos = line.index(f, pos)
                try:
                    values.append(float(f))
                except ValueError:
                    raise InputError(
                        f"not a number: {f!r}", SourceLocation(str(p), lineno, pos + 1)
                    ) from None
                pos += len(f)
            rows.append(values)
    return _cloud(p, np.array(rows, dtype=np.float64).reshape(-1, 3))


def _read_ply(p: Path) -> RangeScan:
    try:
        from plyfile import PlyData, PlyParseError
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise InputError(f"{p}: reading .ply needs plyfile: pip install "
                         "'bracketalg[scan]'") from exc
    try:
        ply = PlyData.read(str(p))
    except PlyParseError as exc:
        line = getattr(exc, "line", None)
        where = SourceLocation(str(p), int(line), 1) if line else None
        raise InputError(f"{'' if where else f'{p}: '}bad PLY file: {exc.message}", where) from None
    except (OSError, ValueError, EOFError) as exc:
        raise SchemaError(f"{p}: not a readable PLY file ({exc})") from exc
    if "vertex" not in ply:
        raise SchemaError(f"{p}: the PLY file has no 'vertex' element")
    v = ply["vertex"]
    names = {prop.name for prop in v.properties}
    if not {"x", "y", "z"} <= names:
        raise SchemaError(f"{p}: the PLY vertices need x, y, z properties, got {sorted(names)}")
    pts = np.stack([np.asarray(v[k], dtype=np.float64) for k in ("x", "y", "z")], axis=1)
    return _cloud(p, pts)
