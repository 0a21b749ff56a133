"""Implicit polynomial fitting: the 3L method (Civi's thesis, sections 2.4.1, 5.3 and 6.2-6.3).

An implicit polynomial ``f(x) = sum_e a_e x^e`` of degree n (raw coefficients, ``a_ij``
multiplying ``x^i y^j``) is fitted to data by linear least squares on three level sets of the
signed distance: the data at level 0 and two offset sets at levels ``+c`` (outside) and
``-c`` (inside).  The fit is computed in normalized coordinates (centred at the mean, unit RMS
radius -- or whitened) where the monomial matrix is well conditioned, then mapped back exactly
by composing with the normalizing affine map, so ``|f|`` approximates the Euclidean distance
to the data in the caller's units.

* ``method="3l"``: offsets ``p +- c n`` along the outward unit normal ``n``.  Ordered 2D
  contours take normals from neighbouring points, oriented by the signed area; unordered 3D
  points from local tangent planes (smallest eigenvector of the neighbours' scatter matrix),
  oriented away from a reference point (the centroid), as in section 5.3.
* ``method="3l-whitened"``: the same in whitened coordinates (section 6.2), so that affinely
  related data give affinely related polynomials.
* ``method="3l-ratio"``: affine-invariant level sets from line-segment ratios (section 6.3.1):
  ``p +- c (p - p_c)`` for a covariant point ``p_c`` (the data mean, or the centre of a
  preliminary whitened conic fit).
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from math import comb

import numpy as np

from bracketalg.errors import InputError, TooExpensiveError

METHODS = ("3l", "3l-whitened", "3l-ratio")
DEFAULT_C = 0.05  # level-set offset, as a fraction of the RMS radius (or the segment ratio)
MAX_COORDINATE = 1e100  # beyond, squares and products of coordinates overflow float64
DEFAULT_MAX_ENTRIES = 50_000_000  # float64 entries of the least-squares system (400 MB)


# --- monomials ------------------------------------------------------------------------------


_KERNELS_MODULE = "bracketalg.evaluators._poly_kernels"


def numba_kernels(load: bool = True):
    """The module of numba kernels (:mod:`bracketalg.evaluators._poly_kernels`: plane-curve
    evaluation and composition, the contour's crossing sweep, the pose's nearest-point grid
    and refinement; compiled once, cached on disk), or None where numba is not installed
    (the numpy and scipy forms are used).

    ``load=False`` returns it only when it is loaded already: numba's start-up (about a
    second per process) pays off over many small evaluations -- a pose table -- not for one
    fit, so the fit's own loops use the kernels only once the pose (or an evaluation of
    ``value_and_gradient``) has loaded them."""
    if not load:
        return sys.modules.get(_KERNELS_MODULE)
    return _load_kernels()


@lru_cache(maxsize=1)
def _load_kernels():
    try:  # optional and slow to import: loaded on first use (the module imports no project
        # module, so this is no cycle)
        return importlib.import_module(_KERNELS_MODULE)
    except ImportError:
        return None


@lru_cache(maxsize=None)
def _grid_index(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Row and column of each curve monomial (:func:`monomial_exponents` order) in the
    ``(degree + 1)^2`` coefficient grid."""
    exps = np.asarray(monomial_exponents(2, degree), dtype=np.int64).reshape(-1, 2)
    return exps[:, 0].copy(), exps[:, 1].copy()


@lru_cache(maxsize=None)
def monomial_exponents(nvars: int, degree: int) -> tuple[tuple[int, ...], ...]:
    """Exponents of all monomials of total degree <= ``degree``, highest degree first.

    Within a degree the order is lexicographic, decreasing: ``x^2, xy, y^2, x, y, 1``.
    """

    def of_degree(d: int, k: int) -> list[tuple[int, ...]]:
        if k == 1:
            return [(d,)]
        return [(i,) + rest for i in range(d, -1, -1) for rest in of_degree(d - i, k - 1)]

    return tuple(e for d in range(degree, -1, -1) for e in of_degree(d, nvars))


def _coordinate_powers(points: np.ndarray, degree: int) -> np.ndarray:
    """``out[v, i, k] = points[i, v] ** k``: the powers of every coordinate in one pass."""
    out = np.empty((points.shape[1], len(points), degree + 1))
    out[:, :, 0] = 1.0
    if degree:
        out[:, :, 1:] = points.T[:, :, None]
        np.cumprod(out[:, :, 1:], axis=2, out=out[:, :, 1:])
    return out


def monomial_matrix(points: np.ndarray, exponents: Sequence[tuple[int, ...]]) -> np.ndarray:
    """The matrix ``M[i, j] = points[i] ** exponents[j]`` (one row per point)."""
    pts = np.asarray(points, dtype=float)
    exps = np.asarray(exponents, dtype=np.int64).reshape(len(exponents), pts.shape[1])
    kernels = numba_kernels(load=False)
    if kernels is not None and pts.ndim == 2 and pts.shape[1] == 2 and exps.size:
        return kernels.curve_monomials(np.ascontiguousarray(pts), exps[:, 0].copy(),
                                       exps[:, 1].copy())
    degree = int(exps.max()) if exps.size else 0
    powers = _coordinate_powers(pts, degree)
    out = np.ones((pts.shape[0], len(exps)))
    for v in range(pts.shape[1]):
        out *= powers[v][:, exps[:, v]]
    return out


def compose_affine(
    coefficients: Mapping[tuple[int, ...], float], degree: int, A: np.ndarray, t: np.ndarray
) -> dict[tuple[int, ...], float]:
    """Coefficients of ``g(x) = f(A x + t)`` (same total degree bound).

    Polynomials are held by Kronecker substitution, ``x^e -> z^(sum_v e_v B^(nvars-1-v))``
    with ``B = degree + 1``: every product formed here has total degree <= ``degree``, so no
    exponent carries into the next variable and a 1D convolution multiplies.
    """
    A = np.asarray(A, dtype=float)
    t = np.asarray(t, dtype=float)
    nvars = A.shape[0]
    base = degree + 1
    size = base**nvars
    place = base ** np.arange(nvars - 1, -1, -1)  # index of x_v is place[v]

    def mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return np.convolve(p, q)[:size]

    one = np.zeros(size)
    one[0] = 1.0
    linear = []  # linear[i][k] = (A[i] . x + t[i]) ** k
    for i in range(nvars):
        L = np.zeros(size)
        L[0] = t[i]
        if degree >= 1:
            L[place] = A[i]
        powers = [one]
        for _ in range(degree):
            powers.append(mul(powers[-1], L))
        linear.append(powers)
    total = np.zeros(size)
    cache: dict[tuple[int, ...], np.ndarray] = {(): one}  # products over leading variables
    for e, c in coefficients.items():
        if c == 0:
            continue
        acc = one
        for i in range(nvars):
            prefix = tuple(e[: i + 1])
            if prefix not in cache:
                cache[prefix] = mul(acc, linear[i][e[i]])
            acc = cache[prefix]
        total += c * acc
    exps = monomial_exponents(nvars, degree)
    values = total[np.asarray(exps, dtype=int) @ place]
    return {e: float(v) for e, v in zip(exps, values, strict=True) if v != 0.0}


# --- the polynomial value ---------------------------------------------------------------------


def _parse_coefficient_name(name: str, nvars: int, degree: int) -> tuple[int, ...]:
    """``a{i}{j}`` (one digit per variable, degree <= 9) or ``a_i_j`` to an exponent tuple."""
    body = name[1:] if name.startswith("a") else None
    if body is None:
        raise InputError(f"coefficient name {name!r} does not start with 'a'")
    if body.startswith("_"):
        parts = body[1:].split("_")
    else:
        parts = list(body)
    if len(parts) != nvars or not all(p.isdigit() for p in parts):
        raise InputError(
            f"coefficient name {name!r}: expected 'a' and {nvars} exponents "
            f"(a{'0' * nvars} or a_{'_'.join('0' * nvars)})"
        )
    exps = tuple(int(p) for p in parts)
    if sum(exps) > degree:
        raise InputError(f"coefficient {name!r} has degree {sum(exps)} > {degree}")
    return exps


@dataclass(frozen=True, eq=False)
class ImplicitPolynomial:
    """``f(x) = sum_e c_e x^e`` with real coefficients; the curve or surface is ``f = 0``.

    ``exponents`` lists every monomial of degree <= ``degree`` (see
    :func:`monomial_exponents`) and ``values`` the matching coefficients.
    """

    nvars: int
    degree: int
    values: np.ndarray

    def __post_init__(self) -> None:
        vals = np.array(self.values, dtype=float)
        if vals.shape != (len(self.exponents),):
            raise InputError(
                f"a degree-{self.degree} polynomial in {self.nvars} variables has "
                f"{len(self.exponents)} coefficients, got {vals.shape}"
            )
        vals.setflags(write=False)
        object.__setattr__(self, "values", vals)

    @classmethod
    def from_coefficients(
        cls, coefficients: Mapping[tuple[int, ...], float], degree: int | None = None
    ) -> ImplicitPolynomial:
        if not coefficients:
            raise InputError("no coefficients")
        nvars = len(next(iter(coefficients)))
        degree = max(sum(e) for e in coefficients) if degree is None else degree
        exps = monomial_exponents(nvars, degree)
        index = {e: i for i, e in enumerate(exps)}
        vals = np.zeros(len(exps))
        for e, c in coefficients.items():
            if tuple(e) not in index:
                raise InputError(f"exponent {e} outside degree {degree} in {nvars} variables")
            vals[index[tuple(e)]] = float(c)
        return cls(nvars, degree, vals)

    @property
    def exponents(self) -> tuple[tuple[int, ...], ...]:
        return monomial_exponents(self.nvars, self.degree)

    @property
    def coefficients(self) -> dict[tuple[int, ...], float]:
        return dict(zip(self.exponents, map(float, self.values), strict=True))

    def coefficient_vector(self, keys: Iterable[str | Sequence[int]]) -> np.ndarray:
        """Coefficients in the order of ``keys``: exponent tuples or names ``a{i}{j}``."""
        coeffs = self.coefficients
        out = []
        for key in keys:
            e = (
                _parse_coefficient_name(key, self.nvars, self.degree)
                if isinstance(key, str)
                else tuple(int(k) for k in key)
            )
            if len(e) != self.nvars:
                raise InputError(f"exponent {e} does not have {self.nvars} entries")
            out.append(coeffs.get(e, 0.0))
        return np.asarray(out)

    def form(self, d: int) -> np.ndarray:
        """Coefficients of the homogeneous part of degree ``d`` (monomial order as above)."""
        mask = np.asarray([sum(e) == d for e in self.exponents])
        return self.values[mask].copy()

    def leading_form(self) -> np.ndarray:
        return self.form(self.degree)

    @cached_property
    def coefficient_grid(self) -> np.ndarray | None:
        """Curves: the coefficients as a read-only (degree+1)^2 matrix, ``C[i, j]`` for
        ``x^i y^j`` (zero for ``i + j > degree``); None for surfaces."""
        if self.nvars != 2:
            return None
        C = np.zeros((self.degree + 1, self.degree + 1))
        C[_grid_index(self.degree)] = self.values
        C.setflags(write=False)
        return C

    def __call__(self, points) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if self.coefficient_grid is not None:  # f = sum_ij C_ij x^i y^j as one matrix product
            X, Y = _coordinate_powers(pts, self.degree)
            return np.einsum("ij,ij->i", X @ self.coefficient_grid, Y)
        return monomial_matrix(pts, self.exponents) @ self.values

    def gradient(self, points) -> np.ndarray:
        """``grad f`` at each point, shape (N, nvars)."""
        return self.value_and_gradient(points)[1]

    def value_and_gradient(self, points) -> tuple[np.ndarray, np.ndarray]:
        """``f`` and ``grad f`` at each point, sharing the powers of the coordinates."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if self.coefficient_grid is None:
            return self(pts), np.stack([d(pts) for d in self._derivatives], axis=1)
        n, C = self.degree, self.coefficient_grid
        kernels = numba_kernels()
        if kernels is not None:
            return kernels.grid_value_gradient(C, pts)
        X, Y = _coordinate_powers(pts, n)
        k = np.arange(1.0, n + 1)
        XC = X @ C
        value = np.einsum("ij,ij->i", XC, Y)
        # d/dx x^i = i x^(i-1): the derivative shifts the power index down by one
        gx = np.einsum("ij,ij->i", (X[:, :-1] * k) @ C[1:], Y)
        gy = np.einsum("ij,ij->i", XC[:, 1:], Y[:, :-1] * k)
        return value, np.stack([gx, gy], axis=1)

    @cached_property
    def _derivatives(self) -> tuple[ImplicitPolynomial, ...]:
        return tuple(self.derivative(v) for v in range(self.nvars))

    def derivative(self, v: int) -> ImplicitPolynomial:
        terms: dict[tuple[int, ...], float] = {}
        for e, c in zip(self.exponents, self.values, strict=True):
            if e[v] > 0 and c != 0.0:
                f = list(e)
                f[v] -= 1
                terms[tuple(f)] = terms.get(tuple(f), 0.0) + e[v] * c
        return ImplicitPolynomial.from_coefficients(
            terms or {(0,) * self.nvars: 0.0}, max(self.degree - 1, 0)
        )

    def compose(self, A, t) -> ImplicitPolynomial:
        """``x -> f(A x + t)``."""
        kernels = numba_kernels(load=False)
        if self.coefficient_grid is not None and kernels is not None:
            D = kernels.grid_compose(self.coefficient_grid, np.asarray(A, dtype=float),
                                     np.asarray(t, dtype=float))
            return ImplicitPolynomial(2, self.degree, D[_grid_index(self.degree)])
        return ImplicitPolynomial.from_coefficients(
            compose_affine(self.coefficients, self.degree, A, t) or {(0,) * self.nvars: 0.0},
            self.degree,
        )

    def transformed(self, A, t) -> ImplicitPolynomial:
        """The polynomial whose zero set is the image of this one under ``x -> A x + t``."""
        Ainv = np.linalg.inv(np.asarray(A, dtype=float))
        return self.compose(Ainv, -Ainv @ np.asarray(t, dtype=float))

    def __mul__(self, scalar: float) -> ImplicitPolynomial:
        return ImplicitPolynomial(self.nvars, self.degree, self.values * float(scalar))

    __rmul__ = __mul__

    def zero_set(self, bounds=None, resolution: int = 300) -> list[np.ndarray]:
        """Sample ``f = 0``: polylines (2D, marching squares) or mesh vertices (3D).

        ``bounds`` is ``((xmin, xmax), (ymin, ymax)[, (zmin, zmax)])``; required.
        """
        from skimage import measure

        if bounds is None:
            raise InputError("zero_set needs bounds ((xmin, xmax), (ymin, ymax)[, ...])")
        bounds = np.asarray(bounds, dtype=float)
        if bounds.shape != (self.nvars, 2) or np.any(bounds[:, 1] <= bounds[:, 0]):
            raise InputError(f"bounds must be {self.nvars} increasing (min, max) pairs")
        axes = [np.linspace(lo, hi, resolution) for lo, hi in bounds]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.nvars)
        values = self(grid).reshape((resolution,) * self.nvars)
        step = (bounds[:, 1] - bounds[:, 0]) / (resolution - 1)
        if self.nvars == 2:
            if values.min() > 0 or values.max() < 0:
                return []
            return [bounds[:, 0] + c * step for c in measure.find_contours(values, 0.0)]
        if self.nvars == 3:
            if values.min() > 0 or values.max() < 0:
                return []
            verts, _faces, _n, _v = measure.marching_cubes(values, 0.0)
            return [bounds[:, 0] + verts * step]
        raise NotImplementedError("zero_set is implemented for curves and surfaces only")


@lru_cache(maxsize=None)
def bombieri_weights(degree: int) -> np.ndarray:
    """``1 / C(n, i)`` for the binary form coefficients ``x^(n-i) y^i``: the rotation-invariant
    inner product ``<a, b> = sum_i a_i b_i / C(n, i)`` on raw coefficients."""
    w = np.asarray([1.0 / comb(degree, i) for i in range(degree + 1)])
    w.setflags(write=False)
    return w


# --- input checks -----------------------------------------------------------------------------


def as_points(points, name: str = "points") -> np.ndarray:
    """A finite float array of shape (N, 2) or (N, 3), or an :class:`InputError`."""
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: not an array of numbers ({exc})") from None
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise InputError(f"{name}: expected an (N, 2) or (N, 3) array, got shape {pts.shape}")
    if pts.shape[0] == 0:
        raise InputError(f"{name}: empty point set")
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        raise InputError(
            f"{name}: {int(bad.sum())} points have NaN or infinite coordinates "
            f"(first at row {int(np.argmax(bad))}); remove them before fitting"
        )
    return pts


def _count_distinct(pts: np.ndarray) -> int:
    """Number of distinct rows: sorted lexicographically, a row is new where it differs from
    the previous one (``np.unique(axis=0)`` sorts a structured view, ten times slower)."""
    if len(pts) < 2:
        return len(pts)
    first = np.sort(pts[:, 0])
    if np.all(first[1:] != first[:-1]):  # distinct first coordinates: all rows distinct
        return len(pts)
    ordered = pts[np.lexsort(pts.T[::-1])]
    return 1 + int(np.count_nonzero(np.any(ordered[1:] != ordered[:-1], axis=1)))


def _check_enough(pts: np.ndarray, degree: int, name: str) -> None:
    ncoef = comb(degree + pts.shape[1], pts.shape[1])  # = len(monomial_exponents(...)), counted
    distinct = _count_distinct(pts)
    if distinct < ncoef:
        raise InputError(
            f"{name}: a degree-{degree} {'curve' if pts.shape[1] == 2 else 'surface'} has "
            f"{ncoef} coefficients and needs at least {ncoef} distinct points; got {distinct}"
        )
    if degree >= 2:
        centred = pts - pts.mean(axis=0)
        sv = np.linalg.svd(centred, compute_uv=False)
        if sv[-1] <= 1e-9 * sv[0]:
            what = "collinear" if pts.shape[1] == 2 else "coplanar"
            raise InputError(
                f"{name}: all points are {what}, which does not determine a degree-{degree} "
                f"{'curve' if pts.shape[1] == 2 else 'surface'}; fit degree 1 instead"
            )


def _check_size(npoints: int, nvars: int, degree: int, max_entries: int | None) -> None:
    """Refuse a least-squares system of more than ``max_entries`` float64 entries."""
    entries = 3 * npoints * comb(degree + nvars, nvars)
    if max_entries is not None and entries > max_entries:
        raise TooExpensiveError(
            f"a degree-{degree} fit of {npoints:,} points solves a system of {entries:,} "
            f"entries ({entries * 8 / 1e6:,.0f} MB), beyond the limit of {max_entries:,}",
            estimate=entries, limit=max_entries, parameter="max_entries")


def _segment_intersections(pts: np.ndarray, closed: bool) -> int:
    """Number of crossings between non-adjacent segments of a 2D polyline.

    Segments are swept in order of their left end; only pairs whose x-ranges overlap are
    tested, so a contour sampled at roughly uniform spacing costs about N^1.5.
    """
    a = pts if closed else pts[:-1]
    b = np.roll(pts, -1, axis=0) if closed else pts[1:]
    m = len(a)
    if m < 3:
        return 0
    lo = np.minimum(a[:, 0], b[:, 0])
    hi = np.maximum(a[:, 0], b[:, 0])
    order = np.argsort(lo)
    lo_s = lo[order]
    ends = np.searchsorted(lo_s, hi[order], side="right")
    kernels = numba_kernels(load=False)
    if kernels is not None:
        return int(kernels.count_crossings(np.ascontiguousarray(a), np.ascontiguousarray(b),
                                           order, ends, bool(closed)))
    counts = ends - np.arange(m) - 1
    counts = np.maximum(counts, 0)
    i_idx = np.repeat(np.arange(m), counts)
    offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    j_idx = i_idx + 1 + offs
    I, J = order[i_idx], order[j_idx]
    gap = np.abs(I - J)
    adjacent = (gap <= 1) | (closed & (gap == m - 1))
    I, J = I[~adjacent], J[~adjacent]

    def orient(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    p1, p2, q1, q2 = a[I], b[I], a[J], b[J]
    d1, d2 = orient(p1, p2, q1), orient(p1, p2, q2)
    d3, d4 = orient(q1, q2, p1), orient(q1, q2, p2)
    cross = (d1 * d2 < 0) & (d3 * d4 < 0)

    def on_segment(p, q, r):  # r collinear with pq: inside the bounding box of pq?
        return (
            (np.minimum(p[:, 0], q[:, 0]) <= r[:, 0]) & (r[:, 0] <= np.maximum(p[:, 0], q[:, 0]))
            & (np.minimum(p[:, 1], q[:, 1]) <= r[:, 1]) & (r[:, 1] <= np.maximum(p[:, 1], q[:, 1]))
        )

    touching = (
        ((d1 == 0) & on_segment(p1, p2, q1)) | ((d2 == 0) & on_segment(p1, p2, q2))
        | ((d3 == 0) & on_segment(q1, q2, p1)) | ((d4 == 0) & on_segment(q1, q2, p2))
    )
    return int(np.count_nonzero(cross | touching))


def contour_is_closed(pts: np.ndarray) -> bool:
    """Whether the last point is about one spacing away from the first."""
    if len(pts) < 3:
        return False
    diff = np.diff(pts, axis=0)
    steps = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    gap = pts[-1] - pts[0]
    k = len(steps) // 2  # the median step, by partition (np.median costs five times more)
    if len(steps) % 2:
        median = np.partition(steps, k)[k]
    else:
        part = np.partition(steps, (k - 1, k))
        median = 0.5 * (part[k - 1] + part[k])
    return bool(np.sqrt(gap @ gap) <= 2.5 * median)


def _check_repeats(pts: np.ndarray, name: str = "contour") -> None:
    same = np.all(pts[1:] == pts[:-1], axis=1)  # equal, not a norm that may underflow to 0
    if np.any(same):
        i = int(np.argmax(same))
        raise InputError(
            f"{name}: points {i + 1} and {i + 2} (counting from 1, in file order) coincide; "
            "remove repeated consecutive points"
        )


def contour_normals(pts: np.ndarray, closed: bool) -> np.ndarray:
    """Outward unit normals of an ordered 2D contour, from neighbouring points.

    The tangent is the central difference ``p[i+1] - p[i-1]``; the contour is oriented
    counter-clockwise by its signed area (closing chord included) and the normal is the
    tangent turned clockwise, which then points outside.
    """
    _check_repeats(pts)
    tangent = np.empty_like(pts)
    tangent[1:-1] = pts[2:] - pts[:-2]
    if closed:
        tangent[0] = pts[1] - pts[-1]
        tangent[-1] = pts[0] - pts[-2]
    else:
        tangent[0] = pts[1] - pts[0]
        tangent[-1] = pts[-1] - pts[-2]
    norm = np.sqrt(np.einsum("ij,ij->i", tangent, tangent))
    if np.any(norm == 0):
        i = int(np.argmax(norm == 0))
        raise InputError(f"contour: the contour doubles back on itself at point {i}")
    x, y = pts[:, 0], pts[:, 1]
    # signed area (shoelace, closing chord included)
    area = 0.5 * (x[:-1] @ y[1:] - x[1:] @ y[:-1] + x[-1] * y[0] - x[0] * y[-1])
    sign = 1.0 if area >= 0 else -1.0
    normals = np.empty_like(pts)
    normals[:, 0] = (sign * tangent[:, 1]) / norm
    normals[:, 1] = (-sign * tangent[:, 0]) / norm
    return normals


def surface_normals(pts: np.ndarray, neighbours: int = 12, reference=None) -> np.ndarray:
    """Unit normals of unordered 3D points from local tangent planes (thesis, section 5.3.1).

    Each normal is the eigenvector of the smallest eigenvalue of the scatter matrix of the
    point's ``neighbours`` nearest points, turned to point away from ``reference`` (default
    the centroid): ``N . (p - reference) > 0``.
    """
    from scipy.spatial import cKDTree

    k = min(neighbours, len(pts))
    _, idx = cKDTree(pts).query(pts, k=k)
    nb = pts[idx]  # (N, k, 3)
    centred = nb - nb.mean(axis=1, keepdims=True)
    scatter = np.einsum("nki,nkj->nij", centred, centred)
    _, vecs = np.linalg.eigh(scatter)
    normals = vecs[:, :, 0]
    ref = pts.mean(axis=0) if reference is None else np.asarray(reference, dtype=float)
    flip = np.einsum("ni,ni->n", normals, pts - ref) < 0
    normals[flip] *= -1
    return normals


# --- fitting ----------------------------------------------------------------------------------


def _solve(M: np.ndarray, d: np.ndarray, ridge: float) -> np.ndarray:
    if ridge < 0:
        raise InputError(f"ridge must be >= 0, got {ridge}")
    if not (np.all(np.isfinite(M)) and np.all(np.isfinite(d))):
        raise InputError("the fit overflows: the coordinates are too large or too spread to "
                         "normalize, or the level-set offset c is too large")
    if ridge > 0:
        M = np.vstack([M, np.sqrt(ridge) * np.eye(M.shape[1])])
        d = np.concatenate([d, np.zeros(M.shape[1])])
    # Normal equations after column equilibration are fast and, in the normalized basis,
    # accurate; a badly conditioned system goes to the orthogonal (SVD) solver instead.
    G = M.T @ M
    scale = np.sqrt(np.diag(G))  # the column norms: D^-1 G D^-1 is the equilibrated system
    if np.all(scale > 0):
        G = G / np.outer(scale, scale)
        ev = np.linalg.eigvalsh(G)  # G is symmetric: its condition number is ev[-1] / ev[0]
        if ev[0] > 0 and ev[-1] < 1e10 * ev[0]:
            return np.linalg.solve(G, (M.T @ d) / scale) / scale
    sol, _res, rank, _sv = np.linalg.lstsq(M, d, rcond=None)
    if rank < M.shape[1]:
        raise InputError(
            f"the level-set points do not determine all {M.shape[1]} coefficients (rank "
            f"{rank}); use more points, a lower degree, or ridge > 0"
        )
    return sol


def fit_implicit(
    points,
    degree: int,
    method: str = "3l",
    c: float | None = None,
    normals=None,
    ridge: float = 0.0,
    *,
    closed: bool | None = None,
    center=None,
    check_simple: bool = True,
    name: str = "points",
    max_entries: int | None = DEFAULT_MAX_ENTRIES,
) -> ImplicitPolynomial:
    """Fit an implicit polynomial of ``degree`` to a 2D ordered contour or unordered 3D points.

    ``c`` is the level-set offset in normalized units (fraction of the RMS radius, or the
    segment ratio for ``3l-ratio``; default 0.05).  ``normals`` (outward, one per point)
    replace the estimated ones.  ``ridge`` adds ``ridge * |a|^2`` in normalized coordinates.
    ``closed`` (2D) defaults to whether the ends are about one spacing apart.  ``center`` is
    the covariant point of ``3l-ratio``: ``"mean"`` (default), ``"conic"`` (centre of a
    preliminary whitened conic fit) or coordinates.  ``name`` says which points the error
    messages are about (``"model"``, a file name).  The least-squares system has
    ``3 N x C(degree + k, k)`` entries; beyond ``max_entries`` (``None``: no limit) the fit is
    refused before it is built (:class:`TooExpensiveError`, ``parameter="max_entries"``).

    Parameters
    ----------
    points : array (N, 2) or (N, 3)
        An ordered 2D contour or unordered 3D points.
    degree : int
        Degree of the implicit polynomial.
    method : str
        One of :data:`METHODS` (``3l`` default; ``3l-whitened`` is affine covariant).
    c, normals, ridge, closed, center, check_simple
        See above; ``check_simple=False`` skips the self-intersection test.
    name : str
        Which points the error messages are about (``"model"``, a file name).
    max_entries : int or None
        Largest least-squares system (entries) built; ``None``: no limit.

    Returns
    -------
    ImplicitPolynomial
        Coefficients normalised to unit norm, outside positive.

    Raises
    ------
    InputError
        For an unknown method, a bad degree or offset, too few or repeated points, or a
        self-intersecting contour.
    TooExpensiveError
        When the system would pass ``max_entries``.

    Examples
    --------
    >>> import numpy as np
    >>> u = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    >>> pts = np.stack([2 * np.cos(u), np.sin(u)], 1)  # an ellipse
    >>> f = fit_implicit(pts, 2)
    >>> f.degree, bool(np.abs(f(pts)).max() < 1e-2)  # small on the contour (3L: not zero)
    (2, True)
    """
    if method not in METHODS:
        raise InputError(f"unknown fitting method {method!r}; expected one of {METHODS}")
    if not isinstance(degree, (int, np.integer)) or degree < 1:
        raise InputError(f"degree must be a positive integer, got {degree!r}")
    pts = as_points(points, name)
    nvars = pts.shape[1]
    biggest = float(np.max(np.abs(pts)))
    if biggest > MAX_COORDINATE:
        raise InputError(f"{name}: a coordinate of {biggest:.3g} is too large to fit (its "
                         "powers overflow); rescale the points")
    _check_enough(pts, int(degree), name)
    _check_size(len(pts), nvars, int(degree), max_entries)
    c = DEFAULT_C if c is None else float(c)
    if not c > 0:
        raise InputError(f"level-set offset c must be positive, got {c}")

    if nvars == 2:
        _check_repeats(pts, name)
        closed = contour_is_closed(pts) if closed is None else bool(closed)
        if check_simple:
            crossings = _segment_intersections(pts, closed)
            if crossings:
                raise InputError(
                    f"{name}: the contour crosses itself ({crossings} segment crossings): pass "
                    "an ordered, "
                    "simple contour (one boundary traced once)"
                )

    mean = pts.mean(axis=0)
    if method == "3l-whitened":
        cov = np.cov((pts - mean).T, bias=True)
        evals, Q = np.linalg.eigh(cov)
        W = (Q / np.sqrt(evals)).T  # Lambda^(-1/2) Q^T
    else:
        rms = np.sqrt(np.mean(np.sum((pts - mean) ** 2, axis=1)))
        W = np.eye(nvars) / rms
    u = (pts - mean) @ W.T

    if normals is not None:
        nrm = as_points(normals, "normals")
        if nrm.shape != pts.shape:
            raise InputError(f"normals: expected shape {pts.shape}, got {nrm.shape}")
        # normals are covectors: they map by the inverse transpose of W
        nrm = nrm @ np.linalg.inv(W)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    elif nvars == 2:
        nrm = contour_normals(u, closed)
    else:
        nrm = surface_normals(u)

    if method == "3l-ratio":
        pc = _ratio_center(pts, center, W, mean, nvars)
        ray = u - pc
        side = np.sign(np.einsum("ni,ni->n", ray, nrm))
        side[side == 0] = 1.0
        outer, inner = u + c * ray, u - c * ray
        level = c * side
        sample = np.vstack([u, outer, inner])
        target = np.concatenate([np.zeros(len(u)), level, -level])
    else:
        sample = np.vstack([u, u + c * nrm, u - c * nrm])
        target = np.concatenate([np.zeros(len(u)), np.full(len(u), c), np.full(len(u), -c)])

    exps = monomial_exponents(nvars, int(degree))
    sol = _solve(monomial_matrix(sample, exps), target, ridge)
    fitted = ImplicitPolynomial(nvars, int(degree), sol)
    # back to the caller's coordinates: f(x) = f_u(W (x - mean)), in units of length for 3l
    back = fitted.compose(W, -W @ mean)
    if method == "3l":
        back = back * (1.0 / W[0, 0])
    return back


def _ratio_center(pts, center, W, mean, nvars) -> np.ndarray:
    """The covariant point of ``3l-ratio`` in normalized coordinates."""
    if center is None or (isinstance(center, str) and center == "mean"):
        return np.zeros(nvars)
    if isinstance(center, str) and center == "conic":
        conic = fit_implicit(pts, 2, method="3l-whitened", check_simple=False)
        x = quadric_center(conic)
        return W @ (x - mean)
    if isinstance(center, str):
        raise InputError(f"center must be 'mean', 'conic' or coordinates, got {center!r}")
    x = np.asarray(center, dtype=float)
    if x.shape != (nvars,) or not np.isfinite(x).all():
        raise InputError(f"center must be {nvars} finite coordinates")
    return W @ (x - mean)


def quadric_center(poly: ImplicitPolynomial) -> np.ndarray:
    """Centre of symmetry of a conic or quadric: where its gradient vanishes (thesis (4.2))."""
    if poly.degree != 2:
        raise InputError(f"a centre of symmetry needs a degree-2 polynomial, got {poly.degree}")
    n = poly.nvars
    H = np.zeros((n, n))
    g = np.zeros(n)
    for e, a in poly.coefficients.items():
        nz = [i for i, k in enumerate(e) if k]
        if sum(e) == 2:
            if len(nz) == 1:
                H[nz[0], nz[0]] = 2 * a
            else:
                H[nz[0], nz[1]] = H[nz[1], nz[0]] = a
        elif sum(e) == 1:
            g[nz[0]] = a
    if np.linalg.cond(H) > 1e12:
        raise InputError("the conic has no centre (a parabola or degenerate leading form)")
    return np.linalg.solve(H, -g)


__all__ = [
    "DEFAULT_C", "ImplicitPolynomial", "METHODS", "as_points", "bombieri_weights",
    "compose_affine", "contour_is_closed", "contour_normals", "fit_implicit",
    "monomial_exponents", "monomial_matrix", "numba_kernels", "quadric_center",
    "surface_normals",
]
