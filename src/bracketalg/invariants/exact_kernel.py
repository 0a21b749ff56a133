"""The exact kernel of a sparse integer matrix, multi-modularly (primes on an executor).

The right kernel over QQ of an integer matrix ``A`` (m × n) is computed from its kernels
modulo word-size primes (``nmod_mat``, dense; the primes are independent jobs for
:func:`~bracketalg.parallel.map_unordered`), lifted by CRT and rational reconstruction, and
then **verified exactly**; the answer is the kernel's reduced basis, the same as the
``fmpz_mat`` nullspace's up to one positive or negative integer factor per vector.

**Reduced basis.**  Let ``R`` be the reduced row echelon form of ``A`` over QQ, with pivot
columns ``P`` and free columns ``F``.  For each free column ``f`` the vector ``k_f`` with
``k_f[f] = 1``, ``k_f[g] = 0`` on the other free columns and ``k_f[p_i] = −R[i, f]`` on the
pivots is in the kernel, and these vectors are a basis; since ``R[i, f] = 0`` for
``f < p_i``, ``k_f`` vanishes on the pivots after ``f`` (so ``f`` is the last non-zero
coordinate of ``k_f``).  FLINT's ``nmod_mat_nullspace`` returns exactly these vectors for
``A mod p``.

**Compression.**  A tall matrix (more rows than ``(1 + COMPRESS_SLACK)`` times its columns, as
the Lie operators' are) is first replaced by ``B = C · A`` with a sparse random integer ``C``
of ``n + COMPRESS_EXTRA`` rows (each row of ``A`` added to two rows of ``B`` with random
coefficients, seeded): ``ker A ⊆ ker B`` always, with equality for almost every ``C``; the
elimination mod p then costs about a third.

**Why the result is exact.**  Let ``d_p`` be the nullity of ``B mod p`` and ``d`` the
smallest over the primes used.  Reduction mod p cannot raise a rank, so
``d ≥ dim ker_QQ B ≥ dim ker_QQ A``.  The candidate basis (``d`` vectors, lifted from the
primes that agree on the smallest nullity and on the lexicographically first pivot set) is
accepted only if (1) ``A · k = 0`` exactly over ZZ for every vector (with the original ``A``,
not ``B``) and (2) every ``k_f`` vanishes on the pivots after ``f``.  By (1) the ``d``
vectors -- independent, the identity on ``F`` -- lie in ``ker A``, whose dimension is at most
``d``: they span it.  By (2) the rows ``e_{p_i} − Σ_f k_f[p_i] e_f`` annihilate them, have
their pivot at ``p_i`` and zeros at the free columns before it: they are a reduced echelon
basis of the row space of ``A``, which is unique, so ``P`` is the pivot set of ``R`` and the
vectors are the reduced basis.  An unlucky prime (one that divides a pivot minor: a larger
nullity, or the same nullity with later pivots) is outvoted by the rule above once a good
prime has been seen; a reconstruction from too few bits, an unlucky compression or only
unlucky primes fail (1) or (2), and more primes are used (and, when the reconstruction is
stable but wrong, the ``fmpz_mat`` nullspace of ``A`` itself).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import flint
import numpy as np

from bracketalg.algebra.multimodular import prime
from bracketalg.parallel import map_unordered, worker_count

__all__ = [
    "COMPRESS_EXTRA",
    "COMPRESS_SLACK",
    "MAX_PRIMES",
    "KernelStats",
    "exact_nullspace",
    "rational_reconstruction",
    "reduced_kernel",
]

COMPRESS_SLACK = 0.2
"""A matrix with more than ``(1 + COMPRESS_SLACK) · ncols`` rows is compressed first."""

COMPRESS_EXTRA = 8
"""Rows of the compressed matrix beyond its column count."""

MAX_PRIMES = 24
"""Primes (62-bit) tried before :func:`exact_nullspace` falls back to the ``fmpz_mat``
nullspace (about 1,500 bits of numerator and denominator)."""


@dataclass
class KernelStats:
    """What :func:`exact_nullspace` did: the primes it used, the candidate bases that failed
    the exact check, whether the matrix was compressed and whether it fell back to the
    ``fmpz_mat`` nullspace."""

    primes: list[int] = field(default_factory=list)
    rejected: int = 0
    compressed: bool = False
    fallback: bool = False


def rational_reconstruction(a: int, modulus: int, bound: int) -> tuple[int, int] | None:
    """``(n, d)`` with ``n ≡ a·d (mod modulus)``, ``|n| ≤ bound``, ``0 < d ≤ bound`` and
    ``gcd(n, d) = 1`` (Wang's algorithm; unique when ``2·bound² < modulus``), or None.

    Examples
    --------
    >>> m = 10007 * 10009
    >>> rational_reconstruction(-3 * pow(7, -1, m) % m, m, 1000)
    (-3, 7)
    """
    r0, r1, s0, s1 = modulus, a % modulus, 0, 1
    while r1 > bound:
        q = r0 // r1
        r0, r1, s0, s1 = r1, r0 - q * r1, s1, s0 - q * s1
    if s1 == 0 or abs(s1) > bound or math.gcd(r1, abs(s1)) != 1:
        return None
    return (r1, s1) if s1 > 0 else (-r1, -s1)


def _compress(nrows: int, ncols: int, rows, cols, vals, seed: int):
    """``C · A`` for a sparse random ``C`` of ``ncols + COMPRESS_EXTRA`` rows: row i of ``A``
    goes to row ``π(i) mod nout`` (every row of the output is hit) and to a random one, with
    random coefficients in [1, 2^20]."""
    rng = np.random.default_rng(seed)
    nout = ncols + COMPRESS_EXTRA
    first = rng.permutation(nrows) % nout
    second = rng.integers(0, nout, size=nrows)
    c1 = rng.integers(1, 2**20, size=nrows)
    c2 = rng.integers(1, 2**20, size=nrows)
    big = vals.dtype == object
    coef = (lambda c: c.astype(object)) if big else (lambda c: c)
    out_rows = np.concatenate([first[rows], second[rows]])
    out_vals = np.concatenate([vals * coef(c1)[rows], vals * coef(c2)[rows]])
    key = out_rows.astype(np.int64) * ncols + np.concatenate([cols, cols])
    uniq, inv = np.unique(key, return_inverse=True)
    summed = np.zeros(len(uniq), object if big else np.int64)
    np.add.at(summed, inv.ravel(), out_vals)
    nz = summed != 0
    return nout, uniq[nz] // ncols, uniq[nz] % ncols, summed[nz]


def _kernel_mod(shared, p: int):
    """The reduced kernel basis of the shared matrix mod ``p``: (free columns, the basis as
    an (ncols × nullity) array of residues)."""
    nrows, ncols, rows, cols, vals = shared
    mat = flint.nmod_mat(nrows, ncols, p)
    for i, j, x in zip(rows.tolist(), cols.tolist(), (vals % p).tolist(), strict=True):
        mat[i, j] = x
    basis, nullity = mat.nullspace()
    r = np.arange(nullity)
    select = flint.nmod_mat(ncols, nullity, p)
    for i in r.tolist():
        select[i, i] = 1
    entries = [int(x) for x in (basis * select).entries()] if nullity else []
    arr = np.array(entries, dtype=np.uint64).reshape(ncols, nullity)
    # the free column of a reduced kernel vector is its last non-zero coordinate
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
        vec = [n * (den // dd) for n, dd in ints]
        g = 0
        for v in vec:
            g = math.gcd(g, v)
        vectors[k] = [v // g for v in vec] if g else vec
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
    prod = vectors[:, cols].T * vals.astype(object)[:, None]  # (nnz × nullity)
    out = np.zeros((nrows, len(vectors)), dtype=object)
    np.add.at(out, rows, prod)
    return not out.any()


def exact_nullspace(nrows: int, ncols: int, rows: np.ndarray, cols: np.ndarray,
                    vals: np.ndarray, executor=None, *, primes=None, seed: int = 0,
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
        Where the primes run (one job each, the matrix sent once; ``None``: here).
    primes : iterable of int, optional
        The primes to use, in order (default: the 62-bit primes of
        :func:`bracketalg.algebra.multimodular.prime`); a test may force unlucky ones.
    seed : int
        The compression's random seed (the result does not depend on it).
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
                                   seed=seed, stats=stats)
    return _columns(vectors, free, ncols)


def reduced_kernel(nrows: int, ncols: int, rows: np.ndarray, cols: np.ndarray,
                   vals: np.ndarray, executor=None, *, primes=None, seed: int = 0,
                   stats: KernelStats | None = None) -> tuple[tuple[int, ...], np.ndarray]:
    """:func:`exact_nullspace` as plain values: the free columns and the vectors (the rows
    of an object array of Python ints, each with a positive free entry) -- picklable."""
    stats = stats if stats is not None else KernelStats()
    original = (nrows, ncols, np.asarray(rows), np.asarray(cols), np.asarray(vals))
    work = original
    if nrows > (1 + COMPRESS_SLACK) * ncols:
        work = (ncols + COMPRESS_EXTRA, ncols, *_compress(*original, seed)[1:])
        stats.compressed = True
    source = iter(primes) if primes is not None else (prime(k) for k in range(MAX_PRIMES))
    per_round = max(1, worker_count(executor))
    results: list[tuple[int, tuple, np.ndarray]] = []
    last = None
    while len(results) < MAX_PRIMES:
        batch = [p for _, p in zip(range(per_round if results else max(2, per_round)),
                                   source, strict=False)]
        if not batch:
            break
        for i, (free, arr) in sorted(map_unordered(_kernel_mod, batch, executor,
                                                   shared=work, batch_size=1)):
            results.append((batch[i], free, arr))
            stats.primes.append(batch[i])
        lifted = _lift(results, ncols)
        if lifted is None:
            continue
        if _verified(*lifted, nrows, *original[2:]):
            return _positive(*lifted)
        stats.rejected += 1
        if last is not None and _same(last, lifted):
            break  # stable but wrong: an unlucky compression, or only unlucky primes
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


def _columns(vectors: np.ndarray, free: tuple, ncols: int) -> flint.fmpz_mat:
    """The vectors as the columns of an fmpz_mat."""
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
        g = 0
        for v in vectors[k].tolist():
            g = math.gcd(g, v)
        vectors[k] //= g
        free.append(int(np.nonzero(vectors[k])[0][-1]))
    return _positive(tuple(free), vectors)
