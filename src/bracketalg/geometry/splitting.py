"""Splitting a quadratic rule of a branch by factoring its forward relation.

On a branch of a reductor set (:mod:`bracketalg.geometry.components`) the implicit rule
``f = a u^2 + b u + c`` of an object is a quadratic over the field of the earlier objects.
Its **forward relation** (:meth:`~bracketalg.geometry.checker.TowerReductorSet.relation`) is
``f`` with the earlier coordinates replaced by their exact values -- gcd-cancelled fractions
in the free parameters (small on the gauge's slice, :mod:`bracketalg.geometry.gauge`) and in
the roots of the earlier rules left quadratic -- cleared of denominators: a polynomial
``R(t, x_J, u)`` with the roots of ``f`` as its roots in ``u``.  :func:`split_quadratic`
decides the rule over that field:

* ``R`` free of earlier roots: flint's ``fmpz_mpoly.factor`` over ``Z[t, u]`` (Gauss: a
  factorisation over ``Q(t)``); two linear factors ``l_1 u + l_0`` give the two rational
  roots ``u = -l_0 / l_1``, one branch each, a squared one a double root;
* ``R`` irreducible, and every earlier unsplit relation free of earlier roots too (a
  multiquadratic tower ``K(sqrt(D_1), ..., sqrt(D_k))``, ``K = Q(t)``): ``f`` splits iff
  ``D prod_J D_j`` is a square ``T^2`` in ``Z[t]`` for some subset ``J`` (Kummer theory);
  then ``sqrt(D) = T prod_J (2 a_j x_j + b_j) / prod_J D_j``, since ``(2 a_j x_j + b_j)^2 =
  D_j`` modulo the relation of ``x_j``, and each sign is a rational rule.  No subset: the rule
  is **irreducible** over the tower, its quotient a field.

Where the relation involves earlier roots, nothing is decided (None).
The roots are *rational rules* (polynomials over ``Z`` in the free parameters and earlier
unsplit roots): on such a branch the exact reductions of :mod:`bracketalg.geometry.checker`
apply as on any rational rule.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from flint.utils.flint_exceptions import DomainError

from bracketalg.deadline import Deadline
from bracketalg.errors import DeadlineExceeded
from bracketalg.geometry.instances import quadratic_in
from bracketalg.geometry.reductor import I_UNIT, ReductorSet, coefficients_in

__all__ = ["SPLIT_SHARE", "SPLIT_SUBSETS", "SPLIT_TERMS", "SPLIT_TERMS_TIMED", "Root", "Split",
           "share_of", "split_quadratic", "square_root"]

#: the size limit (terms) of the forward values a relation is computed from
SPLIT_TERMS = 400_000

#: the same under a deadline: flint's products cannot be interrupted, and one past this size
#: may take seconds (measured: r67 of newclid's minimal rules, 4.7 s at 400,000 terms)
SPLIT_TERMS_TIMED = 100_000

#: the share of the time left that splitting may take (then the rules stay quadratic)
SPLIT_SHARE = 0.25

#: at most this many subsets ``J`` of the earlier unsplit rules are tried
SPLIT_SUBSETS = 64


@dataclass(frozen=True)
class Root:
    """One root ``u = numerator / denominator`` of a split rule and how it was found."""

    numerator: object
    denominator: object
    text: str


@dataclass(frozen=True)
class Split:
    """The decision on one quadratic rule: its rational ``roots`` (one or two), or none and
    ``irreducible`` (proved irreducible over the field of the earlier objects)."""

    roots: tuple[Root, ...]
    irreducible: bool = False


def share_of(deadline: Deadline, share: float) -> Deadline:
    """A deadline ``share`` of the time ``deadline`` leaves (none without a limit).

    Examples
    --------
    >>> share_of(Deadline(), 0.5).remaining()
    inf
    >>> share_of(Deadline(10.0), 0.5).remaining() <= 5.0
    True
    """
    left = deadline.remaining()
    return Deadline() if left == math.inf else Deadline(share * left)


def _relation(sub: ReductorSet, name: str):
    relation = getattr(sub, "relation", None)
    timed = sub.deadline.remaining() != math.inf
    return None if relation is None else relation(name, SPLIT_TERMS_TIMED if timed
                                                  else SPLIT_TERMS)


def square_root(poly):
    """The square root of the integer polynomial ``poly``, or None when it is no square.

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y"))
    >>> x, y = ctx.gens()
    >>> square_root(4 * x**2 + 4 * x * y + y**2), square_root(-x**2), square_root(x * y)
    (2*x + y, None, None)
    """
    if poly == 0:
        return poly
    if poly.leading_coefficient() < 0:
        return None
    try:
        return poly.sqrt()
    except DomainError:  # not a perfect square
        return None


def _algebraic(red: ReductorSet, unsplit: Sequence[str]) -> set[int]:
    """The indices of the variables that are roots: ``I`` and the unsplit rules' variables."""
    return {red.index[I_UNIT], *(red.index[red.rules[m].implicit_var] for m in unsplit)}


def split_quadratic(
    red: ReductorSet, rules, point: Sequence[int], name: str, unsplit: Sequence[str],
    deadline: Deadline | None = None,
) -> Split | None:
    """The implicit rule of ``name`` on the branch ``rules`` (an instance mod p of the
    objects before it: ``point``), decided as the module docstring says; ``unsplit``: the
    earlier objects whose rules stay quadratic on the branch.  None when undecided (the
    relation involves earlier roots, a denominator vanishes at
    ``point``, the reductor set has no forward relations, or the splitting outlasted
    ``deadline``, by default :data:`SPLIT_SHARE` of the time the reductor's deadline leaves;
    one deadline may serve several rules: an expired one splits nothing).

    Raises
    ------
    TooExpensiveError
        When the forward values exceed :data:`SPLIT_TERMS` terms (:data:`SPLIT_TERMS_TIMED`
        under a deadline).
    """
    deadline = share_of(red.deadline, SPLIT_SHARE) if deadline is None else deadline
    if deadline.expired():
        return None
    sub = red.on_branch(rules, point)
    sub.deadline = deadline
    try:
        return _split(red, sub, name, unsplit)
    except DeadlineExceeded:
        red.deadline.check()  # the caller's time is over; else only this rule's share
        return None


def _split(red: ReductorSet, sub: ReductorSet, name: str, unsplit: Sequence[str]):
    rel = _relation(sub, name)
    if rel is None:
        return None
    u = red.rules[name].implicit_var
    i = red.index[u]
    algebraic = _algebraic(red, unsplit)
    if any(d and j in algebraic for j, d in enumerate(rel.degrees())):
        return None  # it involves earlier roots: factoring over Z would not decide it
    roots = []
    zero = rel.context().constant(0)
    for g, e in rel.factor()[1]:
        if g.degrees()[i] != 1:
            continue
        lin = coefficients_in(g, i)
        factor = red.ring.to_string(g)
        factor = f"({factor})" if len(factor) <= 60 else f"{len(roots) + 1}"
        text = (f"{u} = the double root of its rule, of the factor {factor}" if e > 1 else
                f"{u} = the root of the linear factor {factor} of its rule")
        roots.append(Root(-lin.get(0, zero), lin[1], text))
    if roots:
        return Split(tuple(roots))
    return _multiquadratic(sub, rel, i, u, unsplit)


def _multiquadratic(sub: ReductorSet, rel, i: int, u: str, unsplit: Sequence[str]):
    """``rel`` (irreducible over ``Z[t]``) over the multiquadratic tower of the ``unsplit``
    rules, when each of their relations is free of earlier roots (else None)."""
    a, b, c = quadratic_in(rel, i)
    disc = b * b - 4 * a * c
    algebraic = _algebraic(sub, unsplit)
    earlier = []
    for m in unsplit:
        relm = _relation(sub, m)
        if relm is None:
            return None
        im = sub.index[sub.rules[m].implicit_var]
        if any(d and j in algebraic and j != im for j, d in enumerate(relm.degrees())):
            return None
        am, bm, cm = quadratic_in(relm, im)
        earlier.append((m, am, bm, bm * bm - 4 * am * cm, sub.gens[sub.rules[m].implicit_var]))
    subsets = list(itertools.chain.from_iterable(
        itertools.combinations(earlier, k) for k in range(1, len(earlier) + 1)))
    complete = len(subsets) <= SPLIT_SUBSETS
    for subset in subsets[:SPLIT_SUBSETS]:
        sub.deadline.check()
        prod, den, lift = disc, sub.ctx.constant(1), sub.ctx.constant(1)
        for _, am, bm, dm, x in subset:
            prod, den, lift = prod * dm, den * dm, lift * (2 * am * x + bm)
        t = square_root(prod)
        if t is None:
            continue
        root = t * lift  # sqrt(D) = root / den
        names = " ".join(f"sqrt(D_{m})" for m, *_ in subset)
        return Split(tuple(
            Root(-b * den + s * root, 2 * a * den,
                 f"{u} = (-b {'+-'[k]} sqrt(D))/(2a), sqrt(D) a square times {names}")
            for k, s in enumerate((1, -1))))
    return Split((), irreducible=complete)
