"""Standard bracket tableaux: the standard monomial basis of the bracket ring.

A bracket monomial ``[a b c][a d e]...`` over ordered letters is written as a tableau with one
bracket per row, letters sorted within each row.  It is *standard* when rows are strictly
increasing and columns are non-decreasing (rows then appear in lexicographic order).  By the
straightening law (Doubilet–Rota–Stein; Sturmfels, *Algorithms in Invariant Theory*, 3.1) the
standard tableaux of a given content -- the multiset of letters -- form a basis of the
bracket polynomials of that content.  Both wings use this: the invariant generator
(tableaux of the umbral letters of a form) and theorem discovery (standard monomials of a
homogeneous component).

Letters are integers ``0 .. L-1`` here; callers map their names to positions in the order
they choose.
"""

from __future__ import annotations

import random
from collections.abc import Iterator, Sequence

__all__ = [
    "Tableau",
    "tableau_shape_ok",
    "standard_tableaux",
    "random_standard_tableau",
    "count_standard_tableaux",
    "bracket_sign_sort",
]


Tableau = tuple[tuple[int, ...], ...]


def tableau_shape_ok(content: Sequence[int], k: int) -> bool:
    """A content fills rows of length ``k`` exactly, and no letter is in more rows than exist."""
    total = sum(content)
    if k <= 0 or total % k:
        return False
    rows = total // k
    return all(0 <= m <= rows for m in content)


def standard_tableaux(
    content: Sequence[int], k: int, limit: int | None = None, rng: random.Random | None = None
) -> Iterator[Tableau]:
    """Yield the standard tableaux with ``content[i]`` copies of letter ``i``, rows of length ``k``.

    Rows are strictly increasing ``k``-tuples; consecutive rows are componentwise
    non-decreasing.  Transposed, these are the semistandard Young tableaux of the rectangle
    with ``k`` rows and ``w = Σ content / k`` columns; we build those letter by letter, each
    letter adding a horizontal strip (at most one box per column), which never backtracks
    far.  With ``rng``, the choices are tried in a random order (the same tableaux, shuffled
    depth-first; deterministic for a seeded ``rng``).

    >>> list(standard_tableaux([1, 1, 1, 1], 2))
    [((0, 2), (1, 3)), ((0, 1), (2, 3))]
    >>> sum(1 for _ in standard_tableaux([2, 2, 2], 2))   # only [ab][ac][bc]
    1
    """
    content = [int(m) for m in content]
    if not tableau_shape_ok(content, k):
        return
    w = sum(content) // k
    nletters = len(content)
    suffix = [0] * (nletters + 1)
    for i in range(nletters - 1, -1, -1):
        suffix[i] = suffix[i + 1] + content[i]
    strips: list[tuple[int, ...]] = []
    produced = 0

    def strips_of(lam: tuple[int, ...], size: int) -> Iterator[tuple[int, ...]]:
        # a_j boxes in row j: lam_j + a_j <= (lam_{j-1} old, or w for j = 0); sum = size
        out: list[int] = []

        def rec(j: int, left: int) -> Iterator[tuple[int, ...]]:
            if j == k:
                if left == 0:
                    yield tuple(out)
                return
            cap = (w if j == 0 else lam[j - 1]) - lam[j]
            # rows below j can take at most their caps in total
            rest_cap = sum((lam[i - 1] if i else w) - lam[i] for i in range(j + 1, k))
            for a in range(min(cap, left), max(0, left - rest_cap) - 1, -1):
                out.append(a)
                yield from rec(j + 1, left - a)
                out.pop()

        yield from rec(0, size)

    def feasible(lam: tuple[int, ...], i: int) -> bool:
        # necessary: every row's empty boxes can still be filled by the letters left
        later = nletters - i
        return all(w - lam[j] <= suffix[i] and (w - lam[j] == 0 or later > 0) for j in range(k))

    def rec(i: int, lam: tuple[int, ...]) -> Iterator[Tableau]:
        nonlocal produced
        if i == nletters:
            if all(x == w for x in lam):
                produced += 1
                yield _strips_to_rows(strips, k, w)
            return
        choices = strips_of(lam, content[i])
        if rng is not None:
            choices = list(choices)
            rng.shuffle(choices)
        for a in choices:
            new = tuple(x + y for x, y in zip(lam, a))
            if not feasible(new, i + 1):
                continue
            strips.append(a)
            yield from rec(i + 1, new)
            strips.pop()
            if limit is not None and produced >= limit:
                return

    yield from rec(0, (0,) * k)


def random_standard_tableau(
    content: Sequence[int], k: int, rng: random.Random, tries: int = 50
) -> Tableau | None:
    """One standard tableau of the content by a random descent (None if ``tries`` dead ends).

    Not uniform, but independent draws spread over the whole set, unlike a shuffled
    depth-first enumeration, which stays in one subtree for a long time."""
    content = [int(m) for m in content]
    if not tableau_shape_ok(content, k):
        return None
    for _ in range(tries):
        tab = next(standard_tableaux(content, k, limit=1, rng=rng), None)
        if tab is not None:
            return tab
    return None


def _strips_to_rows(strips: list[tuple[int, ...]], k: int, w: int) -> Tableau:
    """Columns of the semistandard tableau built from the strips = rows of the bracket tableau."""
    grid = [[0] * w for _ in range(k)]
    filled = [0] * k
    for letter, a in enumerate(strips):
        for j in range(k):
            for _ in range(a[j]):
                grid[j][filled[j]] = letter
                filled[j] += 1
    return tuple(tuple(grid[j][c] for j in range(k)) for c in range(w))


def count_standard_tableaux(content: Sequence[int], k: int) -> int:
    """Number of standard tableaux of the content (the dimension of the bracket-ring
    component; a Kostka number), by dynamic programming over the strips -- no enumeration,
    and no recursion over the letters (any number of letters).

    >>> count_standard_tableaux([1] * 6, 3), count_standard_tableaux([4] * 9, 3)
    (5, 67530)
    """
    content = [int(m) for m in content]
    if not tableau_shape_ok(content, k):
        return 0
    w = sum(content) // k
    states: dict[tuple[int, ...], int] = {(0,) * k: 1}  # row lengths -> ways so far
    for m in content:  # letter by letter: add a horizontal strip of m boxes
        following: dict[tuple[int, ...], int] = {}
        for lam, ways in states.items():
            for new in _strips(lam, m, w):
                following[new] = following.get(new, 0) + ways
        states = following
    return states.get((w,) * k, 0)


def _strips(lam: tuple[int, ...], m: int, w: int) -> list[tuple[int, ...]]:
    """The shapes ``lam + a`` with ``|a| = m``, row j growing by at most the gap to row j-1
    (row 0: to ``w``): a horizontal strip (recursion depth ``k``, the rows)."""
    out: list[tuple[int, ...]] = []
    k = len(lam)

    def rec(j: int, left: int, new: list[int]) -> None:
        if j == k:
            if left == 0:
                out.append(tuple(new))
            return
        cap = (w if j == 0 else lam[j - 1]) - lam[j]
        for a in range(min(cap, left) + 1):
            new.append(lam[j] + a)
            rec(j + 1, left - a, new)
            new.pop()

    rec(0, m, [])
    return out


def bracket_sign_sort(row: Sequence[int]) -> tuple[int, tuple[int, ...]]:
    """Sort a bracket's letters: (sign of the permutation, sorted letters); sign 0 on repeats."""
    items = list(row)
    if len(set(items)) != len(items):
        return 0, tuple(sorted(items))
    sign = 1
    # insertion sort counts inversions
    for i in range(1, len(items)):
        j = i
        while j > 0 and items[j - 1] > items[j]:
            items[j - 1], items[j] = items[j], items[j - 1]
            sign = -sign
            j -= 1
    return sign, tuple(items)
