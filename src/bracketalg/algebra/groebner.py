"""Degree-truncated homogeneous Gröbner bases, degree by degree (F4-style linear algebra).

For a homogeneous ideal I and the degree-reverse-lexicographic order, a Gröbner basis can be
built one degree at a time: at degree d the S-pairs whose lcm has degree d (after Buchberger's
criteria, in Gebauer–Möller form) are written as rows of a Macaulay matrix, every reducible
monomial gets one reducer ``m · g`` (symbolic preprocessing), and the rows are reduced by the
reducers and echelonised; the new pivots are the basis elements of degree d.  Nothing above a
fixed bound D is ever computed (a *truncated* basis: it is a Gröbner basis of I in every degree
≤ D, and its elements of degree ≤ D are those of the reduced Gröbner basis of I).

Generators may be inserted incrementally in increasing degree (:meth:`TruncatedGroebner.insert`),
which tells which of them are new modulo the ideal of the earlier ones -- Hilbert's redundancy
test of the invariant pruner.  Arithmetic is over GF(p) (``p < 2^31``, so products of residues
fit in int64 and the elimination is vectorised with numpy) or exact over QQ (``field="qq"``,
numpy object arrays of ``fmpq``; meant for small inputs and cross-checks).

Monomials are packed into integers, variable ``n-1`` in the most significant field, so that for
monomials of equal degree a *smaller* packed integer is a *larger* monomial in degrevlex
(variables ordered x0 > x1 > ... as in flint and sympy).  Each field has a guard bit, which
makes divisibility one subtraction: ``l | m`` iff ``((m | H) - l) & H == H``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import flint
import numpy as np

from bracketalg.errors import InputError

__all__ = [
    "GB_PRIME",
    "ModP",
    "Rationals",
    "object_array",
    "make_field",
    "rref",
    "first_independent_rows",
    "Packing",
    "TruncatedGroebner",
    "groebner_basis",
]


#: 2^31 - 1: a prime whose residues multiply without overflow in int64.
GB_PRIME = 2147483647


# --- coefficient fields -------------------------------------------------------------------------


@dataclass(frozen=True)
class ModP:
    """GF(p) on int64 numpy arrays (``p < 2^31``)."""

    p: int = GB_PRIME

    def __post_init__(self) -> None:
        if not 2 <= self.p < 2**31:
            raise ValueError(f"the modular Gröbner engine needs a prime below 2^31, got {self.p}")

    dtype = np.int64
    name = "modp"

    def coerce(self, coeffs: Iterable) -> np.ndarray:
        p = self.p
        out = []
        for c in coeffs:
            if isinstance(c, flint.fmpq):
                num, den = int(c.p), int(c.q)
                if den % p == 0:
                    raise ZeroDivisionError(f"denominator {den} vanishes mod {p}")
                out.append(num * pow(den, -1, p) % p)
            else:
                out.append(int(c) % p)
        return np.array(out, dtype=np.int64)

    def zeros(self, shape) -> np.ndarray:
        return np.zeros(shape, dtype=np.int64)

    def scale_to_monic(self, row: np.ndarray, c: int) -> np.ndarray:
        return row * pow(int(row[c]), -1, self.p) % self.p

    def submul(self, block: np.ndarray, coef: np.ndarray, row: np.ndarray) -> np.ndarray:
        """``block - coef ⊗ row``."""
        return (block - (coef[:, None] * row[None, :]) % self.p) % self.p

    def to_python(self, c) -> int:
        return int(c)


@dataclass(frozen=True)
class Rationals:
    """QQ on numpy object arrays of ``fmpq`` (exact, slow: for small inputs)."""

    dtype = object
    name = "qq"

    def coerce(self, coeffs: Iterable) -> np.ndarray:
        return object_array([flint.fmpq(c) for c in coeffs])

    def zeros(self, shape) -> np.ndarray:
        out = np.empty(shape, dtype=object)
        out.fill(flint.fmpq(0))
        return out

    def scale_to_monic(self, row: np.ndarray, c: int) -> np.ndarray:
        return row * (1 / flint.fmpq(row[c]))

    def submul(self, block: np.ndarray, coef: np.ndarray, row: np.ndarray) -> np.ndarray:
        return block - coef[:, None] * row[None, :]

    def to_python(self, c) -> flint.fmpq:
        return flint.fmpq(c)


def object_array(items: Sequence) -> np.ndarray:
    """A 1-D numpy object array holding ``items`` as they are."""
    out = np.empty(len(items), dtype=object)
    out[:] = list(items)
    return out


def make_field(field: str = "modp", p: int = GB_PRIME):
    if field == "modp":
        return ModP(p)
    if field == "qq":
        return Rationals()
    raise ValueError(f"unknown field {field!r}: expected 'modp' or 'qq'")


def rref(mat: np.ndarray, fld) -> tuple[np.ndarray, list[int]]:
    """Reduced row echelon form of a 2-D array over ``fld``: (non-zero rows, pivot columns)."""
    m = mat.copy()
    nrows, ncols = m.shape
    r = 0
    pivots: list[int] = []
    for c in range(ncols):
        if r == nrows:
            break
        nz = np.flatnonzero(m[r:, c])
        if nz.size == 0:
            continue
        k = r + int(nz[0])
        if k != r:
            m[[r, k]] = m[[k, r]]
        m[r, c:] = fld.scale_to_monic(m[r, c:], 0)
        others = np.flatnonzero(m[:, c])
        others = others[others != r]
        if others.size:
            m[others, c:] = fld.submul(m[others, c:], m[others, c], m[r, c:])
        pivots.append(c)
        r += 1
    return m[:r], pivots


def first_independent_rows(mat: np.ndarray, fld) -> list[int]:
    """Indices of the rows that are independent of the rows before them (greedy, in order)."""
    if mat.shape[0] == 0:
        return []
    _, pivots = rref(np.ascontiguousarray(mat.T), fld)
    return pivots


# --- packed monomials ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Packing:
    """Exponent vectors with entries < 2^(width-1) packed into one integer (guard bit per field)."""

    nvars: int
    width: int

    @classmethod
    def for_degree(cls, nvars: int, max_degree: int) -> Packing:
        return cls(nvars, max(1, int(max_degree)).bit_length() + 1)

    @property
    def dtype(self):
        return np.int64 if self.nvars * self.width <= 63 else object

    @property
    def guard(self) -> int:
        return sum(1 << (i * self.width + self.width - 1) for i in range(self.nvars))

    def pack(self, exps: Sequence[Sequence[int]]) -> np.ndarray:
        if self.dtype is np.int64:
            arr = np.asarray(exps, dtype=np.int64).reshape(-1, self.nvars)
            shifts = np.arange(self.nvars, dtype=np.int64) * self.width
            return np.left_shift(arr, shifts).sum(axis=1)
        w = self.width
        return object_array([sum(int(e) << (i * w) for i, e in enumerate(row)) for row in exps])

    def array(self, packed: Sequence) -> np.ndarray:
        """A numpy array of packed monomials in this packing's dtype."""
        if self.dtype is np.int64:
            return np.array(packed, dtype=np.int64)
        return object_array([int(m) for m in packed])

    def unpack(self, m: int) -> tuple[int, ...]:
        m, mask = int(m), (1 << self.width) - 1
        return tuple((m >> (i * self.width)) & mask for i in range(self.nvars))

    def divisible(self, m, lms: np.ndarray) -> np.ndarray:
        """Boolean array (broadcasting): which packed monomials in ``lms`` divide ``m``."""
        h = self.guard
        return ((m | h) - lms) & h == h


def _divides(a: tuple[int, ...], b: tuple[int, ...]) -> bool:
    return all(x <= y for x, y in zip(a, b, strict=True))


# --- the engine ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Element:
    """A basis element: monic, its monomials packed and sorted (leading monomial first)."""

    degree: int
    monos: np.ndarray
    coeffs: np.ndarray
    lm_exps: tuple[int, ...]

    @property
    def lm(self):
        return self.monos[0]


@dataclass
class TruncatedGroebner:
    """A homogeneous Gröbner basis in degrevlex, complete through :attr:`degree` ≤ ``max_degree``.

    >>> gb = TruncatedGroebner(3, max_degree=3, field="qq")
    >>> x, y, z = flint.fmpq_mpoly_ctx.get(("x", "y", "z"), "degrevlex").gens()
    >>> gb.insert([x*y - z**2, x**2 - y*z])
    [True, True]
    >>> gb.complete(3); [str(g) for g in gb.polynomials(("x", "y", "z"))]
    ['x^2 - y*z', 'x*y - z^2', 'y^2*z - x*z^2']
    >>> gb.insert([x**3 - x*y*z, y**3])        # x^3 - xyz lies in the ideal, y^3 does not
    [False, True]
    """

    nvars: int
    max_degree: int
    field: str = "modp"
    p: int = GB_PRIME
    degree: int = 0
    elements: list[_Element] = dataclasses.field(default_factory=list)
    alive: list[int] = dataclasses.field(default_factory=list)
    stats: dict = dataclasses.field(
        default_factory=lambda: {"pairs": 0, "rows": 0, "reducers": 0, "steps": 0}
    )

    def __post_init__(self) -> None:
        self.fld = make_field(self.field, self.p)
        self.packing = Packing.for_degree(self.nvars, self.max_degree)
        self.pairs = np.zeros((0, 3 + self.nvars), dtype=np.int64)  # (degree, i, j, lcm...)
        self.lms = np.zeros((0, self.nvars), dtype=np.int64)  # leading exponents by element

    # -- conversion ----------------------------------------------------------------------------

    def _sparse(self, poly) -> tuple[int, np.ndarray, np.ndarray] | None:
        """(degree, packed monomials sorted, field coefficients) of a homogeneous polynomial."""
        if isinstance(poly, dict):
            items = [(tuple(e), c) for e, c in poly.items() if c]
            exps, coeffs = [e for e, _ in items], [c for _, c in items]
        else:
            exps, coeffs = list(poly.monoms()), list(poly.coeffs())
        if not exps:
            return None
        if any(len(e) != self.nvars for e in exps):
            raise InputError(
                f"polynomial in {len(exps[0])} variables given to a basis in {self.nvars}"
            )
        degs = {sum(e) for e in exps}
        if len(degs) != 1:
            raise InputError("the truncated Gröbner engine takes homogeneous polynomials only")
        deg = degs.pop()
        if deg > self.max_degree:
            raise InputError(f"degree {deg} exceeds the truncation bound {self.max_degree}")
        monos = self.packing.pack(exps)
        vals = self.fld.coerce(coeffs)
        order = np.argsort(monos, kind="stable")
        monos, vals = monos[order], vals[order]
        keep = np.flatnonzero(vals)
        if keep.size == 0:
            return None
        return deg, monos[keep], vals[keep]

    def terms(self, index: int) -> list[tuple[tuple[int, ...], object]]:
        """Terms ``(exponents, coefficient)`` of basis element ``index``, leading term first."""
        el = self.elements[index]
        return [
            (self.packing.unpack(m), self.fld.to_python(c))
            for m, c in zip(el.monos, el.coeffs, strict=True)
        ]

    def polynomials(self, names: Sequence[str]) -> list:
        """The basis as flint polynomials: ``nmod_mpoly`` (mod p) or ``fmpq_mpoly`` (QQ)."""
        if self.field == "modp":
            ctx = flint.nmod_mpoly_ctx.get(tuple(names), ordering="degrevlex", modulus=self.p)
        else:
            ctx = flint.fmpq_mpoly_ctx.get(tuple(names), "degrevlex")
        return [ctx.from_dict(dict(self.terms(i))) for i in range(len(self.elements))]

    @property
    def leading_monomials(self) -> list[tuple[int, ...]]:
        return [el.lm_exps for el in self.elements]

    # -- linear algebra on Macaulay matrices ---------------------------------------------------

    def _reduce_rows(
        self, rows: list[tuple[np.ndarray, np.ndarray]]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Reduce homogeneous rows (same degree) by multiples of the basis.

        Returns ``(W, monos)``: the reduced rows restricted to the irreducible columns ``monos``
        (packed, sorted); every row of W is the normal form of the corresponding input row.
        """
        fld, pk = self.fld, self.packing
        if self.elements:
            lms = pk.array([el.lm for el in self.elements])
            nterms = np.array([el.monos.size for el in self.elements], dtype=np.int64)
        known = np.unique(np.concatenate([m for m, _ in rows]))
        frontier = known
        reducers: dict = {}  # packed monomial -> element index
        while frontier.size and self.elements:
            div = pk.divisible(frontier[:, None], lms[None, :])
            has = np.flatnonzero(div.any(axis=1))
            if has.size == 0:
                break
            cost = np.where(div[has], nterms[None, :], np.iinfo(np.int64).max)
            choice = cost.argmin(axis=1)
            new_monos = []
            for m, gi in zip(frontier[has], choice, strict=True):
                reducers[m] = int(gi)
                el = self.elements[gi]
                new_monos.append(el.monos + (m - el.lm))
            cand = np.unique(np.concatenate(new_monos))
            frontier = np.setdiff1d(cand, known, assume_unique=True)
            known = np.union1d(known, frontier)
        cols = known
        self.stats["rows"] += len(rows)
        self.stats["reducers"] += len(reducers)
        mat = fld.zeros((len(rows), cols.size))
        for r, (m, c) in enumerate(rows):
            mat[r, np.searchsorted(cols, m)] = c
        red_monos = list(reducers)
        pivot_cols = np.searchsorted(cols, pk.array(red_monos)).astype(np.int64)
        order = np.argsort(pivot_cols, kind="stable")
        for k in order:
            c = int(pivot_cols[k])
            nz = np.flatnonzero(mat[:, c])
            if nz.size == 0:
                continue
            m = red_monos[k]
            el = self.elements[reducers[m]]
            rc = np.searchsorted(cols, el.monos + (m - el.lm))
            sub = np.ix_(nz, rc)
            mat[sub] = fld.submul(mat[sub], mat[nz, c], el.coeffs)
        free = np.ones(cols.size, dtype=bool)
        free[pivot_cols] = False
        return mat[:, free], cols[free]

    def _add_elements(self, echelon: np.ndarray, monos: np.ndarray, degree: int) -> None:
        for row in echelon:
            support = np.flatnonzero(row)
            el_monos, el_coeffs = monos[support], row[support]
            el = _Element(degree, el_monos, el_coeffs, self.packing.unpack(el_monos[0]))
            self.elements.append(el)
            self._update_pairs(len(self.elements) - 1)

    def _update_pairs(self, h: int) -> None:
        """Gebauer–Möller installation of the pairs of a new element ``h`` (Becker–Weispfenning
        UPDATE), on arrays: ``pairs`` rows are (degree, i, j, lcm exponents...)."""
        lh = np.array(self.elements[h].lm_exps, dtype=np.int64)
        self.lms = np.vstack([self.lms, lh])
        alive = np.array(self.alive, dtype=np.int64)
        if alive.size:
            lm_alive = self.lms[alive]
            lcm = np.maximum(lm_alive, lh)
            disjoint = ~np.any((lm_alive > 0) & (lh > 0), axis=1)
            # div[a, b]: lcm b divides lcm a (a pair other than a itself)
            div = np.all(lcm[None, :, :] <= lcm[:, None, :], axis=2)
            np.fill_diagonal(div, False)
            order = np.arange(alive.size)
            kept = np.zeros(alive.size, dtype=bool)
            for a in range(alive.size):
                kept[a] = disjoint[a] or not np.any(div[a] & ((order > a) | kept))
            sel = kept & ~disjoint  # the product criterion drops the disjoint ones
            new = np.column_stack(
                [lcm[sel].sum(axis=1), alive[sel], np.full(int(sel.sum()), h), lcm[sel]]
            ).astype(np.int64)
        else:
            new = np.zeros((0, 3 + self.nvars), dtype=np.int64)
        if self.pairs.shape[0]:
            lp = self.pairs[:, 3:]
            chain = (
                np.all(lh <= lp, axis=1)
                & np.any(np.maximum(self.lms[self.pairs[:, 1]], lh) != lp, axis=1)
                & np.any(np.maximum(self.lms[self.pairs[:, 2]], lh) != lp, axis=1)
            )
            self.pairs = self.pairs[~chain]
        self.pairs = np.vstack([self.pairs, new[new[:, 0] <= self.max_degree]])
        if alive.size:
            alive = alive[~np.all(lh <= self.lms[alive], axis=1)]
        self.alive = [*alive.tolist(), h]

    # -- public operations ---------------------------------------------------------------------

    def complete(self, degree: int) -> None:
        """Process the S-pairs of every degree up to ``degree`` (capped at ``max_degree``)."""
        for e in range(self.degree + 1, min(degree, self.max_degree) + 1):
            now = self.pairs[:, 0] == e
            todo, self.pairs = self.pairs[now], self.pairs[~now]
            if todo.shape[0]:
                self.stats["pairs"] += int(todo.shape[0])
                self.stats["steps"] += 1
                rows = [s for s in (self._spoly(pr) for pr in todo) if s[0].size]
                if not rows:
                    self.degree = e
                    continue
                reduced, monos = self._reduce_rows(rows)
                echelon, _ = rref(reduced, self.fld)
                self._add_elements(echelon, monos, e)
            self.degree = e

    def _spoly(self, pair: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The S-polynomial (lcm/lm_i) g_i − (lcm/lm_j) g_j of a pair row (monic elements)."""
        lcm, (i, j) = pair[3:], (int(pair[1]), int(pair[2]))
        parts = []
        for g in (i, j):
            el = self.elements[g]
            parts.append((el.monos + self.packing.pack([lcm - self.lms[g]])[0], el.coeffs))
        (mi, ci), (mj, cj) = parts
        monos = np.union1d(mi, mj)
        vec = self.fld.zeros((1, monos.size))
        vec[0, np.searchsorted(monos, mi)] = ci
        idx = np.searchsorted(monos, mj)
        vec[:, idx] = self.fld.submul(vec[:, idx], np.ones(1, dtype=self.fld.dtype), cj)
        keep = np.flatnonzero(vec[0])
        return monos[keep], vec[0, keep]

    def insert(self, polys: Sequence) -> list[bool]:
        """Add homogeneous generators of one degree d ≥ :attr:`degree`.

        The basis is first completed through degree d.  Returns, for each input, whether it is
        independent modulo the ideal of the basis *and the inputs before it* (those are kept;
        the others lie in the ideal).  Zero inputs are reported ``False``.
        """
        sparse = [self._sparse(f) for f in polys]
        degs = {s[0] for s in sparse if s is not None}
        if not degs:
            return [False] * len(sparse)
        if len(degs) != 1:
            raise InputError("insert() takes generators of a single degree at a time")
        d = degs.pop()
        if d < self.degree:
            raise InputError(
                f"the basis is already complete through degree {self.degree}; "
                f"generators of degree {d} must be inserted earlier"
            )
        self.complete(d)
        live = [i for i, s in enumerate(sparse) if s is not None]
        reduced, monos = self._reduce_rows([(sparse[i][1], sparse[i][2]) for i in live])
        chosen = first_independent_rows(reduced, self.fld)
        flags = [False] * len(sparse)
        for k in chosen:
            flags[live[k]] = True
        if chosen:
            old = [i for i, el in enumerate(self.elements) if el.degree == d]
            echelon, _ = rref(reduced[chosen], self.fld)
            start = len(self.elements)
            self._add_elements(echelon, monos, d)
            for i in old:
                self._tail_reduce(i, range(start, len(self.elements)))
        return flags

    def _tail_reduce(self, index: int, by: Iterable[int]) -> None:
        """Reduce the tail of element ``index`` by elements ``by`` of its degree (mutually reduced,
        whose supports avoid every older leading monomial), keeping the basis reduced."""
        el = self.elements[index]
        monos, coeffs = el.monos, el.coeffs
        for k in by:
            other = self.elements[k]
            pos = np.searchsorted(monos, other.lm)
            if pos < monos.size and monos[pos] == other.lm and coeffs[pos]:
                allm = np.union1d(monos, other.monos)
                vec = self.fld.zeros((1, allm.size))
                vec[0, np.searchsorted(allm, monos)] = coeffs
                c = np.array([coeffs[pos]], dtype=self.fld.dtype)
                idx = np.searchsorted(allm, other.monos)
                vec[:, idx] = self.fld.submul(vec[:, idx], c, other.coeffs)
                keep = np.flatnonzero(vec[0])
                monos, coeffs = allm[keep], vec[0, keep]
        self.elements[index] = _Element(el.degree, monos, coeffs, el.lm_exps)

    def normal_form_terms(self, poly) -> list[tuple[tuple[int, ...], object]]:
        """Normal form of a homogeneous polynomial (degree ≤ max_degree) as terms."""
        s = self._sparse(poly)
        if s is None:
            return []
        d, monos, coeffs = s
        self.complete(d)
        reduced, free = self._reduce_rows([(monos, coeffs)])
        row = reduced[0]
        return [
            (self.packing.unpack(free[k]), self.fld.to_python(row[k])) for k in np.flatnonzero(row)
        ]

    def normal_form(self, poly, names: Sequence[str]):
        """Normal form as a flint polynomial (``nmod_mpoly`` or ``fmpq_mpoly``) in ``names``."""
        if self.field == "modp":
            ctx = flint.nmod_mpoly_ctx.get(tuple(names), ordering="degrevlex", modulus=self.p)
        else:
            ctx = flint.fmpq_mpoly_ctx.get(tuple(names), "degrevlex")
        return ctx.from_dict(dict(self.normal_form_terms(poly)))

    def contains(self, poly) -> bool:
        """Ideal membership of a homogeneous polynomial of degree ≤ max_degree."""
        return not self.normal_form_terms(poly)

    def hilbert_function(self, degree: int) -> int:
        """dim (R/I)_degree: the monomials of that degree outside the leading-monomial ideal."""
        from itertools import combinations_with_replacement

        self.complete(degree)
        lms = [el.lm_exps for el in self.elements if el.degree <= degree]
        count = 0
        for combo in combinations_with_replacement(range(self.nvars), degree):
            e = [0] * self.nvars
            for v in combo:
                e[v] += 1
            if not any(_divides(lm, e) for lm in lms):
                count += 1
        return count


def groebner_basis(
    polys: Sequence,
    max_degree: int,
    *,
    field: str = "modp",
    p: int = GB_PRIME,
    nvars: int | None = None,
) -> TruncatedGroebner:
    """The truncated Gröbner basis (complete through ``max_degree``) of homogeneous ``polys``."""
    polys = [f for f in polys if not (hasattr(f, "is_zero") and f.is_zero())]
    if nvars is None:
        if not polys:
            raise InputError("give nvars for an empty list of generators")
        nvars = polys[0].context().nvars()
    gb = TruncatedGroebner(nvars, max_degree, field=field, p=p)
    by_degree: dict[int, list] = {}
    for f in polys:
        by_degree.setdefault(f.total_degree(), []).append(f)
    for d in sorted(by_degree):
        if d <= max_degree:
            gb.insert(by_degree[d])
    gb.complete(max_degree)
    return gb
