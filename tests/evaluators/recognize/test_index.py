"""The shape index: classification of affine images (both stages), margins, parallel builds,
settings, index files."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.recognize import (
    CLASSIFIERS,
    SCHEMA,
    ShapeIndex,
    affine_queries,
    confusion_matrix,
    random_affine,
)

SEED = 20261214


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
