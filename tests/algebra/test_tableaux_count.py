"""``count_standard_tableaux`` for any number of letters (issue 16: no RecursionError at a high
invariant degree), against enumeration and the hook length formula."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from bracketalg.algebra.tableaux import count_standard_tableaux, standard_tableaux


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.integers(2, 4), st.lists(st.integers(1, 3), min_size=1, max_size=7))
def test_count_is_the_number_of_enumerated_tableaux(k, content):
    assert count_standard_tableaux(content, k) == sum(1 for _ in standard_tableaux(content, k))


def _hook_length(k: int, w: int) -> int:
    """Standard Young tableaux of the k x w rectangle: n! / product of the hook lengths."""
    hooks = math.prod((w - j) + (k - i) - 1 for i in range(k) for j in range(w))
    return math.factorial(k * w) // hooks


def test_hundreds_of_letters_count_without_recursion():
    assert count_standard_tableaux([1] * 400, 2) == _hook_length(2, 200)  # a Catalan number
    assert count_standard_tableaux([1] * 90, 3) == _hook_length(3, 30)
    assert count_standard_tableaux([1] * 401, 2) == 0  # an odd number of boxes: no rectangle
