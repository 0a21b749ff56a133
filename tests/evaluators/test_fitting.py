"""3L fitting: checked against geometry (circles, ellipses, spheres), exact group actions on the
data, and direct evaluation."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest

from bracketalg.errors import InputError
from bracketalg.evaluators import ImplicitPolynomial, fit_implicit, fitting
from bracketalg.evaluators.fitting import (
    compose_affine,
    contour_normals,
    monomial_exponents,
    monomial_matrix,
    quadric_center,
    surface_normals,
)

SEED = 20261214


def rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def ellipse(a=3.0, b=2.0, phi=0.4, centre=(1.0, -1.0), n=300) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[a * np.cos(t), b * np.sin(t)] @ rotation(phi).T + centre


def blob(n=400) -> np.ndarray:
    """A non-convex, asymmetric star-shaped contour."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 2 + 0.5 * np.cos(3 * t) + 0.3 * np.sin(2 * t + 0.4) + 0.15 * np.cos(5 * t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def test_monomial_count_is_binomial():
    for nvars in (2, 3):
        for d in range(7):
            exps = monomial_exponents(nvars, d)
            assert len(exps) == comb(d + nvars, nvars)
            assert len(set(exps)) == len(exps)
            assert [sum(e) for e in exps] == sorted((sum(e) for e in exps), reverse=True)


@pytest.mark.parametrize("nvars,degree", [(2, 4), (2, 7), (3, 3), (3, 5)])
def test_compose_affine_matches_evaluation(nvars, degree):
    rng = np.random.default_rng(SEED)
    exps = monomial_exponents(nvars, degree)
    f = ImplicitPolynomial(nvars, degree, rng.normal(size=len(exps)))
    A, t = rng.normal(size=(nvars, nvars)), rng.normal(size=nvars)
    x = rng.normal(size=(20, nvars))
    g = ImplicitPolynomial.from_coefficients(compose_affine(f.coefficients, degree, A, t), degree)
    assert np.allclose(g(x), f(x @ A.T + t), rtol=1e-10, atol=1e-10)
    # transformed() is the inverse action: its zero set is the image of f's
    h = f.transformed(A, t)
    assert np.allclose(h(x @ A.T + t), f(x), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("path", ["numba", "numpy"])
@pytest.mark.parametrize("degree", [1, 4, 8])
def test_curve_compose_paths_match_evaluation(degree, path, monkeypatch):
    """``compose`` of a curve (numba's loops over the grid, or the Kronecker convolutions)
    against evaluating ``f(A x + t)`` directly."""
    if path == "numba":
        pytest.importorskip("numba", reason="numba not installed: the numpy path is used")
        assert fitting.numba_kernels() is not None  # loaded: the fit's loops use them
    else:
        monkeypatch.setattr(fitting, "numba_kernels", lambda load=True: None)
    rng = np.random.default_rng(degree + 100)
    exps = monomial_exponents(2, degree)
    f = ImplicitPolynomial(2, degree, rng.normal(size=len(exps)))
    A, t = rng.normal(size=(2, 2)), rng.normal(size=2)
    x = rng.normal(size=(30, 2))
    assert np.allclose(f.compose(A, t)(x), f(x @ A.T + t), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("path", ["numba", "numpy"])
def test_crossing_count_paths_agree_with_brute_force(path, monkeypatch):
    """The segment sweep (numba loop or numpy pairs) counts the crossings of random
    polylines as the test of every pair of non-adjacent segments does."""
    if path == "numba":
        pytest.importorskip("numba", reason="numba not installed: the numpy path is used")
        assert fitting.numba_kernels() is not None
    else:
        monkeypatch.setattr(fitting, "numba_kernels", lambda load=True: None)
    rng = np.random.default_rng(SEED)

    def crosses(p1, p2, q1, q2):  # proper crossings only: random points are in general position
        def o(p, q, r):
            return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        return o(p1, p2, q1) * o(p1, p2, q2) < 0 and o(q1, q2, p1) * o(q1, q2, p2) < 0

    for m in (5, 12, 40):
        pts = rng.normal(size=(m, 2))
        for closed in (False, True):
            segs = [(pts[i], pts[(i + 1) % m]) for i in range(m if closed else m - 1)]
            k = len(segs)
            brute = sum(crosses(*segs[i], *segs[j]) for i in range(k) for j in range(i + 2, k)
                        if not (closed and i == 0 and j == k - 1))
            assert fitting._segment_intersections(pts, closed) == brute


def test_a_single_fit_does_not_load_numba():
    """numba's start-up (about a second) is paid by the pose, not by a fit: a fresh process
    fits without importing it, and the kernels are used once they are loaded."""
    import subprocess
    import sys

    code = ("import sys, numpy as np; from bracketalg.evaluators import fit_implicit; "
            "t = np.linspace(0, 6.283, 50, endpoint=False); "
            "fit_implicit(np.c_[2 * np.cos(t), np.sin(t)], 4); print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_gradient_and_coefficient_vector():
    # f = 3 x^2 y - y + 2
    f = ImplicitPolynomial.from_coefficients({(2, 1): 3.0, (0, 1): -1.0, (0, 0): 2.0})
    p = np.array([[1.5, -2.0], [0.0, 1.0]])
    expected = np.stack([6 * p[:, 0] * p[:, 1], 3 * p[:, 0] ** 2 - 1], axis=1)
    assert np.allclose(f.gradient(p), expected)
    assert list(f.coefficient_vector(["a21", "a01", (0, 0), "a_3_0"])) == [3.0, -1.0, 2.0, 0.0]
    with pytest.raises(InputError):
        f.coefficient_vector(["b21"])


def test_3l_reproduces_a_circle():
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    pts = 5 * np.c_[np.cos(t), np.sin(t)] + [2.0, -3.0]
    f = fit_implicit(pts, 2)
    assert abs(f.coefficients[(1, 1)]) < 1e-12
    assert np.isclose(f.coefficients[(2, 0)], f.coefficients[(0, 2)], rtol=1e-12)
    assert np.allclose(quadric_center(f), [2.0, -3.0], atol=1e-9)
    zero = f.zero_set(((-5, 9), (-10, 4)), 400)[0]
    assert np.allclose(np.linalg.norm(zero - [2.0, -3.0], axis=1), 5.0, rtol=2e-3)
    # |f| approximates the distance: 0.1 outside the circle, f ~ +0.1
    assert np.allclose(f(5.1 * np.c_[np.cos(t), np.sin(t)] + [2.0, -3.0]), 0.1, rtol=0.05)


def test_3l_reproduces_an_ellipse():
    pts = ellipse()
    f = fit_implicit(pts, 2)
    assert np.allclose(quadric_center(f), [1.0, -1.0], atol=1e-9)
    a20, a11, a02 = f.leading_form()
    w, v = np.linalg.eigh([[a20, a11 / 2], [a11 / 2, a02]])
    major = v[:, 0]  # the smaller eigenvalue belongs to the major axis
    assert abs(abs(major @ [np.cos(0.4), np.sin(0.4)]) - 1) < 1e-9
    zero = f.zero_set(((-4, 6), (-5, 4)), 400)[0]
    u = (zero - [1.0, -1.0]) @ rotation(0.4)
    assert np.max(np.abs(np.hypot(u[:, 0] / 3, u[:, 1] / 2) - 1)) < 5e-3


def test_3l_is_similarity_covariant():
    """A 3L fit approximates the distance: fit(s R x + t) = s * fit(x) o T^-1, exactly."""
    pts = blob()
    s, theta, t = 2.5, 1.1, np.array([3.0, -7.0])
    L = s * rotation(theta)
    f = fit_implicit(pts, 4)
    g = fit_implicit(pts @ L.T + t, 4)
    expected = f.transformed(L, t) * s
    assert np.allclose(g.values, expected.values, rtol=1e-7, atol=1e-9 * np.abs(g.values).max())


@pytest.mark.parametrize("method", ["3l-whitened", "3l-ratio"])
def test_affine_variants_are_affine_covariant(method):
    rng = np.random.default_rng(SEED)
    pts = blob()
    f = fit_implicit(pts, 4, method=method)
    for _ in range(3):
        A = rng.normal(size=(2, 2))
        if np.linalg.det(A) < 0:
            A[:, 0] *= -1
        t = rng.normal(size=2) * 5
        g = fit_implicit(pts @ A.T + t, 4, method=method)
        expected = f.transformed(A, t)
        ratio = np.dot(g.values, expected.values) / np.dot(expected.values, expected.values)
        assert np.allclose(g.values, ratio * expected.values, atol=1e-7 * np.abs(g.values).max())


def test_affine_variability_under_quantization():
    """Thesis tables 6.1-6.4 in miniature: fit affinely transformed, pixel-rounded copies and
    map the coefficients back; the affine-invariant level sets vary less than Euclidean ones."""
    rng = np.random.default_rng(SEED)
    pts = blob(600) * 20
    spread = {}
    for method in ("3l", "3l-ratio"):
        f = fit_implicit(pts, 4, method=method)
        ref = f.values / np.linalg.norm(f.values)
        devs = []
        for _ in range(12):
            A = np.eye(2) + 0.35 * rng.uniform(-1, 1, size=(2, 2))
            t = rng.uniform(-10, 10, size=2)
            data = np.round(pts @ A.T + t)
            keep = np.r_[True, np.any(np.diff(data, axis=0) != 0, axis=1)]
            g = fit_implicit(data[keep], 4, method=method, check_simple=False)
            back = g.compose(A, t)  # back to the original frame
            v = back.values / np.linalg.norm(back.values)
            devs.append(np.linalg.norm(v * np.sign(v @ ref) - ref))
        spread[method] = float(np.mean(devs))
    assert spread["3l-ratio"] < 0.5 * spread["3l"], spread


def test_contour_normals_point_outside_for_both_orientations():
    pts = blob()
    for contour in (pts, pts[::-1]):
        n = contour_normals(contour, closed=True)
        assert np.all(np.einsum("ij,ij->i", n, contour) > 0)  # star-shaped about the origin


def test_3d_sphere_and_normals():
    rng = np.random.default_rng(SEED)
    k = np.arange(800) + 0.5
    phi, z = np.pi * (1 + 5**0.5) * k, 1 - 2 * k / 800
    unit = np.c_[np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z]
    pts = 4 * unit[rng.permutation(800)] + [1.0, 2.0, -1.0]
    normals = surface_normals(pts)
    radial = (pts - [1.0, 2.0, -1.0]) / 4
    assert np.min(np.einsum("ij,ij->i", normals, radial)) > 0.99
    f = fit_implicit(pts, 2)
    assert np.allclose(quadric_center(f), [1.0, 2.0, -1.0], atol=1e-6)
    assert np.allclose(np.abs(f(pts)), 0, atol=0.02)
    assert np.allclose(f(pts + 0.2 * radial), 0.2, rtol=0.1)


@pytest.mark.parametrize(
    "points,degree,message",
    [
        (np.array([[0.0, 0.0], [1.0, np.nan], [2.0, 1.0]] * 5), 2, "NaN"),
        (ellipse(n=8), 4, "at least 15 distinct points"),
        (np.c_[np.arange(20.0), 2 * np.arange(20.0) + 1], 2, "collinear"),
        (np.zeros((0, 2)), 2, "empty"),
        (np.ones((5, 4)), 2, "shape"),
    ],
)
def test_bad_input(points, degree, message):
    with pytest.raises(InputError, match=message):
        fit_implicit(points, degree)


def test_self_overlapping_and_repeated_points():
    t = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    eight = np.c_[np.sin(t), np.sin(2 * t)]
    with pytest.raises(InputError, match="crosses itself"):
        fit_implicit(eight, 2)
    pts = ellipse()
    with pytest.raises(InputError, match="coincide"):
        fit_implicit(np.insert(pts, 10, pts[10], axis=0), 2)
    with pytest.raises(InputError, match="unknown fitting method"):
        fit_implicit(pts, 2, method="lsq")
    with pytest.raises(InputError, match="positive integer"):
        fit_implicit(pts, 0)


@pytest.mark.parametrize("path", ["numba", "numpy"])
@pytest.mark.parametrize("degree", [1, 4, 8])
def test_value_and_gradient_match_the_monomial_matrix(degree, path, monkeypatch):
    """The curve fast paths (numba's Horner loops; numpy's power table and matrix products)
    against the generic monomial matrix applied to the polynomial and its derivatives."""
    if path == "numba":
        pytest.importorskip("numba", reason="numba not installed: the numpy path is used")
        assert fitting.numba_kernels() is not None
    else:
        monkeypatch.setattr(fitting, "numba_kernels", lambda load=True: None)
    rng = np.random.default_rng(degree)
    exps = monomial_exponents(2, degree)
    f = ImplicitPolynomial(2, degree, rng.normal(size=len(exps)))
    p = rng.normal(size=(50, 2))
    value, grad = f.value_and_gradient(p)
    assert np.allclose(value, monomial_matrix(p, exps) @ f.values, rtol=1e-12, atol=1e-12)
    assert np.allclose(f(p), value, rtol=1e-12, atol=1e-12)
    for v in range(2):
        d = f.derivative(v)
        expected = monomial_matrix(p, d.exponents) @ d.values
        assert np.allclose(grad[:, v], expected, rtol=1e-12, atol=1e-12)


def test_distinct_count_matches_unique():
    """The lexsort count of distinct rows against ``np.unique(axis=0)`` on points with many
    repeats (small integer coordinates), in 2D and 3D, with signed zeros."""
    rng = np.random.default_rng(SEED)
    for _ in range(100):
        pts = rng.integers(-1, 2, size=(int(rng.integers(1, 40)), int(rng.integers(2, 4))))
        pts = pts.astype(float) * np.where(rng.random(pts.shape) < 0.5, 1.0, -1.0)
        assert fitting._count_distinct(pts) == len(np.unique(pts, axis=0))
