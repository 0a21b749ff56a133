"""Candidate bracket monomials for invariants: standard tableaux of the umbral letters.

For a form system, an invariant degree (one degree per form) and a group, the candidates are
bracket monomials in which every letter of form i appears exactly n_i times:

* projective: the standard tableaux of the letters (rows of k letters);
* affine: the standard tableaux of the letters and ``ξ`` (largest letter, any multiplicity);
* euclidean: at most one ξ-bracket, determinant brackets, and inner products ``(a b)``.

By the straightening law the projective and affine candidates span the invariants of that
degree.  Letters of one form are interchangeable, so monomials that differ by a permutation
of such letters evaluate to ± the same invariant; :func:`orbit_key` detects them (a colour
refinement of the letter/bracket incidence structure -- a cheap key: distinct orbits may
share a key, which is why the generator screens the skipped candidates too whenever the known
dimension is not reached).
"""

from __future__ import annotations

import random
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import combinations, combinations_with_replacement

from bracketalg.algebra.tableaux import (
    count_standard_tableaux,
    random_standard_tableau,
    standard_tableaux,
)
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.groups import XI, Bracket

__all__ = [
    "LETTER_ALPHABETS",
    "SINGLE_FORM_ALPHABET",
    "Candidate",
    "multidegrees",
    "candidates",
    "count_candidates",
    "random_candidates",
    "orbit_key",
    "letter_names",
    "symbol_string",
]


LETTER_ALPHABETS = ("abcdefghijklmno", "pqrstuvw", "ABCDEFGH", "IJKLMNOP")
SINGLE_FORM_ALPHABET = "abcdefghijklmnopqrstuvw"


@dataclass(frozen=True)
class Candidate:
    """A bracket monomial with its multidegree (letters per form) and weight."""

    monomial: tuple[Bracket, ...]
    degrees: tuple[int, ...]
    weight: int


def multidegrees(system: FormSystem, total: int) -> list[tuple[int, ...]]:
    """All (d_1, ..., d_m) with Σ d_i = total (one per form)."""
    m = len(system.forms)
    out: list[tuple[int, ...]] = []

    def rec(prefix: tuple[int, ...], left: int) -> None:
        if len(prefix) == m - 1:
            out.append((*prefix, left))
            return
        for d in range(left, -1, -1):
            rec((*prefix, d), left - d)

    rec((), total)
    return out


def _letter_content(system: FormSystem, degrees: Sequence[int]) -> list[int]:
    return [f.degree for f, d in zip(system.forms, degrees) for _ in range(d)]


def candidates(
    system: FormSystem, group: str, degrees: Sequence[int], rng: random.Random | None = None
) -> Iterator[Candidate]:
    """Yield the candidate bracket monomials of one multidegree (see the module docstring).

    With ``rng`` the standard tableaux come in a shuffled order: the lexicographically first
    ones are the most symmetric, and those often evaluate to zero."""
    k = system.nvars
    content = _letter_content(system, degrees)
    total = sum(content)
    if total == 0:
        return
    degrees = tuple(int(d) for d in degrees)
    if group == "projective":
        if total % k:
            return
        for tab in standard_tableaux(content, k, rng=rng):
            yield Candidate(tuple(Bracket("det", row) for row in tab), degrees, total // k)
    elif group == "affine":
        nl = len(content)
        for m in range(0, total // (k - 1) + 1):
            if (total + m) % k:
                continue
            for tab in standard_tableaux(content + [m], k, rng=rng):
                mono = tuple(
                    Bracket("det", tuple(XI if x == nl else x for x in row)) for row in tab
                )
                yield Candidate(mono, degrees, (total + m) // k)
    elif group == "euclidean":
        yield from _euclidean_candidates(content, k, degrees)
    else:
        raise ValueError(group)


def count_candidates(system: FormSystem, group: str, degree: int) -> int | None:
    """Number of projective/affine candidate tableaux of a total degree (None: Euclidean)."""
    if group == "euclidean":
        return None
    k = system.nvars
    total = 0
    for degs in multidegrees(system, degree):
        content = _letter_content(system, degs)
        s = sum(content)
        ms = [0] if group == "projective" else range(0, s // (k - 1) + 1)
        for m in ms:
            if (s + m) % k == 0 and s:
                total += count_standard_tableaux(content + ([m] if group == "affine" else []), k)
    return total


def random_candidates(
    system: FormSystem, group: str, degrees: Sequence[int], rng: random.Random, count: int
) -> Iterator[Candidate]:
    """Up to ``count`` independent random draws among the projective/affine candidates (with
    repetitions; the caller removes duplicates).  Euclidean candidates are not sampled."""
    k = system.nvars
    content = _letter_content(system, degrees)
    total = sum(content)
    degrees = tuple(int(d) for d in degrees)
    if total == 0 or group == "euclidean":
        return
    if group == "projective":
        shapes = [(content, total // k)] if total % k == 0 else []
    else:
        shapes = [
            (content + [m], (total + m) // k)
            for m in range(0, total // (k - 1) + 1)
            if (total + m) % k == 0
        ]
    if not shapes:
        return
    nl = len(content)
    for _ in range(count):
        shape, weight = shapes[rng.randrange(len(shapes))]
        tab = random_standard_tableau(shape, k, rng)
        if tab is not None:
            yield Candidate(
                tuple(Bracket("det", tuple(XI if x == nl else x for x in row)) for row in tab),
                degrees,
                weight,
            )


def _euclidean_candidates(
    content: list[int], k: int, degrees: tuple[int, ...]
) -> Iterator[Candidate]:
    """Monomials in det brackets (≤ 1 with ξ) and inner products, letters sorted canonically."""
    nl = len(content)
    total = sum(content)
    seen: set[tuple[Bracket, ...]] = set()
    for t in (0, 1):
        for r in range(0, (total - (k - 1) * t) // k + 1):
            rest = total - (k - 1) * t - k * r
            if rest < 0 or rest % 2:
                continue
            s = rest // 2
            for mono in _fill(content, k, t, r, s):
                key = tuple(sorted(mono))
                if key not in seen:
                    seen.add(key)
                    yield Candidate(key, degrees, 0)
    del nl


def _fill(content: list[int], k: int, t: int, r: int, s: int) -> Iterator[list[Bracket]]:
    """All ways to place letters into t ξ-brackets, r det brackets and s dot brackets
    (brackets of each kind in non-decreasing order, so each multiset appears once)."""
    remaining = content[:]
    nl = len(content)
    out: list[Bracket] = []

    def slots_needed() -> int:
        return sum(remaining)

    def rec_xi(count: int, last) -> Iterator[list[Bracket]]:
        if count == 0:
            yield from rec_det(r, None)
            return
        for combo in combinations([i for i in range(nl) if remaining[i] > 0], k - 1):
            if last is not None and combo < last:
                continue
            for i in combo:
                remaining[i] -= 1
            out.append(Bracket("det", (*combo, XI)))
            yield from rec_xi(count - 1, combo)
            out.pop()
            for i in combo:
                remaining[i] += 1

    def rec_det(count: int, last) -> Iterator[list[Bracket]]:
        if count == 0:
            yield from rec_dot(s, None)
            return
        for combo in combinations([i for i in range(nl) if remaining[i] > 0], k):
            if last is not None and combo < last:
                continue
            for i in combo:
                remaining[i] -= 1
            out.append(Bracket("det", combo))
            yield from rec_det(count - 1, combo)
            out.pop()
            for i in combo:
                remaining[i] += 1

    def rec_dot(count: int, last) -> Iterator[list[Bracket]]:
        if count == 0:
            if slots_needed() == 0:
                yield list(out)
            return
        avail = [i for i in range(nl) if remaining[i] > 0]
        for a, b in combinations_with_replacement(avail, 2):
            if last is not None and (a, b) < last:
                continue
            if a == b and remaining[a] < 2:
                continue
            remaining[a] -= 1
            remaining[b] -= 1
            out.append(Bracket("dot", (a, b)))
            yield from rec_dot(count - 1, (a, b))
            out.pop()
            remaining[a] += 1
            remaining[b] += 1

    yield from rec_xi(t, None)


def orbit_key(monomial: Sequence[Bracket], letter_form: Sequence[int], rounds: int = 3) -> tuple:
    """A key equal for monomials related by permuting letters of the same form.

    Colour refinement with bracket multiplicities: letters start coloured by their form; each
    round recolours a letter by the multiset of (kind, multiplicity, colours of the other
    letters) over its distinct brackets.  Equal keys do not imply equivalence (regular
    incidence structures defeat colour refinement).
    """
    counts = Counter(monomial)
    colour: dict[int, object] = {x: letter_form[x] for x in range(len(letter_form))}
    colour[XI] = "xi"
    for _ in range(rounds):
        new = {}
        for x in range(len(letter_form)):
            sig = []
            for b, mult in counts.items():
                if x in b.letters:
                    others = list(b.letters)
                    others.remove(x)
                    sig.append((b.kind, mult, tuple(sorted(repr(colour[y]) for y in others))))
            new[x] = (colour[x], tuple(sorted(sig)))
        palette = {c: i for i, c in enumerate(sorted(set(map(repr, new.values()))))}
        colour = {x: (letter_form[x], palette[repr(new[x])]) for x in new}
        colour[XI] = "xi"
    return tuple(
        sorted(
            (b.kind, mult, tuple(sorted(repr(colour[y]) for y in b.letters)))
            for b, mult in counts.items()
        )
    )


def letter_names(letter_form: Sequence[int]) -> list[str]:
    """Names of the umbral letters: a, b, c, ... (a..w for one form; joint forms: a..o for form
    0, p..w for form 1, ...), numbered beyond the alphabet.  The letters of a form keep its
    alphabet when the other forms have no letters in this degree (a joint invariant of the
    second form alone reads ``[pq]^2``, not ``[ab]^2``).

    >>> letter_names([0, 0]), letter_names([1, 1]), letter_names([0, 1])
    (['a', 'b'], ['p', 'q'], ['a', 'p'])
    """
    counters: Counter = Counter()
    names = []
    single = all(f == 0 for f in letter_form)
    for f in letter_form:
        alphabet = SINGLE_FORM_ALPHABET if single else LETTER_ALPHABETS[f % len(LETTER_ALPHABETS)]
        i = counters[f]
        counters[f] += 1
        names.append(alphabet[i] if i < len(alphabet) else f"{alphabet[0]}{i}")
    return names


def symbol_string(monomial: Sequence[Bracket], letter_form: Sequence[int]) -> str:
    """Readable symbol, equal brackets collected: ``[ab]^2[ac]^2[bc]^2``, ``[abξ](aa)``."""
    names = letter_names(letter_form)
    multi = single = False
    if any(len(n) > 1 for n in names):
        multi = True
    sep = " " if multi else ""
    counts = Counter(monomial)
    parts = []
    for b in sorted(counts, key=lambda b: (b.kind != "det", XI in b.letters, b.letters)):
        inner = sep.join("ξ" if x == XI else names[x] for x in b.letters)
        text = f"[{inner}]" if b.kind == "det" else f"({inner})"
        parts.append(text + (f"^{counts[b]}" if counts[b] > 1 else ""))
    del single
    return "".join(parts)
