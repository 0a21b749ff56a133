"""Shape recognition: invariance of the features under random affine maps and scalings,
Khachiyan's ellipsoid against known ellipses, region moments against closed forms, the
registration stage against known random maps and brute-force distances, classification of
affine images, index files."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.fitting import ImplicitPolynomial, contour_is_closed, monomial_exponents
from bracketalg.evaluators.recognize import (
    CLASSIFIERS,
    GROUPS,
    SCHEMA,
    InvariantFeatures,
    ModelSet,
    ShapeIndex,
    _as_catalog,
    _numba_nearest,
    affine_queries,
    class_ellipsoid,
    close_gap,
    confusion_matrix,
    drop_arc,
    fit_maps_to_lines,
    glyph_shapes,
    khachiyan_ellipsoid,
    normalising_map,
    polygon_moments,
    random_affine,
    random_similarity,
    register,
)

SEED = 20261214


@pytest.fixture(scope="module")
def shapes():
    return glyph_shapes(fonts=("DejaVu Sans",), chars="AEKOSW", n_points=200)


@pytest.fixture(scope="module")
def index(shapes):
    return ShapeIndex.build(shapes, augment=12, drop=0.0, seed=SEED)


def test_random_affine_follows_the_svd_parametrisation():
    A, t = random_affine(500, seed=SEED, stretch=(0.5, 2.0), shift=10.0)
    sv = np.linalg.svd(A, compute_uv=False)
    assert sv.min() >= 0.5 - 1e-12 and sv.max() <= 2.0 + 1e-12
    assert sv.min() < 0.55 and sv.max() > 1.95  # the whole range is used
    assert np.all(np.abs(t) <= 10.0) and A.shape == (500, 2, 2)


@pytest.mark.parametrize("name", ["ternary4_affine.json", "ternary3_affine.json"])
def test_features_are_absolute_invariants(name):
    """Features of λ·(f∘g⁻¹) equal those of f for random affine g and scalars λ > 0."""
    feats = InvariantFeatures(_as_catalog(name))
    rng = np.random.default_rng(SEED)
    exps = monomial_exponents(2, feats.degree)
    f = ImplicitPolynomial(2, feats.degree, rng.normal(size=len(exps)))
    base = feats(feats.coefficients([f]))[0]
    A, t = random_affine(8, rng)
    images = [f.transformed(A[i], t[i]) * float(rng.uniform(0.1, 10)) for i in range(8)]
    moved = feats(feats.coefficients(images))
    # float evaluation of high-degree invariants: agreement to ~1e-8 relative
    assert np.allclose(moved, base[None], rtol=1e-7, atol=1e-9 * np.abs(base).max())
    # and they are not trivially constant: another polynomial gives other values
    g = ImplicitPolynomial(2, feats.degree, rng.normal(size=len(exps)))
    assert not np.allclose(feats(feats.coefficients([g]))[0], base, rtol=1e-3)


@pytest.mark.parametrize("name", ["ternary4_affine.json", "ternary3_affine.json"])
def test_catalog_absolute_invariants_are_products_of_the_features(name):
    """log|A| = Σ_j e_j log|I_j| for each catalog absolute invariant A = Π I_j^e_j; since
    e ⊥ (degrees, weights), this equals Σ_j e_j log|r_j| / γ for the features r."""
    cat = _as_catalog(name)
    feats = InvariantFeatures(cat, gamma=0.5)
    rng = np.random.default_rng(SEED)
    C = rng.normal(size=(6, len(cat.coefficients)))
    ids = feats.evaluator.INVARIANTS
    E = np.array([[a.factors.get(k, 0) for k in ids] for a in cat.absolute], dtype=float)
    assert len(E), "the catalog lists absolute invariants"
    catalog_values = feats.evaluator.absolute(C)
    ours = np.log(np.abs(feats(C))) @ E.T / feats.gamma
    assert np.allclose(np.log(np.abs(catalog_values)), ours, rtol=1e-8, atol=1e-8)


def test_generated_backends_agree():
    """The C (or auto) and numpy evaluators give the same features."""
    cat = _as_catalog("ternary4_affine.json")
    rng = np.random.default_rng(SEED)
    C = rng.normal(size=(5, len(cat.coefficients)))
    a = InvariantFeatures(cat, backend="numpy")(C)
    b = InvariantFeatures(cat, backend="auto")(C)
    assert np.allclose(a, b, rtol=1e-9, atol=0)


def test_khachiyan_recovers_a_sampled_ellipse():
    """Points covering an ellipse's boundary (plus interior points): the minimum-volume
    enclosing ellipsoid is that ellipse."""
    rng = np.random.default_rng(SEED)
    L = np.array([[3.0, 0.0], [1.0, 0.5]])
    c0 = np.array([2.0, -1.0])
    u = np.linspace(0, 2 * np.pi, 60, endpoint=False)
    circle = np.stack([np.cos(u), np.sin(u)], 1)
    inner = rng.uniform(-0.5, 0.5, (40, 2))
    P = np.vstack([circle, inner]) @ L.T + c0
    c, A = khachiyan_ellipsoid(P, tol=1e-7)
    A0 = np.linalg.inv(L @ L.T)
    assert np.allclose(c, c0, atol=1e-3)
    assert np.allclose(A, A0, rtol=1e-2, atol=1e-3)
    assert np.all(np.einsum("ij,jk,ik->i", P - c, A, P - c) <= 1 + 1e-9)


def test_flat_cloud_ellipsoid_encloses_and_is_full_dimensional():
    rng = np.random.default_rng(SEED)
    P = np.zeros((30, 3))
    P[:, :2] = rng.normal(size=(30, 2))
    c, A = class_ellipsoid(P, floor=0.01)
    assert np.all(np.einsum("ij,jk,ik->i", P - c, A, P - c) <= 1 + 1e-9)
    assert np.linalg.eigvalsh(A).min() > 0
    # a single point: a ball of radius floor
    c1, A1 = class_ellipsoid(P[:1], floor=0.5)
    assert np.allclose(c1, P[0]) and np.allclose(A1, 4 * np.eye(3))


@pytest.mark.parametrize("classifier", CLASSIFIERS)
@pytest.mark.parametrize("shortlist", [0, 3])
def test_affine_images_land_in_their_own_class(index, classifier, shortlist):
    """Invariants alone (shortlist 0) and invariants then registration (shortlist 3)."""
    queries = affine_queries(index, per_shape=3, seed=SEED + 1)
    M = confusion_matrix(index, queries, classifier, shortlist=shortlist)
    assert np.trace(M) == len(queries) == 18


def test_registration_decides_affine_images_missing_an_arc(index):
    """Exact affine images missing 8 % of their boundary: the registration stage picks the
    shape with distance ~0 and a clear margin to every other shortlisted shape.  (~0: the O
    is nearly a circle in its normalised frame, where ICP turns it slowly: 1e-3 there.)"""
    queries = affine_queries(index, per_shape=2, seed=SEED + 5, drop=0.08)
    for label, pts in queries:
        d = index.classify(pts, check_simple=False, shortlist=6)
        assert d.stage == "registration" and d.label == label
        assert d.score < (1e-3 if label.endswith("O") else 1e-6) and d.margin > 0.02
        # the registration maps the query onto the model contour it came from
        model = index.points[d.registration.model]
        gap = np.min(np.linalg.norm(d.registration.apply(pts)[:, None] - model[None], axis=-1),
                     axis=1)
        assert gap.max() < (1e-2 if label.endswith("O") else 1e-6) * np.ptp(model)


def test_decision_margin_is_the_score_gap(index, shapes):
    A, t = random_affine(1, seed=SEED + 2)
    d = index.classify(shapes["DejaVu Sans/K"] @ A[0].T + t[0])
    ranked = sorted(d.scores.values())
    assert d.label == "DejaVu Sans/K"
    assert d.score == ranked[0] and d.margin == pytest.approx(ranked[1] - ranked[0])
    assert d.margin > 0


def test_missing_arcs_are_learned_by_augmentation(shapes):
    idx = ShapeIndex.build(shapes, augment=12, drop=0.1, seed=SEED)
    queries = affine_queries(idx, per_shape=2, seed=SEED + 3, drop=0.05)
    M = confusion_matrix(idx, queries)
    assert np.trace(M) >= 0.75 * len(queries)


def test_parallel_build_equals_the_serial_one(shapes):
    from concurrent.futures import ThreadPoolExecutor

    few = {k: shapes[k] for k in list(shapes)[:3]}
    serial = ShapeIndex.build(few, augment=3, seed=SEED)
    with ThreadPoolExecutor(2) as pool:
        threaded = ShapeIndex.build(few, augment=3, seed=SEED, executor=pool)
    assert np.array_equal(serial.features, threaded.features)
    assert np.array_equal(serial.sample_class, threaded.sample_class)


def test_build_rejects_bad_settings(shapes):
    few = {k: shapes[k] for k in list(shapes)[:2]}
    with pytest.raises(InputError, match="affine catalogs"):
        ShapeIndex.build(few, ["ternary3_euclidean.json"], augment=0)
    with pytest.raises(InputError, match="drop"):
        ShapeIndex.build(few, augment=2, drop=1.5)
    with pytest.raises(InputError, match="no shapes"):
        ShapeIndex.build({})


def test_drop_arc_removes_a_contiguous_arc():
    pts = np.arange(100.0)[:, None] * np.ones((1, 2))
    out = drop_arc(pts, 0.1, seed=SEED)
    assert len(out) == 90
    steps = np.diff(out[:, 0]) % 100
    assert np.all(steps == 1)  # consecutive along the contour (cyclically)


def test_close_gap_bridges_a_missing_arc_by_its_chord():
    u = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = np.stack([np.cos(u), np.sin(u)], 1)
    open_arc = drop_arc(circle, 0.1, seed=SEED)
    closed = close_gap(open_arc)
    assert contour_is_closed(closed) and not contour_is_closed(open_arc)
    added = closed[len(open_arc):]
    a, b = open_arc[-1], open_arc[0]
    # the added points lie on the segment from the last point to the first, in order
    cross = (added[:, 0] - a[0]) * (b[1] - a[1]) - (added[:, 1] - a[1]) * (b[0] - a[0])
    assert np.allclose(cross, 0, atol=1e-12)
    s = (added - a) @ (b - a) / ((b - a) @ (b - a))
    assert np.all(np.diff(s) > 0) and 0 < s[0] and s[-1] < 1
    assert np.array_equal(close_gap(circle), circle)  # a closed contour is left alone


def test_index_round_trips_through_its_file(index, shapes, tmp_path):
    path = index.save(tmp_path / "glyphs.npz")
    back = ShapeIndex.load(path)
    assert back.classes == index.classes and back.feature_names == index.feature_names
    assert np.array_equal(back.features, index.features)
    assert np.array_equal(back.sample_class, index.sample_class)
    assert np.array_equal(back.shape_class, index.shape_class)
    assert all(np.array_equal(a, b) for a, b in zip(back.points, index.points, strict=True))
    assert back.settings == index.settings
    query = shapes["DejaVu Sans/S"] @ np.array([[1.3, 0.4], [-0.2, 0.7]]).T
    for classifier in CLASSIFIERS:
        for shortlist in (0, 2):
            a = back.classify(query, classifier, shortlist=shortlist).to_json_dict()
            assert a == index.classify(query, classifier, shortlist=shortlist).to_json_dict()


def _rewrite(src, dst, **changes):
    with np.load(src, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(changes)
    for k in [k for k, v in changes.items() if v is None]:
        del arrays[k]
    np.savez(dst, **arrays)


def test_corrupt_or_wrong_version_files_are_rejected(index, tmp_path):
    good = index.save(tmp_path / "good.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(good.read_bytes()[:200])
    with pytest.raises(SchemaError, match="not a readable shape index"):
        ShapeIndex.load(junk)

    meta = json.loads(str(np.load(good)["meta"]))
    meta["schema"] = "bracketalg.shape-index/99"
    _rewrite(good, tmp_path / "v99.npz", meta=np.array(json.dumps(meta)))
    with pytest.raises(SchemaError, match=r"unknown shape-index schema .*shape-index/99"):
        ShapeIndex.load(tmp_path / "v99.npz")

    meta["schema"] = "bracketalg.shape-index/1"  # the invariant-only format: rebuild
    _rewrite(good, tmp_path / "v1.npz", meta=np.array(json.dumps(meta)))
    with pytest.raises(SchemaError, match=r"shape-index/1.*rebuild"):
        ShapeIndex.load(tmp_path / "v1.npz")

    _rewrite(good, tmp_path / "noshape.npz", sample_shape=None)
    with pytest.raises(SchemaError, match=r"missing arrays \['sample_shape'\]"):
        ShapeIndex.load(tmp_path / "noshape.npz")

    wrong = index.sample_shape.copy()
    wrong[0] = (wrong[0] + 1) % len(index.points)  # a sample of another shape's class
    _rewrite(good, tmp_path / "mixed.npz", sample_shape=wrong)
    with pytest.raises(SchemaError, match="indexed contour of its class"):
        ShapeIndex.load(tmp_path / "mixed.npz")

    _rewrite(good, tmp_path / "nofeat.npz", features=None)
    with pytest.raises(SchemaError, match="missing arrays"):
        ShapeIndex.load(tmp_path / "nofeat.npz")

    _rewrite(good, tmp_path / "narrow.npz", features=index.features[:, :3])
    with pytest.raises(SchemaError, match="feature columns"):
        ShapeIndex.load(tmp_path / "narrow.npz")

    # an npz holding an object array would need pickle: refused, never unpickled
    with zipfile.ZipFile(tmp_path / "obj.npz", "w") as z:
        z.writestr("meta.npy", b"\x93NUMPY\x01\x00v\x00{'descr': '|O', 'fortran_order': "
                   b"False, 'shape': (1,), }" + b" " * 60 + b"\n" + b"\x80\x04N.")
    with pytest.raises(SchemaError):
        ShapeIndex.load(tmp_path / "obj.npz")
    assert SCHEMA.endswith("/2")


# --- the registration stage -------------------------------------------------------------------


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
    from bracketalg.evaluators.recognize import _icp, _numba_icp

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
    from bracketalg.evaluators.recognize import (
        _numba_rotation_scores,
        _rotation,
        _rotation_scores,
    )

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
