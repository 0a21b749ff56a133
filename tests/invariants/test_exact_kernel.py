"""The multi-modular exact kernel against FLINT's fraction-free ``fmpz_mat`` nullspace (an
independent algorithm), on the Lie operators' matrices and on matrices built to have unlucky
primes; the executors give the same basis."""

from __future__ import annotations

import math
import random

import flint
import numpy as np
import pytest

from bracketalg.algebra.linalg import rational_reconstruction
from bracketalg.invariants import lie
from bracketalg.invariants.exact_kernel import (
    KernelStats,
    exact_nullspace,
    modular_primes,
    reduced_kernel,
)
from bracketalg.invariants.forms import FormSystem
from bracketalg.parallel import make_executor


def _operator_matrices(kind: str, degrees: list[int], degree: int, group: str = "projective"):
    """The folded operator matrices of each weight space of ``degree``."""
    system = FormSystem.of(kind, degrees)
    gens = lie.kernel_generators(system, group)
    out = []
    for degs in lie._multidegrees(system, degree):
        for w, _h, monos in lie.weight_spaces(system, group, degs, None):
            if not len(monos):
                continue
            col_of, sign, ncols = lie.swap_symmetry(system, group, monos, w)
            out.append([lie._fold_columns(lie.operator_matrix(op, monos), col_of, sign, ncols)
                        for op in gens])
    return out


def _stacked(mats):
    """All the operators of a weight space as one matrix (its kernel is the common one)."""
    offsets = np.cumsum([0] + [m.nrows for m in mats])
    return (int(offsets[-1]), mats[0].ncols,
            np.concatenate([m.rows + o for m, o in zip(mats, offsets, strict=False)]),
            np.concatenate([m.cols for m in mats]), np.concatenate([m.vals for m in mats]))


def _fmpz_reference(nrows, ncols, rows, cols, vals):
    """FLINT's fmpz_mat nullspace, each column made primitive with a positive entry at its
    last non-zero coordinate (the normalisation of :func:`exact_nullspace`)."""
    mat = flint.fmpz_mat(nrows, ncols)
    for i, j, x in zip(rows.tolist(), cols.tolist(), vals.tolist(), strict=True):
        mat[i, j] = mat[i, j] + x
    basis, nullity = mat.nullspace()
    out = []
    for k in range(nullity):
        col = [int(basis[i, k]) for i in range(ncols)]
        g = math.gcd(*col)
        last = max(i for i, x in enumerate(col) if x)
        sign = 1 if col[last] > 0 else -1
        out.append([sign * x // g for x in col])
    return out


def _columns(mat: flint.fmpz_mat) -> list[list[int]]:
    return [[int(mat[i, k]) for i in range(mat.nrows())] for k in range(mat.ncols())]


@pytest.mark.parametrize("kind, degrees, degree", [
    ("binary", [3], 8), ("binary", [4], 6), ("binary", [4], 8), ("binary", [5], 8),
    ("binary", [5], 10), ("binary", [6], 6), ("binary", [6], 8), ("ternary", [3], 4),
    ("ternary", [3], 6), ("binary", [2, 2], 4),
])
def test_the_multimodular_kernel_is_the_fmpz_nullspace(kind, degrees, degree):
    """Binary forms of degree 3-6, the ternary cubic (two operators, stacked) and a joint
    pair: the same vectors as the fraction-free nullspace, in the same order."""
    spaces = _operator_matrices(kind, degrees, degree)
    assert spaces
    for mats in spaces:
        entries = _stacked(mats)
        stats = KernelStats()
        got = _columns(exact_nullspace(*entries, stats=stats))
        assert got == _fmpz_reference(*entries)
        assert not stats.fallback


def test_a_prime_dividing_a_pivot_is_caught_by_the_exact_check():
    """The pivot 77 of [[77, 1, 1]] vanishes mod 7 and mod 11: those primes alone give the
    basis with the pivot on column 1, which is not in the kernel over QQ; the check rejects
    it and the next primes give the reduced basis (pivot on column 0)."""
    entries = (1, 3, np.array([0, 0, 0]), np.array([0, 1, 2]), np.array([77, 1, 1]))
    stats = KernelStats()
    got = _columns(exact_nullspace(*entries, primes=[7, 11, *modular_primes(4)], stats=stats))
    assert got == [[-1, 77, 0], [-1, 0, 77]] == _fmpz_reference(*entries)
    assert stats.rejected == 1 and stats.primes[:2] == [7, 11] and not stats.fallback


def test_a_prime_that_drops_the_rank_is_caught():
    """det [[1, 2], [3, 83]] = 77: rank 2 over QQ, 1 mod 7 and mod 11 (a one-dimensional
    kernel there, wrong over QQ)."""
    entries = (2, 2, np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1]), np.array([1, 2, 3, 83]))
    stats = KernelStats()
    got = exact_nullspace(*entries, primes=[7, 11, *modular_primes(2)], stats=stats)
    assert got.ncols() == 0 and stats.rejected == 1


def test_an_unlucky_prime_of_a_lie_matrix_is_outvoted():
    """A prime dividing the denominator of a reduced basis vector of the binary sextic's
    degree-8 operator: its kernel mod that prime has other pivots (or more of them), and a
    run that starts with it still gives the fmpz nullspace."""
    (mats,) = _operator_matrices("binary", [6], 8)
    entries = _stacked(mats)
    reference = _fmpz_reference(*entries)
    # the entry at a vector's free column is its denominator: a pivot minor's factor
    den = max(max(v) for v in reference)
    unlucky = next(q for q in range(2, 10_000)
                   if flint.fmpz(q).is_prime() and any(
                       (v[max(i for i, x in enumerate(v) if x)]) % q == 0 for v in reference))
    assert den > 1
    stats = KernelStats()
    got = _columns(exact_nullspace(*entries, primes=[unlucky, *modular_primes(8)],
                                   stats=stats))
    assert got == reference and stats.primes[0] == unlucky


def test_without_enough_primes_it_falls_back_to_the_fmpz_nullspace():
    """Primes too small to reconstruct anything: the fmpz nullspace answers."""
    (mats,) = _operator_matrices("binary", [5], 8)
    entries = _stacked(mats)
    stats = KernelStats()
    got = _columns(exact_nullspace(*entries, primes=[101, 103, 107], stats=stats))
    assert got == _fmpz_reference(*entries) and stats.fallback


def test_rational_reconstruction_recovers_small_fractions():
    rng = random.Random(5)
    m = modular_primes(1)[0] * modular_primes(2)[1]
    bound = math.isqrt(m // 2)
    for _ in range(200):
        d = rng.randint(1, 10**9)
        n = rng.randint(-10**9, 10**9)
        g = math.gcd(n, d)
        n, d = n // g, d // g
        assert rational_reconstruction(n * pow(d, -1, m) % m, m, bound) == (n, d)


def test_every_executor_gives_the_same_kernel_space(cluster):
    """The septic's degree-12 exact kernel (the primes on the workers) and the ternary
    cubic's degree 6 with every block a task of its own: equal to the serial run."""
    septic = FormSystem.of("binary", [7])
    cubic = FormSystem.of("ternary", [3])
    serial = [lie.kernel_invariant_space(septic, "projective", 12, exact=True),
              lie.kernel_invariant_space(cubic, "projective", 6, exact=True)]
    with make_executor("processes", 2) as pool:
        for executor in (pool, cluster):
            got = lie.kernel_invariant_space(septic, "projective", 12, exact=True,
                                             executor=executor)
            assert got == serial[0]
            with pytest.MonkeyPatch.context() as mp:
                mp.setattr(lie, "PARALLEL_BLOCK_ENTRIES", 0)
                got = lie.kernel_invariant_space(cubic, "projective", 6, exact=True,
                                                 executor=executor)
            assert got == serial[1]


def test_reduced_kernel_is_picklable_plain_values():
    (mats,) = _operator_matrices("binary", [4], 6)
    free, vectors = reduced_kernel(*_stacked(mats))
    assert vectors.dtype == object and len(free) == len(vectors)
    assert all(vectors[k, f] > 0 for k, f in enumerate(free))
