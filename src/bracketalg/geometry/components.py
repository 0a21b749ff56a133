"""Components of a reductor set with quadratic rules: exact goal checks branch by branch.

A reductor set (:mod:`bracketalg.geometry.reductor`) is a triangular set over the field ``K``
of rational functions of the free parameters.  Its quadratic rules are

* **implicit** rules ``f_i = a u^2 + b u + c`` in ``u = x_i`` over the earlier objects, and
* **second intersections** through a built point ``Y``, whose quadratic has the roots ``Y``
  and the rule's rational root.

If every ``f_i`` is irreducible over the field of the earlier ones, the quotient is a field:
a goal whose normal form is non-zero is false at *every* choice of roots (Galois conjugation),
one whose normal form is zero holds at all.  Components only separate where some ``f_i`` is
reducible there, i.e. its discriminant ``D_i`` is a square in the earlier tower.  Each rule
is tested in turn, on each branch built so far:

* ``D_i`` a quadratic non-residue mod p at an instance of the earlier tower: no square there
  (a square is one at every instance), ``f_i`` is irreducible;
* ``D_i`` zero at every instance and reducing to zero: a double root ``-b / (2a)``;
* else the rules are substituted into ``D_i`` and into the earlier unsplit ``D_j``, object by
  object from ``x_i`` back (``P / Q`` fractions), until ``D_i prod_J D_j`` is a square
  ``T^2 / (Q_i prod_J P_j)^2`` for a subset ``J``; then
  ``sqrt(D_i) = T prod_J (2 a_j x_j + b_j) / (Q_i prod_J P_j)``, as ``(2 a x + b)^2 = D``
  modulo ``f``, and each sign is a *rational* rule: one branch each.  Reaching the free
  parameters with no such ``J`` (a multiquadratic tower over ``K``) proves irreducibility;
* first of all, the rule's forward relation factored over ``Z[t, u]``, or over a
  multiquadratic tower by Kummer theory (:mod:`bracketalg.geometry.splitting`): rational
  roots, or a proof of irreducibility;
* otherwise (too large, or an unsplit root met) the rule stays unsplit and the branch is
  *open* (it may split further): there a non-zero normal form is decided only by its norm
  ``Res_{x_1}(... Res_{x_k}(g, f_k) ...)`` -- non-zero: the goal fails at every root choice.

On a branch of rational rules whose exact reduction is too large, the multi-modular zero
test of the reductor set decides (``TowerReductorSet.zero_test_of``, a proved coefficient
bound).

On an open branch the goals are also decided without splitting, by *enumerating the roots*
(:func:`enumerate_roots`): at random instances mod p every choice of the unsplit roots is
tried, and a choice where every goal vanishes at each instance means that the norm of the
goals vanishes, i.e. that they hold on some component (probabilistic, Schwartz--Zippel on the
norm); a seeded real instance with such a choice (the goals zero in floating point, the named
points distinct) shows that the component is real.

A point ``x`` fixed as the second intersection through ``Y`` also has the branch ``x = Y`` when
one of them is auxiliary (the point a circle was drawn through may be the intended one, and an
internal bisector's auxiliary point may be a given point); two named points that coincide are a
degenerate configuration and that branch is not considered.  When these choices would make more
than :data:`MAX_BRANCHES` branches they are left to the instances (``Branch.alternatives``):
the enumeration tries both ``x`` and ``Y`` there, and the smallest set of choices ``x = Y``
that makes the goals vanish at its witness becomes a branch of its own (rational rules,
screened, then reduced exactly by :func:`confirm`), named in the verdict.

Each branch gets an instance mod ``p`` (for the reductor's factor stripping and for the
non-degeneracy checks: no rule denominator or leading coefficient vanishes there, no two named
points coincide) and is evaluated at seeded random *real* instances, where its unsplit roots
are real and, for the points ``d`` of ``rays`` (``d -> (b, a, c)``: ``d`` on the ray from ``b``
through ``c``, e.g. the internal bisector), the real condition holds.
"""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum

import flint

from bracketalg.algebra.multimodular import UnluckyPrime
from bracketalg.deadline import Deadline
from bracketalg.errors import DeadlineExceeded, TooExpensiveError
from bracketalg.geometry.instances import (
    Coincidence,
    FloatPolys,
    NoInstance,
    alternative_choices,
    every_root,
    modular_instance,
    quadratic_coefficients,
)
from bracketalg.geometry.reductor import (
    I_UNIT,
    ReductorSet,
    Rule,
    coefficients_in,
    pseudo_remainder,
)
from bracketalg.geometry.splitting import (
    SPLIT_SHARE,
    SPLIT_TERMS,
    share_of,
    split_quadratic,
    square_root,
)

__all__ = [
    "ENUMERATED",
    "FLOAT_ZERO",
    "MAX_BRANCHES",
    "MAX_RESOLVED",
    "MAX_SUBSETS",
    "MAX_TERMS",
    "ZERO_TEST_PRIMES",
    "ZERO_TEST_SHARE",
    "Branch",
    "BranchVerdict",
    "Coincidence",
    "Decision",
    "Enumeration",
    "Evidence",
    "UndefinedOnBranch",
    "branches",
    "confirm",
    "decide",
    "enumerate_roots",
    "instantiate",
    "real_witness",
    "reduce_on_branch",
    "to_parameters",
    "vanishes_at_point",
]

MAX_BRANCHES = 64
MAX_SUBSETS = 64
MAX_TERMS = 20_000

#: the share of the time left that the multi-modular test of a branch may take
ZERO_TEST_SHARE = 0.25

#: the most primes the multi-modular test of a branch may need (its bound is known first)
ZERO_TEST_PRIMES = 4


@dataclass(frozen=True)
class Branch:
    """One branch of a reductor set: its rules (split roots as rational rules), the choices
    that define it (``"u = ..."`` in words), the rules left quadratic (``unsplit``) and whether
    the branch is known to be irreducible (``closed``: every unsplit rule is proved irreducible
    over the earlier tower, so the quotient is a field)."""

    rules: Mapping[str, Rule] = field(repr=False)
    choices: tuple[str, ...]
    unsplit: tuple[str, ...]
    closed: bool
    point: tuple[int, ...] | None = field(default=None, repr=False)
    degenerate: str = ""
    # the degenerate reason is a coincidence of two named points (``degenerate`` names them)
    coincident: bool = False
    real: bool | None = None  # a seeded real instance exists (rays and unsplit roots real)
    # second intersections x whose choice x = Y is left to each instance: x -> rule "x = Y"
    alternatives: Mapping[str, Rule] = field(default_factory=dict, repr=False)

    def describe(self) -> str:
        text = "; ".join(self.choices) if self.choices else "the generic component"
        if self.alternatives:
            text += (f" (each of {', '.join(self.alternatives)} either the second intersection "
                     "or the point it was drawn through)")
        return text


class Evidence(StrEnum):
    """How a branch's verdict was reached: ``screened`` (the goals vanish at the branch's
    instance mod p), ``enumerated`` (at some choice of the unsplit roots), ``reduced`` (exact
    normal form zero) or ``other`` (degenerate, fails, unknown)."""

    SCREENED = "screened"
    ENUMERATED = "enumerated"
    REDUCED = "reduced"
    OTHER = "other"


@dataclass(frozen=True)
class BranchVerdict:
    """The goals on one branch: ``status`` is ``"holds"`` (every goal reduces to zero, or
    vanishes at instances mod p: then ``failure_probability`` bounds the chance that it does
    not hold), ``"fails"`` (a goal is non-zero at every point of the branch) or
    ``"unknown"``."""

    branch: Branch
    status: str
    detail: str = ""
    failure_probability: float = 0.0
    evidence: Evidence = Evidence.OTHER  # how the status was reached


# -- exact substitution down to the free parameters -----------------------------------------


class UndefinedOnBranch(Exception):
    """A fraction's denominator vanishes identically once a branch's rules are substituted
    (the branch is degenerate for it): the computation that needed it cannot go that way."""


def _homogenized(poly, index: int, num, den, degree: int):
    """``den^degree * poly(v = num / den)`` for the variable ``index`` (of degree ``degree``
    in ``poly``): ``(-1)^degree Res_v(poly, den v - num)``."""
    if len(poly) * max(len(num), len(den)) ** min(degree, 2) > 50 * MAX_TERMS:
        raise TooExpensiveError(f"a substitution exceeds {MAX_TERMS} terms")
    var = poly.context().names()[index]
    out = poly.resultant(den * poly.context().gens()[index] - num, var)
    return -out if degree % 2 else out


def _substitute(frac: tuple, index: int, num, den) -> tuple:
    """The fraction ``P / Q`` with the variable ``index`` replaced by ``num / den``."""
    p, q = frac
    if p.is_zero():  # (flint gives the zero polynomial degree -1)
        return frac
    dp, dq = p.degrees()[index], q.degrees()[index]
    if dp == 0 and dq == 0:
        return frac
    p2, q2 = _homogenized(p, index, num, den, dp), _homogenized(q, index, num, den, dq)
    if len(p2) + len(q2) > MAX_TERMS:
        raise TooExpensiveError(f"a substitution exceeds {MAX_TERMS} terms")
    if q2.is_zero():  # Q vanishes at v = num / den: the fraction is undefined there
        raise UndefinedOnBranch("a denominator vanishes identically under a rule of the branch")
    if dp > dq:
        q2 = q2 * den ** (dp - dq)
    elif dq > dp:
        p2 = p2 * den ** (dq - dp)
    return _lowest_terms(p2, q2)


def _lowest_terms(p, q) -> tuple:
    g = p.gcd(q)
    if not g.is_one():
        p, q = p / g, q / g
    if q.leading_coefficient() < 0:
        p, q = -p, -q
    return p, q


def _norm(frac: tuple, index: int, f) -> tuple:
    """The norm of ``P / Q`` over the quadratic ``f`` in the variable ``index``: the product of
    its values at both roots, ``Res(f, P) lc^dQ / (Res(f, Q) lc^dP)``."""
    p, q = frac
    ctx = p.context()
    var = ctx.names()[index]
    lc = coefficients_in(f, index)[2]
    dp, dq = p.degrees()[index], q.degrees()[index]
    rp = f.resultant(p, var) if dp else p * p
    rq = f.resultant(q, var) if dq else q * q
    if dp > dq:
        rq = rq * lc ** (dp - dq)
    elif dq > dp:
        rp = rp * lc ** (dq - dp)
    return _lowest_terms(rp, rq)


def to_parameters(
    red: ReductorSet, rules: Mapping[str, Rule], poly, *, norm: bool = False, keep: bool = False
):
    """``poly`` as a fraction ``(P, Q)`` of polynomials in the free parameters, substituting
    the (branch) ``rules`` from the last object to the first; an unsplit implicit variable is
    replaced by the norm over its rule when ``norm``, kept when ``keep`` (else the answer is
    None)."""
    frac = (red.as_poly(poly), red.ctx.constant(1))
    for n in reversed(red.plan.order):
        red.deadline.check()
        r = rules[n]
        if r.kind == "free":
            continue
        for v, num in zip(r.dependent, r.numerators, strict=False):
            frac = _substitute(frac, red.index[v], num, r.denominator)
        for v, num in zip(r.second, r.second_numerators, strict=True):
            frac = _substitute(frac, red.index[v], num, r.second_denominator)
        if r.kind == "implicit":
            i = red.index[r.implicit_var]
            if frac[0].degrees()[i] or frac[1].degrees()[i]:
                if keep:
                    continue
                if not norm:
                    return None
                frac = _norm(frac, i, r.implicit)
    return frac


# -- branches ------------------------------------------------------------------------------


@dataclass
class _Partial:
    rules: dict
    choices: list
    unsplit: list  # (name, a, b, discriminant) of the unsplit implicit rules
    closed: bool = True


def branches(
    red: ReductorSet, auxiliary: frozenset[str] = frozenset(), *, max_branches: int = MAX_BRANCHES
) -> list[Branch]:
    """Every branch of the reductor set (see the module docstring), without the instances.
    Beyond ``max_branches``, the second intersections through auxiliary points are left as
    ``alternatives`` (the choice ``x = Y`` made at each instance, :func:`enumerate_roots`)."""
    try:
        return _branches(red, auxiliary, max_branches, defer=False)
    except TooExpensiveError:
        return _branches(red, auxiliary, max_branches, defer=True)


def _same_point(red: ReductorSet, n: str, r: Rule) -> Rule:
    """The rule ``x = Y`` for the second intersection ``x`` through the built point ``Y``."""
    y = red.symbols[red.known[n]]
    free = [red.coords[n].index(v) for v in r.second]
    return replace(
        r,
        kind="rational",
        free=(),
        second_numerators=tuple(y[f] for f in free),
        second_denominator=red.ctx.constant(1),
        condition="",
    )


def _branches(red: ReductorSet, auxiliary, max_branches: int, defer: bool) -> list[Branch]:
    # one share of the time left for every splitting of the rules on all branches together
    splits = share_of(red.deadline, SPLIT_SHARE)
    partial = [_Partial(dict(red.rules), [], [])]
    deferred: list[str] = []
    for n in red.plan.order:
        red.deadline.check()
        r = red.rules[n]
        out = []
        through = r.kind == "second_intersection" and not r.free and auxiliary & {n, red.known[n]}
        if through and defer:
            deferred.append(n)
            out = partial
        for br in [] if through and defer else partial:
            if r.kind == "implicit":
                out.extend(_split_implicit(red, br, n, r, splits))
            elif through:
                out.append(br)
                out.append(
                    _Partial(
                        {**br.rules, n: _same_point(red, n, r)},
                        [*br.choices, f"{n} = {red.known[n]}"],
                        list(br.unsplit),
                        br.closed,
                    )
                )
            else:
                out.append(br)
        if len(out) > max_branches:
            raise TooExpensiveError(f"more than {max_branches} branches")
        partial = out
    alternatives = {n: _same_point(red, n, red.rules[n]) for n in deferred}
    return [
        Branch(br.rules, tuple(br.choices), tuple(u[0] for u in br.unsplit),
               br.closed and not deferred, alternatives=alternatives)
        for br in partial
    ]


def _split_implicit(red: ReductorSet, br: _Partial, n: str, r: Rule, splits: Deadline
                    ) -> list[_Partial]:
    a, b, c = quadratic_coefficients(red, r)
    u = r.implicit_var
    if a == 0:  # linear: one rational root
        return [_with_root(br, n, r, -c, b, f"{u} = -c/b (a linear rule)")]
    delta = b * b - 4 * a * c
    kind, point = _residues(red, br.rules, n, delta)
    if kind == "non-residue":  # not a square anywhere in the tower
        return [_Partial(br.rules, br.choices, [*br.unsplit, (n, a, b, delta)], br.closed)]
    if kind == "zero":  # a double root (tangency) when the discriminant reduces to zero
        try:
            zero = red.on_branch(br.rules, point).reduce(delta, 20 * MAX_TERMS).remainder == 0
        except TooExpensiveError:
            zero = False
        if zero:
            return [_with_root(br, n, r, -b, 2 * a, f"{u} = -b/(2a) (a double root)")]
    split = None
    if point is not None:  # the forward relation factored (geometry.splitting)
        try:
            split = split_quadratic(red, br.rules, point, n, [m for m, *_ in br.unsplit],
                                    deadline=splits)
        except TooExpensiveError:
            split = None
    if split is not None and split.roots:
        return [_with_root(br, n, r, x.numerator, x.denominator, x.text) for x in split.roots]
    found = "irreducible" if split is not None and split.irreducible else None
    if found is None:
        found = _staged_root(red, br, n, delta)
    if found is None:
        try:
            roots = _factor_roots(red, br, n, r, (a, b, c))
        except (TooExpensiveError, UndefinedOnBranch):
            roots = None
        if roots is not None:
            return [
                _with_root(br, n, r, num, den, f"{u} = a root in the field of {m} (factor {k})")
                for k, (num, den, m) in enumerate(roots, 1)
            ]
    if found is None or found == "irreducible":
        closed = br.closed and found == "irreducible"
        return [_Partial(br.rules, br.choices, [*br.unsplit, (n, a, b, delta)], closed)]
    t, den, subset = found
    if t == 0:
        return [_with_root(br, n, r, -b, 2 * a, f"{u} = -b/(2a) (a double root)")]
    root = t
    for m, aj, bj, _ in subset:
        root = root * (2 * aj * red.gens[red.rules[m].implicit_var] + bj)
    text = f"sqrt(D) = {_short(red, t)}"
    if subset:
        text += " times " + " ".join(f"sqrt(D_{m})" for m, *_ in subset)
    return [
        _with_root(
            br, n, r, -b * den + s * root, 2 * a * den, f"{u} = (-b {'+-'[k]} sqrt(D))/(2a), {text}"
        )
        for k, s in enumerate((1, -1))
    ]


def _cleared(fracs: Sequence[tuple]) -> list:
    """Numerators of the fractions over their common denominator."""
    den = fracs[0][1]
    for _, q in fracs[1:]:
        den = den * q / den.gcd(q)
    return [p * (den / q) for p, q in fracs]


def _factor_roots(red: ReductorSet, br: _Partial, n: str, r: Rule, coeffs):
    """The two roots of ``f = a u^2 + b u + c`` in ``K(x_m)``, ``x_m`` the one unsplit root
    that its coefficients involve, from a quadratic factor ``g`` of the norm
    ``Res_{x_m}(f, f_m)`` over ``K``: ``lc(g) f - a g`` is linear in ``u`` with the common root
    (the other root is ``-b/a`` minus it); None when ``f`` does not split that way."""
    fa, fb, fc = (to_parameters(red, br.rules, x, keep=True) for x in coeffs)
    kept = {red.index[red.rules[m].implicit_var]: m for m, *_ in br.unsplit}
    used = {i for f in (fa, fb, fc) for x in f for i in kept if x.degrees()[i]}
    if len(used) != 1:
        return None
    (im,) = used
    m = kept[im]
    fm = _cleared([to_parameters(red, br.rules, x, keep=True)
                   for x in quadratic_coefficients(red, red.rules[m])])
    ui = red.index[r.implicit_var]
    x, y = red.gens[r.implicit_var], red.gens[red.rules[m].implicit_var]
    A, B, C = _cleared([fa, fb, fc])
    f = A * x * x + B * x + C
    g_m = fm[0] * y * y + fm[1] * y + fm[2]
    if len(f) * len(g_m) > 50 * MAX_TERMS:
        raise TooExpensiveError("the norm is too large")
    norm = g_m.resultant(f, red.ring.names[im])
    for g, _ in norm.factor()[1]:
        if g.degrees()[ui] != 2:
            continue
        lc = coefficients_in(g, ui)[2]
        lin = coefficients_in(lc * f - A * g, ui)
        l1, l0 = lin.get(1, 0), lin.get(0, 0)
        if l1 == 0:
            continue
        # the two roots: -l0/l1 and -B/A + l0/l1 = (-B l1 + A l0) / (A l1)
        return [(-l0, l1, m), (-B * l1 + A * l0, A * l1, m)]
    return None


def _staged_root(red: ReductorSet, br: _Partial, n: str, delta):
    """``(T, den, J)`` with ``sqrt(D) = T prod_J (2 a_j x_j + b_j) / den`` on the branch, the
    discriminants ``D``, ``D_j`` (``j`` in ``J``, unsplit) written as fractions ``P / Q`` in
    the coordinates left after substituting the rules of the objects from ``n`` back to some
    earlier one: ``T^2 = P Q prod_J P_j Q_j`` and ``den = Q prod_J P_j``.  The substitution
    goes on until such a square appears; ``"irreducible"`` when it reached the free parameters
    with every ``D_j`` there (a multiquadratic tower) and no subset ``J`` gives a square; None
    when it stopped (an unsplit root met, or too large)."""
    order = red.plan.order[: red.plan.order.index(n)]
    one = red.ctx.constant(1)
    fracs = {n: (delta, one), **{m: (d, one) for m, _, _, d in br.unsplit}}
    unsplit = [x for x in br.unsplit]
    subsets = list(
        itertools.chain.from_iterable(
            itertools.combinations(unsplit, k) for k in range(len(unsplit) + 1)
        )
    )[:MAX_SUBSETS]
    stages = [None, *reversed(order)]
    skipped = False
    for obj in stages:
        red.deadline.check()
        if obj is not None:
            r = br.rules[obj]
            if r.kind == "implicit":
                i = red.index[r.implicit_var]
                if any(f[0].degrees()[i] or f[1].degrees()[i] for f in fracs.values()):
                    return None
            try:
                for key, f in fracs.items():
                    for v, num in zip(r.dependent, r.numerators, strict=False):
                        f = _substitute(f, red.index[v], num, r.denominator)
                    for v, num in zip(r.second, r.second_numerators, strict=True):
                        f = _substitute(f, red.index[v], num, r.second_denominator)
                    fracs[key] = f
            except (TooExpensiveError, UndefinedOnBranch):
                return None
            if r.kind in ("free", "implicit") and obj != stages[-1]:
                continue  # nothing substituted: the same fractions
        p, q = fracs[n]
        if p == 0:
            return p, one, ()
        for subset in subsets:
            red.deadline.check()
            size = math.prod(len(x) for m in (n, *(j[0] for j in subset)) for x in fracs[m])
            if size > 50 * MAX_TERMS:
                skipped = True
                continue
            prod, den = p * q, q
            for m, *_ in subset:
                pj, qj = fracs[m]
                prod, den = prod * pj * qj, den * pj
            t = square_root(prod)
            if t is not None:
                return t, den, subset
    complete = len(subsets) == 2 ** len(unsplit) and not skipped
    return "irreducible" if complete and br.closed else None


def _short(red: ReductorSet, poly) -> str:
    text = red.ring.to_string(poly)
    return text if len(text) <= 60 else f"a polynomial of {len(poly)} terms"


def _residues(red: ReductorSet, rules, n: str, delta, tries: int = 12):
    """``("non-residue" | "zero" | "residue", point)``: ``delta`` at instances mod p of the
    rules before ``n``.  A non-residue proves that it is no square in the field of the earlier
    objects (a square there is one at every instance where its denominators do not vanish);
    "zero": it vanished at every instance (``point``, the last one)."""
    p = red.p
    rng = random.Random(len(red.plan.order))
    order = red.plan.order[: red.plan.order.index(n)]
    zeros, last = True, None
    for _ in range(tries):
        point, _ = modular_instance(red, rules, rng, (), tries=1, order=order)
        if point is None:
            continue
        last = point
        v = int(delta(*point)) % p
        if v and pow(v, (p - 1) // 2, p) != 1:
            return "non-residue", point
        zeros = zeros and v == 0
    return ("zero" if zeros and last is not None else "residue"), last


def _with_root(br: _Partial, n: str, r: Rule, num, den, text: str) -> _Partial:
    rule = replace(
        r,
        kind="split",
        implicit_var=None,
        implicit=None,
        second=(r.implicit_var,),
        second_numerators=(num,),
        second_denominator=den,
    )
    return _Partial({**br.rules, n: rule}, [*br.choices, text], list(br.unsplit), br.closed)


# -- instances ----------------------------------------------------------------------------


def _real_instance(red: ReductorSet, br: Branch, rays, rng: random.Random, draws: int = 12) -> bool:
    """Whether a seeded random real instance of the branch has real roots and satisfies the
    ray conditions (``d -> (b, a, c)``: ``(d - b).(c - b) > 0``)."""
    return _real_choice(red, br, [], [], rays, (), rng, draws)


def instantiate(
    red: ReductorSet,
    brs: Sequence[Branch],
    *,
    named: Sequence[str],
    rays: Mapping[str, tuple[str, str, str]] | None = None,
    seed: int = 0,
) -> list[Branch]:
    """The branches with an instance mod p (or why they are degenerate) and the result of the
    real check (seeded by ``seed``)."""
    out = []
    for k, br in enumerate(brs):
        red.deadline.check()
        rng = random.Random(seed * 1000 + k)
        point, why = modular_instance(red, br.rules, rng, [n for n in named if n in red.coords])
        real = _real_instance(red, br, rays or {}, rng) if point is not None else False
        out.append(replace(br, point=point, degenerate=str(why) if point is None else "",
                           coincident=point is None and isinstance(why, Coincidence), real=real))
    return out


# -- goals on some component of an open branch, by choosing the roots at each instance -----

#: how a verdict of :func:`enumerate_roots` begins (no exact normal form is tried for it)
ENUMERATED = "on some component"

#: values below this fraction of their terms' magnitudes count as zero in floating point
FLOAT_ZERO = 1e-7


@dataclass(frozen=True)
class Enumeration:
    """The goals on an open branch by trying every choice of the roots of its unsplit rules at
    instances (:func:`enumerate_roots`).  ``status``: ``"holds"`` (at ``witnesses`` instances
    mod p some choice makes every goal vanish with the named points distinct, and ``real``
    says whether a seeded real instance with such a choice was found), ``"fails"`` (at
    ``witnesses`` instances every choice was tried and none made them vanish: evidence mod p,
    not a proof) or ``"unknown"``."""

    status: str
    witnesses: int
    real: bool
    failure_probability: float
    detail: str
    point: tuple[int, ...] | None = field(default=None, repr=False)  # the first witness
    #: the sets of alternatives (objects taking ``x = Y``) that make every goal vanish at the
    #: first witness (:func:`~bracketalg.geometry.instances.alternative_choices`)
    choices: tuple[tuple[str, ...], ...] = ()


def _proved_degree(red: ReductorSet, br: Branch, polys: Sequence) -> int | None:
    """The proved degree of the resultant of ``polys`` by the branch's unsplit rules (see
    :meth:`~bracketalg.geometry.checker.TowerReductorSet.proved_degree_of`): a random instance
    of the branch where they vanish is a zero of it, non-zero unless they vanish on a
    component of the branch.  None for a reductor set without it (the elimination's own)."""
    sub = red.on_branch(br.rules, br.point)
    degree_of = getattr(sub, "proved_degree_of", None)
    return None if degree_of is None else degree_of(polys)


def enumerate_roots(
    red: ReductorSet,
    br: Branch,
    goal_polys: Sequence[Sequence],
    *,
    named: Sequence[str],
    rays: Mapping[str, tuple[str, str, str]] | None = None,
    positive: Sequence[tuple[object, bool]] = (),
    seed: int = 0,
    instances: int = 3,
    tries: int = 64,
) -> Enumeration:
    """Whether the goals hold on *some* component of the branch ``br``, whose unsplit
    quadratic rules could not be split explicitly.

    Let ``g`` be a goal's normal form and ``N(g)`` its norm down the unsplit rules, the
    product of ``g`` over the ``2^k`` choices of their roots (a rational function of the
    free parameters).  The quotient by the rules is a product of fields, one per component,
    and ``N(g) = 0`` iff ``g`` vanishes on one of them.  So if, at a random instance mod p, no
    choice of the roots makes ``g`` vanish, ``N(g)`` is non-zero there (its other factors are
    the values at the roots that lie in extensions of GF(p)); if some choice does at
    ``instances`` of at most ``tries`` uniform random instances, ``N`` is zero unless they all
    hit its zero set (Schwartz--Zippel: probability at most
    ``C(tries, instances) (deg N / p)^instances``; for ``deg N`` the proved degree of the
    resultant by the unsplit rules (:func:`_proved_degree`: every witness instance is a zero
    of it, and it is non-zero unless the goals vanish on a component) when the branch has no
    alternatives, else ``2^k`` times the degree bound, heuristic as
    the degree bound of an implicit coordinate is).  Several goals must vanish at one choice: on
    one component.  The component must also have a *real* point: seeded real instances are
    searched for a choice of real roots where every goal is zero to :data:`FLOAT_ZERO`, the
    named points are distinct, the ``rays`` conditions hold and each ``(P, strict)`` of
    ``positive`` has ``P > 0`` (``>= 0`` when not strict) -- the diagram.
    """
    p = red.p
    parts = [q for polys in goal_polys for poly in polys for q in _split_i(red, poly)]
    named = [n for n in named if n in red.coords]
    rng = random.Random(seed * 7919 + 17)
    unsplit = [n for n in red.plan.order if br.rules[n].kind == "implicit"]
    paths = 2 ** (len(unsplit) + len(br.alternatives))

    def div(x, d):
        d %= p
        if d == 0:
            raise NoInstance("a denominator vanishes")
        return x * pow(d, -1, p) % p

    pruned = [False]

    def roots(x):
        x %= p
        if x == 0:
            return [0]
        if pow(x, (p - 1) // 2, p) != 1:
            pruned[0] = True
            return []
        r = int(flint.nmod(x, p).sqrt())
        return [r, p - r]

    def leaf(vec):
        if any(int(q(*vec)) % p for q in parts):
            return False
        pts = {n: tuple(vec[red.index[c]] for c in red.coords[n]) for n in named}
        return len(set(pts.values())) == len(pts)

    def ev(f, v):
        return int(f(*v)) % p

    witnesses = refuting = 0
    first = []

    def found(vec):
        if not leaf(vec):
            return False
        first.append(tuple(vec))
        return True

    for _ in range(tries):
        red.deadline.check()
        vec = [rng.randrange(1, p) for _ in red.ring.names]
        vec[red.index[I_UNIT]] = 0
        pruned[0] = False
        if every_root(red, br.rules, vec, ev, div, roots, found, 0, br.alternatives):
            witnesses += 1
        elif not pruned[0]:
            refuting += 1
        if witnesses >= instances or refuting >= instances:
            break
    if witnesses < instances:
        status = "fails" if refuting >= instances else "unknown"
        how = (f"no choice of the roots of {', '.join(unsplit)} makes every goal vanish at "
               f"{refuting} instances mod p" if status == "fails" else
               f"a choice of roots making every goal vanish was found at {witnesses} of "
               f"{tries} instances mod p")
        return Enumeration(status, witnesses, False, 1.0, how)
    proved = None if br.alternatives else _proved_degree(red, br, parts)
    degree = (max((red.degree_bound(q) for q in parts), default=1) * paths if proved is None
              else proved)
    bound = min(1.0, math.comb(tries, instances) * (max(degree, 1) / p) ** instances)
    real = _real_choice(red, br, parts, named, rays or {}, positive, rng)
    chosen = ", ".join([*unsplit, *br.alternatives]) or "no rule"
    how = (f"some choice of the roots of {chosen} makes every goal "
           f"vanish at {witnesses} random instances mod p={p} (the norm of the goals vanishes; "
           f"{'heuristic' if proved is None else 'proved'} bound {bound:.1e})")
    how += ("; a real instance with such a choice (the goals zero to 1e-7, named points "
            "distinct)" if real else "; no real instance with such a choice found")
    choices = ()
    if br.alternatives:
        choices = tuple(alternative_choices(red, br.rules, first[0], ev, div, roots, leaf,
                                            br.alternatives))
    return Enumeration("holds", witnesses, real, bound, how, first[0], choices)


def real_witness(
    red: ReductorSet,
    br: Branch,
    goal_polys: Sequence[Sequence],
    *,
    named: Sequence[str],
    rays: Mapping[str, tuple[str, str, str]] | None = None,
    seed: int = 0,
    draws: int = 24,
) -> bool:
    """Whether a seeded real instance of ``br`` (some choice of its unsplit roots and
    alternatives) makes every goal vanish in floating point (to :data:`FLOAT_ZERO`) with the
    named points distinct and the ``rays`` conditions: numeric evidence, independent of the
    exact and modular checks, that the goals hold on a real, non-degenerate configuration."""
    parts = [q for polys in goal_polys for poly in polys for q in _split_i(red, poly)]
    named = [n for n in named if n in red.coords]
    return _real_choice(red, br, parts, named, rays or {}, (), random.Random(seed), draws)


def _real_choice(red, br, parts, named, rays, positive, rng, draws: int = 24) -> bool:
    """A seeded real instance of ``br`` and choice of its roots where the goal polynomials
    ``parts`` vanish (to :data:`FLOAT_ZERO`), the named points are distinct, the rays hold
    and every ``positive`` sign polynomial is positive (non-negative when not strict)."""
    ev = FloatPolys()

    def div(x, d):
        if abs(d) < 1e-300:
            raise NoInstance("a denominator vanishes")
        return x / d

    def roots(x):
        if x < 0:
            return []
        r = math.sqrt(x)
        return [r, -r] if r else [0.0]

    rays = {d: v for d, v in rays.items() if all(x in red.coords for x in (d, *v))}

    def leaf(vec):
        if not all(math.isfinite(x) for x in vec):
            return False
        if any(abs(ev(q, vec)) > FLOAT_ZERO * ev.scale(q, vec) for q in parts):
            return False
        pt = {n: [vec[red.index[c]] for c in red.coords[n]] for n in red.coords}
        size = max((abs(x) for n in named for x in pt[n]), default=1.0) or 1.0
        if any(math.dist(pt[x], pt[y]) < 1e-6 * size for x, y in itertools.combinations(named, 2)):
            return False
        if not all(sum((pt[d][k] - pt[b][k]) * (pt[c][k] - pt[b][k]) for k in range(2)) > 0
                   for d, (b, _a, c) in rays.items()):
            return False
        for poly, strict in positive:
            v, tol = ev(poly, vec), FLOAT_ZERO * ev.scale(poly, vec)
            if v <= tol if strict else v < -tol:
                return False
        return True

    for _ in range(draws):
        vec = [rng.uniform(-2.0, 2.0) for _ in red.ring.names]
        vec[red.index[I_UNIT]] = 0.0
        if every_root(red, br.rules, vec, ev, div, roots, leaf, 0, br.alternatives):
            return True
    return False


# -- goals on a branch ---------------------------------------------------------------------


def _split_i(red: ReductorSet, poly) -> list:
    """``poly`` modulo ``i^2 + 1`` as its two parts (free of ``i``)."""
    k = red.index[I_UNIT]
    if poly.degrees()[k] == 0:
        return [poly]
    i = red.gens[I_UNIT]
    g = pseudo_remainder(poly, i * i + 1, k)
    cs = coefficients_in(g, k)
    zero = red.ctx.constant(0)
    return [cs.get(0, zero), cs.get(1, zero)]


def vanishes_at_point(red: ReductorSet, br: Branch, polys: Sequence) -> bool:
    """Whether the goal polynomials vanish at the branch's instance mod p.  Where they do not,
    the goal is false on the branch's component through that point (its denominators and
    leading coefficients are non-zero there): on a ``closed`` branch, at every point."""
    return not any(int(q(*br.point)) % red.p for poly in polys for q in _split_i(red, poly))


def reduce_on_branch(
    red: ReductorSet, br: Branch, polys: Sequence, max_terms: int = 60_000, norm: bool = True
):
    """``("holds" | "fails" | "unknown", how)``: the exact normal form of the goal on the
    branch; a non-zero one is decided by the branch being closed or (``norm``) by the norm."""
    sub = red.on_branch(br.rules, br.point)
    try:
        rems = [sub.reduce(q, max_terms).remainder for q in polys]
    except TooExpensiveError as exc:
        return _zero_test(red, sub, br, polys, exc)
    if all(g == 0 for g in rems):
        return "holds", "reduces to zero on the branch"
    if br.closed:
        return "fails", "non-zero normal form on a branch whose quotient is a field"
    if not norm:
        return "unknown", "a non-zero normal form on a branch that may split further"
    try:
        for g in rems:
            norm = to_parameters(sub, br.rules, g, norm=True)[0] if g != 0 else g
            if any(q != 0 for q in _split_i(red, norm)):
                return "fails", "the norm of the normal form is non-zero"
    except (TooExpensiveError, UndefinedOnBranch) as exc:
        return "unknown", str(exc)
    return "unknown", "zero norm on a branch that may split further"


def _zero_test(red: ReductorSet, sub: ReductorSet, br: Branch, polys: Sequence,
               exc: TooExpensiveError):
    """``reduce_on_branch``'s verdict when the reduction is too large: on a branch whose
    rules are all rational (no unsplit root, no alternative), the multi-modular zero test of
    the reductor set (``zero_test_of``, with a proved coefficient bound) where it has one,
    in :data:`ZERO_TEST_SHARE` of the time left and with at most :data:`ZERO_TEST_PRIMES`
    primes (without a deadline, with the exact forward values up to
    :data:`~bracketalg.geometry.splitting.SPLIT_TERMS` terms as its inputs)."""
    test_of = getattr(sub, "zero_test_of", None)
    if test_of is None or br.unsplit or br.alternatives:
        return "unknown", str(exc)
    sub.deadline = share_of(red.deadline, ZERO_TEST_SHARE)
    try:
        unlimited = red.deadline.remaining() == math.inf  # larger exact inputs then
        test = test_of(polys, SPLIT_TERMS if unlimited else None, max_primes=ZERO_TEST_PRIMES)
    except (TooExpensiveError, UnluckyPrime) as again:
        return "unknown", f"{exc}; the multi-modular test: {again}"
    except DeadlineExceeded:
        red.deadline.check()  # over for the caller too; else the test's share only
        return "unknown", f"{exc}; the multi-modular test did not end in its share of the time"
    if test is None:
        return "unknown", f"{exc}; the multi-modular test does not prove the goals zero"
    return "holds", f"zero on the branch by the multi-modular test ({test.describe()})"


@dataclass(frozen=True)
class Decision:
    """The goals over all branches.  ``status``: ``"holds"`` (every goal vanishes on the
    non-degenerate branch ``branch``, which has a real instance; ``exact`` when they reduce to
    zero there), ``"fails"`` (on every non-degenerate branch a goal fails at every point;
    ``exact``: always) or ``"unknown"``.  ``verdicts`` gives each branch's status."""

    status: str
    branch: Branch | None
    verdicts: tuple[BranchVerdict, ...]
    exact: bool
    note: str
    failure_probability: float = 0.0  # of a "holds" that is not exact


def decide(
    red: ReductorSet,
    goal_polys: Sequence[Sequence],
    *,
    named: Sequence[str],
    auxiliary: frozenset[str] = frozenset(),
    rays: Mapping[str, tuple[str, str, str]] | None = None,
    seed: int = 0,
    exact: bool = True,
    brs: Sequence[Branch] | None = None,
) -> Decision:
    """Check every goal (``goal_polys``: the polynomials of each goal in the reductor's ring)
    on every branch of ``red``; the goals must hold together on one branch.  The branches are
    screened at their instances mod p; with ``exact`` the candidate branch is confirmed by
    exact reduction (and a non-closed one refuted by the norm).  ``brs``: the branches
    already instantiated with the same keywords, when the caller has them."""
    if brs is None:
        brs = instantiate(red, branches(red, auxiliary), named=named, rays=rays, seed=seed)
    verdicts = []
    for br in brs:
        red.deadline.check()
        if br.point is None:
            verdicts.append(BranchVerdict(br, "degenerate", br.degenerate))
        elif br.closed:
            if all(vanishes_at_point(red, br, polys) for polys in goal_polys):
                # one instance: Schwartz-Zippel, the resultant's proved degree where the
                # branch's rules are followed (else the heuristic bound with implicit rules)
                polys_all = [q for polys in goal_polys for q in polys]
                degree = _proved_degree(red, br, polys_all)
                if degree is None:
                    degree = max((red.degree_bound(q) for q in polys_all), default=1)
                verdicts.append(BranchVerdict(br, "holds", "vanishes at an instance mod p",
                                              min(1.0, max(degree, 1) / red.p),
                                              Evidence.SCREENED))
            else:
                why = "non-zero at a point of a closed branch"
                verdicts.append(BranchVerdict(br, "fails", why))
        else:  # the instance's component is not known: every choice of the roots is tried
            found = enumerate_roots(red, br, goal_polys, named=named, rays=rays, seed=seed)
            resolved = _resolved(red, br, found, goal_polys, named=named, rays=rays, seed=seed)
            if resolved is not None:
                verdicts.append(resolved)
                continue
            status = "holds" if found.status == "holds" else "unknown"
            # the witness lies on the goals' component: factors are stripped there
            br = replace(br, real=found.real, point=found.point or br.point)
            verdicts.append(BranchVerdict(br, status, f"{ENUMERATED}: {found.detail}",
                                          found.failure_probability, Evidence.ENUMERATED))
    dec = _summarize(tuple(verdicts), False)
    return confirm(red, dec, goal_polys) if exact else dec


#: at most this many sets of alternatives are tried as a component of their own
MAX_RESOLVED = 4


def _resolved(red: ReductorSet, br: Branch, found: Enumeration, goal_polys, *, named, rays,
              seed: int) -> BranchVerdict | None:
    """The component of an open branch whose quadratics are all split (``br.unsplit`` empty)
    on which the enumeration ``found`` made the goals vanish: the branch with each chosen
    alternative ``x = Y`` as its rule and the other second intersections as they are --
    rational rules, a field -- screened at its own instance (the verdict of a closed branch,
    for :func:`confirm` to reduce exactly); None when no such choice has a real instance
    where the goals vanish."""
    if found.status != "holds" or br.unsplit or not br.alternatives:
        return None
    polys = [q for g in goal_polys for q in g]
    for choice in found.choices[:MAX_RESOLVED]:
        red.deadline.check()
        rules = {**br.rules, **{x: br.alternatives[x] for x in choice}}
        words = (*br.choices, *(f"{x} = {red.known[x]}" for x in choice))
        if not choice:
            words = (*words, "every point the second intersection")
        (nb,) = instantiate(red, [Branch(rules, words, (), True)], named=named, rays=rays,
                            seed=seed)
        if nb.point is None or not nb.real:
            continue
        if all(vanishes_at_point(red, nb, g) for g in goal_polys):
            degree = _proved_degree(red, nb, polys)
            if degree is None:
                degree = max((red.degree_bound(q) for q in polys), default=1)
            return BranchVerdict(nb, "holds", "vanishes at an instance mod p of the component "
                                 "the enumeration found", min(1.0, max(degree, 1) / red.p),
                                 Evidence.SCREENED)
    return None


def confirm(red: ReductorSet, dec: Decision, goal_polys: Sequence[Sequence]) -> Decision:
    """The screening ``dec`` of :func:`decide` confirmed by exact reduction on the branches
    with a real instance where the goals vanish mod p, until one holds (a non-zero normal form
    on an open branch is decided by the norm)."""
    verdicts = list(dec.verdicts)
    polys = [q for g in goal_polys for q in g]
    done = False
    for k, v in enumerate(verdicts):
        red.deadline.check()
        enumerated = v.evidence == Evidence.ENUMERATED and v.status == "holds"
        if (v.evidence == Evidence.SCREENED or enumerated) and v.branch.real:
            # an enumerated verdict: the norm vanishes (w.h.p.), only a zero normal form helps
            status, how = reduce_on_branch(red, v.branch, polys, norm=not enumerated)
            if status != "unknown" or v.status == "unknown":
                proof = Evidence.REDUCED if status == "holds" else Evidence.OTHER
                verdicts[k] = BranchVerdict(v.branch, status, how, evidence=proof)
                done = status == "holds"
            if done:
                break
    return _summarize(tuple(verdicts), done)


def _summarize(verdicts: tuple[BranchVerdict, ...], exact: bool) -> Decision:
    live = [v for v in verdicts if v.status != "degenerate"]
    good = [v for v in live if v.status == "holds" and v.branch.real]
    if exact:
        good = [v for v in good if v.evidence == Evidence.REDUCED] or good

    def line(v):
        real = "" if v.branch.real or v.status == "degenerate" else ", no real instance found"
        return f"{v.branch.describe()}: {v.status} ({v.detail}{real})"

    if good:
        b = good[0]
        rest = [line(v) for v in verdicts if v is not b]
        note = f"holds on the branch {b.branch.describe()}"
        if rest:
            note += f"; other branches: {'; '.join(rest)}"
        return Decision("holds", b.branch, verdicts, exact, note,
                        0.0 if exact else b.failure_probability)
    if live and all(v.status == "fails" for v in live):
        return Decision(
            "fails",
            None,
            verdicts,
            True,
            "fails on every non-degenerate branch: " + "; ".join(map(line, verdicts)),
        )
    return Decision("unknown", None, verdicts, False, "; ".join(map(line, verdicts)) or "no branch")
