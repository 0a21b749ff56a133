"""Blocks whose roots lie outside the field: GF(p^k) and QQ(alpha).

A block solved by :func:`bracketalg.geometry.solve.solve_system` finds the points with
coordinates in GF(p) or QQ.  When the univariate polynomial met along the elimination has no
root there -- its roots are conjugate -- :func:`solve_in_extension` adjoins one: over GF(p) the
field GF(p^k) of an irreducible factor of degree k (python-flint's ``fq_default``; every root
of the factor lies in it, so the conjugate roots are all branches), over QQ the number field
QQ(sqrt D) of a quadratic factor (both roots ``(-b +- sqrt D) / 2a`` are explicit elements) or
QQ[z]/(m) of an irreducible factor m of higher degree (its root z).  The exact arithmetic over
QQ is the tower of :mod:`bracketalg.algebra.towers` (one relation ``m(z)``): values are its
reduced fractions, equations are reduced by :func:`~bracketalg.algebra.towers.substitute`.

:class:`Extension` is the field, with the interface of
:class:`bracketalg.geometry.dof.Field` that the block search and the Jacobian ranks use
(elements, random elements, matrices and their rank).  One extension per realization: a root
that needs a further one is not found (the caller tries other random values).

Examples
--------
>>> import random, flint
>>> from bracketalg.geometry.dof import Field
>>> ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
>>> x, y = ctx.gens()
>>> pts, ext, free = solve_in_extension([x * x - 2, x + y], ["x", "y"], None, random.Random(0))
>>> ext.modulus, len(pts), all(p["x"] * p["x"] == 2 and p["x"] + p["y"] == 0 for p in pts)
((-2, 0, 1), 2, True)
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from typing import Any

import flint

from bracketalg.algebra.polynomials import coefficients_in
from bracketalg.algebra.towers import Element, Fraction, Tower, divide, substitute
from bracketalg.geometry.solve import Elimination

__all__ = [
    "MAX_DEGREE",
    "Extension",
    "hashable",
    "is_extension_value",
    "render",
    "solve_in_extension",
    "to_complex",
]

#: the largest degree of an adjoined root (an irreducible factor of larger degree is skipped)
MAX_DEGREE = 8


class Extension:
    """The field ``K = F[z]/(m(z))``, ``F`` = GF(``base``) or QQ (``base`` None), ``m``
    irreducible over F, ``modulus`` its coefficients (lowest first).  ``p`` is None so that
    the generic (dense) paths of :func:`~bracketalg.geometry.solve.jacobian_rank` are taken."""

    p = None

    def __init__(self, base: int | None, modulus: Sequence):
        self.base = base
        self.modulus = tuple(modulus)
        self.degree = len(self.modulus) - 1
        if base:
            self.fq = flint.fq_default_ctx(
                modulus=flint.fmpz_mod_poly_ctx(base)([int(c) for c in self.modulus]))
        else:
            self.ctx = flint.fmpz_mpoly_ctx.get(("z",), "lex")
            m = _integer_poly([flint.fmpq(c) for c in self.modulus], self.ctx, 0)
            self.tower = Tower(self.ctx, [(0, m)])

    def __repr__(self) -> str:
        field = f"GF({self.base})" if self.base else "QQ"
        return f"Extension({field}[z]/({_poly_text(self.modulus)}))"

    @property
    def name(self) -> str:
        """The field in words: ``GF(p^k)`` or ``QQ[z]/(m)``."""
        if self.base:
            return f"GF({self.base}^{self.degree})"
        return f"QQ[z]/({_poly_text(self.modulus)})"

    def __call__(self, x):
        """``x`` (an int, a residue, a rational or an element) as an element of K."""
        if self.base:
            if isinstance(x, flint.fq_default):
                return x
            return self.fq(int(x))
        if isinstance(x, Element):
            return x
        q = flint.fmpq(x)
        return Element(self.tower, Fraction(self.ctx.constant(q.p), self.ctx.constant(q.q)))

    def gen(self):
        """The root ``z`` of the modulus."""
        if self.base:
            return self.fq.gen()
        return Element(self.tower, self.tower.normal(Fraction.of(self.ctx.gens()[0])))

    def random(self, rng: random.Random):
        """A random element of the base field, in K."""
        if self.base:
            return self.fq(rng.randrange(self.base))
        return self(flint.fmpq(rng.randrange(-97, 98), rng.randrange(1, 17)))

    def sqrt(self, x):
        """Square roots are not taken in K (a root is adjoined by the solver instead)."""
        if self.base and x.is_square():
            return x.sqrt()
        return None

    def matrix(self, rows: list[list], ncols: int) -> _Matrix:
        return _Matrix([[self(0) + v for v in r] for r in rows], ncols)

    def coefficients(self, x) -> list:
        """``x`` in the basis ``1, z, ..., z^(k-1)`` (residues or rationals)."""
        if self.base:
            out = [int(c) for c in x.to_list()]
            return out + [0] * (self.degree - len(out))
        v = x.value
        num = _univariate(v.num)
        den = _univariate(v.den)
        mod = flint.fmpq_poly([flint.fmpq(c) for c in self.modulus])
        if den.degree() > 0:
            g, s, _ = den.xgcd(mod)
            num = (num * s / g[0]) % mod
        else:
            num = num / den[0]
        out = [flint.fmpq(num[i]) for i in range(self.degree)]
        return out


class _Matrix:
    """A dense matrix over an :class:`Extension` with its rank (Gaussian elimination)."""

    def __init__(self, rows: list[list], ncols: int):
        self.rows, self.ncols = rows, ncols

    def rank(self) -> int:
        rows = [list(r) for r in self.rows]
        rank = 0
        for col in range(self.ncols):
            pivot = next((i for i in range(rank, len(rows)) if rows[i][col] != 0), None)
            if pivot is None:
                continue
            rows[rank], rows[pivot] = rows[pivot], rows[rank]
            inv = 1 / rows[rank][col] if not isinstance(rows[rank][col], Element) else None
            for i in range(rank + 1, len(rows)):
                if rows[i][col] == 0:
                    continue
                f = rows[i][col] * inv if inv is not None else rows[i][col] / rows[rank][col]
                rows[i] = [a - f * b for a, b in zip(rows[i], rows[rank], strict=True)]
            rank += 1
        return rank

    def __getitem__(self, ij):
        return self.rows[ij[0]][ij[1]]


def _poly_text(coeffs: Sequence) -> str:
    terms = []
    for e in range(len(coeffs) - 1, -1, -1):
        c = coeffs[e]
        if c == 0:
            continue
        mono = "" if e == 0 else ("z" if e == 1 else f"z^{e}")
        if mono and c == 1:
            terms.append(mono)
        elif mono:
            terms.append(f"{c}*{mono}")
        else:
            terms.append(str(c))
    return " + ".join(terms).replace("+ -", "- ") or "0"


def _univariate(f) -> flint.fmpq_poly:
    """A polynomial in ``z`` only (an fmpz_mpoly of K's context) as an fmpq_poly."""
    out = [0] * (max(f.degrees() or (0,)) + 1)
    for exps, c in f.to_dict().items():
        out[exps[0]] = c
    return flint.fmpq_poly(out)


def _integer_poly(coeffs: Sequence, ctx, index: int):
    """``sum coeffs[e] v^e`` (rationals) times a common denominator, in ``ctx``."""
    den = 1
    for c in coeffs:
        den = den * c.q // flint.fmpz(den).gcd(c.q)
    nv = ctx.nvars()
    out = {}
    for e, c in enumerate(coeffs):
        if c != 0:
            exps = [0] * nv
            exps[index] = e
            out[tuple(exps)] = int(c * den)
    return ctx.from_dict(out)


def is_extension_value(x) -> bool:
    """Whether ``x`` is an element of an :class:`Extension` (not of GF(p) or QQ)."""
    return isinstance(x, Element | flint.fq_default)


def hashable(x):
    """A hashable key of a field element (a tower element by its reduced fraction)."""
    if isinstance(x, Element):
        return ("tower", str(x.value.num), str(x.value.den))
    return x


def render(x) -> str:
    """An element of an :class:`Extension` as text (a polynomial in ``z``; an element of
    the base field as itself)."""
    if not isinstance(x, Element):
        return str(x)
    num, den = x.value.num, x.value.den
    return str(num) if den.is_one() else f"({num})/({den})"


def to_complex(x, ext: Extension, root: complex) -> complex:
    """``x`` at ``z = root`` (a complex root of the modulus over QQ)."""
    return complex(sum(complex(float(c.p) / float(c.q)) * root**i
                       for i, c in enumerate(ext.coefficients(x))))


# ----------------------------------------------------------------------------- the solver


class _Arith(Elimination):
    """The elimination of :class:`~bracketalg.geometry.solve.Elimination` on polynomials of
    the solver's ring (its variables and ``z`` last) modulo ``m(z)``; unknowns are variable
    indices, values are polynomials in ``z`` (GF(p)) or tower fractions (QQ)."""

    def __init__(self, ring, base: int | None, ext: Extension | None, rng: random.Random):
        super().__init__(rng)
        self.ring, self.base = ring, base
        self.iz = ring.nvars() - 1
        self.z = ring.gens()[self.iz]
        self.locked = ext is not None  # no further extension once the values lie in one
        self.set_modulus(ext.modulus if ext is not None else (0, 1))

    def set_modulus(self, coeffs: Sequence) -> None:
        self.modulus = tuple(coeffs)
        if self.base:
            self.fq = flint.fq_default_ctx(
                modulus=flint.fmpz_mod_poly_ctx(self.base)([int(c) for c in coeffs]))
            self.m = sum((int(c) * self.z**e for e, c in enumerate(coeffs)), self.ring.constant(0))
        else:
            self.m = _integer_poly([flint.fmpq(c) for c in coeffs], self.ring, self.iz)
            self.tower = Tower(self.ring, [(self.iz, self.m)])

    @property
    def trivial(self) -> bool:
        return len(self.modulus) == 2

    def extension(self) -> Extension | None:
        return None if self.trivial else Extension(self.base, self.modulus)

    # -- values ---------------------------------------------------------------------------

    def const(self, c):
        if self.base:
            return self.ring.constant(int(c))
        q = flint.fmpq(c)
        return Fraction(self.ring.constant(q.p), self.ring.constant(q.q))

    def from_element(self, x):
        """An element of an :class:`Extension` (or of the base field) as a value."""
        if self.base:
            if isinstance(x, flint.fq_default):
                return sum((int(c) * self.z**e for e, c in enumerate(x.to_list())),
                           self.ring.constant(0))
            return self.ring.constant(int(x))
        if isinstance(x, Element):
            conv = {}
            for part in (x.value.num, x.value.den):
                conv[part is x.value.num] = self.ring.from_dict(
                    {tuple([0] * self.iz + [e[0]]): c for e, c in part.to_dict().items()})
            return self.tower.normal(Fraction(conv[True], conv[False]))
        return self.const(x)

    def to_element(self, v, ext: Extension | None):
        if ext is None:  # base field
            if self.base:
                return flint.nmod(int(v.coeffs()[0]) if v != 0 else 0, self.base)
            return flint.fmpq(v.num.leading_coefficient() if v.num != 0 else 0) / flint.fmpq(
                v.den.leading_coefficient())
        if self.base:
            return self._fq(v, ext.fq)
        conv = [ext.ctx.from_dict({(e[self.iz],): c for e, c in part.to_dict().items()})
                for part in (v.num, v.den)]
        return Element(ext.tower, ext.tower.normal(Fraction(conv[0], conv[1])))

    def _fq(self, v, fq):
        out = [0] * self.degree_of_field()
        for exps, c in v.to_dict().items():
            out[exps[self.iz]] = int(c)
        return fq(out)

    def degree_of_field(self) -> int:
        return len(self.modulus) - 1

    def is_zero(self, v) -> bool:
        return (v if self.base else v.num) == 0

    def divide(self, a, b):
        if self.base:
            q = self._fq(a, self.fq) / self._fq(b, self.fq)
            return self.from_element(q)
        return divide(a, b, self.tower)

    def neg(self, a):
        return -a if self.base else Fraction(-a.num, a.den)

    # -- equations ------------------------------------------------------------------------

    def normal(self, f):
        """``f`` modulo ``m(z)`` (an equation: up to a non-zero constant over QQ)."""
        if self.base:
            return f % self.m
        if f == 0:
            return f
        r = self.tower.reduce_poly(f)[0]
        return r.primitive()[1] if r != 0 else r

    def subs(self, f, point: dict):
        """The equation ``f`` at ``point`` (variable index -> value), reduced."""
        if not point or not any(f.degrees()[i] for i in point):
            return self.normal(f)
        if self.base:
            gens = list(self.ring.gens())
            for i, v in point.items():
                gens[i] = v
            return self.normal(f.compose(*gens))
        return self.normal(substitute(f, point, self.tower).num)

    def value(self, f, point: dict):
        """``f`` (in assigned variables only) at ``point``, as a value."""
        if self.base:
            return self.subs(f, point)
        return substitute(f, point, self.tower)

    def z_only(self, f) -> bool:
        return not any(d for i, d in enumerate(f.degrees()) if i != self.iz)

    constant = z_only

    def variables(self, f) -> set[int]:
        return {i for i, d in enumerate(f.degrees()) if d and i != self.iz}

    def degree(self, f, v: int) -> int:
        return f.degrees()[v]

    def linear_parts(self, f, v: int) -> tuple:
        parts = coefficients_in(f, v)
        return parts[1], parts.get(0, self.ring.constant(0))

    def resultant(self, f, g, v: int):
        return f.resultant(g, self.ring.names()[v])

    def solve_linear(self, c1, c0):
        return self.divide(self.neg(c0), c1)

    def random(self):
        return self.const(self.rng.randrange(self.base) if self.base else
                          flint.fmpq(self.rng.randrange(-97, 98), self.rng.randrange(1, 17)))

    # -- univariate roots -------------------------------------------------------------------

    def roots(self, polys: list, index: int) -> list:
        """The common roots in K of ``polys`` (each in variable ``index`` and ``z`` only),
        adjoining a root when K is the base field and there is none."""
        if self.base:
            return self._roots_modp(polys, index)
        return self._roots_qq(polys, index)

    def _fq_poly(self, f, index: int, fq):
        parts = coefficients_in(f, index)
        deg = max(parts)
        ctx = flint.fq_default_poly_ctx(fq)
        return ctx([self._fq(parts.get(e, self.ring.constant(0)), fq) for e in range(deg + 1)])

    def _roots_modp(self, polys, index):
        g = None
        for f in polys:
            u = self._fq_poly(f, index, self.fq)
            g = u if g is None else g.gcd(u)
        found = g.roots()
        if self.trivial and not self.locked and g.degree() > len(found):
            base = flint.nmod_poly([int(c.to_list()[0]) if c != 0 else 0
                                    for c in g.coeffs()], self.base)
            facs = sorted((f for f, _ in base.factor()[1] if 1 < f.degree() <= MAX_DEGREE),
                          key=lambda f: f.degree())
            if facs:
                self.set_modulus([int(c) for c in facs[0].coeffs()])
                return self._roots_modp(polys, index)
        return [self.from_element(r) for r, _ in found]

    def _roots_qq(self, polys, index):
        coeffs = None
        for f in polys:
            parts = coefficients_in(f, index)
            u = [Element(self.tower, self.tower.normal(Fraction.of(parts.get(e, self.ring
                                                                               .constant(0)))))
                 for e in range(max(parts) + 1)]
            coeffs = u if coeffs is None else _gcd(coeffs, u)
        while coeffs and coeffs[-1] == 0:
            coeffs.pop()
        if len(coeffs) < 2:
            return []
        lead = coeffs[-1]
        monic = [c / lead for c in coeffs]
        if len(monic) == 2:
            return [(-monic[0]).value]
        rational = [self._rational(c) for c in monic]
        if any(c is None for c in rational):
            return []  # a polynomial over K of degree > 1: no further extension
        poly = flint.fmpq_poly(rational)
        out = []
        for fac, _ in poly.factor()[1]:
            if fac.degree() == 1:
                out.append(self.const(-fac[0] / fac[1]))
        if not self.trivial or self.locked:
            return out + self._conjugates(poly)
        facs = sorted((f for f, _ in poly.factor()[1] if 1 < f.degree() <= MAX_DEGREE),
                      key=lambda f: f.degree())
        if not facs:
            return out
        return out + self._adjoin(facs[0])

    def _adjoin(self, fac) -> list:
        """Adjoin a root of ``fac`` (irreducible over QQ): its roots in the new K."""
        if fac.degree() == 2:  # QQ(sqrt D): both roots (-b +- sqrt D) / 2a
            a, b, c = fac[2], fac[1], fac[0]
            disc = b * b - 4 * a * c
            n = disc.p * disc.q
            d, r = (1 if n > 0 else -1), 1  # sqrt(disc) = sqrt(pq) / q = r sqrt(d) / q
            for prime, e in flint.fmpz(abs(n)).factor():
                d, r = d * int(prime) ** (e % 2), r * int(prime) ** (e // 2)
            self.set_modulus((-d, 0, 1))
            s = Fraction(self.z * r, self.ring.constant(disc.q))
            return [_affine(self, -b / (2 * a), sign / (2 * a), s) for sign in (1, -1)]
        self.set_modulus([fac[i] for i in range(fac.degree() + 1)])
        return [self.tower.normal(Fraction.of(self.z))]

    def _conjugates(self, poly) -> list:
        """Roots ``+- c sqrt D`` of quadratic factors of ``poly`` when K = QQ(sqrt D)."""
        if len(self.modulus) != 3 or self.modulus[1] != 0 or self.modulus[2] != 1:
            return []
        d = -flint.fmpq(self.modulus[0])
        out = []
        for fac, _ in poly.factor()[1]:
            if fac.degree() != 2:
                continue
            a, b, c = fac[2], fac[1], fac[0]
            ratio = (b * b - 4 * a * c) / d  # disc = ratio D: sqrt = sqrt(ratio) sqrt D
            num, den = ratio.p, ratio.q
            rn, rd = flint.fmpz(num).sqrtrem() if num >= 0 else (None, 1), \
                flint.fmpz(den).sqrtrem()
            if rn is None or rn[1] != 0 or rd[1] != 0:
                continue
            r = flint.fmpq(rn[0], rd[0])
            s = Fraction.of(self.z)
            out += [_affine(self, -b / (2 * a), sign * r / (2 * a), s) for sign in (1, -1)]
        return out

    def _rational(self, c: Element):
        v = c.value
        if v.num == 0:
            return flint.fmpq(0)
        if v.num.degrees()[self.iz] or v.den.degrees()[self.iz]:
            return None
        return flint.fmpq(v.num.leading_coefficient() if v.num != 0 else 0) / flint.fmpq(
            v.den.leading_coefficient())


def _affine(ar: _Arith, c0, c1, s: Fraction) -> Fraction:
    """``c0 + c1 s`` (rationals, a tower fraction) as a reduced fraction."""
    c0, c1 = flint.fmpq(c0), flint.fmpq(c1)
    num = s.num * (c1.p * c0.q) + s.den * (c0.p * c1.q)
    return ar.tower.normal(Fraction(num, s.den * (c0.q * c1.q)))


def _trim(u: list) -> list:
    u = list(u)
    while u and u[-1] == 0:
        u.pop()
    return u


def _gcd(a: list, b: list) -> list:
    """The gcd of two univariate polynomials over K (coefficient lists, lowest first)."""
    a, b = _trim(a), _trim(b)
    while b:
        r = a
        while len(r) >= len(b):
            f, shift = r[-1] / b[-1], len(r) - len(b)
            r = _trim([x - f * b[i - shift] if i >= shift else x for i, x in enumerate(r)])
        a, b = b, r
    return a


def solve_in_extension(polys: Sequence, names: Sequence[str], base: int | None,
                       rng: random.Random, known: dict[str, Any] | None = None,
                       ext: Extension | None = None, fix: Sequence[str] = ()
                       ) -> tuple[list[dict[str, Any]], Extension | None, tuple[str, ...]]:
    """Points of ``polys`` in the unknowns ``names`` over GF(``base``) or QQ (``base``
    None) or an extension of it adjoined along the way (a root of a univariate factor
    without roots in the base field).

    Parameters
    ----------
    polys : sequence of nmod_mpoly or fmpq_mpoly
        The equations, in a ring whose variables are ``names`` and the keys of ``known``.
    names : sequence of str
        The unknowns.
    base : int or None
        The prime of the base field, None for QQ.
    rng : random.Random
        The random values of free coordinates.
    known : dict, optional
        Values of the other variables of the ring (elements of ``ext`` or of the base).
    ext : Extension, optional
        The field of ``known`` (no further extension is adjoined then).
    fix : sequence of str
        Unknowns given random values first (the free coordinates found by
        :func:`~bracketalg.geometry.solve.solve_system`: the rest is zero-dimensional).

    Returns
    -------
    (list of dict, Extension or None, tuple of str)
        The points (name -> element of the returned field), each checked against
        ``polys``; the field (None: the base field itself); the unknowns that got random
        values (free coordinates).
    """
    known = known or {}
    if not polys:
        return [{}], ext, ()
    src = polys[0].context()
    order = list(src.names())
    ring = (flint.nmod_mpoly_ctx.get(tuple(order) + ("z_ext",), ordering="lex", modulus=base)
            if base else flint.fmpz_mpoly_ctx.get(tuple(order) + ("z_ext",), "lex"))

    def lift(f):
        out = {}
        for exps, c in f.to_dict().items():
            out[tuple(exps) + (0,)] = int(c) if base else flint.fmpq(c)
        if base:
            return ring.from_dict(out)
        den = 1
        for c in out.values():
            den = den * c.q // flint.fmpz(den).gcd(c.q)
        return ring.from_dict({e: int(c * den) for e, c in out.items()})

    ar = _Arith(ring, base, ext, rng)
    idx = {n: i for i, n in enumerate(order)}
    point = {idx[n]: ar.from_element(v) for n, v in known.items()}
    chosen = {idx[n]: ar.random() for n in fix}
    ar.randomized.update(chosen)
    point.update(chosen)
    eqs = [ar.subs(lift(f), point) for f in polys]
    found = [{**chosen, **s} for s in ar.solve(eqs, [idx[n] for n in names if n not in fix])]
    field = ar.extension() if ext is None else ext
    out, seen = [], set()
    for s in found:
        full = {**point, **s}
        if any(not ar.is_zero(ar.value(lift(f), full)) if ar.base else
               ar.value(lift(f), full).num != 0 for f in polys):
            continue
        sol = {n: ar.to_element(s[idx[n]], field) for n in names}
        key = tuple(hashable(sol[n]) for n in names)
        if key not in seen:
            seen.add(key)
            out.append(sol)
    return out, field, tuple(n for n in names if idx[n] in ar.randomized)
