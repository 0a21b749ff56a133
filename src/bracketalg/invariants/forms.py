"""Forms (homogeneous polynomials) with raw symbolic coefficients, and tuples of them.

A form of degree ``n`` in ``k`` variables is ``f = Σ_{|e| = n} a_e x^e`` with *raw*
coefficients (no binomial factors; DESIGN.md).  Coefficient names: the prefix followed by the
exponents of all variables but the last, e.g. for the binary quartic ``a3`` multiplies
``x^3 y``, for ternary forms ``a21`` multiplies ``x^2 y z^(n-3)`` (the thesis' ``a_ij`` of
``x^i y^j``); when some exponent exceeds 9 the exponents are joined by underscores
(``a_10_2``).  An implicit curve ``f(x, y)`` of degree ``n`` is the ternary form
``z^n f(x/z, y/z)``: its coefficient of ``x^i y^j`` is ``a_ij`` either way.

Joint invariants act on a :class:`FormSystem`, a tuple of forms in the same variables with
distinct prefixes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import product
from math import comb, factorial, prod

from bracketalg.algebra.polynomials import PolynomialRing, is_identifier
from bracketalg.errors import InputError

__all__ = [
    "VARIABLE_NAMES",
    "FORM_KINDS",
    "exponent_vectors",
    "multinomial",
    "Form",
    "FormSystem",
    "homogenize",
]


VARIABLE_NAMES = {2: ("x", "y"), 3: ("x", "y", "z"), 4: ("x", "y", "z", "w")}
FORM_KINDS = {"binary": 2, "ternary": 3, "quaternary": 4}


def exponent_vectors(nvars: int, degree: int) -> list[tuple[int, ...]]:
    """Exponent vectors of the monomials of ``degree`` in ``nvars`` variables, ordered by the
    exponents of the first ``nvars - 1`` variables (lexicographically increasing).

    >>> exponent_vectors(2, 2)
    [(0, 2), (1, 1), (2, 0)]
    """
    if nvars == 1:
        return [(degree,)]
    out = []
    for head in product(range(degree + 1), repeat=nvars - 1):
        s = sum(head)
        if s <= degree:
            out.append((*head, degree - s))
    return out


def multinomial(exps: Sequence[int]) -> int:
    """The multinomial coefficient |e|! / (e_1! ... e_k!)."""
    return factorial(sum(exps)) // prod(factorial(e) for e in exps)


@dataclass(frozen=True)
class Form:
    """A generic form: ``nvars`` variables, ``degree`` n, coefficient-name ``prefix``."""

    nvars: int
    degree: int
    prefix: str = "a"

    def __post_init__(self) -> None:
        if self.nvars not in VARIABLE_NAMES:
            raise InputError(f"forms in {self.nvars} variables are not supported (2, 3 or 4)")
        if self.degree < 1:
            raise InputError(f"form degree must be at least 1, got {self.degree}")
        if not is_identifier(self.prefix):
            raise InputError(f"coefficient prefix {self.prefix!r} is not an identifier")

    def __reduce__(self):
        # pickle the defining fields only, not the cached properties
        return (Form, (self.nvars, self.degree, self.prefix))

    @property
    def variables(self) -> tuple[str, ...]:
        return VARIABLE_NAMES[self.nvars]

    @cached_property
    def exponents(self) -> tuple[tuple[int, ...], ...]:
        return tuple(exponent_vectors(self.nvars, self.degree))

    @cached_property
    def exponent_index(self) -> dict[tuple[int, ...], int]:
        return {e: i for i, e in enumerate(self.exponents)}

    def coefficient_name(self, exps: Sequence[int]) -> str:
        head = exps[:-1]
        if self.degree <= 9:
            return self.prefix + "".join(str(e) for e in head)
        return self.prefix + "_" + "_".join(str(e) for e in head)

    @cached_property
    def coefficient_names(self) -> tuple[str, ...]:
        return tuple(self.coefficient_name(e) for e in self.exponents)

    @property
    def kind(self) -> str:
        return {2: "binary", 3: "ternary", 4: "quaternary"}[self.nvars]


@dataclass(frozen=True)
class FormSystem:
    """A tuple of forms in the same variables (one form for ordinary invariants)."""

    forms: tuple[Form, ...]

    def __post_init__(self) -> None:
        if not self.forms:
            raise InputError("at least one form is needed")
        if len({f.nvars for f in self.forms}) != 1:
            raise InputError("joint forms must share their variables")
        if len({f.prefix for f in self.forms}) != len(self.forms):
            raise InputError("joint forms need distinct coefficient prefixes")

    def __reduce__(self):
        # the cached ring holds flint contexts, which do not pickle
        return (FormSystem, (self.forms,))

    @classmethod
    def of(cls, kind: str | int, degrees: Sequence[int]) -> FormSystem:
        """``FormSystem.of("ternary", [4])``; joint forms get prefixes a, b, c, ..."""
        nvars = FORM_KINDS.get(kind, kind) if isinstance(kind, str) else kind
        if not isinstance(nvars, int):
            raise InputError(f"unknown form {kind!r}: expected binary, ternary or quaternary")
        prefixes = "abcdefgh"
        if len(degrees) > len(prefixes):
            raise InputError(f"at most {len(prefixes)} joint forms")
        return cls(tuple(Form(nvars, int(n), prefixes[i]) for i, n in enumerate(degrees)))

    @property
    def nvars(self) -> int:
        return self.forms[0].nvars

    @property
    def degrees(self) -> tuple[int, ...]:
        return tuple(f.degree for f in self.forms)

    @property
    def variables(self) -> tuple[str, ...]:
        return self.forms[0].variables

    @cached_property
    def coefficient_names(self) -> tuple[str, ...]:
        return tuple(n for f in self.forms for n in f.coefficient_names)

    @property
    def coefficient_count(self) -> int:
        """Number of coefficients, by binomials (nothing is enumerated).

        >>> FormSystem.of("ternary", [4, 2]).coefficient_count
        21
        """
        return sum(comb(f.degree + f.nvars - 1, f.nvars - 1) for f in self.forms)

    def monomial_count(self, degree: int) -> int:
        """Number of monomials of ``degree`` in the coefficients: a bound on the terms of an
        invariant of that degree, by a binomial (nothing is enumerated).

        >>> FormSystem.of("binary", [1_000_000_000]).monomial_count(4) > 10**34
        True
        """
        return comb(self.coefficient_count + degree - 1, degree)

    @cached_property
    def coefficients(self) -> dict[str, tuple[int, ...]]:
        """Coefficient name → exponent vector (DESIGN.md's catalog field)."""
        return {f.coefficient_name(e): e for f in self.forms for e in f.exponents}

    @cached_property
    def ring(self) -> PolynomialRing:
        """QQ/ZZ polynomial ring in the coefficients (the ring invariants live in)."""
        return PolynomialRing(self.coefficient_names)

    def coefficient_slices(self) -> list[slice]:
        """Positions of each form's coefficients in :attr:`coefficient_names`."""
        out, start = [], 0
        for f in self.forms:
            out.append(slice(start, start + len(f.exponents)))
            start += len(f.exponents)
        return out



def homogenize(
    terms: Mapping[tuple[int, ...], object], degree: int | None = None
) -> dict[tuple[int, ...], object]:
    """Homogenise an implicit polynomial in ``k - 1`` variables to a form in ``k``.

    ``terms`` maps exponent vectors (length k-1) to coefficients; the result maps length-k
    vectors, the last exponent making the total ``degree`` (default: the largest total degree).

    >>> homogenize({(2, 0): 1, (0, 2): 1, (0, 0): -1})
    {(2, 0, 0): 1, (0, 2, 0): 1, (0, 0, 2): -1}
    """
    if not terms:
        return {}
    n = max(sum(e) for e in terms) if degree is None else degree
    out = {}
    for e, c in terms.items():
        if sum(e) > n:
            raise InputError(f"term {e} has degree above {n}")
        out[(*e, n - sum(e))] = c
    return out
