"""Exact multivariate polynomials on python-flint, and their text forms.

A :class:`PolynomialRing` wraps a pair of flint contexts (``fmpz_mpoly`` and ``fmpq_mpoly``)
over the same named variables.  The text form is the catalog form of DESIGN.md: variable
names, integers, ``+ - * **`` and parentheses (and ``/`` between integers for rationals).
:func:`parse_polynomial` reads it back with a real tokenizer and recursive-descent parser --
never ``eval`` or ``sympify`` on user text.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import flint

from bracketalg.errors import InputError, SourceLocation

__all__ = [
    "coefficients_in",
    "is_identifier",
    "pseudo_division",
    "PolynomialRing",
    "primitive_integer_polynomial",
    "primitive_part",
    "polynomial_to_string",
    "parse_polynomial",
]


_IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*\Z")


def is_identifier(name: str) -> bool:
    """True for names usable as polynomial variables (and as Python identifiers)."""
    return bool(_IDENT.match(name))


def coefficients_in(poly, index: int) -> dict[int, object]:
    """A flint ``fmpz_mpoly`` / ``fmpq_mpoly`` as a polynomial in variable ``index``:
    degree -> coefficient (a polynomial of the same context, free of that variable; the
    degrees with a zero coefficient left out).  In flint's C code, no pass over the terms
    here: the constant coefficient by evaluation at 0, then ``(f - c) / x`` (exact).

    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y"), "degrevlex")
    >>> x, y = ctx.gens()
    >>> coefficients_in(3 * x**2 * y + x**2 - 2 * y + 5, 0)
    {0: -2*y + 5, 2: 3*y + 1}
    """
    if poly == 0:
        return {}
    name = poly.context().names()[index]
    x = poly.context().gens()[index]
    out = {}
    for k in range(poly.degrees()[index] + 1):
        c = poly.subs({name: 0})
        if c != 0:
            out[k] = c
            poly = poly - c
        if poly == 0:
            break
        poly = poly / x
    return out


def pseudo_division(poly, q, index: int):
    """Pseudo-remainder of ``poly`` by ``q`` in variable ``index``, and the power of ``q``'s
    leading coefficient ``lc`` that ``poly`` was multiplied by: ``(r, lc**k)`` with
    ``lc**k * poly = s * q + r`` and ``deg_index r < deg_index q``.

    Examples
    --------
    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("x", "y"), "degrevlex")
    >>> x, y = ctx.gens()
    >>> r, m = pseudo_division(x**2 + y, y * x - 1, 0)
    >>> r, m
    (y^3 + 1, y^2)
    """
    parts_q = coefficients_in(q, index)
    dq = max(parts_q)
    lc = parts_q[dq]
    x = poly.context().gens()[index]
    k = 0
    while poly != 0:
        dp = poly.degrees()[index]
        if dp < dq:
            break
        top = coefficients_in(poly, index)[dp]
        poly = lc * poly - top * x ** (dp - dq) * q
        k += 1
    return poly, lc ** k


@dataclass(frozen=True)
class PolynomialRing:
    """QQ[names] and ZZ[names] in degree-reverse-lexicographic order.

    >>> R = PolynomialRing(("a0", "a1"))
    >>> a0, a1 = R.gens()
    >>> R.to_string((a0 + a1) ** 2)
    'a0**2 + 2*a0*a1 + a1**2'
    """

    names: tuple[str, ...]
    ordering: str = "degrevlex"

    def __post_init__(self) -> None:
        bad = [n for n in self.names if not is_identifier(n)]
        if bad:
            raise InputError(f"not identifiers: {', '.join(map(repr, bad))}")
        if len(set(self.names)) != len(self.names):
            raise InputError("repeated variable names")

    def __reduce__(self):
        # flint contexts do not pickle: rebuild them on the other side
        return (PolynomialRing, (self.names, self.ordering))

    @cached_property
    def zz(self) -> flint.fmpz_mpoly_ctx:
        return flint.fmpz_mpoly_ctx.get(self.names or ("_",), self.ordering)

    @cached_property
    def qq(self) -> flint.fmpq_mpoly_ctx:
        return flint.fmpq_mpoly_ctx.get(self.names or ("_",), self.ordering)

    @property
    def nvars(self) -> int:
        return len(self.names)

    def gens(self, exact: str = "qq"):
        return (self.qq if exact == "qq" else self.zz).gens()[: self.nvars]

    def from_terms(self, terms: Mapping[tuple[int, ...], object], domain: str = "qq"):
        ctx = self.qq if domain == "qq" else self.zz
        return ctx.from_dict({tuple(e): c for e, c in terms.items() if c})

    def to_zz_primitive(self, poly) -> flint.fmpz_mpoly:
        """Scale a QQ (or ZZ) polynomial to a primitive integer one with positive leading term."""
        return primitive_integer_polynomial(poly, self.zz)

    def to_string(self, poly) -> str:
        return polynomial_to_string(poly, self.names)

    def parse(self, text: str, source: str = "<string>"):
        return parse_polynomial(text, self.names, ctx=self.qq, source=source)

    def to_sympy(self, poly):
        import sympy

        syms = sympy.symbols(self.names)
        return sympy.Add(
            *[
                sympy.Rational(int(flint.fmpq(c).p), int(flint.fmpq(c).q))
                * sympy.Mul(*[s**k for s, k in zip(syms, e)])
                for e, c in poly.to_dict().items()
            ]
        )

    def from_sympy(self, expr):
        import sympy

        syms = sympy.symbols(self.names)
        p = sympy.Poly(sympy.expand(expr), *syms)
        return self.qq.from_dict(
            {
                tuple(m): flint.fmpq(int(sympy.Rational(c).p), int(sympy.Rational(c).q))
                for m, c in p.terms()
            }
        )


def primitive_part(poly):
    """The primitive part of an integer polynomial (``fmpz_mpoly``), leading coefficient
    positive (the zero polynomial unchanged).

    >>> import flint
    >>> x, y = flint.fmpz_mpoly_ctx.get(("x", "y")).gens()
    >>> primitive_part(-6 * x + 4 * y)
    3*x - 2*y
    """
    if poly.is_zero():
        return poly
    _content, out = poly.primitive()
    return -out if int(out.leading_coefficient()) < 0 else out


def primitive_integer_polynomial(poly, zz_ctx: flint.fmpz_mpoly_ctx) -> flint.fmpz_mpoly:
    """The primitive integer multiple of ``poly`` whose leading coefficient is positive."""
    if isinstance(poly, flint.fmpz_mpoly) and poly.context() is zz_ctx:
        return primitive_part(poly)
    terms = poly.to_dict()
    if not terms:
        return zz_ctx.from_dict({})
    den = 1
    for c in terms.values():
        q = int(flint.fmpq(c).q)
        den = den * q // math.gcd(den, q)
    ints = {e: int(flint.fmpq(c) * den) for e, c in terms.items()}
    g = 0
    for v in ints.values():
        g = math.gcd(g, v)
    out = zz_ctx.from_dict({e: v // g for e, v in ints.items()})
    if int(out.leading_coefficient()) < 0:
        out = -out
    return out


def _monomial_string(exps: Sequence[int], names: Sequence[str]) -> str:
    parts = []
    for name, k in zip(names, exps):
        if k == 1:
            parts.append(name)
        elif k > 1:
            parts.append(f"{name}**{k}")
    return "*".join(parts)


def polynomial_to_string(poly, names: Sequence[str]) -> str:
    """Catalog text of a flint polynomial (terms in the ring's order, leading term first).

    An integer polynomial in variables of these names is printed by flint (its text is this
    one with ``^`` for ``**``; a catalog's largest invariants are printed 30 times faster).

    >>> import flint
    >>> ctx = flint.fmpz_mpoly_ctx.get(("a", "b"), "degrevlex")
    >>> a, b = ctx.gens()
    >>> polynomial_to_string(-a**2 * b + 3 * b - 1, ["a", "b"])
    '-a**2*b + 3*b - 1'
    """
    if isinstance(poly, flint.fmpz_mpoly) and tuple(poly.context().names()) == tuple(names):
        return str(poly).replace("^", "**")
    out: list[str] = []
    for exps, coeff in poly.terms():
        c = flint.fmpq(coeff)
        mono = _monomial_string(exps, names)
        neg = c < 0
        a = -c if neg else c
        if a.q == 1:
            num = str(a.p)
            if mono:
                body = mono if num == "1" else f"{num}*{mono}"
            else:
                body = num
        else:
            if mono:
                body = f"{mono}/{a.q}" if a.p == 1 else f"{a.p}*{mono}/{a.q}"
            else:
                body = f"{a.p}/{a.q}"
        if not out:
            out.append(f"-{body}" if neg else body)
        else:
            out.append(f"- {body}" if neg else f"+ {body}")
    return " ".join(out) if out else "0"


# --- parser -----------------------------------------------------------------------------------

MAX_PARSED_TERMS = 10_000_000
"""Largest product or power the parser expands (a file cannot make it allocate without bound)."""
MAX_PARSED_EXPONENT = 100_000

_TOKEN = re.compile(r"\s*(?:(?P<num>\d+)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<op>\*\*|[-+*/^()]))")


class _Parser:
    """Recursive descent: expr := term (('+'|'-') term)*; term := unary (('*'|'/') unary)*;
    unary := ('+'|'-') unary | power; power := atom (('**'|'^') INT)?;
    atom := NUM | NAME | '(' expr ')'."""

    def __init__(self, text: str, names: Sequence[str], ctx, source: str):
        self.text, self.ctx, self.source = text, ctx, source
        self.index = {n: i for i, n in enumerate(names)}
        self.gens = ctx.gens()
        self.tokens: list[tuple[str, str, int]] = []
        pos = 0
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if not m or m.end() == pos:
                if text[pos:].strip() == "":
                    break
                self.fail(
                    pos + (len(text[pos:]) - len(text[pos:].lstrip())), "unexpected character"
                )
            kind = m.lastgroup
            self.tokens.append((kind, m.group(kind), m.start(kind)))
            pos = m.end()
        self.i = 0

    def fail(self, offset: int, what: str):
        line = self.text.count("\n", 0, offset) + 1
        col = offset - (self.text.rfind("\n", 0, offset) + 1) + 1
        raise InputError(what, SourceLocation(self.source, line, col))

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else ("end", "", len(self.text))

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def parse(self):
        value = self.expr()
        kind, val, pos = self.peek()
        if kind != "end":
            self.fail(pos, f"expected an operator or the end, found {val!r}")
        return value

    def expr(self):
        value = self.term()
        while self.peek()[1] in ("+", "-") and self.peek()[0] == "op":
            op = self.take()[1]
            rhs = self.term()
            value = value + rhs if op == "+" else value - rhs
        return value

    def term(self):
        value = self.unary()
        while self.peek()[0] == "op" and self.peek()[1] in ("*", "/"):
            op, pos = self.take()[1], self.peek()[2]
            rhs = self.unary()
            if op == "*":
                if len(value) * len(rhs) > MAX_PARSED_TERMS:
                    self.fail(pos, f"a product of more than {MAX_PARSED_TERMS:,} terms")
                value = value * rhs
            else:
                if not rhs.is_constant() or rhs.is_zero():
                    self.fail(pos, "division only by non-zero constants")
                value = value * (1 / flint.fmpq(rhs.leading_coefficient()))
        return value

    def unary(self):
        kind, val, _ = self.peek()
        if kind == "op" and val in ("+", "-"):
            self.take()
            inner = self.unary()
            return -inner if val == "-" else inner
        return self.power()

    def power(self):
        base = self.atom()
        kind, val, _ = self.peek()
        if kind == "op" and val in ("**", "^"):
            self.take()
            k2, v2, p2 = self.take()
            if k2 != "num":
                self.fail(p2, "expected a non-negative integer exponent")
            k = int(v2) if len(v2) <= 6 else MAX_PARSED_EXPONENT + 1
            if k > MAX_PARSED_EXPONENT:
                self.fail(p2, f"exponent above {MAX_PARSED_EXPONENT}")
            if len(base) > 1 and math.comb(len(base) + k - 1, k) > MAX_PARSED_TERMS:
                self.fail(p2, f"a power of more than {MAX_PARSED_TERMS:,} terms")
            return base**k
        return base

    def atom(self):
        kind, val, pos = self.take()
        if kind == "num":
            return self.ctx.constant(flint.fmpz(val))
        if kind == "name":
            if val not in self.index:
                self.fail(pos, f"unknown name {val!r}")
            return self.gens[self.index[val]]
        if kind == "op" and val == "(":
            inner = self.expr()
            k2, v2, p2 = self.take()
            if not (k2 == "op" and v2 == ")"):
                self.fail(p2, "expected ')'")
            return inner
        self.fail(
            pos,
            "expected a number, a name or '('" + (f", found {val!r}" if val else ", found the end"),
        )


_POWER = r"[A-Za-z_][A-Za-z_0-9]*(?:\s*(?:\*\*|\^)\s*\d+)?"
_MONOMIAL = rf"{_POWER}(?:\s*\*\s*{_POWER})*"
# One term of the expanded form (what polynomial_to_string writes): sign, integer, monomial,
# denominator.
_TERM = re.compile(rf"\s*(?P<sign>[-+])?\s*(?:(?P<coef>\d+)(?:\s*\*\s*(?P<m1>{_MONOMIAL}))?"
                   rf"|(?P<m2>{_MONOMIAL}))(?:\s*/\s*(?P<den>\d+))?\s*")
_FACTOR = re.compile(r"([A-Za-z_][A-Za-z_0-9]*)(?:\s*(?:\*\*|\^)\s*(\d+))?")


def _expanded(text: str, names: Sequence[str], ctx):
    """Fast path of :func:`parse_polynomial` for a sum of monomial terms (the canonical
    expanded text): one regex match per term, the terms collected in a dict and built by one
    ``from_dict``.  ``None`` when the text is not of that shape, or names an unknown variable,
    divides by zero or exceeds the exponent limit: the recursive-descent parser then decides
    (and locates the error); on every text it accepts, the value is the parser's."""
    index = {n: i for i, n in enumerate(names)}
    zero = [0] * ctx.nvars()
    rational = isinstance(ctx, flint.fmpq_mpoly_ctx)
    terms: dict[tuple[int, ...], object] = {}
    pos, end, match, factors = 0, len(text), _TERM.match, _FACTOR.findall
    try:
        while pos < end:
            m = match(text, pos)
            if m is None or m.end() == pos:
                return None
            sign, coef, m1, m2, den = m.groups()
            if pos and sign is None:
                return None
            pos = m.end()
            exps = zero[:]
            for name, k in factors(m1 or m2 or ""):
                exps[index[name]] += int(k) if k else 1
            c = int(coef) if coef else 1
            if sign == "-":
                c = -c
            if den is not None:
                if not rational:
                    return None
                c = flint.fmpq(c, int(den))  # ZeroDivisionError for /0
            key = tuple(exps)
            terms[key] = terms[key] + c if key in terms else c
    except (KeyError, ZeroDivisionError):  # an unknown name, a division by zero
        return None
    if not terms or max(map(max, terms)) > MAX_PARSED_EXPONENT:
        return None
    return ctx.from_dict({e: c for e, c in terms.items() if c})


def parse_polynomial(text: str, names: Sequence[str], ctx=None, source: str = "<string>"):
    """Parse catalog polynomial text into an ``fmpq_mpoly`` over ``names``.

    A sum of monomial terms (the expanded form of :func:`polynomial_to_string`) is read by one
    regex match per term; anything else by the recursive-descent parser, which also reports
    errors with their line and column.

    >>> str(parse_polynomial("2*a**2 - a*b/3", ("a", "b")))
    '2*a^2 - 1/3*a*b'
    >>> str(parse_polynomial("(a + b)**2", ("a", "b")))
    'a^2 + 2*a*b + b^2'
    """
    if ctx is None:
        ctx = flint.fmpq_mpoly_ctx.get(tuple(names) or ("_",), "degrevlex")
    fast = _expanded(text, names, ctx)
    if fast is not None:
        return fast
    try:
        return _Parser(text, names, ctx, source).parse()
    except RecursionError:
        raise InputError("parentheses nested too deeply", SourceLocation(source, 1, 1)) from None
