"""Pose estimators: the derived equations are checked exactly (rational rotations from
Pythagorean triples, the thesis' published conic formula), the generated code against flint's
exact evaluation, and the estimators by exact recovery of random transformations."""

from __future__ import annotations

import flint
import numpy as np
import pytest
import sympy

from bracketalg.datasets import glyph_contours
from bracketalg.errors import InputError
from bracketalg.evaluators import ImplicitPolynomial, estimate_pose, fit_implicit
from bracketalg.evaluators.fitting import monomial_exponents
from bracketalg.evaluators.pose import _stationary_ev, rotate_form, rotation_stability
from bracketalg.evaluators.pose_derivation import derive_nonuniform, derive_rotation

SEED = 7


def rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def exact_rotated_form(a, c, s):
    """Exact coefficients of a(R^T x) for R = [[c, -s], [s, c]] (rational c, s)."""
    n = len(a) - 1
    X, Y = sympy.symbols("X Y")
    form = sum(a[i] * (c * X + s * Y) ** (n - i) * (-s * X + c * Y) ** i for i in range(n + 1))
    poly = sympy.Poly(sympy.expand(form), X, Y)
    return [poly.coeff_monomial(X ** (n - i) * Y**i) for i in range(n + 1)]


def flint_value(poly, names, values):
    """Exact value of a flint polynomial at rational values (independent of the codegen)."""
    ctx = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    q = ctx.from_dict({e: flint.fmpq(int(c)) for e, c in poly.to_dict().items()})
    return q(*[flint.fmpq(int(sympy.Rational(v).p), int(sympy.Rational(v).q)) for v in values])


@pytest.mark.parametrize("n", [2, 3, 4, 5])
def test_equations_vanish_exactly_at_the_true_rotation(n):
    """With cos = 3/5, sin = 4/5 (k = 4/3) the scale-free equations, the stationary
    equation and the elimination closed form are exact at k."""
    rng = np.random.default_rng(SEED + n)
    d = derive_rotation(n)
    a = [sympy.Rational(int(v)) for v in rng.integers(-9, 10, size=n + 1)]
    c, s = sympy.Rational(3, 5), sympy.Rational(4, 5)
    b = [3 * v for v in exact_rotated_form(a, c, s)]  # an arbitrary scale factor
    k = s / c
    values = a + b + [k]
    for eq in d.pairwise:
        assert flint_value(eq, d.ring.names, values) == 0
    G = sum(flint_value(g, d.ring.names, values) * flint.fmpq(4, 3) ** j
            for j, g in enumerate(d.stationary))
    assert G == 0
    D0, D1 = (flint_value(p, d.ring.names, values) for p in d.elimination)
    assert D1 != 0 and -D0 / D1 == flint.fmpq(4, 3)
    E0, E1 = (flint_value(p, d.ring.names, values) for p in d.elimination_cot)
    assert E1 != 0 and -E0 / E1 == flint.fmpq(3, 4)


def test_conic_closed_form_is_the_thesis_formula():
    """Thesis (4.4): k = -(a20+a02)(b11 a02 + b20 a11 - b02 a11 - b11 a20) / (2 b20 a20^2 -
    2 a02 b20 a20 + b20 a11^2 - 2 b02 a02 a20 + a20 b11 a11 + 2 b02 a02^2 + b11 a02 a11 +
    a11^2 b02)."""
    d = derive_rotation(2)
    a20, a11, a02, b20, b11, b02, k = sympy.symbols(d.ring.names)
    num = -(a20 + a02) * (b11 * a02 + b20 * a11 - b02 * a11 - b11 * a20)
    den = (2 * b20 * a20**2 - 2 * a02 * b20 * a20 + b20 * a11**2 - 2 * b02 * a02 * a20
           + a20 * b11 * a11 + 2 * b02 * a02**2 + b11 * a02 * a11 + a11**2 * b02)
    D0, D1 = (d.ring.to_sympy(p) for p in d.elimination)
    assert sympy.expand(-D0 * den - num * D1) == 0


def test_nonuniform_equation_vanishes_exactly():
    n = 4
    ring, tan_eq, mirror_eq = derive_nonuniform(n)
    assert len(tan_eq) - 1 == 2 * n  # degree 2n in k
    rng = np.random.default_rng(SEED)
    a = [sympy.Rational(int(v)) for v in rng.integers(-9, 10, size=n + 1)]
    s1, s2 = sympy.Rational(3, 2), sympy.Rational(2, 3)
    stretched = [a[i] * s1 ** -(n - i) * s2**-i for i in range(n + 1)]  # a o diag(s1, s2)^-1
    b = exact_rotated_form(stretched, sympy.Rational(5, 13), sympy.Rational(12, 13))
    k = sympy.Rational(12, 5)
    for eq in (tan_eq, mirror_eq):
        total = sum(flint_value(p, ring.names, a + b + [0]) * flint.fmpq(12, 5) ** j
                    for j, p in enumerate(eq))
        assert total == 0, k


def test_generated_code_matches_exact_evaluation():
    d = derive_rotation(4)
    rng = np.random.default_rng(SEED)
    row = [sympy.Rational(int(v), 7) for v in rng.integers(-20, 20, size=11)]
    got = _stationary_ev(4)(np.array([[float(v) for v in row]]))[0]
    want = [float(flint_value(p, d.ring.names, row)) for p in d.stationary + d.stationary_cot]
    assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))


def random_poly(n, rng):
    return ImplicitPolynomial(2, n, rng.normal(size=len(monomial_exponents(2, n))))


@pytest.mark.parametrize(
    "n", [2, 3, 4, 5, *(pytest.param(n, marks=pytest.mark.slow) for n in (6, 7))]
)
@pytest.mark.parametrize("estimator", ["stationary", "elimination"])
def test_exact_recovery_euclidean(n, estimator):
    rng = np.random.default_rng(SEED + 10 * n)
    for theta in rng.uniform(0, 2 * np.pi, size=4):
        f = random_poly(n, rng)
        t = rng.normal(size=2) * 3
        g = f.transformed(rotation(theta), t) * rng.uniform(0.5, 2)
        p = estimate_pose(f, g, estimator=estimator)
        period = np.pi if n == 2 else 2 * np.pi
        err = (p.angle - theta) % period
        assert min(err, period - err) < 1e-9
        assert p.half_turn_resolved == (n != 2)
        if n != 2:
            assert np.allclose(p.translation, t, atol=1e-9)


def test_exact_recovery_similarity_and_nonuniform():
    rng = np.random.default_rng(SEED)
    for n in (3, 4):
        f = random_poly(n, rng)
        theta, s, t = 2.2, 1.7, np.array([1.0, -2.0])
        g = f.transformed(s * rotation(theta), t) * s  # a 3L fit scales like the distance
        p = estimate_pose(f, g, group="similarity")
        assert abs(p.angle - theta) < 1e-9 and np.allclose(p.scale, s, rtol=1e-9)
        assert np.allclose(p.translation, t, atol=1e-9)
        s1, s2 = 2.0, 0.8
        L = rotation(theta) @ np.diag([s1, s2])
        g = f.transformed(L, t) * np.sqrt(s1 * s2)
        p = estimate_pose(f, g, group="nonuniform")
        assert abs(p.angle - theta) < 1e-7
        assert np.allclose(p.scale, (s1, s2), rtol=1e-7)
        assert np.allclose(p.translation, t, atol=1e-6)


def test_stability_flags_a_near_circular_leading_form():
    rng = np.random.default_rng(SEED)
    circle = ImplicitPolynomial.from_coefficients(
        {(4, 0): 1, (2, 2): 2, (0, 4): 1, (1, 0): 0.3, (0, 0): -1}
    )
    g = circle.transformed(rotation(0.5), [1.0, 0.0])
    p = estimate_pose(circle, g)
    assert not p.reliable and np.isnan(p.angle)
    # an annulus-like quartic (x^2 + y^2)^2 - 3 (x^2 + y^2) + 1 is rotation invariant: the
    # angle is undefined, the translation is not
    ring = ImplicitPolynomial.from_coefficients(
        {(4, 0): 1, (2, 2): 2, (0, 4): 1, (2, 0): -3, (0, 2): -3, (0, 0): 1}
    )
    p = estimate_pose(ring, ring.transformed(rotation(1.0), [2.0, -1.0]))
    assert np.isnan(p.angle) and not p.reliable and np.allclose(p.translation, [2.0, -1.0])
    for eps, reliable in ((1e-3, False), (0.5, True)):
        values = circle.values + eps * rng.normal(size=len(circle.values))
        f = ImplicitPolynomial(2, 4, values)
        p = estimate_pose(f, f.transformed(rotation(0.5), [1.0, 0.0]))
        assert p.reliable is reliable, (eps, p.stability)


def test_stability_is_the_derivative_of_the_estimate():
    """|d theta / d b| from the generated implicit derivative vs. finite differences."""
    rng = np.random.default_rng(SEED)
    a = rng.normal(size=5)
    a /= np.sqrt(np.sum(a**2 / [1, 4, 6, 4, 1]))
    theta = 0.7
    b = rotate_form(a, theta)
    grad = []
    for i in range(5):
        db = np.zeros(5)
        db[i] = 1e-6
        fa = ImplicitPolynomial(2, 4, np.r_[a, np.zeros(10)])
        up = estimate_pose(fa, ImplicitPolynomial(2, 4, np.r_[b + db, np.zeros(10)]))
        down = estimate_pose(fa, ImplicitPolynomial(2, 4, np.r_[b - db, np.zeros(10)]))
        diff = (up.angle - down.angle + np.pi / 2) % np.pi - np.pi / 2
        grad.append(diff / 2e-6)
    full = rotation_stability(a, b, theta)
    # the full figure includes d/da; it must dominate the b-part found numerically
    assert np.linalg.norm(grad) <= full * (1 + 1e-4)
    assert np.linalg.norm(grad) > 0.2 * full


def test_contour_pose_with_missing_data():
    pts = glyph_contours("R", n_points=300)[("DejaVu Sans", "R")]
    theta = np.radians(80.0)
    centre = pts.mean(axis=0)
    moved = (pts - centre) @ rotation(theta).T + centre + [5.0, -3.0]
    t_true = centre + [5.0, -3.0] - rotation(theta) @ centre
    keep = np.roll(moved, -40, axis=0)[:-15]  # 5% missing
    rms = np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1)))
    p = estimate_pose(pts, keep, fit_options={"closed": None})
    assert abs(p.degrees - 80.0) < 2.0 and p.half_turn_resolved and p.reliable
    r = estimate_pose(pts, keep, refine=True)
    assert abs(r.degrees - 80.0) < 0.5
    assert np.linalg.norm(r.translation - t_true) < 0.015 * rms


def test_polynomials_only_pose_under_occlusion():
    """Without points: rotation, half turn and the thesis' weighted translation, which does
    better than the degree n-1 part alone."""
    from bracketalg.evaluators._pose_verify import _translation
    from bracketalg.evaluators.pose import DEFAULT_FIT_C

    pts = glyph_contours("R", n_points=300)[("DejaVu Sans", "R")]
    theta, centre = np.radians(80.0), pts.mean(axis=0)
    rms = np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1)))
    moved = (pts - centre) @ rotation(theta).T + centre + [5.0, -3.0]
    t_true = centre + [5.0, -3.0] - rotation(theta) @ centre
    model = fit_implicit(pts, 4, c=DEFAULT_FIT_C)
    data = fit_implicit(np.roll(moved, -40, axis=0)[:-15], 4, closed=False, c=DEFAULT_FIT_C)
    p = estimate_pose(model, data)
    assert abs(p.degrees - 80.0) < 2.0 and p.half_turn_resolved
    linear, _mu, _res = _translation(model, data, rotation(p.angle))
    assert np.linalg.norm(p.translation - t_true) < np.linalg.norm(linear - t_true)
    assert np.linalg.norm(p.translation - t_true) < 0.1 * rms


def test_contour_groups_exact_without_occlusion():
    """On an exactly transformed contour the closed forms (Euclidean, similarity: 3L fits are
    similarity covariant) and the refined non-uniform estimate return the transformation."""
    pts = glyph_contours("P", n_points=300)[("DejaVu Sans", "P")]
    theta, t = np.radians(130.0), np.array([20.0, -5.0])
    cases = (("euclidean", np.eye(2), False), ("similarity", 1.7 * np.eye(2), False),
             ("nonuniform", np.diag([1.5, 0.8]), True))
    for group, D, refine in cases:
        p = estimate_pose(pts, pts @ (rotation(theta) @ D).T + t, group=group, refine=refine)
        assert abs(p.angle - theta) < 1e-6, group
        assert np.allclose(p.scale, np.diag(D), rtol=1e-6)
        assert np.allclose(p.translation, t, atol=1e-5)


def test_bad_pose_input():
    rng = np.random.default_rng(SEED)
    with pytest.raises(InputError, match="same degree"):
        estimate_pose(random_poly(2, rng), random_poly(4, rng))
    with pytest.raises(InputError, match="unknown group"):
        estimate_pose(random_poly(4, rng), random_poly(4, rng), group="projective")
    with pytest.raises(InputError, match="affine pose needs the model contour"):
        estimate_pose(random_poly(4, rng), random_poly(4, rng), group="affine")
    with pytest.raises(InputError, match="leading form is zero"):
        estimate_pose(random_poly(4, rng), ImplicitPolynomial(2, 4, np.r_[np.zeros(5), 1:11]))
    sphere = fit_implicit(np.random.default_rng(1).normal(size=(60, 3)), 2, check_simple=False)
    with pytest.raises(InputError, match="3D pose needs a surface"):
        estimate_pose(random_poly(2, rng), sphere)


def test_rotation_candidates_are_the_stationary_points_once():
    """Each stationary point of ``<b, R(theta) a>`` (located by sign changes of its
    derivative on a fine grid of [0, pi): the form changes at most its sign over a half turn)
    appears once among the tan/cot candidates."""
    from bracketalg.evaluators.fitting import bombieri_weights
    from bracketalg.evaluators.pose import rotation_candidates

    rng = np.random.default_rng(SEED)
    for n in (2, 3, 4):
        w = bombieri_weights(n)
        for _ in range(5):
            a, b = rng.normal(size=n + 1), rng.normal(size=n + 1)
            grid = np.linspace(0.0, np.pi, 4001)[:-1]
            F = np.array([np.sum(w * rotate_form(a, t) * b) for t in grid])
            dF = np.gradient(F)
            crossings = grid[:-1][np.sign(dF[:-1]) != np.sign(dF[1:])]
            thetas, degenerate = rotation_candidates(a, b)
            assert not degenerate
            found = np.sort(np.mod(thetas, np.pi))
            assert len(found) == len(crossings), (n, found, crossings)
            gap = np.abs(found[:, None] - crossings[None, :])
            assert np.all(np.min(np.minimum(gap, np.pi - gap), axis=1) < 2e-3)


@pytest.mark.parametrize("path", ["numba", "numpy"])
def test_batched_translation_registration(path, monkeypatch):
    """Several candidate linear parts registered together (the numba loop, or the numpy
    batched Gauss-Newton): the true one recovers the exact translation, and each result is a
    least-squares optimum (scipy's solver as the oracle)."""
    from scipy.optimize import least_squares

    from bracketalg.evaluators import _pose_verify
    from bracketalg.evaluators._pose_verify import _register_translation

    if path == "numba":
        pytest.importorskip("numba", reason="numba not installed: the numpy path is used")
    else:
        monkeypatch.setattr(_pose_verify, "numba_kernels", lambda load=True: None)

    rng = np.random.default_rng(SEED)
    model = random_poly(4, rng)
    pts = rng.normal(size=(120, 2))
    t_true = np.array([0.7, -0.4])
    data = pts @ rotation(0.9).T + t_true
    Ls = np.stack([rotation(0.9), rotation(0.95), 1.1 * rotation(0.85)])
    target = model(pts)
    ts = _register_translation(model, data, Ls, start=t_true + 0.05, iterations=60, tol=1e-13,
                               target=target)
    assert np.allclose(ts[0], t_true, atol=1e-9)
    for L, t in zip(Ls, ts, strict=True):
        def residual(tt, L=L):
            return model(np.linalg.solve(L, (data - tt).T).T) - target

        ref = least_squares(residual, t_true + 0.05, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        assert np.sum(residual(t) ** 2) <= np.sum(ref.fun**2) * (1 + 1e-8) + 1e-20
