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

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from math import factorial

import flint

from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.groups import XI, Bracket

BracketMonomial = tuple[Bracket, ...]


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


def contraction_order(monomial: BracketMonomial, nletters: int) -> list[int]:
    """A greedy elimination order of the letters (min new-frontier first)."""
    incident: list[list[int]] = [[] for _ in range(nletters)]
    for b_index, b in enumerate(monomial):
        for letter in set(b.letters):
            if letter != XI:
                incident[letter].append(b_index)
    opened: set[int] = set()
    closed: set[int] = set()
    used: set[int] = set()
    order: list[int] = []
    while len(order) < nletters:
        best, best_cost = None, None
        for letter in range(nletters):
            if letter in closed:
                continue
            new = set()
            for bi in incident[letter]:
                if bi not in used:
                    new.update(x for x in monomial[bi].letters if x != XI and x not in opened)
            new.discard(letter)
            cost = (len(opened | new | {letter}), letter not in opened, len(new))
            if best_cost is None or cost < best_cost:
                best, best_cost = letter, cost
        assert best is not None
        for bi in incident[best]:
            if bi not in used:
                used.add(bi)
                opened.update(x for x in monomial[bi].letters if x != XI)
        opened.discard(best)
        closed.add(best)
        order.append(best)
    return order


def max_frontier(monomial: BracketMonomial, order: Sequence[int]) -> int:
    """Largest number of simultaneously open letters along ``order``."""
    opened: set[int] = set()
    used: set[int] = set()
    worst = 0
    for letter in order:
        for bi, b in enumerate(monomial):
            if bi not in used and letter in b.letters:
                used.add(bi)
                opened.update(x for x in b.letters if x != XI)
        worst = max(worst, len(opened))
        opened.discard(letter)
    return worst


class UmbralEvaluator:
    """Evaluates bracket monomials of one letter layout, exactly (``fmpz_mpoly`` in the
    coefficients) or at numeric coefficient values mod ``p`` (``nmod_mpoly``).

    The working ring has the coefficient variables (symbolic mode only) and ``slots × k``
    symbol variables ``u{s}_{i}``; a letter occupies a slot while it is open.
    """

    def __init__(self, layout: LetterLayout, slots: int):
        self.layout = layout
        self.k = layout.system.nvars
        self.slots = slots

    # --- rings ---------------------------------------------------------------------------
    @cached_property
    def symbol_names(self) -> tuple[str, ...]:
        return tuple(f"u{s}_{i}" for s in range(self.slots) for i in range(self.k))

    @cached_property
    def exact_ctx(self) -> flint.fmpz_mpoly_ctx:
        names = self.layout.system.coefficient_names + self.symbol_names
        return flint.fmpz_mpoly_ctx.get(names, "degrevlex")

    def modular_ctx(self, p: int) -> flint.nmod_mpoly_ctx:
        return flint.nmod_mpoly_ctx.get(self.symbol_names, modulus=p)

    # --- evaluation ----------------------------------------------------------------------
    def evaluate_exact(self, monomial: BracketMonomial) -> flint.fmpz_mpoly:
        """``Π n_i!^{d_i}`` times the umbral image, as a polynomial in the coefficients."""
        ctx = self.exact_ctx
        ncoef = len(self.layout.system.coefficient_names)
        gens = ctx.gens()
        coeff_values = [gens[i] for i in range(ncoef)]
        poly = self._run(monomial, ctx, gens[ncoef:], coeff_values, offset=ncoef)
        # drop the symbol variables (all gone) back to the coefficient ring
        zz = self.layout.system.ring.zz
        return zz.from_dict({e[:ncoef]: c for e, c in poly.to_dict().items()})

    def evaluate_modular(self, monomial: BracketMonomial, values: Sequence[int], p: int) -> int:
        """The same quantity at coefficient values ``values`` (mod p)."""
        ctx = self.modular_ctx(p)
        coeff_values = [int(v) % p for v in values]
        poly = self._run(monomial, ctx, ctx.gens(), coeff_values, offset=0)
        if poly.is_zero():
            return 0
        return int(poly.leading_coefficient())

    def _run(self, monomial, ctx, symbol_gens, coeff_values, offset):
        k = self.k
        order = contraction_order(monomial, self.layout.nletters)
        free = list(range(self.slots - 1, -1, -1))
        slot_of: dict[int, int] = {}
        used = [False] * len(monomial)
        poly = ctx.constant(1)
        system = self.layout.system
        slices = system.coefficient_slices()
        for letter in order:
            for bi, b in enumerate(monomial):
                if used[bi] or letter not in b.letters:
                    continue
                used[bi] = True
                for x in b.letters:
                    if x != XI and x not in slot_of:
                        if not free:
                            raise RuntimeError("umbral evaluator ran out of symbol slots")
                        slot_of[x] = free.pop()
                poly = poly * self._bracket_poly(b, slot_of, symbol_gens, ctx)
                if poly.is_zero():
                    return poly
            slot = slot_of.pop(letter)
            form = system.forms[self.layout.letter_form[letter]]
            sl = slices[self.layout.letter_form[letter]]
            poly = self._contract(poly, slot, form, coeff_values[sl], ctx, offset)
            free.append(slot)
            if poly.is_zero():
                return poly
        return poly

    def _bracket_poly(self, bracket: Bracket, slot_of, gens, ctx):
        k = self.k
        if bracket.kind == "dot":
            a, b = bracket.letters
            ua = [gens[slot_of[a] * k + i] for i in range(k - 1)]
            ub = [gens[slot_of[b] * k + i] for i in range(k - 1)]
            return sum((x * y for x, y in zip(ua, ub)), ctx.constant(0))
        rows = []
        for x in bracket.letters:
            if x == XI:
                rows.append([ctx.constant(0)] * (k - 1) + [ctx.constant(1)])
            else:
                rows.append([gens[slot_of[x] * k + i] for i in range(k)])
        return _det(rows, ctx)

    def _contract(self, poly, slot, form, coeff_values, ctx, offset):
        """Σ_e a_e · (∂^e poly)|_{slot vars = 0}, over the form's exponents e."""
        k = self.k
        var = [offset + slot * k + i for i in range(k)]
        result = ctx.constant(0)
        index = {e: j for j, e in enumerate(form.exponents)}

        def recurse(p, i, remaining, exps):
            nonlocal result
            if p.is_zero():
                return
            if i == k - 1:
                q = p
                for _ in range(remaining):
                    q = q.derivative(var[i])
                    if q.is_zero():
                        return
                q = q.subs({var[i]: 0})
                e = (*exps, remaining)
                result = result + q * coeff_values[index[e]]
                return
            q = p
            for j in range(remaining + 1):
                recurse(q.subs({var[i]: 0}), i + 1, remaining - j, (*exps, j))
                q = q.derivative(var[i])
                if q.is_zero():
                    return

        recurse(poly, 0, form.degree, ())
        return result


def _det(rows, ctx):
    """Determinant of a small square matrix of ring elements (Laplace expansion)."""
    n = len(rows)
    if n == 1:
        return rows[0][0]
    if n == 2:
        return rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0]
    total = ctx.constant(0)
    for j in range(n):
        entry = rows[0][j]
        if entry.is_zero():
            continue
        minor = [r[:j] + r[j + 1:] for r in rows[1:]]
        term = entry * _det(minor, ctx)
        total = total + term if j % 2 == 0 else total - term
    return total


def umbral_scale(system: FormSystem, degrees: Sequence[int]) -> int:
    """The factor ``Π (n_i!)^{d_i}`` by which :meth:`UmbralEvaluator.evaluate_exact` scales."""
    out = 1
    for form, d in zip(system.forms, degrees):
        out *= factorial(form.degree) ** d
    return out
