"""Small polynomial systems solved exactly mod p or over QQ, and Jacobian ranks at a point.

A block of coupled objects (:mod:`bracketalg.geometry.blocks`) is a system of a few
polynomials in a few coordinates.  :func:`solve_system` finds its points with coordinates in
the field: a variable that occurs linearly is eliminated by substitution (a resultant with
``c1 v + c0``), otherwise by resultants with the polynomial of lowest degree in it; a
univariate polynomial gives its roots (``nmod_poly.roots`` mod p, the linear factors over
QQ).  A variable that no equation constrains any more is a free coordinate of the solution
set and gets a random value, so the points returned are random points of a positive-
dimensional set too.  Every point is checked against the original polynomials.

:func:`jacobian_rank` evaluates the equations of the constraints on first-order jets
(:class:`Jet`): the exact rank of the Jacobian at a point, without symbolic derivatives.

Examples
--------
>>> import random, flint
>>> from bracketalg.geometry.dof import Field
>>> ctx = flint.fmpq_mpoly_ctx.get(("x", "y"), "lex")
>>> x, y = ctx.gens()
>>> sols, status, free = solve_system([x + y - 3, x * y - 2], ["x", "y"], Field(None),
...                             random.Random(0))
>>> sorted((int(s["x"]), int(s["y"])) for s in sols), status
([(1, 2), (2, 1)], <SolveStatus.SOLVED: 'solved'>)
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from enum import StrEnum
from typing import Any

import flint

from bracketalg.geometry.dof import Field

__all__ = [
    "Elimination",
    "FieldElimination",
    "Jet",
    "SolveStatus",
    "jacobian_rank",
    "mpoly_context",
    "solve_system",
    "variables_of",
]

#: solutions kept per system (a block with more roots is cut to this many)
MAX_ROOTS = 64


class SolveStatus(StrEnum):
    """How :func:`solve_system` ended: ``solved`` (points found), ``inconsistent`` (a non-zero
    constant follows from the equations before any root was chosen, or their solutions all
    make the coefficient of an eliminated variable vanish: no solution in general position
    over the algebraic closure at these values), ``no point`` (none found in the field)."""

    SOLVED = "solved"
    INCONSISTENT = "inconsistent"
    NO_POINT = "no point"


def mpoly_context(names: Sequence[str], p: int | None):
    """The polynomial ring over GF(p) (``nmod_mpoly``) or QQ (``fmpq_mpoly``) in ``names``."""
    if p:
        return flint.nmod_mpoly_ctx.get(tuple(names), ordering="lex", modulus=p)
    return flint.fmpq_mpoly_ctx.get(tuple(names), ordering="lex")


def variables_of(f) -> set[str]:
    """The names of the variables that occur in ``f``."""
    names = f.context().names()
    return {names[i] for i, d in enumerate(f.degrees()) if d > 0}


def _degree(f, name: str) -> int:
    return f.degrees()[f.context().names().index(name)]


def _split_linear(f, name: str):
    """``(c1, c0)`` with ``f = c1 name + c0`` (``f`` of degree one in ``name``)."""
    ctx = f.context()
    i = ctx.names().index(name)
    c1, c0 = {}, {}
    for exps, c in zip(f.monoms(), f.coeffs(), strict=True):
        e = list(exps)
        target = c1 if e[i] else c0
        e[i] = 0
        target[tuple(e)] = c
    return ctx.from_dict(c1), ctx.from_dict(c0)


def _value(f, point: dict[str, Any], fld: Field):
    """``f`` at a point that gives every variable of ``f``."""
    names = f.context().names()
    if fld.p:
        return fld(f(*[int(point.get(n, 0)) for n in names]))
    return fld(0) + f(*[point.get(n, fld(0)) for n in names])


def _univariate_roots(f, name: str, fld: Field) -> list:
    """The roots in the field of ``f``, a polynomial in ``name`` only."""
    i = f.context().names().index(name)
    deg = f.degrees()[i]
    coeffs = [0] * (deg + 1)
    for exps, c in zip(f.monoms(), f.coeffs(), strict=True):
        coeffs[exps[i]] = c
    if fld.p:
        return [fld(int(r)) for r, _ in flint.nmod_poly([int(c) for c in coeffs], fld.p).roots()]
    poly = flint.fmpq_poly([flint.fmpq(c) for c in coeffs])
    out = []
    for fac, _ in poly.factor()[1]:
        if fac.degree() == 1:
            out.append(-flint.fmpq(fac[0]) / flint.fmpq(fac[1]))
    return out


class Elimination:
    """The elimination of :func:`solve_system`, written once over an arithmetic.

    The search: drop zero and repeated equations (a non-zero constant one: no point); give
    the unknowns that no equation constrains random values; take the roots of a univariate
    equation; substitute a variable of degree one (a resultant with ``c1 v + c0``); otherwise
    eliminate the variable of lowest degree by resultants with its equation of lowest degree,
    and lift each point of the rest by the common roots of the equations in that variable.

    A subclass gives the arithmetic (the hooks below): here the points' coordinates lie in GF(p)
    or QQ (:class:`FieldElimination`); in :mod:`bracketalg.geometry.extension`, in an extension
    of it adjoined on the way.  ``randomized`` collects the unknowns that got random values,
    ``inconsistent`` whether the system has no point at all (rather than none in the field).
    """

    def __init__(self, rng: random.Random):
        self.rng = rng
        self.inconsistent = False
        self.randomized: set = set()

    # -- the hooks ---------------------------------------------------------------------------

    def normal(self, f):
        """The equation ``f`` in normal form (e.g. reduced modulo a defining polynomial)."""
        return f

    def constant(self, f) -> bool:
        """Whether ``f`` (in normal form, non-zero) involves no unknown."""
        raise NotImplementedError

    def variables(self, f) -> set:
        """The unknowns of ``f`` (the keys of :meth:`solve`'s ``left``)."""
        raise NotImplementedError

    def degree(self, f, v) -> int:
        raise NotImplementedError

    def linear_parts(self, f, v) -> tuple:
        """``(c1, c0)`` with ``f = c1 v + c0`` (``f`` of degree one in ``v``)."""
        raise NotImplementedError

    def resultant(self, f, g, v):
        raise NotImplementedError

    def subs(self, f, point: dict):
        """The equation ``f`` with the unknowns of ``point`` replaced by their values, in
        normal form."""
        raise NotImplementedError

    def value(self, f, point: dict):
        """``f``, whose unknowns ``point`` all gives, at ``point``."""
        raise NotImplementedError

    def is_zero(self, x) -> bool:
        return x == 0

    def solve_linear(self, c1, c0):
        """``-c0 / c1`` for values ``c1 != 0`` and ``c0``."""
        return -c0 / c1

    def random(self):
        """A random value of an unconstrained unknown."""
        raise NotImplementedError

    def roots(self, polys: list, v) -> list:
        """The common roots of ``polys`` (non-zero equations in ``v`` alone)."""
        raise NotImplementedError

    # -- the search ----------------------------------------------------------------------------

    def _clean(self, polys: list) -> list | None:
        """The non-zero equations in normal form without repeats; None when one is a
        non-zero constant."""
        out, seen = [], set()
        for f in polys:
            f = self.normal(f)
            if f == 0:
                continue
            if self.constant(f):
                return None
            key = str(f)
            if key not in seen:
                seen.add(key)
                out.append(f)
        return out

    def solve(self, polys: list, left: list, rooted: bool = False) -> list[dict]:
        """Points (unknown -> value) of ``polys`` in the unknowns ``left``, at most
        :data:`MAX_ROOTS`; ``rooted``: the caller has fixed a root already (a system without
        a point then says nothing of the whole)."""
        polys = self._clean(polys)
        if polys is None:
            if not rooted:
                self.inconsistent = True
            return []
        if not left:
            return [{}]
        occurs = set().union(*map(self.variables, polys)) if polys else set()
        unconstrained = [v for v in left if v not in occurs]
        if unconstrained:  # free coordinates of the solution set: random values
            point = {v: self.random() for v in unconstrained}
            self.randomized.update(unconstrained)
            rest = [v for v in left if v in occurs]
            return [{**point, **s} for s in self.solve(polys, rest, rooted)]
        single = [(f, next(iter(self.variables(f)))) for f in polys
                  if len(self.variables(f)) == 1]
        if single:  # a univariate equation: its roots
            name = min((v for _, v in single), key=left.index)
            out = []
            for r in self.roots([f for f, v in single if v == name], name):
                sub = [self.subs(f, {name: r}) for f in polys]
                out += [{name: r, **s}
                        for s in self.solve(sub, [v for v in left if v != name], True)]
                if len(out) >= MAX_ROOTS:
                    break
            return out
        linear = [(f, v) for f in polys for v in self.variables(f) if self.degree(f, v) == 1]
        if linear:  # a variable of degree one: substitution
            def cost(item):
                f, v = item
                c1 = self.linear_parts(f, v)[0]
                return (not self.constant(c1), len(self.variables(c1)), len(f), -left.index(v))

            f, name = min(linear, key=cost)
            c1, c0 = self.linear_parts(f, name)
            sub = [g if name not in self.variables(g) else self.resultant(f, g, name)
                   for g in polys if g is not f]
            out = []
            found = self.solve(sub, [v for v in left if v != name], rooted)
            for s in found:
                d = self.value(c1, s)
                if not self.is_zero(d):
                    out.append({name: self.solve_linear(d, self.value(c0, s)), **s})
            if found and not out and not rooted:
                self.inconsistent = True  # solutions only where the coefficient c1 vanishes
            return out
        # otherwise: eliminate by resultants with the equation of lowest degree in a variable
        name = min(occurs, key=lambda v: (min(self.degree(f, v) for f in polys
                                              if v in self.variables(f)), -left.index(v)))
        having = [f for f in polys if name in self.variables(f)]
        f = min(having, key=lambda g: (self.degree(g, name), len(g)))
        sub = [g for g in polys if name not in self.variables(g)]
        for g in having:
            if g is not f:
                r = self.resultant(f, g, name)
                if r != 0:  # else a common factor: g is used again when ``name`` is solved
                    sub.append(r)
        out = []
        for s in self.solve(sub, [v for v in left if v != name], rooted):
            uni = [self.subs(g, s) for g in having]
            uni = [u for u in uni if u != 0]
            if any(self.constant(u) for u in uni):
                continue
            if not uni:
                out.append({name: self.random(), **s})
                self.randomized.add(name)
                continue
            out += [{name: r, **s} for r in self.roots(uni, name)]
            if len(out) >= MAX_ROOTS:
                break
        return out


class FieldElimination(Elimination):
    """:class:`Elimination` with coordinates in GF(p) or QQ: equations are polynomials of
    :func:`mpoly_context`, unknowns their variables' names, values elements of ``fld``."""

    def __init__(self, fld: Field, rng: random.Random):
        super().__init__(rng)
        self.fld = fld

    def constant(self, f) -> bool:
        return f.is_constant()

    def variables(self, f) -> set:
        return variables_of(f)

    def degree(self, f, v) -> int:
        return _degree(f, v)

    def linear_parts(self, f, v) -> tuple:
        return _split_linear(f, v)

    def resultant(self, f, g, v):
        return f.resultant(g, v)

    def subs(self, f, point: dict):
        return f.subs(point) if point else f

    def value(self, f, point: dict):
        return _value(f, point, self.fld)

    def random(self):
        return self.fld.random(self.rng)

    def roots(self, polys: list, v) -> list:
        g = polys[0]
        for f in polys[1:]:
            g = g.gcd(f)
        return _univariate_roots(g, v, self.fld)


def solve_system(polys: Sequence, names: Sequence[str], fld: Field, rng: random.Random
                 ) -> tuple[list[dict[str, Any]], SolveStatus, tuple[str, ...]]:
    """Points with coordinates in ``fld`` of the system ``polys`` in the variables ``names``
    (polynomials of :func:`mpoly_context`), a random point of each positive-dimensional
    part along the variables that stay free.

    Parameters
    ----------
    polys : sequence of nmod_mpoly or fmpq_mpoly
        The equations.
    names : sequence of str
        The unknowns (variables of the ring not listed must not occur).
    fld : Field
        GF(p) or QQ, the field of the ring.
    rng : random.Random
        The random values of free coordinates.

    Returns
    -------
    (list of dict, SolveStatus, tuple of str)
        The points (name -> value), each checked against ``polys``, at most
        :data:`MAX_ROOTS`; how the search ended; the variables that were free (random).
    """
    run = FieldElimination(fld, rng)
    found = run.solve(list(polys), list(names))
    good, seen = [], set()
    for s in found:
        key = tuple(s.get(v) for v in names)
        if key in seen or any(_value(f, s, fld) != 0 for f in polys):
            continue
        seen.add(key)
        good.append(s)
    free = tuple(v for v in names if v in run.randomized)
    if good:
        return good, SolveStatus.SOLVED, free
    return [], SolveStatus.INCONSISTENT if run.inconsistent else SolveStatus.NO_POINT, free


# ----------------------------------------------------------------------------- jets


class Jet:
    """A value with its gradient (a sparse dict column -> coefficient): first-order
    automatic differentiation through :func:`bracketalg.geometry.dof.constraint_equations`."""

    __slots__ = ("grad", "val")

    def __init__(self, val, grad: dict[int, Any]):
        self.val, self.grad = val, grad

    def __add__(self, other):
        if not isinstance(other, Jet):  # a constant: the gradient is shared, never mutated
            return Jet(self.val + other, self.grad)
        if not other.grad:
            return Jet(self.val + other.val, self.grad)
        g = dict(self.grad)
        for k, v in other.grad.items():
            g[k] = g[k] + v if k in g else v
        return Jet(self.val + other.val, g)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.val, {k: -v for k, v in self.grad.items()})

    def __sub__(self, other):
        if not isinstance(other, Jet):
            return Jet(self.val - other, self.grad)
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if not isinstance(other, Jet):
            return Jet(self.val * other, {k: v * other for k, v in self.grad.items()})
        g = {k: v * other.val for k, v in self.grad.items()}
        for k, v in other.grad.items():
            g[k] = g[k] + v * self.val if k in g else v * self.val
        return Jet(self.val * other.val, g)

    __rmul__ = __mul__


def jacobian_rank(rows: Sequence, ncols: int, fld: Field, select: bool = False):
    """The rank of the Jacobian whose rows are the gradients of ``rows`` (:class:`Jet` or
    constants) in ``ncols`` columns; with ``select`` also the indices of a maximal set of
    independent rows, greedily in order (a constraint's rows that raise no rank are
    redundant there)."""
    nrows = len(rows)
    if not nrows or ncols == 0:
        return (0, []) if select else 0
    if fld.p:  # flat residues straight into nmod_mat
        flat = [0] * (nrows * ncols)
        for i, r in enumerate(rows):
            if isinstance(r, Jet):
                base = i * ncols
                for k, v in r.grad.items():
                    flat[base + k] = int(v)
        mat = flint.nmod_mat(nrows, ncols, flat, fld.p)
        dense = None
    else:
        dense = []
        for r in rows:
            line = [fld(0)] * ncols
            if isinstance(r, Jet):
                for k, v in r.grad.items():
                    line[k] = fld(0) + v
            dense.append(line)
        mat = fld.matrix(dense, ncols)
    rank = mat.rank()
    if not select:
        return rank
    if dense is None:
        dense = [[mat[i, j] for j in range(ncols)] for i in range(nrows)]
    chosen: list[int] = []
    current = 0
    for i in range(len(dense)):
        if current == rank:
            break
        trial = fld.matrix([dense[j] for j in chosen + [i]], ncols).rank()
        if trial > current:
            chosen.append(i)
            current = trial
    return rank, chosen
