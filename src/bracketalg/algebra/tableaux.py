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

from collections.abc import Iterator, Sequence
from itertools import combinations

Tableau = tuple[tuple[int, ...], ...]


def tableau_shape_ok(content: Sequence[int], k: int) -> bool:
    """A content fills rows of length ``k`` exactly, and no letter is in more rows than exist."""
    total = sum(content)
    if k <= 0 or total % k:
        return False
    rows = total // k
    return all(0 <= m <= rows for m in content)


def standard_tableaux(content: Sequence[int], k: int, limit: int | None = None) -> Iterator[Tableau]:
    """Yield the standard tableaux with ``content[i]`` copies of letter ``i`` and rows of length ``k``.

    Rows are strictly increasing ``k``-tuples; consecutive rows are componentwise
    non-decreasing.  Yields in lexicographic order of the rows.

    >>> list(standard_tableaux([1, 1, 1, 1], 2))
    [((0, 1), (2, 3)), ((0, 2), (1, 3))]
    >>> sum(1 for _ in standard_tableaux([2, 2, 2], 2))   # only [ab][ac][bc]
    1
    """
    content = list(content)
    if not tableau_shape_ok(content, k):
        return
    nrows = sum(content) // k
    nletters = len(content)
    remaining = content[:]
    rows: list[tuple[int, ...]] = []
    count = 0

    def feasible(rows_left: int) -> bool:
        # every letter still has to fit, one per row, in the rows left
        return all(m <= rows_left for m in remaining)

    def extend() -> Iterator[Tableau]:
        nonlocal count
        if len(rows) == nrows:
            count += 1
            yield tuple(rows)
            return
        prev = rows[-1] if rows else None
        rows_left = nrows - len(rows)
        # letters that must appear in this row: those needed in every remaining row
        forced = [i for i in range(nletters) if remaining[i] == rows_left]
        available = [i for i in range(nletters) if remaining[i] > 0]
        for row in combinations(available, k):
            if prev is not None and any(a < b for a, b in zip(row, prev)):
                continue
            if forced and not set(forced).issubset(row):
                continue
            for i in row:
                remaining[i] -= 1
            if feasible(rows_left - 1):
                rows.append(row)
                yield from extend()
                rows.pop()
            for i in row:
                remaining[i] += 1
            if limit is not None and count >= limit:
                return

    yield from extend()


def count_standard_tableaux(content: Sequence[int], k: int) -> int:
    """Number of standard tableaux of the content (the dimension of the bracket-ring component)."""
    return sum(1 for _ in standard_tableaux(content, k))


def bracket_sign_sort(row: Sequence[int]) -> tuple[int, tuple[int, ...]]:
    """Sort a bracket's letters; return (sign of the permutation, sorted letters), sign 0 on repeats."""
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
