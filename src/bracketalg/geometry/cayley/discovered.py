"""Cayley readings of discovered relations: the glue between :mod:`bracketalg.geometry.discover`
and the factorization (:func:`read_unmatched`, the :class:`Cayley` record of a relation).

>>> goal_property("midpoint M A B").args
(('M',), ('A', 'B'))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum
from fractions import Fraction
from typing import TypeVar

from bracketalg.geometry.brackets import BracketExpression
from bracketalg.geometry.cayley.factor import Factorization, cayley_factor
from bracketalg.geometry.cayley.readings import read_factorization
from bracketalg.geometry.interpret import Property

__all__ = ["Cayley", "CayleyScope", "goal_property", "read_unmatched"]

D = TypeVar("D")


@dataclass(frozen=True)
class Cayley:
    """The Grassmann–Cayley reading of a relation (:mod:`bracketalg.geometry.cayley`):
    ``expression`` (``None`` with ``note`` saying why when none was found), the form it
    factors (``of``: the relation itself or one of its equivalent forms), words and a goal;
    ``invariant`` is False for readings that depend on the origin of the coordinates."""

    expression: str | None
    reading: str | None = None
    goal: str | None = None
    of: str | None = None
    note: str | None = None
    invariant: bool = True

    def to_json(self) -> dict:
        out = {"cayley": self.expression, "reading": self.reading, "cayley_goal": self.goal}
        if self.expression is not None:
            out.update(cayley_of=self.of, translation_invariant=self.invariant)
        else:
            out["cayley_note"] = self.note
        return out


def goal_property(goal: str) -> Property | None:
    """The table property of a named goal (``midpoint M A B``, ``parallel A B C D``, ...)."""
    kind, *args = goal.split()
    groups = {"collinear": (len(args),), "coplanar": (len(args),), "midpoint": (1, 2),
              "parallel": (2, 2), "perpendicular": (2, 2)}.get(kind)
    if groups is None or sum(groups) != len(args):
        return None
    out, k = [], 0
    for size in groups:
        out.append(tuple(args[k:k + size]))
        k += size
    return Property(kind, tuple(out), BracketExpression())


class CayleyScope(Enum):
    """Which relations :func:`read_unmatched` factors."""

    UNREAD = "unread"  # those the table leaves without a reading
    ALL = "all"  # every theorem (``discover --explain``)


def read_unmatched(discovery: D, dimension: int,
                   holds: Callable[[BracketExpression], bool] | None = None,
                   goal_holds: Callable[[str], bool] | None = None,
                   is_hypothesis: Callable[[Property], bool] | None = None,
                   forms: int = 3, scope: CayleyScope = CayleyScope.UNREAD) -> D:
    """Cayley-factor every relation the table left without a reading.

    ``discovery`` is a :class:`bracketalg.geometry.discover.Discovery` (any frozen dataclass
    with ``components``, each with ``relations`` having ``relation``, ``equivalent``,
    ``interpretation``, ``hypothesis`` and ``cayley``); a copy is returned.

    The relation is tried first, then up to ``forms - 1`` of its equivalent forms (they
    differ by ring identities and multiples of lower relations); the first factorization
    found is read (:func:`bracketalg.geometry.cayley.read_factorization`, ``holds`` picking
    the vanishing factor of a product, ``goal_holds`` finding degenerate planes).  A reading
    that restates a constraint (``is_hypothesis``) moves the relation to the hypotheses, as
    the table's readings do.  Otherwise ``Cayley.note`` says why.
    """
    def explain(rel):
        if rel.hypothesis or (rel.interpretation is not None and scope is CayleyScope.UNREAD):
            return rel
        last = None
        for form in [rel.relation, *(e.relation for e in rel.equivalent)][:forms]:
            fact = cayley_factor(form, dimension)
            if isinstance(fact, Factorization):
                rd = read_factorization(fact, dimension, holds, goal_holds)
                prop = goal_property(rd.goal)
                hyp = (rel.interpretation is None and is_hypothesis is not None
                       and prop is not None and is_hypothesis(prop))
                return replace(rel, hypothesis=hyp, cayley=Cayley(
                    str(fact.expression), rd.words, rd.goal, str(form),
                    invariant=rd.translation_invariant))
            last = last or fact
        words = None
        if rel.interpretation is not None:  # the table's reading stands
            return replace(rel, cayley=Cayley(None, note=str(last)))
        if len(rel.relation.terms) == 2:  # a binomial keeps its ratio reading
            (c1, m1), (c2, m2) = rel.relation.terms
            q = Fraction(-c2, c1)
            words = f"ratio: {m1} / ({m2}) = {q}"
        return replace(rel, cayley=Cayley(None, words, f"bracket {rel.relation}" if words
                                          else None, note=str(last)))

    return replace(discovery, components=tuple(
        replace(c, relations=tuple(explain(r) for r in c.relations))
        for c in discovery.components))
