"""Exact and modular linear algebra on python-flint matrices.

Every stage that needs a rank, an echelon form or a kernel calls these functions, so the
conventions live in one place:

* matrices are given as sequences of rows (lists of ints / ``fmpz`` / ``fmpq``) or flint matrices;
* kernels are returned as lists of row vectors (the flint routines return column bases);
* modular routines take a prime ``p`` (default :data:`DEFAULT_PRIME`, a 62-bit prime);
  a rank computed mod p is a lower bound of the rank over QQ, equal to it unless p divides
  one of the finitely many non-zero maximal minors -- callers that claim exactness verify.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import flint

__all__ = [
    "rational_reconstruction",
    "DEFAULT_PRIME",
    "PRIME_1_MOD_4",
    "Row",
    "nmod_matrix",
    "fmpz_matrix",
    "fmpq_matrix",
    "rank_mod_p",
    "rank_exact",
    "nullspace_mod_p",
    "nullspace_exact",
    "primitive_vector",
    "rref_mod_p",
    "lll_reduce",
    "saturated_kernel_basis",
    "determinant",
    "IncrementalEchelon",
]


#: A 62-bit prime (2^62 - 57); fits flint's word-size ``nmod``.
DEFAULT_PRIME = 4611686018427387847
#: A prime p = 1 mod 4 (so that i = sqrt(-1) exists mod p): 2^62 - 143.
#: (2^62 - 131, used before, is 199 * 23174301600137627.)
PRIME_1_MOD_4 = 4611686018427387761

Row = Sequence[int]


def _as_rows(matrix) -> list[list]:
    if isinstance(matrix, (flint.fmpz_mat, flint.fmpq_mat, flint.nmod_mat)):
        return [list(r) for r in matrix.tolist()]
    return [list(r) for r in matrix]


def nmod_matrix(
    rows: Sequence[Row], p: int = DEFAULT_PRIME, ncols: int | None = None
) -> flint.nmod_mat:
    """The matrix of ``rows`` reduced mod ``p`` (rational entries are reduced too)."""
    rows = _as_rows(rows)
    n = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    if not rows:
        return flint.nmod_mat(0, n, p)
    flat = [
        int(x) % p if not isinstance(x, flint.fmpq) else _fmpq_mod(x, p) for r in rows for x in r
    ]
    return flint.nmod_mat(len(rows), n, flat, p)


def _fmpq_mod(x: flint.fmpq, p: int) -> int:
    num, den = int(x.p), int(x.q)
    if den % p == 0:
        raise ZeroDivisionError(f"denominator {den} vanishes mod {p}")
    return num * pow(den, -1, p) % p


def fmpz_matrix(rows: Sequence[Row], ncols: int | None = None) -> flint.fmpz_mat:
    rows = _as_rows(rows)
    n = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    if not rows:
        return flint.fmpz_mat(0, n)
    return flint.fmpz_mat(rows)


def fmpq_matrix(rows: Sequence[Row], ncols: int | None = None) -> flint.fmpq_mat:
    rows = _as_rows(rows)
    n = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    if not rows:
        return flint.fmpq_mat(0, n)
    return flint.fmpq_mat(rows)


def rank_mod_p(rows: Sequence[Row], p: int = DEFAULT_PRIME) -> int:
    """Rank of ``rows`` over GF(p)."""
    rows = _as_rows(rows)
    return nmod_matrix(rows, p).rank() if rows else 0


def rank_exact(rows: Sequence[Row]) -> int:
    """Rank over QQ (fraction-free on ``fmpz_mat`` when the entries are integers)."""
    rows = _as_rows(rows)
    if not rows:
        return 0
    if any(isinstance(x, flint.fmpq) for r in rows for x in r):
        return fmpq_matrix(rows).rank()
    return fmpz_matrix(rows).rank()


def nullspace_mod_p(
    rows: Sequence[Row], p: int = DEFAULT_PRIME, ncols: int | None = None
) -> list[list[int]]:
    """A basis (as row vectors with entries in [0, p)) of {x : M x = 0} over GF(p)."""
    mat = nmod_matrix(rows, p, ncols)
    basis, nullity = mat.nullspace()
    cols = basis.tolist()
    return [[int(cols[i][j]) for i in range(mat.ncols())] for j in range(nullity)]


def nullspace_exact(rows: Sequence[Row], ncols: int | None = None) -> list[list[int]]:
    """An integer basis (row vectors, primitive) of the rational kernel {x : M x = 0}."""
    rows = _as_rows(rows)
    n = ncols if ncols is not None else (len(rows[0]) if rows else 0)
    if not rows:
        return [[int(i == j) for i in range(n)] for j in range(n)]
    if any(isinstance(x, flint.fmpq) for r in rows for x in r):
        rows = _clear_row_denominators(rows)
    mat = fmpz_matrix(rows, n)
    basis, nullity = mat.nullspace()
    cols = basis.tolist()
    out = []
    for j in range(nullity):
        vec = [int(cols[i][j]) for i in range(n)]
        out.append(primitive_vector(vec))
    return out


def _clear_row_denominators(rows):
    out = []
    for r in rows:
        den = 1
        for x in r:
            if isinstance(x, flint.fmpq):
                den = den * int(x.q) // _gcd(den, int(x.q))
        out.append([int(flint.fmpq(x) * den) for x in r])
    return out


def _gcd(a: int, b: int) -> int:
    return math.gcd(a, b)


def primitive_vector(vec: Sequence[int]) -> list[int]:
    """Divide an integer vector by the gcd of its entries; first non-zero entry positive."""
    g = 0
    for x in vec:
        g = math.gcd(g, int(x))
    if g == 0:
        return [0] * len(vec)
    out = [int(x) // g for x in vec]
    for x in out:
        if x:
            if x < 0:
                out = [-y for y in out]
            break
    return out


def rref_mod_p(rows: Sequence[Row], p: int = DEFAULT_PRIME) -> tuple[list[list[int]], list[int]]:
    """Reduced row echelon form over GF(p): (non-zero rows, pivot columns)."""
    mat = nmod_matrix(rows, p)
    red, rank = mat.rref()
    lst = [[int(x) for x in r] for r in red.tolist()[:rank]]
    pivots = [next(j for j, x in enumerate(r) if x) for r in lst]
    return lst, pivots


def lll_reduce(vectors: Sequence[Row]) -> list[list[int]]:
    """LLL-reduced basis of the integer lattice spanned by ``vectors`` (independent rows)."""
    if not vectors:
        return []
    reduced = fmpz_matrix(vectors).lll()
    return [[int(x) for x in r] for r in reduced.tolist() if any(r)]


def saturated_kernel_basis(rows: Sequence[Row], ncols: int | None = None) -> list[list[int]]:
    """A short integer basis of the kernel lattice ker(M) ∩ Z^n, LLL-reduced.

    The kernel lattice is saturated (every integer kernel vector is an integer combination),
    obtained as the HNF-saturation of flint's rational kernel basis, then LLL-reduced.
    """
    basis = nullspace_exact(rows, ncols)
    if not basis:
        return []
    # Saturate: the lattice Q-span ∩ Z^n is the kernel of the kernel of the basis.
    dual = nullspace_exact(basis)
    saturated = (
        nullspace_exact(dual, len(basis[0]))
        if dual
        else [[int(i == j) for i in range(len(basis[0]))] for j in range(len(basis[0]))]
    )
    return lll_reduce(saturated)


def determinant(rows: Sequence[Sequence]):
    """Determinant of a square matrix over any commutative ring (ints, fmpq, nmod, flint
    polynomials): cofactor expansion along the first row, skipping zeros, up to 4×4; above
    that fraction-free Bareiss elimination, whose divisions are exact (entries must support
    exact ``/``: flint polynomials, fmpq).
    """
    m = [list(r) for r in rows]
    n = len(m)
    if n == 0:
        return 1
    if n <= 4:
        return _cofactor(m)
    sign, prev = 1, None
    for c in range(n - 1):
        if m[c][c] == 0:
            swap = next((r for r in range(c + 1, n) if m[r][c] != 0), None)
            if swap is None:
                return m[0][0] * 0
            m[c], m[swap] = m[swap], m[c]
            sign = -sign
        for r in range(c + 1, n):
            for j in range(c + 1, n):
                val = m[r][j] * m[c][c] - m[r][c] * m[c][j]
                m[r][j] = val if prev is None else val / prev
        prev = m[c][c]
    return sign * m[n - 1][n - 1]


def _cofactor(m):
    n = len(m)
    if n == 1:
        return m[0][0]
    if n == 2:
        return m[0][0] * m[1][1] - m[0][1] * m[1][0]
    total = m[0][0] * 0
    for j in range(n):
        if m[0][j] == 0:
            continue
        term = m[0][j] * _cofactor([row[:j] + row[j + 1:] for row in m[1:]])
        total = total + term if j % 2 == 0 else total - term
    return total


@dataclass
class IncrementalEchelon:
    """Incremental row echelon basis over GF(p): add vectors one at a time, keep the
    independent ones.

    ``add(v)`` reduces ``v`` against the rows kept so far and returns ``True`` (and keeps the
    reduced row) when it is independent of them.  Used to select a basis from a stream of
    candidates -- invariant evaluations, products of generators -- and to stop as soon as a
    known dimension is reached.

    >>> e = IncrementalEchelon(ncols=3, p=7)
    >>> e.add([1, 2, 3]), e.add([2, 4, 6]), e.add([0, 1, 0]), e.rank
    (True, False, True, 2)
    """

    ncols: int
    p: int = DEFAULT_PRIME
    rows: dict[int, list[int]] = field(default_factory=dict)  # pivot -> normalised row

    @property
    def rank(self) -> int:
        return len(self.rows)

    def reduce(self, vec: Iterable[int]) -> list[int]:
        p = self.p
        v = [int(x) % p for x in vec]
        for pivot in sorted(self.rows):
            c = v[pivot]
            if c:
                row = self.rows[pivot]
                v = [(a - c * b) % p for a, b in zip(v, row)]
        return v

    def add(self, vec: Iterable[int]) -> bool:
        v = self.reduce(vec)
        pivot = next((j for j, x in enumerate(v) if x), None)
        if pivot is None:
            return False
        inv = pow(v[pivot], -1, self.p)
        v = [x * inv % self.p for x in v]
        # keep the basis fully reduced so that reduce() needs one pass in pivot order
        for piv, row in self.rows.items():
            c = row[pivot]
            if c:
                self.rows[piv] = [(a - c * b) % self.p for a, b in zip(row, v)]
        self.rows[pivot] = v
        return True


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
