"""Instances of a reductor set's branches: the coordinates filled rule by rule at chosen
values of the free parameters (mod p, or in floating point), with every choice of the roots
of the quadratic rules and of the alternatives ``x = Y`` of second intersections tried in
turn.  Used by :mod:`bracketalg.geometry.components` (screening, enumeration, the real
instances) and :mod:`bracketalg.geometry.splitting` (which alternatives a witness took).
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Mapping, Sequence

import flint
from flint.utils.flint_exceptions import DomainError

from bracketalg.geometry.reductor import I_UNIT, ReductorSet, Rule, coefficients_in

__all__ = [
    "Coincidence",
    "alternative_choices",
    "FloatPolys",
    "NoInstance",
    "every_root",
    "fill",
    "forward_fill",
    "modular_instance",
    "quadratic_at",
    "quadratic_coefficients",
    "quadratic_in",
]


class Coincidence(str):
    """A reason for a degenerate branch that is a coincidence of two named points."""


def quadratic_in(poly, i: int) -> tuple:
    """``(a, b, c)`` of ``poly = a x_i^2 + b x_i + c`` (zeros included)."""
    cs = coefficients_in(poly, i)
    zero = poly.context().constant(0)
    return cs.get(2, zero), cs.get(1, zero), cs.get(0, zero)


def quadratic_coefficients(red: ReductorSet, r: Rule) -> tuple:
    """``(a, b, c)`` of the implicit rule ``a u^2 + b u + c`` (zeros included)."""
    return quadratic_in(r.implicit, red.index[r.implicit_var])


class NoInstance(Exception):
    """A denominator or leading coefficient vanishes, or a root does not exist, here."""


def fill(red: ReductorSet, r: Rule, vec: list, ev, div, value=None) -> None:
    """Set the coordinates of one object in ``vec``; ``value``: the chosen root of an
    implicit rule."""
    if r.kind == "implicit":
        vec[red.index[r.implicit_var]] = value
    if r.second:
        d = ev(r.second_denominator, vec)
        for v, num in zip(r.second, r.second_numerators, strict=True):
            vec[red.index[v]] = div(ev(num, vec), d)
    if r.dependent:
        d = ev(r.denominator, vec)
        for v, num in zip(r.dependent, r.numerators, strict=False):
            vec[red.index[v]] = div(ev(num, vec), d)


def quadratic_at(red: ReductorSet, r: Rule, vec: list, ev) -> tuple:
    """``(a, b, b^2 - 4ac)`` of an implicit rule at ``vec``."""
    a, b, c = (ev(k, vec) for k in quadratic_coefficients(red, r))
    if a == 0:
        raise NoInstance("the leading coefficient of an implicit rule vanishes")
    return a, b, b * b - 4 * a * c


def forward_fill(
    red: ReductorSet,
    rules: Mapping[str, Rule],
    vec: list,
    ev,
    div,
    sqrt,
    order: Sequence[str] | None = None,
):
    """Fill ``vec`` (random values of every variable) with the branch's dependent values,
    from the first object to the last (of ``order``, a prefix of the plan's); an unsplit
    rule takes the root ``(-b + sqrt(D)) / 2a``."""
    for n in red.plan.order if order is None else order:
        r = rules[n]
        value = None
        if r.kind == "implicit":
            a, b, disc = quadratic_at(red, r, vec, ev)
            value = div(-b + sqrt(disc), 2 * a)
        fill(red, r, vec, ev, div, value)
    return vec


def every_root(
    red: ReductorSet, rules, vec: list, ev, div, roots, leaf, start: int = 0, alternatives=None
) -> bool:
    """Depth-first over the choices of the roots of the implicit rules (``roots(D)``: the
    square roots of ``D`` that exist in the field, none where it has none) and of the
    ``alternatives`` (object -> its other rule), from the object ``start`` of the plan's order
    on; True as soon as ``leaf(vec)`` is (``vec`` complete).  A path on which a denominator or
    leading coefficient vanishes is dropped."""
    alternatives = alternatives or {}
    order = red.plan.order
    for k in range(start, len(order)):
        r = rules[order[k]]
        if order[k] in alternatives:
            for rule in (r, alternatives[order[k]]):
                branch = list(vec)
                try:
                    fill(red, rule, branch, ev, div)
                except (NoInstance, ZeroDivisionError, OverflowError):
                    continue
                if every_root(red, rules, branch, ev, div, roots, leaf, k + 1, alternatives):
                    return True
            return False
        if r.kind != "implicit":
            try:
                fill(red, r, vec, ev, div)
            except (NoInstance, ZeroDivisionError, OverflowError):
                return False
            continue
        try:
            a, b, disc = quadratic_at(red, r, vec, ev)
        except NoInstance:
            return False
        for root in roots(disc):
            branch = list(vec)
            try:
                fill(red, r, branch, ev, div, div(-b + root, 2 * a))
            except (NoInstance, ZeroDivisionError, OverflowError):
                continue
            if every_root(red, rules, branch, ev, div, roots, leaf, k + 1, alternatives):
                return True
        return False
    return leaf(vec)


def alternative_choices(
    red: ReductorSet, rules, vec: Sequence, ev, div, roots, leaf, alternatives,
    limit: int = 8, max_size: int = 3,
) -> list[tuple[str, ...]]:
    """The sets of objects of ``alternatives`` that, taking their other rule (``x = Y``)
    while the others keep theirs, give a path of :func:`every_root` from the free values of
    ``vec`` to a complete ``vec`` where ``leaf`` holds: the sets of the smallest size that has
    any (up to ``max_size``, at most ``limit`` of them, each in the plan's order)."""
    names = [n for n in red.plan.order if n in alternatives]
    for size in range(min(max_size, len(names)) + 1):
        found = []
        for choice in itertools.combinations(names, size):
            chosen = {**rules, **{x: alternatives[x] for x in choice}}
            if every_root(red, chosen, list(vec), ev, div, roots, leaf):
                found.append(choice)
                if len(found) >= limit:
                    break
        if found:
            return found
    return []


def modular_instance(
    red: ReductorSet,
    rules,
    rng: random.Random,
    named: Sequence[str],
    tries: int = 8,
    order: Sequence[str] | None = None,
):
    """An instance mod p of the branch, or the reason why none was found (a vanishing
    denominator or two named points that coincide at every try)."""
    p = red.p

    def div(x, d):
        if d % p == 0:
            raise NoInstance("a rule's denominator vanishes")
        return x * pow(d, -1, p) % p

    def sqrt(x):
        return int(flint.nmod(x % p, p).sqrt())

    why = ""
    for _ in range(tries):
        red.deadline.check()
        vec = [rng.randrange(1, p) for _ in red.ring.names]
        vec[red.index[I_UNIT]] = 0
        try:
            vec = forward_fill(red, rules, vec, lambda f, v: int(f(*v)) % p, div, sqrt, order)
        except NoInstance as exc:
            why = str(exc)
            continue
        except DomainError:  # no square root mod p at this instance
            continue
        pts = {n: tuple(vec[red.index[c]] for c in red.coords[n]) for n in named}
        same = [(x, y) for x, y in itertools.combinations(named, 2) if pts[x] == pts[y]]
        if same:
            why = Coincidence(f"{same[0][0]} = {same[0][1]}")
            continue
        return tuple(vec), ""
    return None, why or "no instance mod p"


class FloatPolys:
    """Floating-point evaluation of flint polynomials (terms cached per polynomial): the
    value, and the scale ``sum |c m(vec)|`` against which a value counts as zero."""

    def __init__(self) -> None:
        self._cache: dict[int, tuple] = {}

    def _terms(self, poly) -> list:
        key = id(poly)
        if key not in self._cache:
            terms = [
                (float(c), [(i, int(e)) for i, e in enumerate(exps) if e])
                for exps, c in poly.to_dict().items()
            ]
            self._cache[key] = (poly, terms)  # the polynomial kept alive: ids stay unique
        return self._cache[key][1]

    def _monomials(self, poly, vec):
        for c, mon in self._terms(poly):
            t = c
            for i, e in mon:
                t *= vec[i] ** e
            yield t

    def __call__(self, poly, vec) -> float:
        return sum(self._monomials(poly, vec))

    def scale(self, poly, vec) -> float:
        return sum(abs(t) for t in self._monomials(poly, vec))
