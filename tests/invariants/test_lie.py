"""Lie-algebra verification and the kernel method, against independent oracles: the
Cayley–Sylvester formula (implemented here), the published table of dimensions, textbook
formulas for classical invariants, exact substitution by random group elements, and the
correspondence between affine invariants and joint invariants with the line at infinity."""

from __future__ import annotations

import random
import re
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from itertools import permutations

import flint
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bracketalg.errors import InputError
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.lie import (
    kernel_dimensions,
    kernel_invariant_space,
    lie_operators,
    polarization,
    transform_coefficients,
    verify_by_group_elements,
    verify_invariant,
)

# ------------------------------------------------------------------------------------------
# Oracles written out in the test


@lru_cache(maxsize=None)
def partitions_in_box(total: int, parts: int, largest: int) -> int:
    """Partitions of ``total`` into at most ``parts`` parts, each at most ``largest``."""
    if total == 0:
        return 1
    if total < 0 or parts == 0 or largest == 0:
        return 0
    # either no part equals ``largest``, or remove one part of size ``largest``
    return partitions_in_box(total, parts, largest - 1) + partitions_in_box(
        total - largest, parts - 1, largest
    )


def cayley_sylvester(n: int, d: int) -> int:
    """Dimension of the degree-d invariants of the binary n-ic."""
    if (n * d) % 2:
        return 0
    w = n * d // 2
    return partitions_in_box(w, d, n) - partitions_in_box(w - 1, d, n)


def gens(system: FormSystem) -> dict[str, flint.fmpz_mpoly]:
    return dict(zip(system.coefficient_names, system.ring.gens("zz"), strict=True))


def leibniz_det(m):
    """The determinant of a square matrix of polynomials by the Leibniz formula."""
    n = len(m)
    total = 0
    for perm in permutations(range(n)):
        inversions = sum(perm[i] > perm[j] for i in range(n) for j in range(i + 1, n))
        term = (-1) ** inversions
        for i in range(n):
            term = term * m[i][perm[i]]
        total = total + term
    return total


def quadric_determinant(nvars: int):
    """det of the symmetric matrix 2Q of the quadratic form Σ a_e x^e (a_ii doubled)."""
    system = FormSystem.of(nvars, [2])
    form, a = system.forms[0], gens(system)

    def unit(i):
        return tuple(int(t == i) for t in range(nvars))

    def entry(i, j):
        e = tuple(u + v for u, v in zip(unit(i), unit(j), strict=True))
        c = a[form.coefficient_name(e)]
        return 2 * c if i == j else c

    return system, leibniz_det([[entry(i, j) for j in range(nvars)] for i in range(nvars)])


def linear_forms_determinant(nvars: int):
    system = FormSystem.of(nvars, [1] * nvars)
    a = gens(system)
    rows = []
    for f in system.forms:
        rows.append(
            [a[f.coefficient_name(tuple(int(t == i) for t in range(nvars)))] for i in range(nvars)]
        )
    return system, leibniz_det(rows)


def classical():
    """(name, system, polynomial, weight) from textbook formulas."""
    out = []
    s = FormSystem.of("binary", [2])
    a = gens(s)
    out.append(("quadratic discriminant", s, a["a1"] ** 2 - 4 * a["a0"] * a["a2"], 2))
    s = FormSystem.of("binary", [3])
    a = gens(s)
    A, B, C, D = a["a3"], a["a2"], a["a1"], a["a0"]  # A x^3 + B x^2 y + C x y^2 + D y^3
    disc = B**2 * C**2 - 4 * A * C**3 - 4 * B**3 * D - 27 * A**2 * D**2 + 18 * A * B * C * D
    out.append(("cubic discriminant", s, disc, 6))
    s = FormSystem.of("binary", [4])
    a = gens(s)
    # test vectors of symbolic_method.md
    out.append(("quartic I", s, 12 * a["a0"] * a["a4"] - 3 * a["a1"] * a["a3"] + a["a2"] ** 2, 4))
    out.append(
        (
            "quartic J",
            s,
            72 * a["a0"] * a["a2"] * a["a4"]
            - 27 * a["a0"] * a["a3"] ** 2
            - 27 * a["a1"] ** 2 * a["a4"]
            + 9 * a["a1"] * a["a2"] * a["a3"]
            - 2 * a["a2"] ** 3,
            6,
        )
    )
    for k in (3, 4):
        s, det = quadric_determinant(k)
        out.append((f"{k}x{k} quadric determinant", s, det, 2))
        s, det = linear_forms_determinant(k)
        out.append((f"{k}x{k} determinant of linear forms", s, det, 1))
    return out


CLASSICAL = classical()
IDS = [c[0] for c in CLASSICAL]


# ------------------------------------------------------------------------------------------
# The operators


def test_polarization_matches_the_substitution_derivative():
    """D_ij a_e is the coefficient of x^e in x_i ∂f/∂x_j (computed on the generic form)."""
    system = FormSystem.of("ternary", [3, 1])
    ctx = flint.fmpz_mpoly_ctx.get(system.coefficient_names + system.variables, "lex")
    g = ctx.gens()
    ncoef = len(system.coefficient_names)
    a, x = g[:ncoef], g[ncoef:]
    generic = []
    for form, sl in zip(system.forms, system.coefficient_slices(), strict=True):
        f = sum(
            (c * _monomial(x, e) for c, e in zip(a[sl], form.exponents, strict=True)),
            ctx.from_dict({}),
        )
        generic.append((form, sl, f))
    ring = system.ring
    for i in range(3):
        for j in range(3):
            op = polarization(system, i, j)
            for form, _sl, f in generic:
                polar = x[i] * f.derivative(ncoef + j)
                for e, name in zip(form.exponents, form.coefficient_names, strict=True):
                    expected = _coefficient_of(polar, e, ncoef)
                    got = op(ring.zz.gens()[system.coefficient_names.index(name)])
                    assert _rename(got, ring, ctx) == expected, (op.name, name)


def _monomial(x, e):
    out = 1
    for v, k in zip(x, e, strict=True):
        out = out * v**k
    return out


def _coefficient_of(poly, e, ncoef):
    """The part of ``poly`` whose exponents in the trailing variables are ``e``, as a
    polynomial in the leading ones."""
    ctx = poly.context()
    return ctx.from_dict(
        {
            m[:ncoef] + (0,) * len(e): c
            for m, c in poly.to_dict().items()
            if tuple(m[ncoef:]) == tuple(e)
        }
    )


def _rename(poly, ring, ctx):
    extra = ctx.nvars() - ring.nvars
    return ctx.from_dict({tuple(m) + (0,) * extra: c for m, c in poly.to_dict().items()})


def test_lie_operator_counts():
    s = FormSystem.of("ternary", [2])
    assert [len(x) for x in lie_operators(s, "projective")] == [6, 3]
    # affine: gl_2 off-diagonal and 2 translations; euclidean: one rotation and 2 translations
    assert [len(x) for x in lie_operators(s, "affine")] == [4, 2]
    assert [len(x) for x in lie_operators(s, "euclidean")] == [3, 0]


# ------------------------------------------------------------------------------------------
# Verification of classical invariants


@pytest.mark.parametrize("name,system,poly,weight", CLASSICAL, ids=IDS)
def test_classical_invariants_verify(name, system, poly, weight):
    res = verify_invariant(poly, system, "projective")
    assert res.ok and res.weight == weight, res
    assert verify_invariant(poly, system, "projective", weight).ok
    assert not verify_invariant(poly, system, "projective", weight + 1).ok
    assert verify_by_group_elements(poly, system, "projective", weight, samples=2, seed=1).ok
    assert not verify_by_group_elements(
        poly, system, "projective", weight + 1, samples=2, seed=1
    ).ok


@pytest.mark.parametrize("name,system,poly,weight", CLASSICAL, ids=IDS)
def test_perturbed_invariants_fail(name, system, poly, weight):
    # add a monomial of the same degree and torus weight (so only the off-diagonal
    # operators can notice): the product of the leading monomial's variables, permuted
    lead = poly.monoms()[0]
    bump = system.ring.zz.from_dict({tuple(lead): 1})
    perturbed = poly + bump
    res = verify_invariant(perturbed, system, "projective", weight)
    assert not res.ok and res.failing and all(not f.startswith("D11") for f in res.failing)
    assert not verify_by_group_elements(
        perturbed, system, "projective", weight, samples=2, seed=2
    ).ok


def test_affine_and_euclidean_invariants_of_conics():
    s = FormSystem.of("ternary", [2])
    a = gens(s)
    trace = a["a20"] + a["a02"]
    disc = 4 * a["a20"] * a["a02"] - a["a11"] ** 2
    _, det = quadric_determinant(3)
    for poly in (trace, disc, det):
        assert verify_invariant(poly, s, "euclidean").ok
        assert verify_by_group_elements(poly, s, "euclidean", 0, samples=2, seed=3).ok
    assert verify_invariant(disc, s, "affine", 2).ok and verify_invariant(det, s, "affine", 2).ok
    assert verify_by_group_elements(disc, s, "affine", 2, seed=4).ok
    assert not verify_invariant(trace, s, "affine").ok  # not invariant under x ↦ A x
    assert not verify_by_group_elements(trace, s, "affine", 1, seed=4).ok
    assert not verify_invariant(a["a20"], s, "euclidean").ok
    assert not verify_by_group_elements(a["a20"], s, "euclidean", 0, seed=5).ok
    assert not verify_invariant(
        disc, s, "projective"
    ).ok  # the leading part alone is not projective


def test_thesis_affine_invariant_of_quartics():
    """The thesis' I2 (3.3.1; symbolic_method.md): affine, weight 6, ternary quartic."""
    s = FormSystem.of("ternary", [4])
    a = gens(s)
    i2 = (
        6 * a["a22"] ** 3
        - 27 * a["a13"] * a["a22"] * a["a31"]
        + 81 * a["a04"] * a["a31"] ** 2
        + 81 * a["a13"] ** 2 * a["a40"]
        - 216 * a["a04"] * a["a22"] * a["a40"]
    )
    assert verify_invariant(i2, s, "affine") == verify_invariant(i2, s, "affine", 6)
    assert verify_invariant(i2, s, "affine").ok
    assert verify_by_group_elements(i2, s, "affine", 6, seed=6).ok
    assert not verify_invariant(i2, s, "projective").ok


def test_verification_inputs():
    s = FormSystem.of("binary", [2])
    assert verify_invariant("a1**2 - 4*a0*a2", s, "projective").ok  # catalog text
    assert not verify_invariant(s.ring.zz.from_dict({}), s, "projective").ok
    with pytest.raises(InputError):
        verify_invariant("a1", s, "conformal")
    with pytest.raises(InputError):
        verify_invariant("a1 + q", s, "projective")
    other = flint.fmpz_mpoly_ctx.get(("a2", "q", "a0", "a1"), "lex")
    a2, q, a0, a1 = other.gens()
    assert verify_invariant(a1**2 - 4 * a0 * a2, s, "projective").ok  # another ring, unused name
    with pytest.raises(InputError):
        verify_invariant(a1 * q, s, "projective")


def test_transform_coefficients_composes():
    """(f∘g)∘h = f∘(g h), checked on exact coefficients."""
    rng = random.Random(7)
    s = FormSystem.of("ternary", [3, 1])
    vals = [rng.randint(-9, 9) for _ in s.coefficient_names]
    g = flint.fmpq_mat([[rng.randint(-3, 3) for _ in range(3)] for _ in range(3)])
    h = flint.fmpq_mat([[rng.randint(-3, 3) for _ in range(3)] for _ in range(3)])
    assert transform_coefficients(
        s, transform_coefficients(s, vals, g), h
    ) == transform_coefficients(s, vals, g * h)


# ------------------------------------------------------------------------------------------
# Kernel dimensions


def test_cayley_sylvester_dimensions():
    for n in range(2, 9):
        dims = kernel_dimensions(FormSystem.of("binary", [n]), "projective", 8)
        assert dims == {d: cayley_sylvester(n, d) for d in range(1, 9)}, n


def test_published_dimension_table(shared_dir):
    text = (shared_dir / "reference" / "invariant_generators.md").read_text()
    block = text.split("```")[1]
    rows = [line.split() for line in block.strip().splitlines()[1:]]
    table = {int(r[0]): [int(x) for x in r[1:]] for r in rows if r and re.fullmatch(r"\d+", r[0])}
    assert sorted(table) == list(range(2, 9))
    for n, dims in table.items():
        assert dims == [cayley_sylvester(n, d) for d in range(1, len(dims) + 1)], n
    for n in (5, 6):
        got = kernel_dimensions(FormSystem.of("binary", [n]), "projective", 12)
        assert list(got.values()) == table[n][:12]


@pytest.mark.slow
def test_published_dimension_table_in_high_degree(shared_dir):
    text = (shared_dir / "reference" / "invariant_generators.md").read_text()
    rows = [line.split() for line in text.split("```")[1].strip().splitlines()[1:]]
    table = {int(r[0]): [int(x) for x in r[1:]] for r in rows}
    for n, top in ((5, 20), (6, 18), (7, 16)):
        got = kernel_dimensions(FormSystem.of("binary", [n]), "projective", top)
        assert list(got.values()) == table[n][:top], n


@pytest.mark.parametrize(
    "kind,n,generators,top",
    [
        ("binary", 4, (2, 3), 12),  # I, J
        ("ternary", 2, (3,), 9),  # the determinant
        ("ternary", 3, (4, 6), 12),  # Aronhold S, T
        ("quaternary", 2, (4,), 8),  # the determinant
    ],
)
def test_polynomial_invariant_rings(kind, n, generators, top):
    """Where the invariant ring is a polynomial ring on classical generators (of the given
    degrees, algebraically independent), dim = number of monomials in them of degree d."""

    def monomials(d, degs):
        if not degs:
            return int(d == 0)
        return sum(monomials(d - k * degs[0], degs[1:]) for k in range(d // degs[0] + 1))

    dims = kernel_dimensions(FormSystem.of(kind, [n]), "projective", top)
    assert dims == {d: monomials(d, generators) for d in range(1, top + 1)}


def test_ternary_cubic_and_euclidean_conic_dimensions():
    assert list(kernel_dimensions(FormSystem.of("ternary", [3]), "projective", 6).values()) == [
        0,
        0,
        0,
        1,
        0,
        1,
    ]
    assert list(kernel_dimensions(FormSystem.of("ternary", [2]), "euclidean", 3).values()) == [
        1,
        2,
        3,
    ]


def test_modular_dimension_bounds_the_exact_one():
    s = FormSystem.of("binary", [5])
    exact = kernel_dimensions(s, "projective", 8, exact=True)
    assert kernel_dimensions(s, "projective", 8) == exact
    small = kernel_dimensions(s, "projective", 8, p=3)
    assert all(small[d] >= exact[d] for d in exact)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_affine_invariants_are_joint_invariants_with_the_line_at_infinity(n):
    """dim of affine invariants (degree d, weight w) = dim of projective joint invariants of
    (f, ℓ) of degree (d, 3w − n d): an invariant J(f, ℓ) is fixed by its value at ℓ = z."""
    f, joint = FormSystem.of("ternary", [n]), FormSystem.of("ternary", [n, 1])
    for d in range(1, 4):
        affine = Counter(kernel_invariant_space(f, "affine", d, basis=False).weights)
        for w in range(n * d // 2 + 1):
            e = 3 * w - n * d
            expected = (
                kernel_invariant_space(joint, "projective", (d, e), basis=False).dimension
                if e >= 0
                else 0
            )
            assert affine[w] == expected, (n, d, w)


# ------------------------------------------------------------------------------------------
# Kernel bases


@pytest.mark.parametrize("name,system,poly,weight", CLASSICAL[:4], ids=IDS[:4])
def test_kernel_recovers_classical_binary_invariants(name, system, poly, weight):
    degree = poly.total_degree()
    space = kernel_invariant_space(system, "projective", degree, exact=True)
    assert space.dimension == 1 and space.weights == (weight,)
    assert space.basis[0] == system.ring.to_zz_primitive(poly)


def test_kernel_recovers_odd_weight_determinants():
    """Weight 1: the swap x ↔ y acts by −1, so the kernel lives on antisymmetric vectors."""
    for k in (3, 4):
        system, det = linear_forms_determinant(k)
        space = kernel_invariant_space(system, "projective", (1,) * k, exact=True)
        assert space.weights == (1,) and space.basis == (system.ring.to_zz_primitive(det),)
        assert kernel_invariant_space(system, "projective", k, basis=False).dimension == 1


def test_kernel_dimensions_on_an_executor():
    s = FormSystem.of("binary", [6])
    with ThreadPoolExecutor(2) as pool:
        assert kernel_dimensions(s, "projective", 10, executor=pool) == kernel_dimensions(
            s, "projective", 10
        )


def test_kernel_recovers_conic_determinant_and_aronhold_s():
    system, det = quadric_determinant(3)
    space = kernel_invariant_space(system, "projective", 3, exact=True)
    assert space.basis == (system.ring.to_zz_primitive(det),)
    cubic = FormSystem.of("ternary", [3])
    (s_inv,) = kernel_invariant_space(cubic, "projective", 4, exact=True).basis
    assert (
        s_inv.total_degree() == 4
        and verify_by_group_elements(s_inv, cubic, "projective", 4, seed=8).ok
    )


CASES = [
    (FormSystem.of("binary", [6]), "projective", 4),
    (FormSystem.of("ternary", [3]), "projective", 4),
    (FormSystem.of("ternary", [2]), "affine", 3),
    (FormSystem.of("ternary", [3]), "affine", 3),
    (FormSystem.of("ternary", [2]), "euclidean", 3),
    (FormSystem.of("ternary", [3]), "euclidean", 2),
    (FormSystem.of("ternary", [4, 1]), "projective", (2, 4)),
    (FormSystem.of("quaternary", [2]), "projective", 4),
]


@pytest.mark.parametrize("system,group,degree", CASES)
def test_every_kernel_basis_element_verifies(system, group, degree):
    space = kernel_invariant_space(system, group, degree, exact=True)
    assert space.dimension == len(space.basis) == len(space.weights) > 0
    for poly, w in zip(space.basis, space.weights, strict=True):
        assert verify_invariant(poly, system, group, w).ok
        assert verify_by_group_elements(poly, system, group, w, samples=1, seed=9).ok
    # the basis is independent: rank of the coefficient matrix over QQ
    monos = sorted({m for poly in space.basis for m in poly.monoms()})
    rows = [[int(poly.to_dict().get(m, 0)) for m in monos] for poly in space.basis]
    assert flint.fmpz_mat(rows).rank() == space.dimension


def test_modular_basis_matches_exact_basis():
    s = FormSystem.of("binary", [6])
    exact = kernel_invariant_space(s, "projective", 6, exact=True)
    modular = kernel_invariant_space(s, "projective", 6, p=1000003)
    assert modular.modulus == 1000003 and modular.dimension == exact.dimension == 3
    ctx = modular.basis[0].context()
    reduced = [ctx.from_dict(b.to_dict()) for b in exact.basis]
    # same span mod p: each modular vector is a combination of the exact ones
    monos = sorted({m for b in reduced + list(modular.basis) for m in b.monoms()})

    def row(b):
        d = b.to_dict()
        return [int(d.get(m, 0)) for m in monos]

    base = flint.nmod_mat([row(b) for b in reduced], 1000003).rank()
    both = flint.nmod_mat([row(b) for b in reduced + list(modular.basis)], 1000003).rank()
    assert base == both == 3
    for poly, w in zip(modular.basis, modular.weights, strict=True):
        assert verify_invariant(poly, s, "projective", w).ok
        assert verify_by_group_elements(poly, s, "projective", w, samples=1, seed=10).ok
        assert not verify_invariant(poly + ctx.gens()[0] ** 6, s, "projective", w).ok


def test_kernel_input_errors():
    s = FormSystem.of("ternary", [4, 1])
    with pytest.raises(InputError):
        kernel_invariant_space(s, "projective", (3,))
    with pytest.raises(InputError):
        kernel_invariant_space(s, "similarity", 3)
    assert (
        kernel_invariant_space(FormSystem.of("binary", [3]), "projective", 3).dimension == 0
    )  # odd n·d
    assert (
        kernel_invariant_space(FormSystem.of("binary", [4]), "projective", 2, weight=3).dimension
        == 0
    )


# ------------------------------------------------------------------------------------------
# Property: products of invariants verify with additive weights

PRODUCT_SYSTEMS = {}
for _name, _system, _poly, _weight in CLASSICAL:
    PRODUCT_SYSTEMS.setdefault(_system.forms, (_system, []))[1].append((_poly, _weight))
PRODUCT_CHOICES = [v for v in PRODUCT_SYSTEMS.values() if len(v[1]) > 0]


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(PRODUCT_CHOICES),
    st.lists(st.integers(0, 2), min_size=2, max_size=2),
    st.integers(-3, 3).filter(bool),
)
def test_products_of_invariants_verify(choice, exponents, scalar):
    system, invariants = choice
    poly, weight = system.ring.zz.from_dict({(0,) * system.ring.nvars: scalar}), 0
    for (inv, w), e in zip(invariants * 2, exponents, strict=False):
        poly, weight = poly * inv**e, weight + w * e
    res = verify_invariant(poly, system, "projective")
    assert res.ok and res.weight == weight
    assert verify_by_group_elements(poly, system, "projective", weight, samples=1, seed=weight).ok


def test_components_are_networkx_components_in_the_same_order():
    """lie._components (scipy's connected_components) against networkx's BFS on random
    sparse bipartite graphs and on an operator matrix: the same components, each sorted,
    in the order of their smallest column (empty columns are components of their own)."""
    import numpy as np

    nx = pytest.importorskip("networkx", reason="the oracle needs networkx")
    from bracketalg.invariants import lie

    rng = np.random.default_rng(3)
    system = FormSystem.of("binary", [5])
    _, _, monos = lie.weight_spaces(system, "projective", (8,))[0]
    mats = [lie.operator_matrix(lie.polarization(system, 0, 1), monos)]
    for nrows, ncols, nnz in [(0, 4, 0), (5, 9, 6), (40, 30, 35), (200, 150, 260)]:
        rows, cols = rng.integers(0, max(nrows, 1), nnz), rng.integers(0, ncols, nnz)
        mats.append(lie._Sparse(nrows, ncols, rows, cols, np.ones(nnz, np.int64)))
    for mat in mats:
        g = nx.Graph()
        g.add_nodes_from(range(mat.ncols))
        g.add_edges_from(zip(mat.cols.tolist(), (mat.rows + mat.ncols).tolist()))
        expected = []
        for comp in nx.connected_components(g):
            nodes = np.fromiter(comp, np.int64)
            expected.append((sorted(nodes[nodes >= mat.ncols] - mat.ncols),
                             sorted(nodes[nodes < mat.ncols])))
        got = [(r.tolist(), c.tolist()) for r, c in lie._components(mat)]
        assert got == [([int(x) for x in r], [int(x) for x in c]) for r, c in expected]
