"""Umbral evaluation of bracket monomials, streaming, on python-flint polynomials.

Each letter ``α`` of a form of degree ``n`` stands for a copy of ``f = (α·x)^n``; expanding,
``α^e ↦ a_e / multinomial(n; e)``.  We evaluate ``n!`` times that (integers only):

    α^e ↦ e! · a_e,   i.e.   U_α(P) = Σ_{|e| = n} a_e · (∂_α^e P)|_{α = 0},

for P homogeneous of degree n in α's k symbol variables, so that ``∂^e α^e = e!`` does the
scaling.  A bracket monomial is multiplied out letter by letter: when every bracket containing
letter α has been multiplied in, α is contracted at once, freeing its variables for later
letters.  The order of the letters is chosen greedily to keep the open frontier small, so the
intermediate polynomial involves few symbol variables.  The same code evaluates numerically
(coefficients specialised to numbers mod p) for fast rank screening.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass
from math import factorial

import flint

from bracketalg.algebra.linalg import determinant
from bracketalg.errors import TooExpensiveError
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.groups import XI, Bracket

__all__ = [
    "BracketMonomial",
    "DEFAULT_MAX_TERMS",
    "LetterLayout",
    "contraction_order",
    "ContractionPlan",
    "contraction_plan",
    "UmbralEvaluator",
]


BracketMonomial = tuple[Bracket, ...]

#: Exact expansions give way to kernel coordinates beyond this many intermediate terms.
DEFAULT_MAX_TERMS = 1_000_000


@dataclass(frozen=True)
class LetterLayout:
    """The umbral letters of one invariant degree: ``letter_form[l]`` is letter l's form."""

    system: FormSystem
    letter_form: tuple[int, ...]

    @classmethod
    def for_degrees(cls, system: FormSystem, degrees: Sequence[int]) -> LetterLayout:
        letters: list[int] = []
        for i, d in enumerate(degrees):
            letters += [i] * int(d)
        return cls(system, tuple(letters))

    @property
    def nletters(self) -> int:
        return len(self.letter_form)


def contraction_order(monomial: BracketMonomial, nletters: int,
                      rng: random.Random | None = None) -> list[int]:
    """A greedy elimination order of the letters: next, the letter whose closing keeps the
    open frontier smallest (ties: already open, fewest new letters, lowest index).  With
    ``rng``, a randomised greedy order: next, a random letter whose frontier is within one
    (with probability 0.3; else equal to) the smallest."""
    incident: list[list[int]] = [[] for _ in range(nletters)]
    members = [frozenset(x for x in b.letters if x != XI) for b in monomial]
    for b_index, letters in enumerate(members):
        for letter in letters:
            incident[letter].append(b_index)
    opened: set[int] = set()
    used = [False] * len(monomial)
    remaining = set(range(nletters))
    order: list[int] = []
    while remaining:
        costs = []
        for letter in sorted(remaining):
            new: set[int] = set()
            for bi in incident[letter]:
                if not used[bi]:
                    new |= members[bi]
            new -= opened
            new.discard(letter)
            costs.append((
                len(opened) + len(new) + (letter not in opened),
                letter not in opened,
                len(new),
                letter,
            ))
        if rng is None:
            best = min(costs)[3]
        else:
            low = min(costs)[0] + (rng.random() < 0.3)
            best = rng.choice([c for c in costs if c[0] <= low])[3]
        for bi in incident[best]:
            if not used[bi]:
                used[bi] = True
                opened |= members[bi]
        opened.discard(best)
        remaining.discard(best)
        order.append(best)
    return order


@dataclass(frozen=True)
class ContractionPlan:
    """How to evaluate one monomial: for each step, the brackets to multiply in (as tuples of
    slot indices, ``XI`` kept) and then the slot to contract with the letter's form."""

    steps: tuple[
        tuple[tuple[tuple[str, tuple[int, ...]], ...], int, int], ...
    ]  # (brackets, slot, form)
    slots: int


def contraction_plan(monomial: BracketMonomial, letter_form: Sequence[int]) -> ContractionPlan:
    nletters = len(letter_form)
    order = contraction_order(monomial, nletters)
    free: list[int] = []
    nslots = 0
    slot_of: dict[int, int] = {}
    used = [False] * len(monomial)
    steps = []
    for letter in order:
        brackets = []
        for bi, b in enumerate(monomial):
            if used[bi] or letter not in b.letters:
                continue
            used[bi] = True
            for x in b.letters:
                if x != XI and x not in slot_of:
                    if free:
                        slot_of[x] = free.pop()
                    else:
                        slot_of[x] = nslots
                        nslots += 1
            brackets.append((b.kind, tuple(XI if x == XI else slot_of[x] for x in b.letters)))
        slot = slot_of.pop(letter)
        steps.append((tuple(brackets), slot, letter_form[letter]))
        free.append(slot)
    return ContractionPlan(tuple(steps), max(nslots, 1))


class UmbralEvaluator:
    """Evaluates bracket monomials of one letter layout, exactly (``fmpz_mpoly`` in the
    coefficients) or at numeric coefficient values mod ``p`` (``nmod_mpoly``).

    The working ring has the coefficient variables (symbolic mode only) and ``slots × k``
    symbol variables ``u{s}_{i}``; a letter occupies a slot while it is open.
    """

    def __init__(self, layout: LetterLayout, slots: int | None = None):
        self.layout = layout
        self.k = layout.system.nvars
        self.slots = slots

    def plan(self, monomial: BracketMonomial) -> ContractionPlan:
        return contraction_plan(monomial, self.layout.letter_form)

    # --- rings ---------------------------------------------------------------------------
    def _symbol_names(self, slots: int) -> tuple[str, ...]:
        return tuple(f"u{s}_{i}" for s in range(slots) for i in range(self.k))

    def exact_ctx(self, slots: int) -> flint.fmpz_mpoly_ctx:
        names = self.layout.system.coefficient_names + self._symbol_names(slots)
        return flint.fmpz_mpoly_ctx.get(names, "degrevlex")

    def modular_ctx(self, slots: int, p: int) -> flint.nmod_mpoly_ctx:
        return flint.nmod_mpoly_ctx.get(self._symbol_names(slots), modulus=p)

    # --- evaluation ----------------------------------------------------------------------
    def evaluate_exact(
        self,
        monomial: BracketMonomial,
        plan: ContractionPlan | None = None,
        max_terms: int | None = None,
    ) -> flint.fmpz_mpoly:
        """``Π n_i!^{d_i}`` times the umbral image, as a polynomial in the coefficients.

        Raises :class:`TooExpensiveError` when an intermediate polynomial passes
        ``max_terms`` terms (default :data:`DEFAULT_MAX_TERMS`; about 100 bytes a term),
        before memory runs out."""
        max_terms = DEFAULT_MAX_TERMS if max_terms is None else max_terms
        plan = plan or self.plan(monomial)
        ctx = self.exact_ctx(plan.slots)
        ncoef = len(self.layout.system.coefficient_names)
        gens = ctx.gens()
        coeff_values = [gens[i] for i in range(ncoef)]
        brackets = self._bracket_polys(plan, gens[ncoef:], ctx)
        poly = self._run(plan, brackets, ctx, coeff_values, offset=ncoef, max_terms=max_terms)
        zz = self.layout.system.ring.zz
        return zz.from_dict({e[:ncoef]: c for e, c in poly.to_dict().items()})

    def evaluate_modular(
        self,
        monomial: BracketMonomial,
        points: Sequence[Sequence[int]],
        p: int,
        plan: ContractionPlan | None = None,
    ) -> list[int]:
        """The same quantity at each coefficient point of ``points`` (mod p)."""
        plan = plan or self.plan(monomial)
        ctx = self.modular_ctx(plan.slots, p)
        brackets = self._bracket_polys(plan, ctx.gens(), ctx)
        out = []
        for values in points:
            poly = self._run(plan, brackets, ctx, [int(v) % p for v in values], offset=0)
            out.append(0 if poly.is_zero() else int(poly.leading_coefficient()))
            if not out[-1] and not out[0]:
                # a monomial that vanishes at two generic points is (almost surely) zero: the
                # caller treats all-zero vectors as zero, and a zero invariant vanishes anywhere
                if len(out) >= 2:
                    return out + [0] * (len(points) - len(out))
        return out

    def evaluate_integer(
        self,
        monomial: BracketMonomial,
        points: Sequence[Sequence[int]],
        plan: ContractionPlan | None = None,
    ) -> list[int]:
        """The same quantity at integer coefficient points, exactly (intermediates are
        polynomials in the symbol variables only, so this is cheap even where
        :meth:`evaluate_exact` is not)."""
        plan = plan or self.plan(monomial)
        ctx = flint.fmpz_mpoly_ctx.get(self._symbol_names(plan.slots), "degrevlex")
        brackets = self._bracket_polys(plan, ctx.gens(), ctx)
        out = []
        for values in points:
            poly = self._run(plan, brackets, ctx, [int(v) for v in values], offset=0)
            out.append(0 if poly.is_zero() else int(poly.leading_coefficient()))
        return out

    def _bracket_polys(self, plan: ContractionPlan, gens, ctx) -> list[list]:
        k = self.k
        out = []
        for brackets, _slot, _form in plan.steps:
            polys = []
            for kind, slots in brackets:
                if kind == "dot":
                    a, b = slots
                    polys.append(
                        sum(
                            (gens[a * k + i] * gens[b * k + i] for i in range(k - 1)),
                            ctx.constant(0),
                        )
                    )
                else:
                    rows = []
                    for s in slots:
                        if s == XI:
                            rows.append([ctx.constant(0)] * (k - 1) + [ctx.constant(1)])
                        else:
                            rows.append([gens[s * k + i] for i in range(k)])
                    polys.append(determinant(rows))
            out.append(polys)
        return out

    def _run(self, plan: ContractionPlan, brackets, ctx, coeff_values, offset, max_terms=None):
        system = self.layout.system
        slices = system.coefficient_slices()
        poly = ctx.constant(1)
        for (_, slot, form_index), factors in zip(plan.steps, brackets):
            for factor in factors:
                poly = poly * factor
                if max_terms is not None and len(poly) > max_terms:
                    raise TooExpensiveError(
                        f"the exact expansion passed {max_terms:,} terms in an intermediate "
                        "polynomial", estimate=len(poly), limit=max_terms,
                        parameter="max_terms")
            form = system.forms[form_index]
            poly = self._contract(poly, slot, form, coeff_values[slices[form_index]], offset)
            if poly.is_zero():
                return poly
        return poly

    def _contract(self, poly, slot, form, coeff_values, offset):
        """Σ_e a_e · (∂^e poly)|_{slot vars = 0}, over the form's exponents e (``poly`` is
        homogeneous of the form's degree in the slot's variables)."""
        k = self.k
        var = [offset + slot * k + i for i in range(k)]
        terms = []
        index = form.exponent_index

        def recurse(p, i, remaining, exps):
            if i == k - 1:
                # p is homogeneous of degree ``remaining`` in the last variable (the slot's
                # polynomial is homogeneous of degree n): ∂^r then u = 0 is r! times u = 1
                if p.is_zero():
                    return
                terms.append(p.subs({var[i]: 1})
                             * (factorial(remaining) * coeff_values[index[(*exps, remaining)]]))
                return
            q = p
            for j in range(remaining + 1):
                recurse(q.subs({var[i]: 0}), i + 1, remaining - j, (*exps, j))
                q = q.derivative(var[i])
                if q.is_zero():
                    return

        recurse(poly, 0, form.degree, ())
        result = poly * 0
        for t in terms:
            result += t
        return result
