"""The exact kernel of a sparse integer matrix, multi-modularly (primes on an executor).

The right kernel over QQ of an integer matrix ``A`` (m × n) is computed from its kernels
modulo primes below 2^31 (a sparse elimination per prime, :mod:`._modp_kernels`; the primes
are independent jobs for :func:`~bracketalg.parallel.map_unordered`), lifted by CRT and
rational reconstruction, and then **verified exactly**; the answer is the kernel's reduced
basis, the same as the ``fmpz_mat`` nullspace's up to one integer factor per vector.

**Reduced basis.**  Let ``R`` be the reduced row echelon form of ``A`` over QQ, with pivot
columns ``P`` and free columns ``F``.  For each free column ``f`` the vector ``k_f`` with
``k_f[f] = 1``, ``k_f[g] = 0`` on the other free columns and ``k_f[p_i] = −R[i, f]`` on the
pivots is in the kernel, and these vectors are a basis; since ``R[i, f] = 0`` for
``f < p_i``, ``k_f`` vanishes on the pivots after ``f`` (so ``f`` is the last non-zero
coordinate of ``k_f``).  Conversely a kernel basis whose vectors have distinct last non-zero
coordinates ``F`` and are 0 at each other's is the echelon form of its rows with the columns
reversed -- unique -- so the sparse elimination (any pivot order) gives any basis mod p and
that echelon form turns it into the reduced one (FLINT's ``nmod_mat_nullspace``'s).

**Why the result is exact.**  Let ``d_p`` be the nullity of ``A mod p`` and ``d`` the
smallest over the primes used.  Reduction mod p cannot raise a rank, so
``d ≥ dim ker_QQ A``.  The candidate basis (``d`` vectors, lifted from the primes that agree
on the smallest nullity and on the lexicographically first pivot set) is accepted only if
(1) ``A · k = 0`` exactly over ZZ for every vector and (2) every ``k_f`` vanishes on the
pivots after ``f``.  By (1) the ``d`` vectors -- independent, the identity on ``F`` -- lie
in ``ker A``, whose dimension is at most ``d``: they span it.  By (2) the rows
``e_{p_i} − Σ_f k_f[p_i] e_f`` annihilate them, have their pivot at ``p_i`` and zeros at the
free columns before it: they are a reduced echelon basis of the row space of ``A``, which is
unique, so ``P`` is the pivot set of ``R`` and the vectors are the reduced basis.  An unlucky
prime (one that divides a pivot minor: a larger nullity, or the same nullity with later
pivots -- mod-p independence of columns implies their independence over QQ, so a prime's
pivot set is never lexicographically before ``P``) is outvoted by the rule above once a good
prime has been seen; a reconstruction from too few bits or from unlucky primes only fails
(1) or (2), and more primes are used (and, when the reconstruction is stable but wrong,
the ``fmpz_mat`` nullspace of ``A`` itself).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import flint
import numpy as np

from bracketalg.algebra.linalg import primitive_vector, rational_reconstruction
from bracketalg.invariants._modp_kernels import MAX_PRIME, kernel_mod_p
from bracketalg.parallel import map_unordered, worker_count

__all__ = [
    "MAX_PRIMES",
    "KernelStats",
    "exact_nullspace",
    "kernel_columns",
    "modular_primes",
    "reduced_kernel",
]

MAX_PRIMES = 48
"""Primes (31-bit) tried before :func:`exact_nullspace` falls back to the ``fmpz_mat``
nullspace (about 740 bits of numerator and denominator)."""


@dataclass
class KernelStats:
    """What :func:`exact_nullspace` did: the primes it used, the candidate bases that failed
    the exact check and whether it fell back to the ``fmpz_mat`` nullspace."""

    primes: list[int] = field(default_factory=list)
    rejected: int = 0
    fallback: bool = False


@functools.lru_cache(maxsize=None)
def modular_primes(count: int) -> tuple[int, ...]:
    """The ``count`` largest primes below 2^31, descending (primality proved by flint's
    ``fmpz.is_prime``).

    >>> modular_primes(2)
    (2147483647, 2147483629)
    """
    out, q = [], MAX_PRIME - 1
    while len(out) < count:
        if flint.fmpz(q).is_prime():
            out.append(q)
        q -= 2
    return tuple(out)


def _kernel_mod(shared, p: int):
    """The reduced kernel basis of the shared matrix mod ``p``: (free columns, the basis as
    an (ncols × nullity) array of residues), from the sparse elimination's basis by the
    echelon form of its rows with the columns reversed (the module docstring)."""
    nrows, ncols, rows, cols, vals = shared
    basis = kernel_mod_p(nrows, ncols, rows, cols, vals, p)
    nullity = len(basis)
    if nullity == 0:
        return (), np.zeros((ncols, 0), np.uint64)
    mat = flint.nmod_mat(nullity, ncols, basis[:, ::-1].ravel().tolist(), p)
    rref, _rank = mat.rref()
    arr = np.array([int(x) for x in rref.entries()], dtype=np.uint64).reshape(nullity, ncols)
    arr = np.ascontiguousarray(arr[::-1, ::-1].T)  # free columns in increasing order
    free = tuple(int(ncols - 1 - np.argmax(arr[::-1, k] != 0)) for k in range(nullity))
    return free, arr


def _lift(results: list[tuple[int, tuple, np.ndarray]], ncols: int):
    """The candidate reduced basis over QQ, as primitive integer vectors (an object array,
    one row per vector), from the primes that agree on the smallest nullity and the first
    pivot set; None when a coordinate does not reconstruct."""
    nullity = min(len(free) for _, free, _ in results)
    best = [r for r in results if len(r[1]) == nullity]
    pivots = min(tuple(sorted(set(range(ncols)) - set(free))) for _, free, _ in best)
    good = [r for r in best if tuple(sorted(set(range(ncols)) - set(r[1]))) == pivots]
    if nullity == 0:
        return good[0][1], np.zeros((0, ncols), dtype=object)
    modulus = math.prod(p for p, _, _ in good)
    acc = np.zeros((ncols, nullity), dtype=object)
    for p, _, arr in good:  # CRT: Σ r_p · (M/p) · ((M/p)^-1 mod p)
        cofactor = modulus // p
        acc = acc + arr.astype(object) * (cofactor * pow(cofactor, -1, p))
    acc %= modulus
    bound = math.isqrt(modulus // 2)
    vectors = np.zeros((nullity, ncols), dtype=object)
    for k in range(nullity):
        den, nums = 1, []  # a common denominator grows as the coordinates come
        for x in acc[:, k].tolist():
            y = x * den % modulus
            if y <= bound or modulus - y <= bound:
                nums.append((y if y <= bound else y - modulus, 1))
                continue
            rr = rational_reconstruction(y, modulus, bound)
            if rr is None:
                return None
            nums.append(rr)
            den *= rr[1]
        # x_j = n_j / (d_j · D_j), D_j the common denominator before j: times the final one
        ints, run = [], 1
        for n, d in nums:
            ints.append((n, run * d))
            run *= d
        vectors[k] = primitive_vector([n * (den // dd) for n, dd in ints])
    return good[0][1], vectors


def _verified(free: tuple, vectors: np.ndarray, nrows: int, rows, cols, vals) -> bool:
    """Whether ``A · k = 0`` over ZZ for every vector and each vanishes on the pivots after
    its free column (the exact check of the module docstring)."""
    ncols = vectors.shape[1]
    is_pivot = np.ones(ncols, bool)
    is_pivot[list(free)] = False
    for k, f in enumerate(free):
        later = np.nonzero(is_pivot[f + 1:])[0] + f + 1
        if any(vectors[k, later]):
            return False
    if not len(vals) or not len(vectors):
        return True
    big = vals.astype(object)
    for vec in vectors:  # one vector at a time: nnz Python integers, not nnz × nullity
        out = np.zeros(nrows, dtype=object)
        np.add.at(out, rows, vec[cols] * big)
        if out.any():
            return False
    return True


def exact_nullspace(nrows: int, ncols: int, rows: np.ndarray, cols: np.ndarray,
                    vals: np.ndarray, executor=None, *, primes=None,
                    stats: KernelStats | None = None) -> flint.fmpz_mat:
    """The right kernel over QQ of the integer matrix with entries ``vals`` at
    ``(rows, cols)`` (no duplicates), as the columns of an ``fmpz_mat`` (ncols × nullity):
    the reduced basis of the module docstring, each vector primitive with a positive entry
    at its free column.

    Parameters
    ----------
    nrows, ncols : int
        The shape.
    rows, cols, vals : numpy.ndarray
        The non-zero entries (``vals``: int64, or Python ints in an object array).
    executor : optional
        Where the primes run (one job each, the matrix sent once per round of one prime per
        worker, lifted after each round; ``None``: here, one after the other).
    primes : iterable of int, optional
        The primes (below 2^31) to use, in order (default: :func:`modular_primes`); a test
        may force unlucky ones.
    stats : KernelStats, optional
        Filled in with what was done.

    Returns
    -------
    flint.fmpz_mat
        The kernel basis as columns; its span is proved to be the rational kernel.

    Examples
    --------
    >>> import numpy as np
    >>> k = exact_nullspace(1, 3, np.array([0, 0, 0]), np.array([0, 1, 2]),
    ...                     np.array([2, 3, 5]))
    >>> k.transpose()
    [-3, 2, 0]
    [-5, 0, 2]
    """
    free, vectors = reduced_kernel(nrows, ncols, rows, cols, vals, executor, primes=primes,
                                   stats=stats)
    return kernel_columns(vectors, ncols)


def reduced_kernel(nrows: int, ncols: int, rows: np.ndarray, cols: np.ndarray,
                   vals: np.ndarray, executor=None, *, primes=None,
                   stats: KernelStats | None = None) -> tuple[tuple[int, ...], np.ndarray]:
    """:func:`exact_nullspace` as plain values: the free columns and the vectors (the rows
    of an object array of Python ints, each with a positive free entry) -- picklable."""
    stats = stats if stats is not None else KernelStats()
    original = (nrows, ncols, np.asarray(rows), np.asarray(cols), np.asarray(vals))
    chosen = list(primes) if primes is not None else list(modular_primes(MAX_PRIMES))
    results: list[tuple[int, tuple, np.ndarray]] = []
    last = None
    # in rounds of one prime per worker (one at a time serially), lifted after each round:
    # a stream with more primes in flight computes up to two per worker that the verified
    # lift no longer needs, and a pool cannot stop a prime that has started
    width = worker_count(executor)
    for start in range(0, len(chosen), width):
        batch = chosen[start:start + width]
        for i, (free, arr) in sorted(map_unordered(_kernel_mod, batch, executor,
                                                   shared=original, batch_size=1)):
            results.append((batch[i], free, arr))
            stats.primes.append(batch[i])
        lifted = _lift(results, ncols) if len(results) >= 2 else None
        if lifted is None:
            continue
        if _verified(*lifted, nrows, *original[2:]):
            return _positive(*lifted)
        stats.rejected += 1
        if last is not None and _same(last, lifted):
            break  # stable but wrong: only unlucky primes
        last = lifted
    stats.fallback = True
    return _fmpz_nullspace(*original)


def _same(a, b) -> bool:
    return a[0] == b[0] and a[1].shape == b[1].shape and bool((a[1] == b[1]).all())


def _positive(free: tuple, vectors: np.ndarray) -> tuple[tuple, np.ndarray]:
    """Each vector with a positive entry at its free column."""
    for k, f in enumerate(free):
        if vectors[k, f] < 0:
            vectors[k] = -vectors[k]
    return free, vectors


def kernel_columns(vectors: np.ndarray, ncols: int) -> flint.fmpz_mat:
    """The vectors of :func:`reduced_kernel` (rows of Python ints) as the columns of an
    ``fmpz_mat`` (ncols × nullity), as :func:`exact_nullspace` returns them."""
    out = flint.fmpz_mat(ncols, len(vectors))
    for k in range(len(vectors)):
        for j in np.nonzero(vectors[k])[0].tolist():
            out[j, k] = int(vectors[k, j])
    return out


def _fmpz_nullspace(nrows: int, ncols: int, rows, cols, vals) -> tuple[tuple, np.ndarray]:
    """The same basis from FLINT's fraction-free ``fmpz_mat`` nullspace (the fallback)."""
    mat = flint.fmpz_mat(nrows, ncols)
    for i, j, x in zip(rows.tolist(), cols.tolist(), vals.tolist(), strict=True):
        mat[i, j] = mat[i, j] + x
    basis, nullity = mat.nullspace()
    vectors = np.array([[int(basis[i, k]) for i in range(ncols)] for k in range(nullity)],
                       dtype=object).reshape(nullity, ncols)
    free = []
    for k in range(nullity):
        vectors[k] = primitive_vector(vectors[k].tolist())
        free.append(int(np.nonzero(vectors[k])[0][-1]))
    return _positive(tuple(free), vectors)
