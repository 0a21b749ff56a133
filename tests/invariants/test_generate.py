"""The symbolic method against independent oracles: classical formulas, Cayley–Sylvester,
the thesis' printed invariants, and Lie-algebra / group-element verification."""

from __future__ import annotations

import random

import flint
import pytest

from bracketalg.algebra.linalg import rank_exact
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.generate import invariant_space
from bracketalg.invariants.lie import verify_by_group_elements, verify_invariant


def cayley_sylvester(n: int, d: int) -> int:
    """Partitions of nd/2 into at most d parts each at most n, minus those of nd/2 - 1."""
    if (n * d) % 2:
        return 0

    def p(total: int, parts: int, size: int) -> int:
        # partitions of total into at most `parts` parts, each at most `size`
        table = {}

        def rec(t, k, s):
            if t == 0:
                return 1
            if k == 0 or s == 0:
                return 0
            key = (t, k, s)
            if key not in table:
                # largest part j
                table[key] = sum(rec(t - j, k - 1, j) for j in range(1, min(s, t) + 1))
            return table[key]

        return rec(total, parts, size)

    half = n * d // 2
    return p(half, d, n) - (p(half - 1, d, n) if half >= 1 else 0)


def proportional(p, q) -> bool:
    """p = c·q for a non-zero rational c."""
    pd, qd = p.to_dict(), q.to_dict()
    if set(pd) != set(qd) or not pd:
        return False
    e0 = next(iter(pd))
    c = flint.fmpq(pd[e0]) / flint.fmpq(qd[e0])
    return all(flint.fmpq(pd[e]) == c * flint.fmpq(qd[e]) for e in pd)


def single_invariant(kind, n, degree, group="projective"):
    system = FormSystem.of(kind, [n])
    space = invariant_space(system, group, degree)
    assert space.dimension == 1
    return system, space.invariants[0].polynomial


@pytest.mark.parametrize("n", range(2, 9))
def test_dimensions_match_cayley_sylvester(n):
    system = FormSystem.of("binary", [n])
    top = 8 if n <= 6 else 6
    for d in range(1, top + 1):
        space = invariant_space(system, "projective", d)
        assert space.dimension == cayley_sylvester(n, d), (n, d)
        assert len(space.invariants) == space.dimension


@pytest.mark.parametrize("n,d", [(3, 4), (4, 6), (5, 4), (6, 4)])
def test_exhaustive_screening_agrees(n, d):
    """Without a known dimension, screening every tableau finds the same dimension."""
    system = FormSystem.of("binary", [n])
    space = invariant_space(system, "projective", d, use_kernel=False, use_formula=False)
    assert space.dimension_source == "exhaustive"
    assert space.dimension == cayley_sylvester(n, d)


def test_binary_quadratic_and_cubic_discriminants():
    system, inv = single_invariant("binary", 2, 2)
    R = system.ring
    a0, a1, a2 = R.gens()
    assert proportional(inv, R.to_zz_primitive(a1**2 - 4 * a0 * a2))
    system, inv = single_invariant("binary", 3, 4)
    a0, a1, a2, a3 = system.ring.gens()
    # f = a3 x^3 + a2 x^2 y + a1 x y^2 + a0 y^3
    disc = (
        a2**2 * a1**2
        - 4 * a3 * a1**3
        - 4 * a2**3 * a0
        - 27 * a3**2 * a0**2
        + 18 * a3 * a2 * a1 * a0
    )
    assert proportional(inv, system.ring.to_zz_primitive(disc))


def test_binary_quartic_I_and_J():
    system = FormSystem.of("binary", [4])
    a0, a1, a2, a3, a4 = system.ring.gens()
    I = 12 * a0 * a4 - 3 * a1 * a3 + a2**2
    J = 72 * a0 * a2 * a4 - 27 * a0 * a3**2 - 27 * a1**2 * a4 + 9 * a1 * a2 * a3 - 2 * a2**3
    for degree, expected in ((2, I), (3, J)):
        space = invariant_space(system, "projective", degree)
        assert space.dimension == 1
        assert proportional(space.invariants[0].polynomial, system.ring.to_zz_primitive(expected))


def test_ternary_quadratic_determinant():
    system, inv = single_invariant("ternary", 2, 3)
    g = dict(zip(system.coefficient_names, system.ring.gens()))
    m = [
        [2 * g["a20"], g["a11"], g["a10"]],
        [g["a11"], 2 * g["a02"], g["a01"]],
        [g["a10"], g["a01"], 2 * g["a00"]],
    ]
    det = (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )
    assert proportional(inv, system.ring.to_zz_primitive(det))


def test_aronhold_invariants_on_the_hesse_family():
    """On x³ + y³ + z³ + 6m·xyz, S ∝ m − m⁴ and T ∝ 1 − 20m³ − 8m⁶ (Sturmfels, 4.4)."""
    system = FormSystem.of("ternary", [3])
    ctx = flint.fmpq_mpoly_ctx.get(("m",), "lex")
    (m,) = ctx.gens()
    values = {name: ctx.from_dict({}) for name in system.coefficient_names}
    values.update(
        {"a30": ctx.constant(1), "a03": ctx.constant(1), "a00": ctx.constant(1), "a11": 6 * m}
    )
    args = [values[n] for n in system.coefficient_names]
    expected = {4: m - m**4, 6: 1 - 20 * m**3 - 8 * m**6}
    for degree, target in expected.items():
        space = invariant_space(system, "projective", degree)
        assert space.dimension == 1
        poly = space.invariants[0].polynomial
        restricted = system.ring.qq.from_dict(poly.to_dict()).compose(*args, ctx=ctx)
        assert proportional(restricted, target)


THESIS_I3 = (
    "144*a40*a04*a00 - 36*a40*a03*a01 + 12*a40*a02*a02 - 36*a31*a13*a00 + 9*a31*a12*a01"
    " - 6*a31*a11*a02 + 9*a31*a10*a03 + 9*a30*a13*a01 - 6*a30*a12*a02 + 9*a30*a11*a03"
    " - 36*a30*a10*a04 + 12*a22*a22*a00 - 6*a22*a21*a01 + 4*a22*a20*a02 - 6*a22*a12*a10"
    " + 2*a22*a11*a11 + 2*a21*a21*a02 - 6*a21*a20*a03 + 9*a21*a13*a10 - a21*a12*a11"
    " + 12*a20*a20*a04 - 6*a20*a13*a11 + 2*a20*a12*a12"
)
THESIS_I2 = "6*a22**3 - 27*a13*a22*a31 + 81*a04*a31**2 + 81*a13**2*a40 - 216*a04*a22*a40"


def test_thesis_I3_is_abc4():
    """Thesis 3.3.1 prints I3 = [αβγ]⁴ for the ternary quartic (23 terms)."""
    system, inv = single_invariant("ternary", 4, 3)
    expected = system.ring.parse(THESIS_I3)
    assert len(expected.to_dict()) == 23
    assert proportional(inv, system.ring.to_zz_primitive(expected))


def test_thesis_I2_is_an_affine_invariant_of_degree_3():
    """I2 (the binary quartic's J on the leading form) lies in the affine degree-3 space."""
    system = FormSystem.of("ternary", [4])
    space = invariant_space(system, "affine", 3)
    I2 = system.ring.to_zz_primitive(system.ring.parse(THESIS_I2))
    monos = sorted(
        {e for inv in space.invariants for e in inv.polynomial.to_dict()} | set(I2.to_dict())
    )
    rows = [[int(inv.polynomial.to_dict().get(e, 0)) for e in monos] for inv in space.invariants]
    i2_row = [int(I2.to_dict().get(e, 0)) for e in monos]
    assert rank_exact(rows + [i2_row]) == rank_exact(rows) == space.dimension
    weights = {inv.weight for inv in space.invariants}
    assert 6 in weights  # I2 has weight 6 (thesis table 3.1)


def test_euclidean_conic_dimensions():
    system = FormSystem.of("ternary", [2])
    assert [invariant_space(system, "euclidean", d).dimension for d in (1, 2, 3)] == [1, 2, 3]


CASES = [
    ("binary", 4, "projective", 4),
    ("binary", 5, "projective", 8),
    ("binary", 6, "projective", 6),
    ("ternary", 3, "projective", 6),
    ("ternary", 2, "affine", 3),
    ("ternary", 3, "affine", 3),
    ("ternary", 4, "affine", 2),
    ("ternary", 2, "euclidean", 3),
    ("ternary", 3, "euclidean", 2),
    ("quaternary", 2, "projective", 4),
    ("quaternary", 2, "affine", 2),
]


@pytest.mark.parametrize("kind,n,group,top", CASES)
def test_every_invariant_verifies(kind, n, group, top):
    """Lie-algebra annihilation (exact) and random integer group elements (det^w factor)."""
    system = FormSystem.of(kind, [n])
    for d in range(1, top + 1):
        for inv in invariant_space(system, group, d).invariants:
            weight = None if group == "euclidean" else inv.weight
            assert verify_invariant(inv.polynomial, system, group, weight).ok, inv.symbol
            res = verify_by_group_elements(inv.polynomial, system, group, weight, samples=2, seed=d)
            assert res.ok, inv.symbol


def test_joint_invariants_of_two_binary_quadratics():
    """Two binary quadratics: degree (1,1) has the bilinear a0 b2 − a1 b1/2 + a2 b0."""
    system = FormSystem.of("binary", [2, 2])
    space = invariant_space(system, "projective", 2)
    assert space.dimension == 3  # disc(f), disc(g), and the bilinear invariant
    for inv in space.invariants:
        assert verify_invariant(inv.polynomial, system, "projective", inv.weight).ok


def test_seed_changes_nothing_but_the_basis():
    system = FormSystem.of("binary", [6])
    a = invariant_space(system, "projective", 6, seed=1)
    b = invariant_space(system, "projective", 6, seed=2)

    def rows(s):
        return [[int(inv.polynomial.to_dict().get(e, 0)) for e in monos] for inv in s.invariants]

    monos = sorted({e for s in (a, b) for inv in s.invariants for e in inv.polynomial.to_dict()})
    assert rank_exact(rows(a)) == rank_exact(rows(a) + rows(b)) == 3


def test_random_invariant_combinations_verify():
    rng = random.Random(5)
    system = FormSystem.of("binary", [4])
    space = invariant_space(system, "projective", 6)
    combo = sum(
        (rng.randint(-5, 5) * inv.polynomial for inv in space.invariants),
        system.ring.zz.from_dict({}),
    )
    if not combo.is_zero():
        assert verify_invariant(combo, system, "projective", 12).ok


def test_process_pool_gives_the_same_space():
    """Screening on a process pool (the forms and rings must pickle) finds the same space."""
    from concurrent.futures import ProcessPoolExecutor

    system = FormSystem.of("ternary", [3])
    serial = invariant_space(system, "projective", 6, seed=3)
    with ProcessPoolExecutor(max_workers=2) as pool:
        pooled = invariant_space(system, "projective", 6, seed=3, executor=pool, batch_size=4)
    assert pooled.dimension == serial.dimension == 1
    assert proportional(pooled.invariants[0].polynomial, serial.invariants[0].polynomial)


@pytest.mark.parametrize("kind,n,group,degree", [("binary", 5, "projective", 8),
                                                 ("ternary", 3, "projective", 6),
                                                 ("ternary", 4, "affine", 4)])
def test_kernel_coordinates_equal_the_expansion(monkeypatch, kind, n, group, degree):
    """When expansion is refused (term budget), the kernel-coordinate route gives the same
    invariants (same seed, so the same tableaux are kept)."""
    from bracketalg.invariants import umbral

    system = FormSystem.of(kind, [n])
    expanded = invariant_space(system, group, degree, seed=4)
    monkeypatch.setattr(umbral, "DEFAULT_MAX_TERMS", 3)
    via_kernel = invariant_space(system, group, degree, seed=4)
    assert [i.symbol for i in expanded.invariants] == [i.symbol for i in via_kernel.invariants]
    for a, b in zip(expanded.invariants, via_kernel.invariants):
        assert a.polynomial == b.polynomial


def test_kernel_coordinates_survive_singular_draws(monkeypatch):
    """A draw of Waring points with a singular evaluation matrix is redrawn on a wider range
    (entries in [-3, 3] were singular at every draw on the septic's degree 16): here the
    first draws repeat one point, and the invariants still equal the expansion."""
    from bracketalg.invariants import generate, umbral

    system = FormSystem.of("binary", [5])
    expanded = invariant_space(system, "projective", 8, seed=4)
    drawn = generate.random_waring_points
    ranges = []

    def degenerate_first(form, count, rng, bound, rank=None):
        ranges.append(bound)
        pts = drawn(form, count, rng, bound, rank)
        return pts if bound > 12 else [pts[0]] * count

    monkeypatch.setattr(generate, "random_waring_points", degenerate_first)
    monkeypatch.setattr(umbral, "DEFAULT_MAX_TERMS", 3)
    generate.clear_kernel_cache()  # the draws of an earlier test are kept with the kernel
    via_kernel = invariant_space(system, "projective", 8, seed=4)
    assert [b for b in ranges if b < 2**20][:3] == [3, 12, 48]  # (screening: mod-p points)
    for a, b in zip(expanded.invariants, via_kernel.invariants, strict=True):
        assert a.polynomial == b.polynomial


def test_values_mod_the_screen_prime_are_the_exact_values_reduced():
    """The kernel draws' singularity screen (numpy power tables mod a 31-bit prime) against
    flint's exact evaluation, reduced: large coefficients, negative and large points."""
    from bracketalg.invariants import generate

    rng = random.Random(5)
    ctx = flint.fmpz_mpoly_ctx.get(("a", "b", "c"), "degrevlex")
    polys = [ctx.from_dict({tuple(rng.randint(0, 7) for _ in range(3)):
                            rng.randint(-10**30, 10**30) for _ in range(25)}) for _ in range(4)]
    points = [[rng.randint(-10**25, 10**25) for _ in range(3)] for _ in range(6)]
    q = generate._SCREEN_PRIME
    assert generate._values_mod(generate._residues(polys, q), points, q) == [
        [int(f(*pt)) % q for f in polys] for pt in points]


@pytest.mark.parametrize("kind", ["threads", "dask"])
def test_kernel_route_overlapped_on_workers_equals_the_expansion(monkeypatch, request, kind):
    """On an executor of 2 workers the kernel-coordinate tableaux are computed in a thread of
    their own while the expansions run (the kernel's primes on the workers); the invariants
    are those of the serial expansion (a different algorithm)."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from bracketalg.invariants import generate, umbral

    system = FormSystem.of("binary", [5])
    expanded = invariant_space(system, "projective", 8, seed=4)
    monkeypatch.setattr(umbral, "DEFAULT_MAX_TERMS", 3)  # every tableau by the kernel
    generate.clear_kernel_cache()
    threads = []
    job = generate._KernelRoute._job

    def recorded(self, cand):
        threads.append(threading.current_thread().name)
        return job(self, cand)

    monkeypatch.setattr(generate._KernelRoute, "_job", recorded)
    if kind == "threads":
        with ThreadPoolExecutor(2) as pool:
            via_kernel = invariant_space(system, "projective", 8, seed=4, executor=pool)
    else:
        client = request.getfixturevalue("cluster")  # tests/conftest.py
        via_kernel = invariant_space(system, "projective", 8, seed=4, executor=client)
    assert threads and all(t.startswith("bracketalg-kernel") for t in threads)
    for a, b in zip(expanded.invariants, via_kernel.invariants, strict=True):
        assert a.polynomial == b.polynomial
        if b.text is not None:
            assert b.text == system.ring.to_string(b.polynomial)
