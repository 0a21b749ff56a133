"""The runtime of checked evaluators: every value of the default call within RTOL of exact
rational evaluation (python-flint) on random rows and on rows built to cancel, the
double-double stage before the exact one, the NaN + reason mask of ``refine=False``, and the
double-double interpreters (numpy and C) against exact values and their stated bound."""

from __future__ import annotations

import shutil

import flint
import numpy as np
import pytest

from bracketalg.evaluators.codegen import compile_polynomials

SEED = 20261218
HAVE_CC = shutil.which("cc") is not None
BACKENDS = ["numpy", pytest.param("c", marks=pytest.mark.skipif(not HAVE_CC, reason="no cc"))]
NAMES = ("a0", "a1", "a2", "a3", "a4")


def quartic_discriminant():
    """The discriminant of a0 + a1 t + ... + a4 t^4 (flint resultant), and its ring."""
    ctx = flint.fmpz_mpoly_ctx.get(NAMES + ("t",), "degrevlex")
    g = ctx.gens()
    d = sum(g[i] * g[-1] ** i for i in range(5)).discriminant("t")
    qq = flint.fmpq_mpoly_ctx.get(NAMES, "degrevlex")
    return qq.from_dict({e[:-1]: c for e, c in d.to_dict().items()}), qq


def exact(poly, X):
    """Exact values at the float rows (flint rationals), rounded once."""
    return np.array([float(poly(*[flint.fmpq(*float(v).as_integer_ratio()) for v in row]))
                     for row in X])


def cancelling_rows(rng, n, smallest=-7, zeros=True):
    """Coefficients of (t - r)(t - r - e)(t - s)(t - w) with tiny e: the discriminant, a
    product of squared root differences, cancels about 2 log10(1/e) digits; e spans
    10^smallest ... 1e-2.  With ``zeros``, every tenth row has dyadic roots and e = 0, so
    that its float coefficients have an exact double root (an exact zero)."""
    rows = []
    for k in range(n):
        if zeros and k % 10 == 0:
            r, s, w = rng.integers(-16, 17, 3) / 8.0
            c = np.polynomial.polynomial.polyfromroots([r, r, s, w]) * 2.0 ** rng.integers(-3, 4)
        else:
            r, s, w = rng.uniform(-2, 2, 3)
            e = 10.0 ** rng.uniform(smallest, -2)
            c = np.polynomial.polynomial.polyfromroots([r, r + e, s, w]) * rng.uniform(0.5, 2)
        rows.append(c)
    return np.array(rows)


@pytest.fixture(scope="module")
def disc():
    return quartic_discriminant()


@pytest.mark.parametrize("backend", BACKENDS)
def test_default_call_meets_rtol_on_random_and_cancelling_rows(disc, backend):
    poly, qq = disc
    f = compile_polynomials({"D": poly}, NAMES, backend=backend)
    rng = np.random.default_rng(SEED)
    X = np.vstack([rng.standard_normal((200, 5)), cancelling_rows(rng, 120)])
    ex = exact(poly, X)
    got = f(X)[:, 0]
    zero = ex == 0
    assert zero.sum() >= 10 and np.all(got[zero] == 0)  # exact zeros come back exactly
    rel = np.abs(got[~zero] - ex[~zero]) / np.abs(ex[~zero])
    assert rel.max() <= f.module.RTOL
    # the raw kernel is far off on the same rows: the test rows do cancel
    raw = compile_polynomials({"D": poly}, NAMES, backend=backend, checked=False)(X)[:, 0]
    assert np.max(np.abs(raw[~zero] - ex[~zero]) / np.abs(ex[~zero])) > 1e-6


def test_double_double_stage_precedes_the_exact_one(disc, monkeypatch):
    """Entries whose float64 bound is up to 1e-3 relative (well beyond float64, far within
    double-double) are settled in double-double arithmetic; exact zeros (no relative bound can
    hold) reach the exact stage, and come back exactly zero."""
    poly, _ = disc
    m = compile_polynomials({"D": poly}, NAMES).module
    sent = []
    exact_row = m._exact_row
    monkeypatch.setattr(m, "_exact_row", lambda row, *a: sent.append(row.copy())
                        or exact_row(row, *a))
    X = cancelling_rows(np.random.default_rng(SEED + 1), 60)
    values, refined = m.evaluate(X, check=True)
    ex = exact(poly, X)
    assert refined.sum() >= 30  # most rows needed more than float64
    sent_rows = {tuple(r) for r in sent}
    with np.errstate(divide="ignore"):
        relbound = m.error_bound(X)[:, 0] / np.abs(ex)
    for i, row in enumerate(X):
        if ex[i] == 0:
            assert tuple(row) in sent_rows and values[i, 0] == 0
        elif relbound[i] <= 1e-3:
            assert tuple(row) not in sent_rows
    assert np.sum(ex == 0) == 6 and np.sum((relbound > m.RTOL) & (relbound <= 1e-3)) >= 10
    nz = ex != 0
    assert np.all(np.abs(values[nz, 0] - ex[nz]) <= m.RTOL * np.abs(ex[nz]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_refine_false_returns_nan_with_the_reason(disc, backend):
    poly, _ = disc
    m = compile_polynomials({"D": poly}, NAMES, backend=backend).module
    rng = np.random.default_rng(SEED + 2)
    X = np.vstack([rng.standard_normal((50, 5)), cancelling_rows(rng, 30)])
    X[3, 2] = np.inf
    X[4, 0] = np.nan
    values, reason = m.evaluate(X, refine=False)
    raw = compile_polynomials({"D": poly}, NAMES, backend=backend, checked=False).module
    bound, rawv = raw.error_bound(X)[:, 0], raw.evaluate(X)[:, 0]
    with np.errstate(invalid="ignore"):
        flagged = ~(bound <= m.RTOL * np.abs(rawv))
    assert np.array_equal(np.isnan(values[:, 0]), flagged)
    assert reason[3, 0] == reason[4, 0] == m.NONFINITE
    assert set(reason[flagged, 0]) <= {m.CANCELLATION, m.NONFINITE}
    assert np.all(reason[~flagged, 0] == m.OK)
    ok = ~flagged
    ex = exact(poly, X[ok])
    assert np.all(np.abs(values[ok, 0] - ex) <= m.RTOL * np.abs(ex))
    with pytest.raises(ValueError, match="rtol"):
        m.evaluate(X, rtol=1e-17)


@pytest.mark.parametrize("backend", BACKENDS)
def test_double_double_values_within_their_bound(disc, backend):
    """``_dd`` (numpy interpreter, or dd_eval in C) against exact values: the error is within
    the stated double-double bound (``_RATIO`` times the float64 bound) plus the final
    rounding, and far below float64 accuracy."""
    poly, _ = disc
    m = compile_polynomials({"D": poly}, NAMES, backend=backend).module
    rng = np.random.default_rng(SEED + 3)
    X = np.vstack([rng.standard_normal((40, 5)), cancelling_rows(rng, 40)])
    dd = m._dd(X, m._OUT, m._DEN)[:, 0]
    ex = exact(poly, X)
    bound = m.error_bound(X)[:, 0] * m._RATIO[0] + 4 * 2.0**-53 * np.abs(ex)
    assert np.all(np.abs(dd - ex) <= bound)
    assert np.all(np.abs(dd - ex) <= 1e-14 * m.error_bound(X)[:, 0] + 4 * 2.0**-53 * np.abs(ex))


@pytest.mark.skipif(not HAVE_CC, reason="no cc")
def test_compiled_double_double_kernel_equals_the_interpreter(disc):
    """A small C module refines through a straight-line double-double kernel (built in the
    background at the first refinement; the interpreter dd_eval until then): the same
    operation sequences (up to where the compiler contracts a cross product into an FMA),
    within the stated bound of exact values, and agreeing with the interpreter far beyond
    float64."""
    poly, _ = disc
    m = compile_polynomials({"D": poly}, NAMES, backend="c").module
    assert m._DD_ALL is not None and "dd" in m._C_GROUPS
    rng = np.random.default_rng(SEED + 4)
    X = np.vstack([rng.standard_normal((41, 5)), cancelling_rows(rng, 40)])
    interpreted = m._dd_c(X, m._OUT, m._DEN, 1, False)
    m._dd(X, m._OUT, m._DEN)
    assert not m._DD_ALL.started()  # a few rows to refine: the interpreter, no compiler
    m._library("dd")  # build it now
    compiled = m._bind_dd(1)(X, 2)
    ex = exact(poly, X)
    bound = m.error_bound(X)[:, 0] * m._RATIO[0] + 4 * 2.0**-53 * np.abs(ex)
    assert np.all(np.abs(compiled[:, 0] - ex) <= bound)
    assert np.all(np.abs(compiled - interpreted)[:, 0] <= 2 * bound)
    assert np.mean(compiled == interpreted) > 0.5
    m._DD_ALL(X[:2], 1)  # the tiered kernel finds the built library and switches
    assert m._DD_ALL.ready()
    values = m.evaluate(X)[:, 0]
    nz = ex != 0
    assert np.all(np.abs(values[nz] - ex[nz]) <= m.RTOL * np.abs(ex[nz]))
