"""Generated evaluators against independent oracles: exact rational evaluation (flint), the
classical discriminant a_n^(2n-2) prod (r_i - r_j)^2 from numerical roots, and invariance of
binary-quartic invariants under random linear substitutions."""

from __future__ import annotations

import importlib
import json
import math
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import flint
import numpy as np
import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.codegen import (
    compile_polynomials,
    generate_files,
    generate_source,
    load_evaluator,
    plan_catalog,
    write_evaluator,
)
from bracketalg.evaluators.optimize import UNIT_ROUNDOFF
from bracketalg.invariants.catalog import catalog_from_json, read_catalog
from bracketalg.invariants.forms import FormSystem

SEED = 20261214
HAVE_CC = shutil.which("cc") is not None
try:
    import numba  # noqa: F401

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is optional
    HAVE_NUMBA = False

# Textbook formulas for f = a x^n + b x^(n-1) y + ... written in the raw names a_i of x^i y^(n-i).
QUADRATIC_DISC = "a1**2 - 4*a0*a2"                       # b^2 - 4ac
# b^2c^2 - 4ac^3 - 4b^3d - 27a^2d^2 + 18abcd
CUBIC_DISC = "a2**2*a1**2 - 4*a3*a1**3 - 4*a2**3*a0 - 27*a3**2*a0**2 + 18*a3*a2*a1*a0"
QUARTIC_I = "12*a4*a0 - 3*a3*a1 + a2**2"                 # 12ae - 3bd + c^2
QUARTIC_J = ("72*a4*a2*a0 + 9*a3*a2*a1 - 27*a4*a1**2 - 27*a0*a3**2"
             " - 2*a2**3")                               # 72ace + 9bcd - 27ad^2 - 27eb^2 - 2c^3


def binary_catalog(degree, invariants, absolute=(), group="projective"):
    """Catalog of the binary ``degree``-ic; ``invariants``: id -> (deg, weight, text, symbol)."""
    system = FormSystem.of("binary", [degree])
    data = {
        "schema": "bracketalg.catalog/1",
        "form": {"kind": "binary", "nvars": 2, "degrees": [degree], "variables": ["x", "y"]},
        "group": group,
        "max_degree": max(v[0] for v in invariants.values()),
        "coefficients": {k: list(v) for k, v in system.coefficients.items()},
        "dimensions": {},
        "invariants": [{"id": i, "degree": d, "weight": w, "symbol": s, "polynomial": text,
                        "terms": len(system.ring.parse(text).to_dict())}
                       for i, (d, w, text, s) in invariants.items()],
        "absolute": [{"id": a, "factors": f, "expression": a} for a, f in absolute],
        "provenance": {"seed": SEED},
    }
    return catalog_from_json(data)


def quartic_catalog():
    return binary_catalog(4, {"I": (2, 4, QUARTIC_I, "[ab]^4"),
                              "J": (3, 6, QUARTIC_J, "[ab]^2[bc]^2[ca]^2")},
                          absolute=[("j_ratio", {"I": 3, "J": -2})])


def discriminant(n):
    """Discriminant of the binary n-ic in a0..an (flint resultant: independent of our code)."""
    names = tuple(f"a{i}" for i in range(n + 1))
    ctx = flint.fmpz_mpoly_ctx.get(names + ("x",), "degrevlex")
    g = ctx.gens()
    d = sum(g[i] * g[-1] ** i for i in range(n + 1)).discriminant("x")
    qq = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    return qq.from_dict({e[:-1]: c for e, c in d.to_dict().items()}), names


def exact(poly, row):
    return poly(*[flint.fmpq(*float(v).as_integer_ratio()) for v in row])


def assert_within_bound(poly, values, bounds, X):
    """|computed - exact| <= bound, compared exactly in the rationals."""
    for v, b, row in zip(values, bounds, X, strict=True):
        err = abs(flint.fmpq(*float(v).as_integer_ratio()) - exact(poly, row))
        assert err <= flint.fmpq(*float(b).as_integer_ratio()), (v, b, row)


def root_discriminant(coeffs):
    """a_n^(2n-2) prod_{i<j} (r_i - r_j)^2 for f = sum a_i x^i (numerical roots)."""
    n = len(coeffs) - 1
    r = np.roots(coeffs[::-1])
    prod = 1.0 + 0j
    for i in range(n):
        for j in range(i + 1, n):
            prod *= (r[i] - r[j]) ** 2
    return (coeffs[-1] ** (2 * n - 2) * prod).real


def substitute(coeffs, g):
    """Raw coefficients of f(g00 x + g01 y, g10 x + g11 y), f = sum a_i x^i y^(n-i)."""
    n = len(coeffs) - 1
    lx = np.array([g[0, 1], g[0, 0]])  # x' = g00 x + g01 y in t = x/y: coefficients of t^0, t^1
    ly = np.array([g[1, 1], g[1, 0]])  # y' = g10 x + g11 y
    out = np.zeros(n + 1)
    for i, a in enumerate(coeffs):
        term = np.array([a])
        for _ in range(i):
            term = np.convolve(term, lx)
        for _ in range(n - i):
            term = np.convolve(term, ly)
        out += term
    return out


# --- classical oracles ------------------------------------------------------------------------

def test_discriminants_match_roots_and_exact_evaluation():
    rng = np.random.default_rng(SEED)
    cat = binary_catalog(2, {"D2": (2, 2, QUADRATIC_DISC, "[ab]^2")})
    cat3 = binary_catalog(3, {"D3": (4, 6, CUBIC_DISC, None)})
    for catalog, n in ((cat, 2), (cat3, 3)):
        ev = load_evaluator(catalog)
        X = rng.standard_normal((200, n + 1))
        values = ev.evaluate(X)[:, 0]
        oracle = np.array([root_discriminant(row) for row in X])
        np.testing.assert_allclose(values, oracle, rtol=1e-7, atol=1e-9)
        poly = catalog.polynomials()[ev.INVARIANTS[0]]
        assert_within_bound(poly, values, ev.error_bound(X)[:, 0], X)


def test_quartic_invariants_weights_and_absolute_invariant():
    """I(f∘g) = det(g)^4 I(f), J(f∘g) = det(g)^6 J(f), 4I^3 - J^2 = 27 disc, I^3/J^2 invariant."""
    rng = np.random.default_rng(SEED + 1)
    ev = load_evaluator(quartic_catalog())
    assert ev.INVARIANTS == ("I", "J") and ev.ABSOLUTE == ("j_ratio",)
    X = rng.standard_normal((50, 5))
    G = rng.standard_normal((200, 2, 2))
    G = G[np.abs(np.linalg.det(G)) > 0.5][:50]  # well away from singular substitutions
    Y = np.array([substitute(x, g) for x, g in zip(X, G, strict=True)])
    det = np.linalg.det(G)
    vx, vy = ev.evaluate(X), ev.evaluate(Y)
    # tolerance relative to M = error_bound / GAMMA (the magnitude before cancellation)
    mx, my = ev.error_bound(X) / ev.GAMMA, ev.error_bound(Y) / ev.GAMMA
    for k, w in enumerate((4, 6)):
        tol = 1e-12 * (np.abs(det) ** w * mx[:, k] + my[:, k])
        assert np.all(np.abs(vy[:, k] - det**w * vx[:, k]) <= tol)
    disc = np.array([root_discriminant(x) for x in X])
    np.testing.assert_allclose(4 * vx[:, 0] ** 3 - vx[:, 1] ** 2, 27 * disc, rtol=1e-6,
                               atol=1e-9 * np.abs(vx[:, 1] ** 2).max())
    np.testing.assert_allclose(ev.absolute(Y)[:, 0], ev.absolute(X)[:, 0], rtol=1e-7)
    np.testing.assert_allclose(ev.absolute(X)[:, 0], vx[:, 0] ** 3 / vx[:, 1] ** 2, rtol=1e-14)
    np.testing.assert_array_equal(ev.I(X), vx[:, 0])
    assert "degree 2" in ev.I.__doc__ and "[ab]^4" in ev.I.__doc__


# --- exactness and the stated bound ------------------------------------------------------------

def test_septic_discriminant_within_bound_and_accurate():
    """1,103 terms: every value within the rigorous bound; well-conditioned rows to 1e-13."""
    poly, names = discriminant(7)
    f = compile_polynomials({"D7": poly}, names)
    rng = np.random.default_rng(SEED + 2)
    X = rng.standard_normal((60, len(names)))
    values, bounds = f(X)[:, 0], f.error_bound(X)[:, 0]
    assert_within_bound(poly, values, bounds, X)
    ex = np.array([float(exact(poly, row)) for row in X])
    rel = np.abs(values - ex) / np.abs(ex)
    cond = bounds / np.abs(ex) / f.module.GAMMA[0]  # M / |p|
    assert rel[cond < 100].max() <= 1e-13
    before, after = f.plan.before, f.plan.after
    assert after.flops * 4 < before.flops and after.add <= before.add
    # refinement: flagged rows exactly, correctly rounded; all entries to 1e-13
    refined, flags = f(X, check=True, rtol=1e-13, refine=True)
    assert flags.any() and not flags.all()
    assert np.all(np.abs(refined[:, 0] - ex) <= 1e-13 * np.abs(ex))
    for i in np.flatnonzero(flags[:, 0]):
        e = exact(poly, X[i])
        assert refined[i, 0] == float(Fraction(int(e.p), int(e.q)))


def test_random_3000_term_polynomials_exact_without_recursion_error():
    """Random integer polynomials (3,000 terms, 16 variables) compile flat and stay in bound."""
    rng = np.random.default_rng(SEED + 3)
    nv = 16
    names = tuple(f"c{i}" for i in range(nv))
    ctx = flint.fmpq_mpoly_ctx.get(names, "degrevlex")
    polys = []
    for _ in range(2):
        terms = {}
        while len(terms) < 3000:
            e = np.zeros(nv, dtype=int)
            for v in rng.integers(0, nv, size=rng.integers(1, 7)):
                e[v] += 1
            terms[tuple(int(k) for k in e)] = int(rng.integers(-10**6, 10**6)) or 1
        polys.append(ctx.from_dict(terms))
    f = compile_polynomials(polys, names)
    X = rng.uniform(-2, 2, size=(12, nv))
    values, bounds = f(X), f.error_bound(X)
    for k, p in enumerate(polys):
        assert_within_bound(p, values[:, k], bounds[:, k], X)


def test_rational_and_huge_coefficients():
    ctx = flint.fmpq_mpoly_ctx.get(("u", "v"), "degrevlex")
    u, v = ctx.gens()
    polys = [u / 3 + v / 7 - flint.fmpq(5, 21), (2**60 + 1) * u * v - 3 * v**5, ctx.constant(0)]
    f = compile_polynomials(polys, ("u", "v"), names=["r", "h", "z"])
    X = np.random.default_rng(SEED + 4).standard_normal((40, 2))
    values, bounds = f(X), f.error_bound(X)
    for k in range(2):
        assert_within_bound(polys[k], values[:, k], bounds[:, k], X)
    assert np.all(values[:, 2] == 0)


def test_check_flags_cancellation():
    """b^2 - 4ac at a near-double root is dominated by cancellation; random rows are not."""
    ev = load_evaluator(binary_catalog(2, {"D2": (2, 2, QUADRATIC_DISC, None)}))
    rng = np.random.default_rng(SEED + 5)
    good = rng.uniform(1, 2, size=(20, 3)) * np.array([1, 5, 1])  # b^2 >= 25 > 16 >= 4ac
    bad = np.array([[1.0, 2.0, 1.0 + 1e-12 * k] for k in range(1, 11)])  # b^2 - 4ac = -4e-12 k
    values, flags = ev.evaluate(np.vstack([good, bad]), check=True, rtol=1e-6)
    assert not flags[:20].any() and flags[20:].all()
    # the bound is the a-priori one: gamma_d * (b^2 + 4ac), d the rounding depth
    np.testing.assert_allclose(ev.error_bound(bad)[:, 0], ev.GAMMA[0] * (4 + 4 * bad[:, 2]),
                               rtol=1e-12)
    assert ev.GAMMA[0] < 4 * UNIT_ROUNDOFF


def test_sharing_across_outputs():
    """Equal sub-polynomials are computed once: [p, 2p, p] costs one evaluation plus one mul."""
    poly, names = discriminant(5)
    alone = compile_polynomials([poly], names).plan.after
    three = compile_polynomials([poly, 2 * poly, poly], names).plan.after
    assert three.add == alone.add and three.mul <= alone.mul + 1


# --- standalone modules, backends, provenance --------------------------------------------------

def _run_clean(path, X):
    """Import a generated module in a fresh interpreter in which bracketalg cannot be imported."""
    code = ("import sys, json, importlib.util, numpy as np; sys.modules['bracketalg'] = None\n"
            f"spec = importlib.util.spec_from_file_location('gen', {str(path)!r})\n"
            "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
            f"X = np.array(json.loads({json.dumps(X.tolist())!r}))\n"
            "print(json.dumps({'v': m.evaluate(X).tolist(), 'a': m.absolute(X).tolist(),"
            " 'sha': m.CATALOG_SHA256, 'inv': m.INVARIANTS, 'coef': m.COEFFICIENTS}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


BACKENDS = ["numpy", pytest.param("c", marks=pytest.mark.skipif(not HAVE_CC, reason="no cc")),
            pytest.param("numba", marks=pytest.mark.skipif(not HAVE_NUMBA, reason="no numba"))]


@pytest.mark.parametrize("backend", BACKENDS)
def test_standalone_module_agrees_with_exact(tmp_path, backend):
    cat = quartic_catalog()
    written = write_evaluator(cat, tmp_path / "quartic_eval.py", backend=backend)
    assert (tmp_path / "quartic_eval.py") in written
    X = np.random.default_rng(SEED + 6).standard_normal((37, 5))  # not a multiple of the lanes
    got = _run_clean(tmp_path / "quartic_eval.py", X)
    assert got["sha"] == cat.digest() and tuple(got["inv"]) == ("I", "J")
    assert tuple(got["coef"]) == cat.coefficient_names
    values = np.array(got["v"])
    ref = load_evaluator(cat)
    bounds = ref.error_bound(X)
    for k, p in enumerate(cat.polynomials().values()):
        assert_within_bound(p, values[:, k], bounds[:, k], X)
    np.testing.assert_allclose(np.array(got["a"])[:, 0], values[:, 0] ** 3 / values[:, 1] ** 2,
                               rtol=1e-13)


@pytest.mark.parametrize("backend", BACKENDS[1:])
def test_compiled_backends_agree_with_numpy(backend):
    poly, names = discriminant(5)
    X = np.random.default_rng(SEED + 7).standard_normal((1001, len(names)))
    other = 3 * poly - poly.context().gens()[0] ** 2
    ref = compile_polynomials([poly, other], names)
    f = compile_polynomials([poly, other], names, backend=backend)
    bounds = ref.error_bound(X)
    assert np.all(np.abs(f(X) - ref(X)) <= 2 * bounds)
    np.testing.assert_allclose(f.error_bound(X), bounds, rtol=1e-12)
    assert f(np.empty((0, len(names)))).shape == (0, 2)


@pytest.mark.skipif(not HAVE_CC, reason="no cc")
def test_c_kernels_split_into_chunks(monkeypatch):
    """Values crossing the splits of a long C kernel (through the scratch array) stay exact."""
    # the package re-exports the function render, which shadows the module of that name
    monkeypatch.setattr(importlib.import_module("bracketalg.evaluators.codegen.render"),
                        "C_CHUNK", 7)
    poly, names = discriminant(4)
    f = compile_polynomials([poly, 5 * poly + 1], names, backend="c")
    assert "void k_all_3(" in Path(f.module.__file__).with_suffix(".c").read_text()
    X = np.random.default_rng(SEED + 10).standard_normal((19, len(names)))
    bounds = f.error_bound(X)
    for k, p in enumerate([poly, 5 * poly + 1]):
        assert_within_bound(p, f(X)[:, k], bounds[:, k], X)


def test_module_interface_and_provenance():
    cat = quartic_catalog()
    src = generate_source(cat)
    assert "import bracketalg" not in src and "from bracketalg" not in src
    ev = load_evaluator(cat)
    assert ev is load_evaluator(cat)  # cached by digest
    assert ev.SCHEMA == "bracketalg.catalog/1" and ev.GROUP == "projective"
    assert ev.FORM["degrees"] == (4,) and ev.CATALOG_SHA256 == cat.digest()
    assert ev.DEGREES == {"I": 2, "J": 3}
    assert ev.OPS_AFTER["mul"] + ev.OPS_AFTER["add"] <= ev.OPS_BEFORE["mul"] + ev.OPS_BEFORE["add"]
    with pytest.raises(ValueError, match="shape"):
        ev.evaluate(np.zeros((3, 4)))
    only_j = load_evaluator(cat, ids=["J"])
    assert only_j.INVARIANTS == ("J",) and only_j.ABSOLUTE == ()
    with_abs = load_evaluator(cat, ids=["J"], absolute=True)
    X = np.random.default_rng(SEED + 8).standard_normal((5, 5))
    np.testing.assert_allclose(with_abs.absolute(X), ev.absolute(X), rtol=1e-15)


# --- bad input ---------------------------------------------------------------------------------

def test_bad_input_clear_errors_nothing_written(tmp_path):
    cat = quartic_catalog()
    out = tmp_path / "e.py"
    with pytest.raises(InputError, match="empty selection"):
        write_evaluator(cat, out, ids=[])
    with pytest.raises(SchemaError, match="unknown invariant ids: K"):
        write_evaluator(cat, out, ids=["K"])
    with pytest.raises(InputError, match="unknown backend"):
        write_evaluator(cat, out, backend="fortran")
    reserved = binary_catalog(2, {"evaluate": (2, 2, QUADRATIC_DISC, None)})
    with pytest.raises(SchemaError, match="cannot name a generated function"):
        write_evaluator(reserved, out)
    keyword = binary_catalog(2, {"lambda": (2, 2, QUADRATIC_DISC, None)})
    with pytest.raises(SchemaError, match="keyword"):
        write_evaluator(keyword, out)
    bad_schema = tmp_path / "bad.json"
    bad_schema.write_text(json.dumps({"schema": "bracketalg.catalog/99"}))
    with pytest.raises(SchemaError, match="unknown catalog schema"):
        write_evaluator(bad_schema, out)
    with pytest.raises(InputError, match="absolute"):
        write_evaluator(binary_catalog(2, {"D": (2, 2, QUADRATIC_DISC, None)}), out, absolute=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]
    ctx = flint.fmpq_mpoly_ctx.get(("u", "v"), "degrevlex")
    u, v = ctx.gens()
    with pytest.raises(InputError, match="not among the variables"):
        compile_polynomials([u + v], ("u",))
    with pytest.raises(InputError, match="identifiers"):
        compile_polynomials([u], ("u", "1v"))
    with pytest.raises(InputError, match="empty selection"):
        compile_polynomials([], ("u",))


def test_catalog_text_is_never_embedded():
    """A symbol carrying code is dropped; only validated names and numbers reach the module."""
    evil = 'x"""; import os; os.system("echo pwned"); """'
    cat = binary_catalog(2, {"D": (2, 2, QUADRATIC_DISC, evil)})
    files = generate_files(cat, backend="c")
    for text in files.values():
        assert "pwned" not in text and "a1**2" not in text
    assert plan_catalog(cat).outputs[0].symbol is None


def test_gamma_is_the_stated_constant():
    ev = load_evaluator(binary_catalog(2, {"D": (2, 2, QUADRATIC_DISC, None)}))
    d = round(ev.GAMMA[0] / UNIT_ROUNDOFF)  # g(1+g) ~ d u for small d
    g = d * UNIT_ROUNDOFF / (1 - d * UNIT_ROUNDOFF)
    assert math.isclose(ev.GAMMA[0], g * (1 + g), rel_tol=1e-14)
    assert Fraction(ev.GAMMA[0]) >= Fraction(g) * (1 + Fraction(g))


# --- committed catalogs ------------------------------------------------------------------------

CATALOGS = Path(__file__).resolve().parents[3] / "catalogs"
COMMITTED = [pytest.param(p, id=p.stem, marks=[pytest.mark.slow] if p.stat().st_size > 1e5 else [])
             for p in sorted(CATALOGS.glob("*.json"))]  # large catalogs: --runslow


@pytest.mark.parametrize("path", COMMITTED)
def test_committed_evaluator_is_current_and_within_bound(path):
    """``catalogs/<name>_eval.py`` is what the generator writes today, and its values on random
    rows equal exact evaluation within the stated bound (every invariant)."""
    cat = read_catalog(path)
    committed = path.with_name(path.stem + "_eval.py")
    assert committed.exists(), "run scripts/generate_evaluators.py"
    assert committed.read_text() == generate_source(cat), "stale: rerun generate_evaluators.py"
    ev = load_evaluator(cat)
    X = np.random.default_rng(SEED + 9).standard_normal((4, len(cat.coefficient_names)))
    values, bounds = ev.evaluate(X), ev.error_bound(X)
    polys = cat.polynomials()
    for k, inv_id in enumerate(ev.INVARIANTS):
        assert_within_bound(polys[inv_id], values[:, k], bounds[:, k], X)
