"""Candidates and verification of the 2D pose: margin, residual, equivalent poses of
symmetric shapes, ``reliable``; the affine and non-uniform groups.  Oracles: the KNOWN random
transformation applied to glyph outlines of two fonts, the horse and analytic curves, and the
shapes' own symmetry groups."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.datasets import glyph_contours, horse_contour, resample_contour
from bracketalg.errors import InputError
from bracketalg.evaluators import ImplicitPolynomial, estimate_pose, fit_implicit
from bracketalg.evaluators._pose_verify import _model_tree, _values_on
from bracketalg.evaluators.pose import DEFAULT_FIT_C

SEED = 20
FONTS = ("DejaVu Sans", "DejaVu Serif")


def rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def angle_gap(a: float, b: float) -> float:
    return float(np.degrees(abs((a - b + np.pi) % (2 * np.pi) - np.pi)))


def occlude(points, fraction, start):
    n = len(points)
    return np.roll(points, -start, axis=0)[: n - int(round(fraction * n))]


@pytest.fixture(scope="module")
def outlines():
    """Model (even samples) and data (odd samples) contours: no point in common."""
    shapes = glyph_contours("GKSR", fonts=FONTS, n_points=600)
    shapes[("horse", "")] = resample_contour(horse_contour(), 600)
    return {k: (c[0::2], c[1::2]) for k, c in shapes.items()}


def test_a_wrong_candidate_is_never_reported_reliable(outlines):
    """Closed form, 10% of the boundary missing, random rotations: every estimate that is
    more than 10 degrees off (a wrong candidate, not the closed form's imprecision of a few
    degrees) is flagged unreliable; with refinement all are within 1 degree."""
    rng = np.random.default_rng(SEED)
    flagged = 0
    for key, (model, other) in outlines.items():
        # the fits estimate_pose makes of contours, made once per shape
        model_p = fit_implicit(model, 4, c=DEFAULT_FIT_C)
        field = fit_implicit(model, 8)
        for _ in range(3):
            theta = rng.uniform(0, 2 * np.pi)
            data = occlude(other @ rotation(theta).T + rng.normal(size=2) * 10, 0.10,
                           int(rng.integers(len(other))))
            data_p = fit_implicit(data, 4, c=DEFAULT_FIT_C)
            common = {"model_points": model, "data_points": data}
            p = estimate_pose(model_p, data_p, **common)
            err = min(angle_gap(a, theta) for a in (p.angle, *p.equivalent))
            assert err < 10.0 or not p.reliable, (key, err, p.margin, p.residual)
            flagged += not p.reliable
            r = estimate_pose(model_p, data_p, refine=True, refine_model=field, **common)
            assert angle_gap(r.angle, theta) < 1.0, key
            assert r.reliable and r.margin > 0.2 and r.residual < 0.03
    assert flagged < 10  # the verdict is not "unreliable" across the board


def test_margin_measures_the_asymmetry():
    """``(2 cos t + eps cos 2t, sin t)``: centrally symmetric at eps = 0 (both half turns
    are equivalent poses, no margin is claimed between them), clearly not at eps = 0.4."""
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    theta = 0.9
    for eps in (0.0, 0.4):
        model = np.c_[2 * np.cos(t) + eps * np.cos(2 * t), np.sin(t)]
        data = model[1::2] @ rotation(theta).T + [3.0, 1.0]
        p = estimate_pose(model[0::2], data)
        if eps == 0.0:
            assert len(p.equivalent) == 1 and not p.half_turn_resolved
            assert angle_gap(p.equivalent[0], p.angle) == pytest.approx(180.0, abs=0.5)
            assert min(angle_gap(a, theta) for a in (p.angle, *p.equivalent)) < 0.5
        else:
            assert p.equivalent == () and p.half_turn_resolved and p.margin > 0.5
            assert angle_gap(p.angle, theta) < 0.5 and p.reliable


def test_fourfold_symmetric_shape_reports_its_four_poses():
    """A superellipse |x|^4 + |y|^4 = 1 is symmetric under quarter turns: the pose and its
    equivalents are theta + k pi/2, k = 0..3, once each, with 5% of the data missing."""
    t = np.linspace(0, 2 * np.pi, 600, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    r = (c**4 + s**4) ** -0.25
    shape = np.c_[r * c, r * s]
    rng = np.random.default_rng(SEED)
    for theta in rng.uniform(0, 2 * np.pi, size=3):
        data = occlude(shape[1::2] @ rotation(theta).T, 0.05, int(rng.integers(300)))
        p = estimate_pose(shape[0::2], data, refine=True)
        found = sorted(round(((a - theta) % (2 * np.pi)) / (np.pi / 2)) % 4
                       for a in (p.angle, *p.equivalent))
        assert found == [0, 1, 2, 3]
        assert min(angle_gap(a, theta + k * np.pi / 2) for a in (p.angle,) for k in range(4)) < 1


def test_polynomials_only_symmetry():
    """Without points, a polynomial symmetric under the half turn (only even-degree terms)
    gives both half turns as equivalent poses, an asymmetric one does not."""
    sym = ImplicitPolynomial.from_coefficients(
        {(4, 0): 1.0, (3, 1): 0.4, (0, 4): 2.0, (2, 0): -1.0, (1, 1): 0.3, (0, 0): -1.0})
    theta, t = 1.1, np.array([2.0, -1.0])
    p = estimate_pose(sym, sym.transformed(rotation(theta), t))
    assert len(p.equivalent) == 1 and angle_gap(p.equivalent[0], p.angle) > 179
    asym = ImplicitPolynomial(2, 4, sym.values + np.r_[np.zeros(5), 0.5, -0.2, 0.1, 0.3,
                                                       np.zeros(6)])
    p = estimate_pose(asym, asym.transformed(rotation(theta), t))
    assert p.equivalent == () and angle_gap(p.angle, theta) < 1e-6 and p.margin > 0.5


@pytest.mark.parametrize("key", [("DejaVu Sans", "R"), ("DejaVu Serif", "G"), ("horse", "")])
def test_affine_pose_with_missing_data(outlines, key):
    """Random affine maps (shear and unequal scales, det > 0), 5% missing: the refined
    affine estimate recovers the linear part within 1% and the translation."""
    rng = np.random.default_rng(SEED)
    model, other = outlines[key]
    size = np.sqrt(np.mean(np.sum((model - model.mean(axis=0)) ** 2, axis=1)))
    for _ in range(3):
        A = rotation(rng.uniform(0, 2 * np.pi)) @ np.array(
            [[rng.uniform(0.6, 1.6), rng.uniform(-0.4, 0.4)], [0.0, rng.uniform(0.6, 1.6)]])
        t = rng.normal(size=2) * 20
        data = occlude(other @ A.T + t, 0.05, int(rng.integers(len(other))))
        p = estimate_pose(model, data, group="affine", refine=True)
        assert np.linalg.norm(p.linear() - A) < 0.01 * np.linalg.norm(A), key
        centre = model.mean(axis=0)
        assert np.linalg.norm(p.apply(centre[None])[0] - (A @ centre + t)) < 0.01 * size
        assert p.reliable and p.matrix is not None
        assert np.allclose(sorted(p.scale), sorted(np.linalg.svd(A, compute_uv=False)),
                           rtol=0.01)


def test_affine_needs_points_and_reports_json(outlines):
    model, other = outlines[("DejaVu Sans", "K")]
    f = fit_implicit(model, 4)
    with pytest.raises(InputError, match="affine pose needs the data contour"):
        estimate_pose(model, f, group="affine")
    p = estimate_pose(model, other @ np.diag([1.5, 0.7]).T, group="affine", refine=True)
    out = p.to_json()
    assert np.allclose(out["matrix"], [[1.5, 0], [0, 0.7]], atol=0.01)
    assert out["margin"] == p.margin and "equivalent_deg" in out


def test_nonuniform_group_with_points(outlines):
    model, other = outlines[("DejaVu Serif", "K")]
    theta, D, t = 2.5, np.diag([1.4, 0.75]), np.array([5.0, 3.0])
    data = occlude(other @ (rotation(theta) @ D).T + t, 0.05, 40)
    p = estimate_pose(model, data, group="nonuniform", refine=True)
    assert angle_gap(p.angle, theta) < 0.5
    assert np.allclose(p.scale, np.diag(D), rtol=0.01) and p.reliable


def test_sweep_when_no_closed_form_candidate_fits():
    """DejaVu Serif's J with its first 10% missing: the quartic leading form's only
    candidate is about 39 degrees off and fits badly, so swept angles join the screening."""
    c = glyph_contours("J", fonts=("DejaVu Serif",), n_points=800)[("DejaVu Serif", "J")]
    model, other = c[0::2], c[1::2]
    theta = np.radians(7.0)
    data = (other @ rotation(theta).T)[len(other) // 10:]
    p = estimate_pose(model, data, refine=True)
    assert angle_gap(p.angle, theta) < 1.0 and p.reliable
    assert min(angle_gap(a, theta) for a in p.candidates) > 10  # the closed form alone fails


@pytest.mark.parametrize("key", [("DejaVu Serif", "K"), ("horse", "")])
def test_noisy_similarity_with_missing_data(outlines, key):
    """Scale, rotation and translation from a noisy (0.3% of the radius), 5%-occluded copy."""
    rng = np.random.default_rng(SEED + 1)
    model, other = outlines[key]
    size = np.sqrt(np.mean(np.sum((model - model.mean(axis=0)) ** 2, axis=1)))
    theta, s, t = rng.uniform(0, 2 * np.pi), 1.6, rng.normal(size=2) * 30
    data = s * other @ rotation(theta).T + t
    data = occlude(data + rng.normal(size=data.shape) * 0.003 * s * size, 0.05, 100)
    p = estimate_pose(model, data, group="similarity", refine=True)
    assert angle_gap(p.angle, theta) < 1.0 and p.reliable
    assert abs(p.scale[0] - s) < 0.01 * s and p.scale[0] == p.scale[1]


def test_prepared_model_cache_follows_the_data():
    """The cached KD-tree and field values are keyed by content: equal points share them, a
    point moved in place (same array object) or another polynomial gets fresh ones, checked
    against brute-force nearest distances and a direct evaluation."""
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(60, 2))
    q = rng.normal(size=(20, 2))
    tree = _model_tree(pts)
    assert _model_tree(pts.copy()) is tree
    pts[3] += 5.0  # mutated in place: the cache must not serve the old tree
    brute = np.min(np.linalg.norm(q[:, None] - pts[None], axis=2), axis=1)
    assert np.allclose(_model_tree(pts).query(q)[0], brute)
    f = fit_implicit(resample_contour(horse_contour(), 200), 4)
    g = f * 2.0
    assert np.allclose(_values_on(f, pts), f(pts))
    assert np.allclose(_values_on(g, pts), 2.0 * f(pts))


def test_nearest_grid_is_exact():
    """The nearest-point grid against brute force: queries on, near, far from and outside the
    model's bounding box, a NaN; the chamfer score of stacked candidate maps likewise."""
    pytest.importorskip("numba", reason="numba not installed: the KD-tree is used")
    from bracketalg.evaluators._pose_verify import _chamfer, _NearestGrid, _rotations

    rng = np.random.default_rng(SEED)
    curve = resample_contour(horse_contour(), 300)
    for model in (curve, rng.normal(size=(50, 2)) * [3.0, 0.2]):
        grid = _model_tree(model + 1e-3)  # fresh points: not a cached structure
        assert isinstance(grid, _NearestGrid)
        ext = np.ptp(model, axis=0).max()
        q = np.vstack([model[rng.integers(len(model), size=100)]
                       + rng.normal(size=(100, 2)) * sc * ext for sc in (0.0, 0.01, 0.3, 3.0)])
        dist, idx = grid.query(q)
        brute = np.linalg.norm(q[:, None] - (model + 1e-3)[None], axis=2)
        assert np.allclose(dist, brute.min(axis=1), rtol=1e-12, atol=1e-12)
        assert np.allclose(brute[np.arange(len(q)), idx], brute.min(axis=1), rtol=1e-12)
        d_nan, _ = grid.query(np.array([[np.nan, 0.0]]))
        assert np.isinf(d_nan[0])
        Linv = _rotations(rng.uniform(0, 6, size=5)) * rng.uniform(0.5, 2, size=(5, 1, 1))
        t = rng.normal(size=(5, 2))
        pts = q[:80]
        mapped = np.einsum("mij,mnj->mni", Linv, pts[None] - t[:, None])
        ref = np.linalg.norm(mapped[:, :, None] - (model + 1e-3)[None, None], axis=3)
        assert np.allclose(_chamfer(grid, pts, Linv, t), ref.min(axis=2).mean(axis=1))


@pytest.mark.parametrize("group", ["euclidean", "similarity", "nonuniform"])
def test_refinement_kernel_and_numpy_forms_agree(group, outlines, monkeypatch):
    """The numba Levenberg-Marquardt loop and the numpy one, from the same start 3 degrees
    and 2% off: the same optimum, within 1e-6 of the radius and 1e-4 degrees, and near the
    known pose."""
    pytest.importorskip("numba", reason="numba not installed: only the numpy form exists")
    from scipy.spatial import cKDTree

    from bracketalg.evaluators import _pose_verify
    from bracketalg.evaluators._pose_verify import _refine

    model, other = outlines[("DejaVu Sans", "G")]
    field = fit_implicit(model, 8)
    theta, scale, t = 1.3, (1.2, 0.9) if group == "nonuniform" else (1.1, 1.1), [4.0, -2.0]
    if group == "euclidean":
        scale = (1.0, 1.0)
    data = occlude(other @ np.diag(scale) @ rotation(theta).T + t, 0.05, 50)[::2]
    size = np.sqrt(np.mean(np.sum((data - data.mean(axis=0)) ** 2, axis=1)))
    start = (theta + np.radians(3.0), np.asarray(t) + 0.02 * size, tuple(1.02 * s for s in scale))
    fast = _refine(field, data, *start, group, model, tree=_model_tree(model))
    monkeypatch.setattr(_pose_verify, "numba_kernels", lambda load=True: None)
    slow = _refine(field, data, *start, group, model, tree=cKDTree(model))
    assert angle_gap(fast[0], slow[0]) < 1e-4
    assert np.allclose(fast[1], slow[1], atol=1e-6 * size)
    assert np.allclose(fast[2], slow[2], rtol=1e-6)
    assert angle_gap(fast[0], theta) < 0.3 and np.allclose(fast[2], scale, rtol=0.01)


def test_pose_without_numba_matches(outlines, monkeypatch):
    """The whole estimate on the numpy/scipy forms (fit, screening, refinement: as where
    numba is not installed) gives the kernels' answer, closed form and refined."""
    pytest.importorskip("numba", reason="numba not installed: only the numpy forms exist")
    from bracketalg.evaluators import _pose_verify, fitting

    model, other = outlines[("DejaVu Serif", "R")]
    theta = 2.2
    data = occlude(other @ rotation(theta).T + [1.0, 2.0], 0.10, 120)
    fast = [estimate_pose(model, data, refine=r) for r in (False, True)]
    monkeypatch.setattr(fitting, "numba_kernels", lambda load=True: None)
    monkeypatch.setattr(_pose_verify, "numba_kernels", lambda load=True: None)
    _pose_verify._tree_of.cache_clear()  # no grid built with numba is served
    try:
        slow = [estimate_pose(model, data, refine=r) for r in (False, True)]
    finally:
        _pose_verify._tree_of.cache_clear()
    for f, s in zip(fast, slow, strict=True):
        assert angle_gap(f.angle, s.angle) < 1e-5
        assert np.allclose(f.translation, s.translation, atol=1e-6)
        assert f.reliable == s.reliable and f.candidates == pytest.approx(s.candidates)
        assert f.residual == pytest.approx(s.residual, rel=1e-6)
    assert angle_gap(fast[1].angle, theta) < 0.5
