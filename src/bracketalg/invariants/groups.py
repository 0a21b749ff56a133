"""The groups of the catalogs and the brackets that their invariants are built from.

* ``projective`` -- SL_k acting on forms in k variables: determinant brackets ``[a b c]`` of
  the umbral letters only.
* ``affine`` -- the forms are homogenised implicit polynomials and the group fixes the line
  (plane) at infinity z = 0: joint invariants with the linear form z, whose umbral symbol
  ``ξ`` evaluates to (0, ..., 0, 1); brackets ``[a b ξ]`` may appear any number of times.
* ``euclidean`` -- rotations and translations also fix the absolute conic: add the inner
  product brackets ``(a b) = a_1 b_1 + ... + a_{k-1} b_{k-1}`` (repeated letters allowed).
  Since ``[a b ξ][c d ξ] = (a c)(b d) - (a d)(b c)``, at most one ξ-bracket is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

from bracketalg.errors import InputError

__all__ = [
    "GROUPS",
    "XI",
    "Bracket",
    "check_group",
]


GROUPS = ("projective", "affine", "euclidean")

#: The letter index standing for ξ, the symbol of the linear form at infinity.
XI = -1


@dataclass(frozen=True, order=True)
class Bracket:
    """One bracket of a symbolic monomial.

    ``kind == "det"``: the determinant of the letters' symbol vectors (``k`` letters, ``XI``
    allowed, sorted, distinct).  ``kind == "dot"``: the inner product of two letters' finite
    parts (sorted, may repeat).
    """

    kind: str
    letters: tuple[int, ...]


def check_group(group: str, nvars: int) -> str:
    if group not in GROUPS:
        raise InputError(f"unknown group {group!r}: expected one of {', '.join(GROUPS)}")
    if group != "projective" and nvars < 3:
        raise InputError(
            f"the {group} group acts on implicit curves and surfaces: use a ternary form "
            "(plane curve) or a quaternary form (surface); binary forms are projective only"
        )
    return group
