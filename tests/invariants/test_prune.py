"""Minimal generators: both pruners against published generator degrees and classical facts.

Input spaces come from the Lie-algebra kernel method (:mod:`bracketalg.invariants.lie`, exact),
an algorithm independent of the pruners and of the symbolic generator.  Oracles: published
generator degrees (``shared/reference/invariant_generators.md``), Krull dimensions
(#coefficients − dim SL_k), and for the non-reductive trap the classical covariants of the
binary cubic (f, H, T, Δ with the syzygy T² + 4H³ = f²Δ in degree 6).
"""

from __future__ import annotations

import itertools
from functools import cache

import flint
import pytest
import sympy

from bracketalg.algebra.linalg import nullspace_exact
from bracketalg.errors import BracketalgError, InputError
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.generate import DegreeSpace, Invariant
from bracketalg.invariants.lie import kernel_invariant_space
from bracketalg.invariants.prune import (
    PruneResult,
    algebraically_independent,
    generator_monomials,
    prune,
    prune_by_ideal,
)


@cache
def kernel_spaces(kind: str, n: int | tuple[int, ...], max_degree: int) -> tuple[DegreeSpace, ...]:
    system = FormSystem.of(kind, list(n) if isinstance(n, tuple) else [n])
    out = []
    for d in range(1, max_degree + 1):
        ks = kernel_invariant_space(system, "projective", d, exact=True)
        invs = tuple(
            Invariant(d, w, None, poly) for w, poly in zip(ks.weights, ks.basis, strict=True)
        )
        out.append(DegreeSpace(d, ks.dimension, invs))
    return tuple(out)


PUBLISHED = [  # (form, n, max degree, generator degrees through it, Krull dimension)
    ("binary", 4, 8, [2, 3], 2),
    ("binary", 5, 12, [4, 8, 12], 3),
    ("binary", 6, 10, [2, 4, 6, 10], 4),
    ("ternary", 3, 12, [4, 6], 2),
]


@pytest.mark.parametrize(("kind", "n", "top", "degrees", "krull"), PUBLISHED)
@pytest.mark.parametrize("method", ["linear", "groebner"])
def test_published_generator_degrees(kind, n, top, degrees, krull, method):
    res = prune(kernel_spaces(kind, n, top), method, group="projective", exact=True)
    assert res.method == method and res.verified
    assert res.generator_degrees == degrees
    assert res.max_degree == top
    assert res.jacobian_rank == krull
    # the generators are minimal: the flags select exactly dim V_d − dim S_d per degree
    for d, dim in res.dimensions.items():
        assert res.generators_by_degree[d] == dim - res.subalgebra_dimensions[d]


@pytest.mark.parametrize(("kind", "n", "top", "degrees", "krull"), PUBLISHED)
def test_pruners_agree_flag_for_flag_and_without_exact_mode(kind, n, top, degrees, krull):
    spaces = kernel_spaces(kind, n, top)
    a = prune(spaces, "linear", group="projective", exact=False, seed=3)
    b = prune(spaces, "groebner", group="projective", exact=False, seed=3)
    assert not a.verified and not b.verified
    assert a.generators_by_degree == b.generators_by_degree
    assert a.relations_by_degree == b.relations_by_degree
    assert a.generator_degrees == degrees


@pytest.mark.slow
@pytest.mark.parametrize(
    ("n", "top", "degrees"), [(5, 18, [4, 8, 12, 18]), (6, 15, [2, 4, 6, 10, 15])]
)
@pytest.mark.parametrize("method", ["linear", "groebner"])
def test_published_generators_slow(n, top, degrees, method):
    res = prune(kernel_spaces("binary", n, top), method, group="projective", exact=True)
    assert res.generator_degrees == degrees
    # the binary quintic's degree-18 invariant is algebraic over I4, I8, I12 (its square is a
    # polynomial in them): the transcendence degree stays 3 = 6 − dim SL2
    assert res.jacobian_rank == n + 1 - 3


@pytest.mark.parametrize("method", ["linear", "groebner"])
def test_joint_invariants_of_linear_forms_and_the_pluecker_relation(method):
    # four binary linear forms: the six brackets [ij] (degree 2) generate, with one minimal
    # relation, the Plücker relation [12][34] − [13][24] + [14][23] = 0 in degree 4
    res = prune(kernel_spaces("binary", (1, 1, 1, 1), 4), method, group="projective")
    assert res.generator_degrees == [2] * 6
    assert res.relations_by_degree[4] == 1 and res.minimal_relations_by_degree[4] == 1
    assert res.jacobian_rank == 8 - 3


@pytest.mark.parametrize("method", ["linear", "groebner"])
def test_joint_invariants_of_two_quadratics_are_free(method):
    # two binary quadratics: both discriminants and their joint invariant, algebraically
    # independent (Krull dimension 6 − 3), so no relations in any degree
    res = prune(kernel_spaces("binary", (2, 2), 8), method, group="projective")
    assert res.generator_degrees == [2, 2, 2]
    assert not any(res.relations_by_degree.values()) and res.jacobian_rank == 3


# --- the non-reductive trap ---------------------------------------------------------------------

CUBIC = ("a0", "a1", "a2", "a3")  # a_i multiplies x^i y^(3-i)
ZZ = flint.fmpz_mpoly_ctx.get(CUBIC, "degrevlex")


def translation_derivation(f):
    """x ↦ x + t·y on the cubic: a_j ↦ a_j + t (j+1) a_{j+1}, i.e. D = Σ (j+1) a_{j+1} ∂/∂a_j."""
    gens = ZZ.gens()
    return sum((f.derivative(j) * (j + 1) * gens[j + 1] for j in range(3)), ZZ.from_dict({}))


@cache
def translation_invariant_spaces(max_degree: int) -> tuple[DegreeSpace, ...]:
    """Invariants of the translations (a unipotent, non-reductive group): ker D by degree, exact."""
    out = []
    for d in range(1, max_degree + 1):
        monos = [e for e in itertools.product(range(d + 1), repeat=4) if sum(e) == d]
        images = [translation_derivation(ZZ.from_dict({e: 1})) for e in monos]
        targets = sorted({m for img in images for m in img.monoms()})
        col = {m: k for k, m in enumerate(targets)}
        matrix = [[0] * len(monos) for _ in targets]
        for j, img in enumerate(images):
            for m, c in zip(img.monoms(), img.coeffs(), strict=True):
                matrix[col[m]][j] = int(c)
        kernel = nullspace_exact(matrix, len(monos))
        invs = tuple(
            Invariant(d, 0, None, ZZ.from_dict({e: c for e, c in zip(monos, v, strict=True) if c}))
            for v in kernel
        )
        out.append(DegreeSpace(d, len(invs), invs))
    return tuple(out)


def test_ideal_test_discards_a_true_generator_of_a_non_reductive_ring():
    spaces = translation_invariant_spaces(9)
    linear = prune(spaces, "linear", exact=True)
    # covariants of the binary cubic: f (1), Hessian (2), cubicovariant T (3), discriminant (4)
    assert linear.generator_degrees == [1, 2, 3, 4]
    # one syzygy, in degree 6; the relation ideal is principal, so in degree d its dimension
    # is the number of generator monomials of degree d − 6
    assert linear.minimal_relations_by_degree == {d: int(d == 6) for d in range(1, 10)}
    for d in range(1, 10):
        expected = len(generator_monomials([1, 2, 3, 4], d - 6)) if d >= 6 else 0
        assert linear.relations_by_degree[d] == expected
    ideal = prune_by_ideal(spaces)
    # T and the discriminant are wrongly thrown away: modulo f the Hessian is a square, a1²
    assert ideal.generator_degrees == [1, 2]
    # independent check with sympy: T and Δ lie in the ideal (f, H), yet they are not
    # polynomials in the lower generators (the linear pruner certified that exactly)
    syms = sympy.symbols(CUBIC)
    f, hessian, t, delta = (
        sympy.sympify(str(g.polynomial).replace("^", "**")) for g in linear.generators
    )
    ideal_fh = sympy.groebner([f, hessian], *syms, order="grevlex")
    assert ideal_fh.contains(t) and ideal_fh.contains(delta)
    with pytest.raises(BracketalgError, match="codimension"):
        prune_by_ideal(spaces, exact=True)  # the exact cross-check catches the wrong answer


def test_groebner_request_on_a_non_reductive_group_switches_to_the_subalgebra_test():
    spaces = translation_invariant_spaces(5)
    res = prune(spaces, "groebner", group="affine")
    assert res.method == "linear" and res.requested_method == "groebner"
    assert res.generator_degrees == [1, 2, 3, 4]
    assert any("not reductive" in note for note in res.notes)
    with pytest.raises(InputError, match="group"):
        prune(spaces, "groebner")  # the group is needed to decide


# --- resuming, state and bad input -------------------------------------------------------------


@pytest.mark.parametrize("method", ["linear", "groebner"])
def test_resume_extends_without_redoing_lower_degrees(method):
    spaces = kernel_spaces("binary", 5, 12)
    full = prune(spaces, method, group="projective")
    seen = []
    part = prune(
        spaces[:8], method, group="projective", on_degree=lambda r: seen.append(r.max_degree)
    )
    assert seen == list(range(1, 9))
    resumed = prune(spaces[8:], method, group="projective", previous=part)
    assert resumed.flags == full.flags and resumed.generator_degrees == full.generator_degrees
    assert resumed.relations_by_degree == full.relations_by_degree
    # the accepted generator polynomials alone are enough state
    from_polys = prune(
        spaces[8:], method, group="projective", previous=[g.polynomial for g in part.generators]
    )
    assert from_polys.generators_by_degree[12] == full.generators_by_degree[12] == 1


def test_bad_input():
    spaces = kernel_spaces("binary", 4, 4)
    with pytest.raises(InputError, match="missing"):
        prune([spaces[0], spaces[2]], "linear")
    with pytest.raises(InputError, match="unknown pruner"):
        prune(spaces, "sagbi")


def test_incomplete_space_is_detected():
    spaces = list(kernel_spaces("binary", 4, 6))
    # drop one basis element in degree 6 (dim 2): the products I2^3, I3^2 no longer fit in it
    d6 = spaces[5]
    spaces[5] = DegreeSpace(6, 1, d6.invariants[:1])
    with pytest.raises(BracketalgError, match="incomplete"):
        prune(spaces, "linear")


def test_generator_monomials_count_matches_partition_formula():
    # products of generators of degrees 2 and 3 of total degree d: #{(a, b): 2a + 3b = d}
    for d in range(20):
        expected = sum(1 for b in range(d // 3 + 1) if (d - 3 * b) % 2 == 0)
        assert len(generator_monomials([2, 3], d)) == expected


def test_algebraic_independence_of_powers_and_products():
    ctx = flint.fmpz_mpoly_ctx.get(("u", "v", "w"), "degrevlex")
    u, v, w = ctx.gens()
    # u*v, u^2 v^2 (a function of the first), w: rank 2, the second is dependent
    assert algebraically_independent([u * v, u**2 * v**2, w]) == (0, 2)


def test_catalog_fields_are_json_ready():
    import json

    res = prune(kernel_spaces("binary", 4, 6), "groebner", group="projective")
    fields = res.catalog_fields()
    assert json.loads(json.dumps(fields))["generators_by_degree"] == {"2": 1, "3": 1}
    assert isinstance(res, PruneResult)


def test_groebner_engine_mod_p_matches_rationals_on_the_quintic_ideal():
    # the ideal (I4, I8, I12) of the binary quintic: the truncated reduced basis over QQ,
    # reduced mod p, is the basis computed mod p (p is a good prime for it)
    from bracketalg.algebra.groebner import GB_PRIME, groebner_basis

    gens = [g.polynomial for g in prune(kernel_spaces("binary", 5, 12), "linear").generators]
    over_qq = groebner_basis(gens, 14, field="qq")
    mod_p = groebner_basis(gens, 14)
    expected = {
        frozenset(
            (e, int(c.p) * pow(int(c.q), -1, GB_PRIME) % GB_PRIME) for e, c in over_qq.terms(i)
        )
        for i in range(len(over_qq.elements))
    }
    assert {frozenset(mod_p.terms(i)) for i in range(len(mod_p.elements))} == expected
    # membership: products of generators are in; a5^12 is not, since every invariant vanishes
    # at the unstable form x^5 (coefficient point e_5) while a5^12 does not
    assert mod_p.contains(gens[0] ** 3) and mod_p.contains(gens[0] * gens[1])
    point = [0] * 5 + [1]
    assert all(int(g(*point)) == 0 for g in gens)
    a5 = gens[0].context().gens()[5]
    assert not mod_p.contains(a5**12)


def test_affine_invariants_of_the_quartic_curve_same_counts_with_both_pruners():
    system = FormSystem.of("ternary", [4])
    spaces = []
    for d in range(1, 5):
        ks = kernel_invariant_space(system, "affine", d, exact=True)
        invs = tuple(Invariant(d, w, None, f) for w, f in zip(ks.weights, ks.basis, strict=True))
        spaces.append(DegreeSpace(d, ks.dimension, invs))
    linear = prune(spaces, "linear")
    switched = prune(spaces, "groebner", group="affine")
    raw_ideal = prune_by_ideal(spaces)
    assert linear.generators_by_degree == switched.generators_by_degree
    assert linear.generators_by_degree == raw_ideal.generators_by_degree
    # the degree-4 space contains the square of the degree-2 invariant: one product, one new
    assert linear.subalgebra_dimensions[4] == 1
    assert linear.generators_by_degree[4] == spaces[3].dimension - 1


def test_executor_gives_the_same_result():
    from concurrent.futures import ThreadPoolExecutor

    spaces = kernel_spaces("binary", 6, 10)
    serial = prune(spaces, "linear", seed=5)
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = prune(spaces, "linear", seed=5, executor=pool)
    assert parallel.flags == serial.flags


def test_rational_input_polynomials_give_the_same_generators():
    spaces = kernel_spaces("binary", 4, 6)
    names = spaces[1].invariants[0].polynomial.context().names()
    qq = flint.fmpq_mpoly_ctx.get(names, "degrevlex")

    def scaled(f):
        return qq.from_dict({e: flint.fmpq(int(c), 7) for e, c in f.to_dict().items()})

    rational = [
        DegreeSpace(s.degree, s.dimension,
                    tuple(Invariant(i.degree, i.weight, None, scaled(i.polynomial))
                          for i in s.invariants))
        for s in spaces
    ]  # fmt: skip
    for method in ("linear", "groebner"):
        res = prune(rational, method, group="projective")
        assert res.flags == prune(spaces, method, group="projective").flags


def test_a_continued_run_reuses_the_points_values_and_agrees():
    """Pruning degree by degree, each run continued from the last result (which carries the
    seeded points' values and Jacobian rows), equals one run over all degrees and a
    continuation whose carried values were dropped."""
    from dataclasses import replace

    spaces = kernel_spaces("binary", 5, 12)
    full = prune(spaces, "linear", group="projective")
    step = None
    for space in spaces:
        step = prune([space], "linear", group="projective", previous=step)
    assert step.cache is not None and len(step.cache.gradients) == len(step.generators)
    for attr in ("flags", "generator_degrees", "relations_by_degree", "independent",
                 "subalgebra_dimensions", "minimal_relations_by_degree"):
        assert getattr(step, attr) == getattr(full, attr)
    part = prune(spaces[:8], "linear", group="projective")
    fresh = prune(spaces[8:], "linear", group="projective", previous=replace(part, cache=None))
    carried = prune(spaces[8:], "linear", group="projective", previous=part)
    assert fresh.flags == carried.flags and fresh.independent == carried.independent


def test_values_shipped_to_workers_are_the_local_ones(monkeypatch):
    """evaluate_at_points on 2 workers (polynomials as exponent arrays and integers, the
    points sent once) gives flint's values computed here."""
    from concurrent.futures import ThreadPoolExecutor

    from bracketalg.invariants import prune as prune_module

    space = kernel_spaces("binary", 5, 8)[7]
    polys = [inv.polynomial for inv in space.invariants]
    points = [[(-1) ** k * (k + 2) ** 9 for k in range(j, j + 6)] for j in range(4)]
    local = prune_module.evaluate_at_points(polys, points)
    monkeypatch.setattr(prune_module, "SHIP_TERM_VALUES", 0)
    with ThreadPoolExecutor(2) as pool:
        assert prune_module.evaluate_at_points(polys, points, pool) == local
