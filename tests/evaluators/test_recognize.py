"""Shape recognition: invariance of the features under random affine maps and scalings,
Khachiyan's ellipsoid against known ellipses, classification of affine images, index files."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.fitting import ImplicitPolynomial, contour_is_closed, monomial_exponents
from bracketalg.evaluators.recognize import (
    CLASSIFIERS,
    SCHEMA,
    InvariantFeatures,
    ShapeIndex,
    _as_catalog,
    affine_queries,
    class_ellipsoid,
    close_gap,
    confusion_matrix,
    drop_arc,
    glyph_shapes,
    khachiyan_ellipsoid,
    random_affine,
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
def test_affine_images_land_in_their_own_class(index, classifier):
    queries = affine_queries(index, per_shape=3, seed=SEED + 1)
    M = confusion_matrix(index, queries, classifier)
    assert np.trace(M) == len(queries) == 18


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
        assert back.classify(query, classifier) == index.classify(query, classifier)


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
    assert SCHEMA.endswith("/1")
