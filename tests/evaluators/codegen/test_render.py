"""Rendering of the backends: C kernels split into translation units compiled in parallel,
OpenMP threads, the C interpreter of large kernels and its switch to the compiled library,
numba's ``prange`` kernels and its refusal of large programs, and the on-disk cache of
rendered catalogs.  Values are checked against exact rational evaluation (python-flint)."""

from __future__ import annotations

import importlib
import shutil
import tempfile
import time
from pathlib import Path

import flint
import numpy as np
import pytest

from bracketalg.errors import TooExpensiveError
from bracketalg.evaluators.codegen import (
    compile_polynomials,
    load_evaluator,
    plan_polynomials,
    render,
)
from bracketalg.invariants.catalog import read_catalog

SEED = 20261219
HAVE_CC = shutil.which("cc") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no cc")
RENDER = importlib.import_module("bracketalg.evaluators.codegen.render")  # the package's
LOAD = importlib.import_module("bracketalg.evaluators.codegen.load")  # names shadow these


def polys():
    """Two quintic-ish polynomials in 4 variables with rational coefficients."""
    ctx = flint.fmpq_mpoly_ctx.get(("w", "x", "y", "z"), "lex")
    w, x, y, z = ctx.gens()
    p = (x - y) ** 5 + flint.fmpq(1, 3) * w * z**4 - 7 * x * y * z * w + 2
    q = (w + x + y + z) ** 4 - (w * x - y * z) ** 2
    return [p, q], ("w", "x", "y", "z")


def exact(ps, X):
    out = np.empty((len(X), len(ps)))
    for i, row in enumerate(X):
        vals = [flint.fmpq(*float(v).as_integer_ratio()) for v in row]
        out[i] = [float(p(*vals)) for p in ps]
    return out


def assert_accurate(values, ex, rtol=1e-12):
    nz = ex != 0
    assert np.all(np.abs(values[nz] - ex[nz]) <= rtol * np.abs(ex[nz]))


@needs_cc
def test_c_translation_units_and_threads(monkeypatch):
    """Tiny functions and translation units (many parts, compiled in parallel and linked):
    values within RTOL of exact ones, and the same bits on 1 and 3 threads."""
    monkeypatch.setattr(RENDER, "C_CHUNK", 9)
    monkeypatch.setattr(RENDER, "C_PART", 30)
    ps, names = polys()
    f = compile_polynomials(ps, names, backend="c")
    assert f.module._C_GROUPS["main"][0] >= 4
    src = Path(f.module.__file__).with_suffix(".c").read_text()
    for group, (nparts, _, _, spans) in f.module._C_GROUPS.items():  # units compiled alone
        assert [src[a:b].split("\n")[0] for a, b in spans] == [
            f"#ifdef BRACKETALG_{group.upper()}_{p}" for p in range(nparts)]
        assert all(src[a:b].rstrip().endswith("#endif") for a, b in spans)
    X = np.random.default_rng(SEED).standard_normal((3001, 4))
    X[:50, 1] = X[:50, 2] * (1 + 1e-9)  # x ~ y: (x - y)^5 cancels
    one, three = f(X, threads=1), f(X, threads=3)
    assert np.array_equal(one, three)
    assert_accurate(one, exact(ps, X))
    raw = compile_polynomials(ps, names, backend="c", checked=False)
    np.testing.assert_array_equal(raw(X, threads=1), raw(X, threads=2))


@needs_cc
def test_large_c_kernels_start_interpreted_then_compiled(monkeypatch):
    """Above C_INTERPRET statements the kernel runs on the C interpreter at once, and on the
    compiled library once the background build is done: both within RTOL of exact values,
    bounds equal up to rounding."""
    monkeypatch.setattr(RENDER, "C_INTERPRET", 10)
    ps, names = polys()
    X = np.random.default_rng(SEED + 1).standard_normal((500, 4))
    ex = exact(ps, X)
    for checked in (True, False):
        f = compile_polynomials(ps, names, backend="c", checked=checked)
        kernel = f.module._k_all
        first, bound = f(X, refine=checked), f.error_bound(X)
        start = time.monotonic()
        while not kernel.ready() and time.monotonic() - start < 120:
            time.sleep(0.05)
        assert kernel.ready()
        assert_accurate(first, ex, 1e-12 if checked else 1e-6)
        np.testing.assert_allclose(f.error_bound(X), bound, rtol=1e-14)
        np.testing.assert_allclose(f(X, refine=checked), first, rtol=1e-12 if checked else 1e-9)
        assert not hasattr(f.module, "_k_1")  # invariants take their column of the main kernel
        np.testing.assert_array_equal(f.module.p1(X), f(X, refine=checked)[:, 1])


@needs_cc
def test_background_compile_can_be_switched_off(monkeypatch, tmp_path):
    """BRACKETALG_CODEGEN_BACKGROUND=0: a kernel above C_INTERPRET statements stays on the
    interpreter (no build started, nothing built in a fresh cache) and is still accurate."""
    monkeypatch.setattr(RENDER, "C_INTERPRET", 10)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    monkeypatch.setenv("BRACKETALG_CODEGEN_BACKGROUND", "0")
    ps, names = polys()
    X = np.random.default_rng(SEED + 2).standard_normal((300, 4))
    f = compile_polynomials(ps, names, backend="c")
    kernel = f.module._k_all
    values = f(X)
    assert kernel.started() and not kernel.building() and not kernel.ready()
    assert not list(tmp_path.rglob("*_kall.so"))
    assert_accurate(values, exact(ps, X))


def test_numba_refuses_large_programs(monkeypatch):
    monkeypatch.setattr(RENDER, "NUMBA_MAX_STATEMENTS", 20)
    ps, names = polys()
    with pytest.raises(TooExpensiveError, match="C backend"):
        render(plan_polynomials(ps, names), "numba")
    assert "py" in render(plan_polynomials(ps, names), "numpy")  # the others still render


def test_numba_prange_kernels_agree_with_exact():
    pytest.importorskip("numba")
    ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
    x, y = ctx.gens()
    ps = [(x - y) ** 3, x * y + 1]
    f = compile_polynomials(ps, ("x", "y"), backend="numba")
    X = np.random.default_rng(SEED + 2).standard_normal((1500, 2))
    X[:20, 0] = X[:20, 1] + 1e-7
    got = f(X, threads=2)
    np.testing.assert_array_equal(got, f(X, threads=1))
    assert_accurate(got, exact(ps, X))


def test_rendered_catalogs_are_cached_on_disk(monkeypatch, tmp_path):
    """A second load of a catalog (a later process) reads the rendered module from the
    per-user cache instead of planning and rendering it again."""
    monkeypatch.setattr(LOAD.tempfile, "gettempdir", lambda: str(tmp_path))
    cat = read_catalog("catalogs/binary3_projective.json")
    first = LOAD._cached_files(cat, "numpy", None, False, True)
    monkeypatch.setattr(LOAD, "generate_files", lambda *a, **k: pytest.fail("re-rendered"))
    assert LOAD._cached_files(cat, "numpy", None, False, True) == first
    LOAD._CACHE.clear()
    m = load_evaluator(cat)
    X = np.random.default_rng(SEED + 3).standard_normal((7, len(cat.coefficient_names)))
    polys_ = cat.polynomials()
    assert_accurate(m.evaluate(X), exact([polys_[i] for i in m.INVARIANTS], X))


@needs_cc
def test_fused_c_kernel_counts_the_entries_beyond_rtol():
    """The compiled kernel returns, with values and bounds, the number of entries whose bound
    exceeds rtol times the value; it is the count numpy finds from those arrays (random rows,
    rows built to cancel, a partial last block, two threads), and the default call that skips
    the acceptance test when it is 0 returns the values the full test returns."""
    ps, names = polys()
    f = compile_polynomials(ps, names, backend="c")
    rng = np.random.default_rng(SEED + 4)
    X = rng.standard_normal((1003, 4))
    X[:40, 1] = X[:40, 2] * (1 + 1e-11)  # (x - y)^5 cancels
    for rtol in (1e-12, 1e-8, 1e-15):
        for threads in (1, 2):
            values, bounds, flagged = f.module._k_all(X, threads, rtol)
            assert flagged == int((~(bounds <= rtol * np.abs(values))).sum())
    assert f.module._k_all(X, 1, 1e-12)[2] >= 40
    good = X[40:][~f(X[40:], check=True)[1].any(axis=1)]
    assert f.module._k_all(good, 1, 1e-12)[2] == 0
    values, flags = f(good, check=True)
    assert not flags.any()
    assert_accurate(values, exact(ps, good))
    values, reason = f(good, refine=False)
    assert not reason.any() and np.array_equal(values, f(good))


@needs_cc
def test_runtime_library_is_shared_by_modules():
    """The interpreters' library is named by its own content hash: two different programs
    load the same file (built once per user), their kernels by the hash of their own C."""
    ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
    x, y = ctx.gens()
    f = compile_polynomials([(x - y) ** 3], ("x", "y"), backend="c")
    g = compile_polynomials([x * y + 1, x**2], ("x", "y"), backend="c")
    src_f = Path(f.module.__file__).with_suffix(".c")
    src_g = Path(g.module.__file__).with_suffix(".c")
    assert f.module._places(src_f, "rt")[1] == g.module._places(src_g, "rt")[1]
    assert f.module._places(src_f, "main")[1] != g.module._places(src_g, "main")[1]
    X = np.array([[1.0 + 2**-40, 1.0]])
    # double-double by the shared library: (2^-40)^3 exactly
    assert f.module._dd(X, f.module._OUT, f.module._DEN)[0, 0] == 2.0**-120
    assert g.module._dd(X, g.module._OUT, g.module._DEN)[0, 1] == (1.0 + 2**-40) ** 2


@needs_cc
def test_fused_c_bound_of_squares_and_constants_is_the_magnitude_program():
    """Squares (whose bound is their own value, no ``abs``) and constant operands (vector
    tables beside each function): on rows with negative entries the fused C kernel's bounds
    are those of the numpy backend (the magnitude program run on ``|C|``, an independent
    path) and bound the actual error against exact rational evaluation."""
    ctx = flint.fmpq_mpoly_ctx.get(("x", "y", "z"), "lex")
    x, y, z = ctx.gens()
    ps = [(x**2 - 3 * y**2) ** 2 * z + 5 * x**2 * y**2 * z - 7 * z**5 + 11 * x**4 * y,
          (x * y) ** 2 * (z**2 - 2 * x * z) ** 2 - 13 * y**6]
    names = ("x", "y", "z")
    f = compile_polynomials(ps, names, backend="c")
    text = render(plan_polynomials(ps, names), "c")["c"].split("#ifdef BRACKETALG_RT_0")[0]
    assert "HIDDEN_DATA vd k_all_0_K[" in text and " * 7.0;" not in text
    ref = compile_polynomials(ps, names, backend="numpy")
    X = -np.abs(np.random.default_rng(SEED + 9).standard_normal((2003, 3)))
    X[::3, 1] *= -1
    values, bounds, _ = f.module._k_all(X, 1, 1e-12)
    np.testing.assert_allclose(bounds, ref.error_bound(X), rtol=1e-13)
    ex = exact(ps, X)
    assert np.all(np.abs(values - ex) <= bounds)
    raw = compile_polynomials(ps, names, backend="c", checked=False)
    np.testing.assert_allclose(raw(X), ex, rtol=1e-9)


@needs_cc
def test_refinement_runs_on_the_threads_asked_for(monkeypatch):
    """The double-double refinement of the flagged rows gets the caller's ``threads`` (it
    used all cores whatever was asked); the refined values are the same bits on 1 and 2
    threads and within RTOL of the exact ones."""
    ps, names = polys()
    f = compile_polynomials(ps, names, backend="c")
    X = np.random.default_rng(SEED + 11).standard_normal((9000, 4))
    X[:, 1] = X[:, 2] * (1 + 1e-10)  # (x - y)^5 cancels on every row
    seen = []
    dd = f.module._dd
    monkeypatch.setattr(f.module, "_dd", lambda *a: seen.append(a[3]) or dd(*a))
    one, flags = f(X, threads=1, check=True)
    two = f(X, threads=2)
    assert flags.sum() > 100 and seen == [1, 2]
    assert np.array_equal(one, two)
    assert_accurate(one[:300], exact(ps, X[:300]))
