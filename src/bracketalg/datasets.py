"""Shapes to fit: contours from data bundled with installable packages, and contour files.

* :func:`horse_contour` -- the horse silhouette of scikit-image (``skimage.data.horse()``);
* :func:`glyph_contours` -- outer outlines of glyphs of matplotlib's bundled fonts;
* :func:`animal_mnist` -- contours of the Animal-MNIST silhouettes (``pip install --no-deps
  animal-mnist``; its data file is read directly, its TensorFlow loader is not imported);
* :func:`cgal_mesh` -- vertices of the OFF meshes of Debian's ``libcgal-demo`` package;
* :func:`read_points` / :func:`write_points` -- the CSV contour files of ``examples/shapes``.

Contours are ``(N, 2)`` float arrays, ordered along the boundary, in image coordinates with
the y axis pointing up (so shapes are not mirrored).  A missing optional dependency raises
:class:`MissingDependencyError`, whose message says what to install.
"""

from __future__ import annotations

import gzip
import importlib.util
import io
import math
import pickle
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from bracketalg.errors import BracketalgError, InputError, SourceLocation
from bracketalg.fileio import atomic_write_text, read_text

__all__ = [
    "EXAMPLES_SHAPES",
    "ANIMAL_MNIST_CLASSES",
    "CGAL_DATA",
    "MissingDependencyError",
    "resample_contour",
    "mask_contour",
    "horse_contour",
    "glyph_contours",
    "animal_mnist",
    "read_off",
    "parse_off",
    "cgal_mesh",
    "read_points",
    "write_points",
    "shipped_shape",
    "read_contour",
]


EXAMPLES_SHAPES = Path(__file__).resolve().parents[2] / "examples" / "shapes"
ANIMAL_MNIST_CLASSES = (
    "bear", "bird", "cat", "cow", "dog", "elephant", "giraffe", "horse", "sheep", "zebra",
)
# Debian's libcgal-demo ships its sample data as one tarball; meshes are data/meshes/*.off
CGAL_DATA = Path("/usr/share/doc/libcgal-dev/data.tar.gz")


class MissingDependencyError(BracketalgError, ImportError):
    """An optional package or data file is not installed; the message says how to get it."""


def _require(module: str, install: str):
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependencyError(
            f"this loader needs {module!r}: install it with `{install}` "
            "(or `pip install bracketalg[datasets]`)"
        ) from None


# --- contour utilities ------------------------------------------------------------------------


def resample_contour(points, n: int, closed: bool = True) -> np.ndarray:
    """``n`` points at equal arc-length spacing along a polyline (closed by default)."""
    pts = np.asarray(points, dtype=float)
    if closed:
        pts = np.vstack([pts, pts[:1]])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] == 0:
        raise InputError("cannot resample a contour of zero length")
    targets = np.linspace(0.0, s[-1], n, endpoint=not closed)
    return np.stack([np.interp(targets, s, pts[:, i]) for i in range(pts.shape[1])], axis=1)


def mask_contour(mask: np.ndarray, n_points: int | None = None) -> np.ndarray:
    """The longest boundary of a binary image (marching squares), y axis up."""
    measure = _require("skimage.measure", "pip install scikit-image")
    img = np.asarray(mask, dtype=float)
    if img.max() == img.min():
        raise InputError("the mask is empty: no boundary to trace")
    padded = np.pad(img, 1)  # boundaries touching the border still close
    contours = measure.find_contours(padded, 0.5 * (img.max() + img.min()))
    rc = max(contours, key=len)[:-1] - 1.0  # drop the repeated end point, undo the pad
    xy = np.stack([rc[:, 1], (img.shape[0] - 1) - rc[:, 0]], axis=1)
    return resample_contour(xy, n_points) if n_points else xy


# --- bundled shapes ---------------------------------------------------------------------------


def horse_contour(n_points: int | None = None) -> np.ndarray:
    """Outline of scikit-image's horse silhouette (the image is inverted: horse = 1)."""
    data = _require("skimage.data", "pip install scikit-image")
    return mask_contour(~np.asarray(data.horse(), dtype=bool), n_points)


def glyph_contours(
    chars: Iterable[str] = "ABEGKMRSWZ",
    fonts: Sequence[str] = ("DejaVu Sans",),
    n_points: int | None = 400,
    size: float = 100.0,
) -> dict[tuple[str, str], np.ndarray]:
    """Outer outlines of glyphs from matplotlib's fonts, keyed by ``(font, char)``.

    The outline is the polygon of largest area among the glyph's flattened paths (holes such
    as the counter of ``A`` are dropped).
    """
    _require("matplotlib", "pip install matplotlib")
    from matplotlib.font_manager import FontProperties, findfont
    from matplotlib.textpath import TextPath

    out = {}
    for font in fonts:
        prop = FontProperties(family=font)
        found = Path(findfont(prop, fallback_to_default=False))
        if not found.exists():
            raise InputError(f"font {font!r} is not available to matplotlib")
        for ch in chars:
            if len(ch) != 1 or ch.isspace():
                raise InputError(f"glyph_contours takes single visible characters, got {ch!r}")
            polys = TextPath((0, 0), ch, size=size, prop=prop).to_polygons()
            if not polys:
                raise InputError(f"font {font!r} has no outline for {ch!r}")

            def area(p):
                x, y = p[:, 0], p[:, 1]
                return abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) / 2

            outer = max(polys, key=area)
            outer = outer[:-1] if np.allclose(outer[0], outer[-1]) else outer
            out[(font, ch)] = resample_contour(outer, n_points) if n_points else outer
    return out


def _animal_mnist_dir() -> Path:
    spec = importlib.util.find_spec("animal_mnist")
    if spec is None or not spec.submodule_search_locations:
        raise MissingDependencyError(
            "Animal-MNIST is not installed: `pip install --no-deps animal-mnist` "
            "(its data ships in the package; --no-deps skips its TensorFlow loader)"
        )
    return Path(list(spec.submodule_search_locations)[0]) / "data" / "Animal_MNIST"


class _NumpyOnlyUnpickler(pickle.Unpickler):
    """Unpickles plain numpy arrays and nothing else (no arbitrary callables)."""

    _ALLOWED = {
        ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
        ("numpy", "ndarray"), ("numpy", "dtype"), ("numpy.core.multiarray", "scalar"),
        ("numpy._core.multiarray", "scalar"),
    }

    def find_class(self, module: str, name: str):
        if (module, name) not in self._ALLOWED:
            raise InputError(f"refusing to unpickle {module}.{name}: not a plain numpy array")
        return super().find_class(module, name)


def _load_array(path: Path) -> np.ndarray:
    with gzip.open(path, "rb") as handle:
        return np.asarray(_NumpyOnlyUnpickler(io.BytesIO(handle.read())).load())


def animal_mnist(
    classes: Iterable[str] | None = None, per_class: int = 10, n_points: int | None = 100
) -> list[tuple[str, np.ndarray]]:
    """``(class, contour)`` pairs from the first ``per_class`` images of each class.

    Images are 28x28, so contours are coarse (tens of boundary pixels); images whose
    silhouette is empty are skipped.
    """
    root = _animal_mnist_dir()
    images = _load_array(root / "animal_data_version_3.gz")
    labels = _load_array(root / "animal_label_version_3.gz")
    wanted = ANIMAL_MNIST_CLASSES if classes is None else tuple(classes)
    bad = [c for c in wanted if c not in ANIMAL_MNIST_CLASSES]
    if bad:
        raise InputError(f"unknown Animal-MNIST classes {bad}; known: {ANIMAL_MNIST_CLASSES}")
    out = []
    for name in wanted:
        idx = np.flatnonzero(labels == ANIMAL_MNIST_CLASSES.index(name))[:per_class]
        for i in idx:
            img = images[i] > 127
            if img.any() and not img.all():
                out.append((name, mask_contour(img, n_points)))
    return out


# --- meshes and files -------------------------------------------------------------------------


def read_off(path: str | Path) -> tuple[np.ndarray, list[list[int]]]:
    """Vertices and faces of an OFF mesh file."""
    path = Path(path)
    return parse_off(read_text(path), str(path))


def parse_off(text: str, source: str = "<string>") -> tuple[np.ndarray, list[list[int]]]:
    """Parse OFF text: ``OFF``, the vertex/face/edge counts, vertices, faces (``#`` comments)."""
    tokens: list[tuple[str, int, int]] = []
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0]
        col = 0
        for word in body.split():
            col = body.index(word, col)
            tokens.append((word, lineno, col + 1))
            col += len(word)
    pos = 1

    def take(kind: type, what: str):
        nonlocal pos
        if pos >= len(tokens):
            last = tokens[-1]
            raise InputError(f"expected {what}, found end of file",
                             SourceLocation(source, last[1], last[2] + len(last[0])))
        word, line, col = tokens[pos]
        pos += 1
        try:
            return kind(word)
        except ValueError:
            raise InputError(f"expected {what}, found {word!r}",
                             SourceLocation(source, line, col)) from None

    if not tokens or tokens[0][0] != "OFF":
        where = (tokens[0][1], tokens[0][2]) if tokens else (1, 1)
        raise InputError("expected the OFF header", SourceLocation(source, *where))
    nv, nf = take(int, "the vertex count"), take(int, "the face count")
    take(int, "the edge count")
    verts = np.array([[take(float, "a coordinate") for _ in range(3)] for _ in range(nv)])
    faces = []
    for _ in range(nf):
        m = take(int, "a face size")
        faces.append([take(int, "a vertex index") for _ in range(m)])
        while pos < len(tokens) and tokens[pos][1] == tokens[pos - 1][1]:
            pos += 1  # optional per-face colour on the same line
    return verts.reshape(nv, 3), faces


def cgal_mesh(name: str = "elephant", archive: str | Path | None = None) -> np.ndarray:
    """Vertices (an unordered 3D point set) of ``data/meshes/<name>.off`` of CGAL's data.

    ``archive`` defaults to the tarball installed by ``apt-get install libcgal-demo``.
    """
    import tarfile

    path = Path(archive) if archive is not None else CGAL_DATA
    if not path.exists():
        raise MissingDependencyError(
            f"CGAL's sample meshes are not installed ({path} is missing): "
            "`apt-get install libcgal-demo`"
        )
    member = f"data/meshes/{name}.off"
    with tarfile.open(path, "r:*") as tar:
        try:
            handle = tar.extractfile(member)
        except KeyError:
            handle = None
        if handle is None:
            known = sorted(
                Path(m).stem for m in tar.getnames()
                if m.startswith("data/meshes/") and m.endswith(".off")
            )
            raise InputError(f"no mesh {name!r} in {path}; available: {', '.join(known)}")
        text = handle.read().decode("utf-8", errors="replace")
    return parse_off(text, f"{path}:{member}")[0]


def read_points(path: str | Path) -> np.ndarray:
    """Points of a CSV file: one point per line, 2 or 3 comma-separated numbers.

    Blank lines, ``#`` comments and one header line of names (``x,y``) are allowed.  Any
    other content (a value that is not a finite number, a file that is not UTF-8 text) raises
    :class:`InputError` at its 1-based line and column (the header counts as a line).
    """
    path = Path(path)
    text = read_text(path)
    rows: list[list[float]] = []
    width = None
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = []  # (text, 1-based column)
        start = 0
        for piece in body.split(","):
            fields.append((piece.strip(), start + len(piece) - len(piece.lstrip()) + 1))
            start += len(piece) + 1
        if not rows and all(f.isidentifier() for f, _ in fields):
            continue  # header
        values = []
        for f, col in fields:
            try:
                value = float(f)
            except ValueError:
                value = None
            if value is None or not math.isfinite(value):
                what = "a number" if value is None else "a finite number"
                raise InputError(
                    f"expected {what}, found {f!r}" if f else "expected a number",
                    SourceLocation(str(path), lineno, col + len(line) - len(line.lstrip())),
                )
            values.append(value)
        if width is None:
            width = len(values)
            if width not in (2, 3):
                raise InputError(f"expected 2 or 3 coordinates per line, found {width}",
                                 SourceLocation(str(path), lineno, 1))
        elif len(values) != width:
            raise InputError(f"expected {width} coordinates as on the first line, found "
                             f"{len(values)}", SourceLocation(str(path), lineno, 1))
        rows.append(values)
    if not rows:
        raise InputError(f"{path}: no points")
    return np.asarray(rows)


def read_contour(path: str | Path, role: str = "") -> np.ndarray:
    """The points of a CSV file that must be a 2D contour (x,y per line); ``role`` (e.g.
    ``"model"``) is named in the error.

    Raises
    ------
    InputError
        As :func:`read_points`, or when the file has 3 coordinates per line.

    Examples
    --------
    >>> read_contour(EXAMPLES_SHAPES / "glyph_A.csv").shape
    (300, 2)
    """
    pts = read_points(path)
    if pts.shape[1] != 2:
        who = f"{role} {path}" if role else str(path)
        raise InputError(f"{who}: 2D contours only (x,y per line); this file has "
                         f"{pts.shape[1]} coordinates per line")
    return pts


def write_points(path: str | Path, points, header: str = "") -> Path:
    """Write points as CSV (atomically), with an optional ``#`` comment header."""
    pts = np.asarray(points, dtype=float)
    names = "x,y" if pts.shape[1] == 2 else "x,y,z"
    lines = [f"# {h}" for h in header.splitlines()] + [names]
    lines += [",".join(f"{v:.6g}" for v in row) for row in pts]
    return atomic_write_text(path, "\n".join(lines) + "\n")


def shipped_shape(name: str) -> np.ndarray:
    """A contour shipped in ``examples/shapes`` (e.g. ``"horse"``, ``"glyph_A"``)."""
    path = EXAMPLES_SHAPES / f"{name}.csv"
    if not path.exists():
        known = sorted(p.stem for p in EXAMPLES_SHAPES.glob("*.csv"))
        raise InputError(f"no shipped shape {name!r}; available: {known}")
    return read_points(path)
