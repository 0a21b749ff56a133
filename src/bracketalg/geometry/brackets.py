"""Bracket expressions: integer combinations of products of brackets, ``H(P)`` and ``Q(P, R)``.

The factors (DESIGN.md, "Bracket notation"), on homogeneous coordinates ``(x, y, 1)`` in the
plane and ``(x, y, z, 1)`` in space:

* ``|A B C|`` (plane) / ``|A B C D|`` (space): the determinant of the points' coordinates.
  In planar brackets the letters ``I`` and ``J`` are the circular points ``(1, i, 0)`` and
  ``(1, -i, 0)``, with ``i`` a square root of -1 supplied by the caller.
* ``H(P)``: the line (plane) at infinity as a linear form -- the last coordinate of ``P``.
* ``Q(P, R)``: the metric on directions -- the sum of products of the non-last coordinates.

The names ``H``, ``Q``, ``I`` and ``J`` are reserved: they are never point names in an
expression.  A configuration that names its points so is computed under aliases
(:func:`reserved_aliases`) and shown with the user's names, quoted in the notation
(:func:`show_names`: ``|A B "H"|``).

Evaluation is generic over the coordinate ring: coordinates may be any values closed under
``+ - *`` with Python integers (``int``, flint ``fmpz``/``fmpq``/``nmod``, ``fmpz_mpoly`` ...),
so the same expression is evaluated mod p (``nmod``), over QQ (``fmpq``) and symbolically
(``fmpz_mpoly``).  ``I`` and ``J`` need ``i_unit``, an element of that ring with
``i_unit**2 == -1`` (mod p with p = 1 mod 4, see :data:`bracketalg.algebra.linalg.PRIME_1_MOD_4`;
symbolically a variable ``i`` whose results the caller reduces modulo ``i**2 + 1``).

The text syntax is read by a real tokenizer and recursive-descent parser::

    expression := ["+" | "-"] term (("+" | "-") term)*
    term       := INT ["*"] [factor ...] | factor ["*"] factor ...
    factor     := atom [("^" | "**") INT]
    atom       := "|" NAME [","] NAME ... "|" | "H" "(" NAME ")" | "Q" "(" NAME "," NAME ")"

>>> e = parse_bracket_expression("2 |A C A1| |B B1 C1| - |A A1 C1| |B C B1|")
>>> str(e)
'2 |A C A1| |B B1 C1| - |A A1 C1| |B C B1|'
>>> e.evaluate({"A": (0, 0, 1), "B": (2, 0, 1), "C": (0, 2, 1), "A1": (1, 1, 1),
...             "B1": (0, 1, 1), "C1": (1, 0, 1)}, 2)  # 2 (-2)(1) - (-1)(2)
-2
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Union

from bracketalg.algebra.linalg import determinant
from bracketalg.algebra.polynomials import is_identifier
from bracketalg.algebra.tableaux import bracket_sign_sort
from bracketalg.errors import InputError, SourceLocation

__all__ = [
    "CIRCULAR",
    "RESERVED",
    "Bracket",
    "BracketExpression",
    "Factor",
    "HForm",
    "Monomial",
    "QForm",
    "canonical_factors",
    "evaluate_factor",
    "factor_key",
    "parse_bracket_expression",
    "point_names_ok",
    "sqrt_minus_one",
    "reserved_aliases",
    "show_names",
]

#: Letters with a fixed meaning; never point names.
RESERVED = frozenset({"H", "Q", "I", "J"})
#: The circular points, allowed inside planar brackets only.
CIRCULAR = ("I", "J")


@dataclass(frozen=True)
class Bracket:
    """``|P1 ... Pk|``: determinant of k = dimension + 1 points (``I``, ``J`` in the plane)."""

    letters: tuple[str, ...]

    def __str__(self) -> str:
        return "|" + " ".join(self.letters) + "|"

    @property
    def support(self) -> tuple[str, ...]:
        return self.letters


@dataclass(frozen=True)
class HForm:
    """``H(P)``: the hyperplane at infinity evaluated at P (P's last coordinate)."""

    point: str

    def __str__(self) -> str:
        return f"H({self.point})"

    @property
    def support(self) -> tuple[str, ...]:
        return ("H", self.point)


@dataclass(frozen=True)
class QForm:
    """``Q(P, R)``: the metric on the finite parts, ``P_x R_x + P_y R_y (+ P_z R_z)``."""

    first: str
    second: str

    def __str__(self) -> str:
        return f"Q({self.first}, {self.second})"

    @property
    def support(self) -> tuple[str, ...]:
        return ("Q", self.first, self.second)


Factor = Union[Bracket, HForm, QForm]


def factor_key(factor: Factor, rank: Mapping[str, int] | None = None) -> tuple:
    """Total order on factors: brackets, ``H``, ``Q``; letters by ``rank`` (else by name)."""
    kind = {Bracket: 0, HForm: 1, QForm: 2}[type(factor)]
    letters = factor.support[0 if kind == 0 else 1:]
    return (kind, tuple(_letter_key(x, rank) for x in letters))


def _letter_key(letter: str, rank: Mapping[str, int] | None) -> tuple:
    if rank is not None and letter in rank:
        return (0, rank[letter], "")
    # points by name, then the circular points I < J
    return (1 if letter in CIRCULAR else 0, 0, letter)


@dataclass(frozen=True)
class Monomial:
    """A product of factors, kept in the order written (repeats allowed)."""

    factors: tuple[Factor, ...] = ()

    def __str__(self) -> str:
        return " ".join(map(str, self.factors))

    @property
    def degree(self) -> int:
        """The number of factors (brackets, ``H`` and ``Q`` forms)."""
        return len(self.factors)

    @property
    def support(self) -> dict[str, int]:
        """The multiset of letters: points, ``H``, ``Q``, ``I``, ``J`` with multiplicities."""
        return dict(sorted(Counter(x for f in self.factors for x in f.support).items()))

    def __mul__(self, other: Monomial) -> Monomial:
        return Monomial(self.factors + other.factors)

    def evaluate(self, points: Mapping[str, Sequence[Any]], dimension: int, i_unit: Any = None):
        value: Any = 1
        for f in self.factors:
            value = value * evaluate_factor(f, points, dimension, i_unit)
        return value


@dataclass(frozen=True)
class BracketExpression:
    """``Σ c_k m_k``: integer coefficients ``c_k`` times bracket monomials ``m_k``."""

    terms: tuple[tuple[int, Monomial], ...] = ()

    def __str__(self) -> str:
        if not self.terms:
            return "0"
        out = []
        for k, (c, m) in enumerate(self.terms):
            body = str(m) if abs(c) == 1 and m.factors else f"{abs(c)} {m}".rstrip()
            if k == 0:
                out.append(f"-{body}" if c < 0 else body)
            else:
                out.append(f"{'-' if c < 0 else '+'} {body}")
        return " ".join(out)

    @property
    def monomials(self) -> tuple[Monomial, ...]:
        return tuple(m for _, m in self.terms)

    @property
    def letters(self) -> frozenset[str]:
        """Every letter used (points and ``H``, ``Q``, ``I``, ``J``)."""
        return frozenset(x for _, m in self.terms for x in m.support)

    @property
    def points(self) -> frozenset[str]:
        """The point names used (the letters other than ``H``, ``Q``, ``I``, ``J``)."""
        return self.letters - RESERVED

    @property
    def dimension(self) -> int | None:
        """2 or 3 from the bracket sizes (``None`` when the expression has no bracket)."""
        sizes = {len(f.letters) for m in self.monomials for f in m.factors
                 if isinstance(f, Bracket)}
        return sizes.pop() - 1 if sizes else None

    @property
    def support(self) -> dict[str, int]:
        """The common support of the monomials; raises ``ValueError`` when not homogeneous."""
        supports = {tuple(m.support.items()) for m in self.monomials}
        if len(supports) != 1:
            raise ValueError(f"not homogeneous: {len(supports)} supports in {self}")
        return dict(supports.pop())

    @property
    def is_homogeneous(self) -> bool:
        return len({tuple(m.support.items()) for m in self.monomials}) <= 1

    def canonical(self, order: Sequence[str] | None = None) -> BracketExpression:
        """The normal form: letters sorted in brackets (with the permutation's sign), ``Q``
        arguments sorted, factors sorted, like terms merged, zero terms dropped.

        ``order`` ranks the letters (default: points by name, then ``I``, ``J``); it is a
        syntactic normal form -- Grassmann–Plücker identities are not applied.
        """
        rank = {x: k for k, x in enumerate(order)} if order is not None else None
        merged: dict[tuple[Factor, ...], int] = {}
        for c, m in self.terms:
            sign, factors = canonical_factors(m.factors, rank)
            if sign:
                merged[factors] = merged.get(factors, 0) + sign * c
        items = sorted(((f, c) for f, c in merged.items() if c),
                       key=lambda fc: [factor_key(x, rank) for x in fc[0]])
        return BracketExpression(tuple((c, Monomial(f)) for f, c in items))

    def evaluate(self, points: Mapping[str, Sequence[Any]], dimension: int, i_unit: Any = None):
        """The value at homogeneous coordinates ``points[name]`` (length ``dimension + 1``)."""
        total: Any = 0
        for c, m in self.terms:
            total = total + c * m.evaluate(points, dimension, i_unit)
        return total


def canonical_factors(factors: Sequence[Factor], rank: Mapping[str, int] | None = None
                      ) -> tuple[int, tuple[Factor, ...]]:
    """(sign, sorted factors) of a monomial; sign 0 when a bracket repeats a letter."""
    sign = 1
    out: list[Factor] = []
    for f in factors:
        if isinstance(f, Bracket):
            s, letters = _sign_sort(f.letters, rank)
            sign *= s
            out.append(Bracket(letters))
        elif isinstance(f, QForm):
            a, b = sorted((f.first, f.second), key=lambda x: _letter_key(x, rank))
            out.append(QForm(a, b))
        else:
            out.append(f)
    out.sort(key=lambda f: factor_key(f, rank))
    return sign, tuple(out)


def _sign_sort(letters: Sequence[str], rank) -> tuple[int, tuple[str, ...]]:
    keys = [_letter_key(x, rank) for x in letters]
    sign, _ = bracket_sign_sort(keys)
    if sign == 0:
        return 0, tuple(letters)
    perm = sorted(range(len(letters)), key=keys.__getitem__)
    return sign, tuple(letters[k] for k in perm)


# -- evaluation ---------------------------------------------------------------------------

def evaluate_factor(factor: Factor, points: Mapping[str, Sequence[Any]], dimension: int,
                    i_unit: Any = None):
    """The value of one factor at the points' homogeneous coordinates."""
    if dimension not in (2, 3):
        raise ValueError(f"dimension must be 2 or 3, not {dimension}")
    if isinstance(factor, Bracket):
        if len(factor.letters) != dimension + 1:
            raise ValueError(f"{factor} is not a bracket of dimension {dimension}")
        return determinant([_vector(x, points, dimension, i_unit) for x in factor.letters])
    if isinstance(factor, HForm):
        return _vector(factor.point, points, dimension, i_unit)[dimension]
    p = _vector(factor.first, points, dimension, i_unit)
    r = _vector(factor.second, points, dimension, i_unit)
    total: Any = 0
    for k in range(dimension):
        total = total + p[k] * r[k]
    return total


def _vector(name: str, points: Mapping[str, Sequence[Any]], dimension: int, i_unit: Any):
    if name in CIRCULAR:
        if dimension != 2:
            raise ValueError("the circular points I, J exist in the plane only")
        if i_unit is None:
            raise ValueError("brackets with I or J need i_unit, a square root of -1")
        return (1, i_unit, 0) if name == "I" else (1, -i_unit, 0)
    try:
        vec = points[name]
    except KeyError:
        raise KeyError(f"no coordinates for point {name!r}") from None
    if len(vec) != dimension + 1:
        raise ValueError(f"point {name!r} needs {dimension + 1} homogeneous coordinates")
    return vec


# -- parsing ------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Token:
    kind: str  # INT, NAME, or the punctuation itself; END at the end
    text: str
    line: int
    column: int


_PUNCT = ("**", "|", "(", ")", ",", "+", "-", "*", "^")


def _tokenize(text: str, location: SourceLocation | None) -> list[_Token]:
    tokens: list[_Token] = []
    line, col, k = 0, 0, 0
    while k < len(text):
        ch = text[k]
        if ch == "\n":
            line, col, k = line + 1, 0, k + 1
            continue
        if ch in " \t\r":
            col, k = col + 1, k + 1
            continue
        if ch == "#":  # a comment runs to the end of the line
            while k < len(text) and text[k] != "\n":
                k += 1
            continue
        start = k
        if ch.isdigit():
            while k < len(text) and text[k].isdigit():
                k += 1
            kind = "INT"
        elif ch.isalpha() or ch == "_":
            while k < len(text) and (text[k].isalnum() or text[k] == "_"):
                k += 1
            kind = "NAME"
        else:
            punct = next((s for s in _PUNCT if text.startswith(s, k)), None)
            if punct is None:
                raise InputError(f"unexpected character {ch!r} in bracket expression",
                                 _at(location, line, col))
            k += len(punct)
            kind = punct
        tokens.append(_Token(kind, text[start:k], line, col))
        col += k - start
    tokens.append(_Token("END", "", line, col))
    return tokens


def _at(location: SourceLocation | None, line: int, column: int) -> SourceLocation:
    base = location or SourceLocation("<string>", 1, 1)
    if line == 0:
        return SourceLocation(base.file, base.line, base.column + column)
    return SourceLocation(base.file, base.line + line, column + 1)


class _Parser:
    def __init__(self, text: str, location: SourceLocation | None):
        self.location = location
        self.tokens = _tokenize(text, location)
        self.pos = 0
        self.bracket_size: int | None = None

    @property
    def tok(self) -> _Token:
        return self.tokens[self.pos]

    def error(self, expected: str, tok: _Token | None = None) -> InputError:
        tok = tok or self.tok
        found = "end of input" if tok.kind == "END" else repr(tok.text)
        return InputError(f"expected {expected}, found {found}",
                          _at(self.location, tok.line, tok.column))

    def take(self, kind: str, expected: str) -> _Token:
        if self.tok.kind != kind:
            raise self.error(expected)
        tok = self.tok
        self.pos += 1
        return tok

    def expression(self) -> BracketExpression:
        terms = []
        sign = 1
        if self.tok.kind in ("+", "-"):
            sign = -1 if self.tok.kind == "-" else 1
            self.pos += 1
        while True:
            terms.append(self.term(sign))
            if self.tok.kind in ("+", "-"):
                sign = -1 if self.tok.kind == "-" else 1
                self.pos += 1
                continue
            if self.tok.kind != "END":
                raise self.error("'+', '-' or the end of the expression")
            return BracketExpression(tuple(terms))

    def term(self, sign: int) -> tuple[int, Monomial]:
        coeff = 1
        factors: list[Factor] = []
        if self.tok.kind == "INT":
            coeff = int(self.tok.text)
            self.pos += 1
            if self.tok.kind == "*":
                self.pos += 1
                if not self.starts_factor():
                    raise self.error("a bracket, H(P) or Q(P, R) after '*'")
        elif not self.starts_factor():
            raise self.error("an integer, a bracket |...|, H(P) or Q(P, R)")
        while self.starts_factor():
            factors.extend(self.factor())
            if self.tok.kind == "*":
                self.pos += 1
                if not self.starts_factor():
                    raise self.error("a bracket, H(P) or Q(P, R) after '*'")
        return sign * coeff, Monomial(tuple(factors))

    def starts_factor(self) -> bool:
        t = self.tok
        return t.kind == "|" or (t.kind == "NAME" and t.text in ("H", "Q")
                                 and self.tokens[self.pos + 1].kind == "(")

    def factor(self) -> list[Factor]:
        atom = self.atom()
        if self.tok.kind in ("^", "**"):
            self.pos += 1
            exp = self.take("INT", "a positive integer exponent")
            if int(exp.text) < 1:
                raise self.error("a positive integer exponent", exp)
            return [atom] * int(exp.text)
        return [atom]

    def point_name(self, circular_ok: bool) -> str:
        tok = self.take("NAME", "a point name")
        if tok.text in RESERVED and not (circular_ok and tok.text in CIRCULAR):
            what = ("the circular points I, J are allowed inside planar brackets only"
                    if tok.text in CIRCULAR else f"{tok.text} is reserved (write {tok.text}(...))")
            raise InputError(f"{tok.text!r} is not a point name: {what}",
                             _at(self.location, tok.line, tok.column))
        return tok.text

    def atom(self) -> Factor:
        start = self.tok
        if start.kind == "|":
            self.pos += 1
            letters = []
            while self.tok.kind == "NAME":
                tok = self.tok
                letters.append(tok.text)
                if tok.text in RESERVED - set(CIRCULAR):
                    self.point_name(False)  # raises the located error
                self.pos += 1
                if self.tok.kind == ",":
                    self.pos += 1
            if self.tok.kind != "|":
                raise self.error("a point name or the closing '|'")
            self.pos += 1
            if len(letters) not in (3, 4):
                raise InputError("a bracket has 3 (plane) or 4 (space) letters, "
                                 f"not {len(letters)}",
                                 _at(self.location, start.line, start.column))
            if self.bracket_size is None:
                self.bracket_size = len(letters)
            elif self.bracket_size != len(letters):
                raise InputError("planar (3-letter) and spatial (4-letter) brackets mixed",
                                 _at(self.location, start.line, start.column))
            if len(letters) == 4 and set(letters) & set(CIRCULAR):
                raise InputError("the circular points I, J are allowed inside planar brackets only",
                                 _at(self.location, start.line, start.column))
            return Bracket(tuple(letters))
        name = self.take("NAME", "a bracket |...|, H(P) or Q(P, R)")
        self.take("(", "'('")
        first = self.point_name(False)
        if name.text == "H":
            self.take(")", "')' closing H(")
            return HForm(first)
        self.take(",", "',' between the two points of Q(P, R)")
        second = self.point_name(False)
        self.take(")", "')' closing Q(")
        return QForm(first, second)


def parse_bracket_expression(text: str, location: SourceLocation | None = None
                             ) -> BracketExpression:
    """Read a bracket expression; ``location`` is where ``text`` starts in its file.

    Errors are :class:`~bracketalg.errors.InputError` naming file, line and column.
    """
    return _Parser(text, location).expression()


def point_names_ok(names: Sequence[str]) -> None:
    """Raise ``InputError`` unless every name is an identifier and none is reserved."""
    for n in names:
        if not is_identifier(n) or n in RESERVED:
            raise InputError(f"{n!r} cannot be a point name in bracket expressions "
                             f"(identifiers other than {', '.join(sorted(RESERVED))})")


def sqrt_minus_one(p: int) -> int:
    """A square root of -1 modulo a prime p = 1 mod 4 (the ``i_unit`` of ``I``, ``J`` mod p)."""
    if p % 4 != 1:
        raise ValueError(f"-1 is not a square mod {p} (need p = 1 mod 4)")
    for g in range(2, 200):
        r = pow(g, (p - 1) // 4, p)
        if r * r % p == p - 1:
            return r
    raise ValueError(f"no square root of -1 found mod {p}: is {p} prime?")


# -- points named by reserved letters ------------------------------------------------------

def reserved_aliases(names: Iterable[str]) -> dict[str, str]:
    """Internal names for the object names that are letters of the bracket notation
    (``H``, ``Q``, ``I``, ``J``): user's name -> a fresh identifier (``H_1``, ...)."""
    taken = set(names)
    out = {}
    for name in sorted(taken & RESERVED):
        k = 1
        while f"{name}_{k}" in taken:
            k += 1
        out[name] = f"{name}_{k}"
        taken.add(out[name])
    return out



def show_names(text: str, names: Mapping[str, str], notation: bool = True) -> str:
    """Replace internal aliases by the user's names (quoted in notation)."""
    if not names or not text:
        return text
    pattern = re.compile(r"\b(" + "|".join(map(re.escape, names)) + r")\b")
    return pattern.sub(lambda m: f'"{names[m.group(1)]}"' if notation else names[m.group(1)],
                       text)
