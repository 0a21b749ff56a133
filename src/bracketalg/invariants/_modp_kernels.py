"""Numba kernels of :mod:`bracketalg.invariants.exact_kernel`: sparse elimination modulo a
prime below 2^31 (products of two residues fit in an int64)."""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["MAX_PRIME", "kernel_mod_p"]

MAX_PRIME = 2**31
"""The primes of :func:`kernel_mod_p` are below this (a product of residues fits an int64)."""


@numba.njit(cache=True)
def _inverse(a: int, p: int) -> int:
    r, e = 1, p - 2
    a %= p
    while e:
        if e & 1:
            r = r * a % p
        a = a * a % p
        e >>= 1
    return r


@numba.njit(cache=True)
def _echelon(nrows, ncols, indptr, indices, data, p, col_at, pos_of):
    """Row-by-row elimination in the column order ``col_at``: per column, its pivot row
    (normalised to 1 there; only the entries of later positions stored), or none."""
    start = np.full(ncols, -1, np.int64)
    length = np.zeros(ncols, np.int64)
    cap = max(1024, 2 * len(data))
    cols = np.empty(cap, np.int64)
    vals = np.empty(cap, np.int64)
    used = 0
    w = np.zeros(ncols, np.int64)
    for r in range(nrows):
        lo = ncols
        for k in range(indptr[r], indptr[r + 1]):
            c = indices[k]
            w[c] = (w[c] + data[k]) % p
            lo = min(lo, pos_of[c])
        for j in range(lo, ncols):
            c = col_at[j]
            x = w[c]
            if x == 0:
                continue
            w[c] = 0
            if start[c] >= 0:  # reduce by the pivot row of c (later positions only)
                for k in range(start[c], start[c] + length[c]):
                    w[cols[k]] = (w[cols[k]] - x * vals[k]) % p
                continue
            inv = _inverse(x, p)  # a new pivot row: the rest of w, normalised
            first = used
            for jj in range(j + 1, ncols):
                cc = col_at[jj]
                if w[cc] != 0:
                    if used == cap:
                        cap *= 2
                        cols2 = np.empty(cap, np.int64)
                        cols2[:used] = cols[:used]
                        cols = cols2
                        vals2 = np.empty(cap, np.int64)
                        vals2[:used] = vals[:used]
                        vals = vals2
                    cols[used] = cc
                    vals[used] = w[cc] * inv % p
                    used += 1
                    w[cc] = 0
            start[c] = first
            length[c] = used - first
            break
    return start, length, cols[:used], vals[:used]


@numba.njit(cache=True)
def _back_substitute(ncols, p, col_at, start, length, cols, vals, free):
    """The kernel vector per free column (1 there, 0 at the other free columns)."""
    out = np.zeros((len(free), ncols), np.int64)
    for i in range(len(free)):
        x = out[i]
        x[free[i]] = 1
        for j in range(ncols - 1, -1, -1):
            c = col_at[j]
            if start[c] < 0:
                continue
            s = 0
            for k in range(start[c], start[c] + length[c]):
                s = (s + vals[k] * x[cols[k]]) % p
            x[c] = (p - s) % p
    return out


def kernel_mod_p(nrows: int, ncols: int, rows: np.ndarray, cols: np.ndarray,
                 vals: np.ndarray, p: int) -> np.ndarray:
    """A basis of the right kernel mod ``p`` (< :data:`MAX_PRIME`) of the sparse matrix, as
    the rows of an int64 array (one per free column of the elimination; any basis).

    The columns are eliminated from the last one to the first, the rows in their order:
    on the Lie operators' matrices (monomials in order, nearly triangular) this keeps the
    fill below the matrix's own entries, where a dense elimination fills everything."""
    if not 1 < p < MAX_PRIME:
        raise ValueError(f"the prime must be below 2^31, got {p}")
    order = np.lexsort((cols, rows))
    r, c = rows[order], cols[order]
    v = np.asarray(vals[order] % p, dtype=np.int64)
    indptr = np.searchsorted(r, np.arange(nrows + 1)).astype(np.int64)
    col_at = np.arange(ncols - 1, -1, -1, dtype=np.int64)
    pos_of = np.empty(ncols, np.int64)
    pos_of[col_at] = np.arange(ncols)
    start, length, pcols, pvals = _echelon(nrows, ncols, indptr, c.astype(np.int64), v, p,
                                           col_at, pos_of)
    free = np.nonzero(start < 0)[0].astype(np.int64)
    return _back_substitute(ncols, p, col_at, start, length, pcols, pvals, free)
