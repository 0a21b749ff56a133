"""Region moments against closed forms, normalised frames, the point-to-line fit, closest points
against brute force, registration against known random maps; numba and numpy kernels agree."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.evaluators.recognize import (
    GROUPS,
    ModelSet,
    drop_arc,
    fit_maps_to_lines,
    normalising_map,
    polygon_moments,
    random_affine,
    random_similarity,
    register,
)
from bracketalg.evaluators.recognize.augment import _rotation
from bracketalg.evaluators.recognize.register import (
    _icp,
    _numba_icp,
    _numba_nearest,
    _numba_rotation_scores,
    _rotation_scores,
)

SEED = 20261214


def _polygon_moments_by_triangles(P):
    """Oracle: centroid and central second moments of a star-shaped polygon as the sum of the
    triangles (centroid, P_i, P_i+1), each by its classical closed form."""
    o = P.mean(axis=0)
    area, first, second = 0.0, np.zeros(2), np.zeros((2, 2))
    for a, b in zip(P, np.roll(P, -1, axis=0), strict=True):
        tri = np.array([o, a, b])
        A = 0.5 * ((a - o)[0] * (b - o)[1] - (a - o)[1] * (b - o)[0])
        m = tri.mean(axis=0)
        # ∫ x x^T over a triangle = A/12 (Σ v v^T + 9 m m^T)
        area += A
        first += A * m
        second += A / 12 * (tri.T @ tri + 9 * np.outer(m, m))
    c = first / area
    return c, second / area - np.outer(c, c)


def test_polygon_moments_match_closed_forms_and_are_affine_covariant():
    rng = np.random.default_rng(SEED)
    # a rectangle [0, a] x [0, b]: centroid (a/2, b/2), moments diag(a^2, b^2) / 12
    rect = np.array([[0, 0], [3.0, 0], [3.0, 2.0], [0, 2.0]])
    c, S = polygon_moments(rect)
    assert np.allclose(c, [1.5, 1.0]) and np.allclose(S, np.diag([9.0, 4.0]) / 12)
    # a random star-shaped polygon against the triangle decomposition, either orientation
    u = np.sort(rng.uniform(0, 2 * np.pi, 40))
    P = np.stack([np.cos(u), np.sin(u)], 1) * rng.uniform(0.5, 1.5, (40, 1)) + [2.0, -1.0]
    for Q in (P, P[::-1]):
        c, S = polygon_moments(Q)
        c0, S0 = _polygon_moments_by_triangles(Q)
        assert np.allclose(c, c0, atol=1e-12) and np.allclose(S, S0, atol=1e-12)
    A, t = random_affine(1, rng)
    c1, S1 = polygon_moments(P @ A[0].T + t[0])
    assert np.allclose(c1, A[0] @ c + t[0]) and np.allclose(S1, A[0] @ S @ A[0].T)


@pytest.mark.parametrize("group", GROUPS)
def test_normalised_frames_differ_by_a_rotation(shapes, group):
    """For g(x) = A x + t of the group (det A > 0), L_g A L^-1 is a rotation."""
    rng = np.random.default_rng(SEED)
    P = shapes["DejaVu Sans/K"]
    L, _ = normalising_map(P, group)
    maps = random_affine(5, rng) if group == "affine" else random_similarity(5, rng)
    for A, t in zip(*maps, strict=True):
        Lg, cg = normalising_map(P @ A.T + t, group)
        U = Lg @ A @ np.linalg.inv(L)
        assert np.allclose(U @ U.T, np.eye(2), atol=1e-10) and np.linalg.det(U) > 0


@pytest.mark.parametrize("group", GROUPS)
def test_point_to_line_fit_recovers_a_map_in_one_step(group):
    """The point-to-line residual is linear in the map's parameters: on exact data (each
    target on its line) with two independent normals per point, one undamped step from any
    start returns the map."""
    rng = np.random.default_rng(SEED)
    A, t = (random_affine if group == "affine" else random_similarity)(3, rng)
    P = rng.normal(size=(3, 30, 2))
    Q = P @ A.transpose(0, 2, 1) + t[:, None]
    N = rng.normal(size=(3, 60, 2))
    N /= np.linalg.norm(N, axis=-1, keepdims=True)
    slide = rng.normal(size=(3, 60, 1)) * np.stack([-N[..., 1], N[..., 0]], -1)
    C = np.concatenate([Q, Q], 1) + slide  # moved along each line: the same line
    M, tt = fit_maps_to_lines(np.concatenate([P, P], 1), C, N, np.ones((3, 60)), group,
                              np.tile(np.eye(2), (3, 1, 1)), np.zeros((3, 2)), damping=0.0)
    assert np.allclose(M, A, atol=1e-10) and np.allclose(tt, t, atol=1e-9)


def _brute_polyline_distance(X, V, closed=True):
    a = V if closed else V[:-1]
    b = np.roll(V, -1, axis=0) if closed else V[1:]
    ab = b - a
    s = np.clip(np.einsum("nki,ki->nk", X[:, None] - a[None], ab) / (ab**2).sum(1), 0, 1)
    return np.linalg.norm(X[:, None] - (a[None] + s[..., None] * ab[None]), axis=-1).min(1)


def test_grid_closest_points_are_the_exact_ones(shapes):
    """Against all segments (brute force): the grid search returns the true distance for points
    near the contour (where ICP and the scores use it), and never a smaller one."""
    rng = np.random.default_rng(SEED)
    ms = ModelSet("affine", (shapes["DejaVu Sans/S"], shapes["DejaVu Sans/W"]))
    for k, V in enumerate(ms.normalised):
        X = V[rng.integers(len(V), size=500)] + rng.normal(scale=0.02, size=(500, 2))
        d, C = ms.nearest(X[None], np.array([k]))
        exact = _brute_polyline_distance(X, V)
        assert np.all(d[0] >= exact - 1e-12)
        assert np.mean(np.abs(d[0] - exact) < 1e-12) > 0.99
        assert np.allclose(np.linalg.norm(X - C[0], axis=1), d[0])


def test_numba_and_numpy_closest_points_agree(shapes):
    kernel = _numba_nearest()
    if kernel is None:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(SEED)
    ms = ModelSet("similarity", tuple(shapes.values()))
    X = rng.normal(scale=1.5, size=(4, 300, 2))
    models = rng.integers(len(shapes), size=4)
    a, b = ms._nearest(X, models, kernel), ms._nearest(X, models, None)
    assert np.allclose(a[0], b[0], atol=1e-12) and np.allclose(a[1], b[1], atol=1e-12)
    unique = np.abs(a[2] - b[2]).max(-1) < 1e-9  # normals differ only at ties (vertices)
    assert unique.mean() > 0.95


@pytest.mark.parametrize("group", GROUPS)
@pytest.mark.parametrize("missing", [0.0, 0.06])
def test_registration_recovers_a_known_map(shapes, group, missing):
    """Query = g(part of the model), re-started at a random point, g random in the group:
    the registration is g^-1 to 1e-6, and the distance (one-sided, and model coverage) is 0.
    Seeded (SEED + i).  O and S are left out: a half turn maps them (nearly) onto themselves,
    so their registration is not unique."""
    names = [n for n in shapes if n[-1] not in "OS"]
    ms = ModelSet(group, tuple(shapes[n] for n in names))
    for i in range(4):
        rng = np.random.default_rng(SEED + i)
        A, t = (random_affine if group == "affine" else random_similarity)(1, rng)
        k = int(rng.integers(len(names)))
        query = drop_arc(shapes[names[k]] @ A[0].T + t[0], missing, rng)
        (r,) = register(query, ms, [k])
        Ainv = np.linalg.inv(A[0])
        assert np.allclose(r.linear, Ainv, atol=1e-6)
        assert np.allclose(r.translation, -Ainv @ t[0], atol=1e-6 * np.abs(t[0]).max())
        assert r.distance < 1e-9


def test_registration_distance_is_zero_on_a_subset_and_not_on_other_shapes(shapes):
    """A query that is an exact image of part of a model (covering more than the coverage
    fraction) is at distance 0 from it; the other glyphs are far; in particular a query is
    not shrunk onto a piece of a larger model (the model-side pairs prevent it)."""
    names = list(shapes)
    ms = ModelSet("affine", tuple(shapes[n] for n in names))
    A, t = random_affine(1, seed=SEED + 9)
    for k, name in enumerate(names):
        if name[-1] in "OS":  # a half turn nearly maps them onto themselves: see above
            continue
        query = drop_arc(shapes[name], 0.1, seed=SEED + k) @ A[0].T + t[0]
        regs = register(query, ms, range(len(names)))
        dist = np.array([r.distance for r in regs])
        assert dist[k] < 1e-9
        assert np.delete(dist, k).min() > 0.02
        # coarse to fine: the rotation search and the screening steps keep the exact match
        (best,) = register(query, ms, range(len(names)), refine=4, final=1)
        assert best.model == k and best.distance < 1e-9


def test_numba_and_numpy_icp_agree(shapes):
    """The compiled ICP steps and the numpy ones give the same maps and residuals."""
    kernel = _numba_icp()
    if kernel is None:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(SEED)
    names = list(shapes)
    for group in GROUPS:
        ms = ModelSet(group, tuple(shapes[n] for n in names))
        A, t = random_affine(1, rng)
        query = drop_arc(shapes[names[2]] @ A[0].T + t[0], 0.05, rng)
        mine = ModelSet(group, (query,), frozenset({0}), 64)
        qs = mine.normalised[0][::5]
        mods = np.arange(len(names))
        M0 = np.array([np.linalg.qr(rng.normal(size=(2, 2)))[0] for _ in mods])
        M0[np.linalg.det(M0) < 0, :, 0] *= -1  # rotations: the starts of register
        Ms = ms.subsets[mods]
        for tol in (0.0, 1e-3):  # without and with early stops
            a = _icp(qs, M0, np.zeros((len(mods), 2)), mods, Ms, ms, mine, 0.9, 0.8, 5, kernel,
                     tol)
            b = _icp(qs, M0, np.zeros((len(mods), 2)), mods, Ms, ms, mine, 0.9, 0.8, 5, None,
                     tol)
            for x, y in zip(a, b, strict=True):
                assert np.allclose(x, y, rtol=1e-7, atol=1e-9)


def test_numba_and_numpy_rotation_scores_agree(shapes):
    kernel = _numba_rotation_scores()
    if kernel is None:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(SEED)
    ms = ModelSet("affine", tuple(shapes.values()))
    qa = rng.normal(size=(32, 2))
    R = _rotation(np.linspace(0, 2 * np.pi, 12, endpoint=False))
    cand = np.arange(len(shapes))
    assert np.allclose(_rotation_scores(qa, R, cand, ms, 0.9, kernel),
                       _rotation_scores(qa, R, cand, ms, 0.9), rtol=1e-12, atol=1e-15)
