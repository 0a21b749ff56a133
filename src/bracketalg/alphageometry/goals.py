"""AlphaGeometry goals as our goals: brackets through the circular points, signs, ratios.

``eqangle`` and ``eqratio`` are bracket relations through the circular points ``I``, ``J``
(Laguerre: ``angle(AB, CD) = angle(PQ, UV)`` is
``|C D I| |A B J| |P Q I| |U V J| - |C D J| |A B I| |P Q J| |U V I| = 0``); Newclid's
inequality goals become the sign goals of :mod:`bracketalg.geometry.goals`.

>>> eqangle_bracket("a", "b", "c", "d", "p", "q", "u", "v")
'|c d I| |a b J| |p q I| |u v J| - |c d J| |a b I| |p q J| |u v I|'
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from fractions import Fraction

from bracketalg.alphageometry.angles import _angle_degrees
from bracketalg.alphageometry.builder import (
    Line,
    Unsupported,
    _Builder,
    _fraction,
    _signed_fraction,
)
from bracketalg.alphageometry.syntax import Term
from bracketalg.errors import InputError
from bracketalg.geometry.config import Goal

__all__ = [
    "angle_bracket",
    "eqangle_bracket",
    "eqratio_bracket",
    "rconst_bracket",
    "simtri_bracket",
]


def _angle_factors(lines: Sequence[tuple[Line, Line, int]]) -> tuple[list[Line], list[Line]]:
    """``prod angle(u, v)^k`` as a complex number up to a real factor,
    ``prod ((v1 - v0) conj(u1 - u0))^k``: the plain and the conjugated factors."""
    plain: list[Line] = []
    conj: list[Line] = []
    for u, v, k in lines:
        first, second = (plain, conj) if k > 0 else (conj, plain)
        for _ in range(abs(k)):
            first.append(v)
            second.append(u)
    return plain, conj


def angle_bracket(
    lines: Sequence[tuple[Line, Line, int]],
    right: bool = False,
    turn: tuple[Line, Sequence[tuple[int, Line]]] | None = None,
) -> str:
    """``sum k angle(u, v) = 0`` (or ``= 90`` degrees when ``right``), mod 180, as a bracket
    relation: ``z = prod ((v1 - v0) conj(u1 - u0))^k`` is real (imaginary), ``z -+ conj z``;
    ``|X Y I| = i (Y - X)`` and ``|X Y J| = -i conj(Y - X)``, so with as many conjugated as
    plain factors ``z = P`` and ``conj z = P'``, ``P`` the product of the ``|. . I|`` of the
    plain and the ``|. . J|`` of the conjugated factors, ``P'`` with ``I``, ``J`` swapped.
    ``turn = (s, [(c_i, w_i)])`` multiplies ``z`` by ``s conj(sum c_i w_i)``: by ``e^{-i psi}``
    up to a real factor when the vector ``sum c_i w_i`` is at the angle ``psi`` from ``s``."""
    plain, conj = _angle_factors(lines)
    if turn is not None:
        plain.append(turn[0])
    if not plain:
        raise Unsupported("an angle relation without lines")

    def product(k1: str, k2: str) -> str:
        return " ".join([_ij(*ln, k1) for ln in plain] + [_ij(*ln, k2) for ln in conj])

    sign = 1 if right else -1
    if turn is None:
        return f"{product('I', 'J')} {'+' if right else '-'} {product('J', 'I')}"
    terms = [(c, f"{product('I', 'J')} {_ij(*w, 'J')}") for c, w in turn[1] if c]
    terms += [(sign * c, f"{product('J', 'I')} {_ij(*w, 'I')}") for c, w in turn[1] if c]
    text = " ".join(f"{'-' if c < 0 else '+'} {abs(c)} {m}" for c, m in terms)
    return text[2:] if text.startswith("+ ") else text


def _combinations(count: int, budget: int) -> list[tuple[int, ...]]:
    """Integer vectors of length ``count`` with ``sum |n_j| <= budget``, smallest first."""
    out = [()]
    for _ in range(count):
        out = [v + (k,) for v in out for k in range(-budget, budget + 1)]
    out = [v for v in out if sum(map(abs, v)) <= budget]
    return sorted(out, key=lambda v: (sum(map(abs, v)), v))


def _angle_goal(
    b: _Builder, lines: Sequence[tuple[Line, Line, int]], targets: Sequence[Fraction], loc,
    budget: int = 6,
) -> list[Goal]:
    """Candidate goals ``sum k angle(u, v) = target`` for each target value: the target minus
    an integer combination ``sum n_j g_j`` of the free angles must be exact (a multiple of
    ``step``, then read off the frame, or 0 / 90 in free mode).  Each candidate equals the
    target at the real values; the one that holds at a random instance is then checked
    (:func:`choose_goals`)."""
    ang = b.angles
    gens = ang.generators
    out = []
    for n in _combinations(len(gens), budget if gens else 0):
        for target in targets:
            psi = (target - sum(k * g.value for k, g in zip(n, gens, strict=True))) % 180
            if not ang.exact(psi):
                continue
            terms = list(lines) + [(g.u, g.v, -k) for k, g in zip(n, gens, strict=True) if k]
            turn = ang.rotation(psi) if psi % 90 else None  # e^{-i psi}, read off the frame
            out.append(Goal("bracket", (), angle_bracket(terms, psi == 90, turn), loc))
    if not out:
        raise Unsupported(
            f"goal angle not a combination of the problem's angles ({ang.mode} angles)"
        )
    return out


def _angle_goals(term: Term, b: _Builder) -> list[Goal]:
    """``aconst a b c d r``, ``acompute a b c d`` and ``aequation k1 a1 b1 c1 d1 ... k``
    (``sum k_i angle(a_i b_i, c_i d_i) = k``, integer ``k_i``) as candidate bracket goals."""
    k, a, loc = term.name, term.args, term.location
    name = lambda x: x if x in b.points or x.lower() not in b.points else x.lower()  # noqa: E731
    if k == "aequation":
        if (len(a) - 1) % 5 or len(a) < 6:
            raise InputError("aequation: coefficients, each with 4 points, then the angle", loc)
        lines = []
        for i in range(0, len(a) - 1, 5):
            coef = Fraction(*_signed_fraction(a[i], loc))
            if coef.denominator != 1:
                raise Unsupported("goal aequation with a fractional coefficient")
            pts = [name(x) for x in a[i + 1 : i + 5]]
            lines.append(((pts[0], pts[1]), (pts[2], pts[3]), int(coef)))
        targets = [_angle_degrees(a[-1], loc)]
    else:
        if len(a) != _GOAL_ARITY[k]:
            raise InputError(f"goal {k} expects {_GOAL_ARITY[k]} arguments, got {len(a)}", loc)
        lines = [((a[0], a[1]), (a[2], a[3]), 1)]
        if k == "aconst":
            targets = [_angle_degrees(a[4], loc)]
            if targets[0] % 90 == 0:  # a right angle: rational
                kind = "perpendicular" if targets[0] else "parallel"
                return [Goal(kind, a[:4], str(term), loc)]
        else:  # acompute: the angle is one of the problem's constants
            targets = [Fraction(t) for t in range(0, 180, int(b.angles.step))]
    for (p, q), (r, s), _ in lines:
        for x in (p, q, r, s):
            if x not in b.points or x in b.aux:
                raise InputError(f"goal names an unknown point {x!r}", loc)
    return _angle_goal(b, lines, targets, loc)



# goal predicate -> number of points (None: any number >= 3)
_GOAL_ARITY = {
    "coll": None,
    "ncoll": None,
    "npara": 4,
    "sameclock": 6,
    "sameside": 6,
    "nsameside": 6,
    "obtuse_angle": 3,
    "lequation": 0,  # coefficients and segments: read by _lequation
    "cyclic": None,
    "para": 4,
    "perp": 4,
    "cong": 4,
    "midp": 3,
    "eqangle": 8,
    "eqratio": 8,
    "simtri": 6,
    "simtrir": 6,
    "contri": 6,
    "contrir": 6,
    "rconst": 5,
    "lconst": 3,
    "r2const": 5,
    "aconst": 5,
    "acompute": 4,
    "aequation": 0,  # coefficients and angles: read by _angle_goals
    "circle": 4,
}


def _ij(x: str, y: str, c: str) -> str:
    return f"|{x} {y} {c}|"


def eqangle_bracket(a, b, c, d, p, q, u, v) -> str:
    """Laguerre: ``angle(ab, cd) = angle(pq, uv)`` (directed lines, mod pi)."""
    return (
        f"{_ij(c, d, 'I')} {_ij(a, b, 'J')} {_ij(p, q, 'I')} {_ij(u, v, 'J')} - "
        f"{_ij(c, d, 'J')} {_ij(a, b, 'I')} {_ij(p, q, 'J')} {_ij(u, v, 'I')}"
    )


def eqratio_bracket(a, b, c, d, p, q, u, v) -> str:
    """``|ab| |uv| = |cd| |pq|`` squared: ``|ab|^2 = |a b I| |a b J|``."""
    sq = lambda x, y: f"{_ij(x, y, 'I')} {_ij(x, y, 'J')}"  # noqa: E731
    return f"{sq(a, b)} {sq(u, v)} - {sq(c, d)} {sq(p, q)}"


def rconst_bracket(a, b, c, d, r: tuple[int, int]) -> str:
    """``|ab| / |cd| = p / q`` squared: ``q^2 |ab|^2 - p^2 |cd|^2``."""
    p, q = r
    return f"{q * q} {_ij(a, b, 'I')} {_ij(a, b, 'J')} - {p * p} {_ij(c, d, 'I')} {_ij(c, d, 'J')}"




def simtri_bracket(a, b, c, p, q, r, reflect: bool = False) -> str:
    """``(c - a) / (b - a) = (r - p) / (q - p)`` as complex numbers (conjugated on the right
    when ``reflect``); real and imaginary parts both vanish."""
    k1, k2 = ("J", "J") if reflect else ("I", "I")
    return f"{_ij(a, c, 'I')} {_ij(p, q, k1)} - {_ij(p, r, k2)} {_ij(a, b, 'I')}"


# Newclid's inequality goals -> the kinds of bracketalg.geometry.goals / signs
_INEQUALITY_GOALS = {
    "sameclock": "same_orientation",
    "sameside": "same_arc",
    "nsameside": "opposite_arc",
    "obtuse_angle": "obtuse",
    "npara": "not_parallel",
    "ncoll": "not_collinear",
}

_NUMBER = re.compile(r"-?\d+(?:/\d+)?")


def _lequation(
    term: Term, unit: Callable[[], tuple[str, str]], points: Sequence[str]
) -> list[Goal]:
    """``lequation k1 a1 b1 * a2 b2 ... k2 c1 d1 ... k``: ``sum k_i prod |seg| = k``, as a
    polynomial when every segment of a product occurs an even number of times (squared
    lengths ``|x y I| |x y J|``); the constant and unequal degrees are made homogeneous with
    the numeric unit.  A relation between up to three plain lengths is squared exactly
    (:func:`_plain_lengths`).  Point names are matched case-insensitively when not found."""
    loc = term.location
    args = list(term.args)
    if not args or _NUMBER.fullmatch(args[-1]) is None:
        raise InputError("lequation ends with its constant (a fraction like 0/1)", loc)
    *body, constant = args
    name = lambda x: x if x in points or x.lower() not in points else x.lower()  # noqa: E731
    terms: list[tuple[Fraction, list[tuple[str, str]]]] = []
    i = 0
    while i < len(body):
        if _NUMBER.fullmatch(body[i]) is None:
            raise InputError(f"lequation: expected a coefficient, found {body[i]!r}", loc)
        coef, segs = Fraction(body[i]), []
        i += 1
        while True:
            pair = body[i : i + 2]
            if len(pair) < 2 or any(_NUMBER.fullmatch(x) or x == "*" for x in pair):
                raise InputError("lequation: expected a segment (two points)", loc)
            segs.append((name(body[i]), name(body[i + 1])))
            i += 2
            if i < len(body) and body[i] == "*":
                i += 1
                continue
            break
        terms.append((coef, segs))
    rhs = Fraction(constant)
    squares = []
    for coef, segs in terms:
        count: dict[tuple[str, str], int] = {}
        for s in segs:
            key = tuple(sorted(s))
            count[key] = count.get(key, 0) + 1  # type: ignore[index]
        if any(c % 2 for c in count.values()):
            if all(len(s) == 1 for _, s in terms):
                plain = [(c, s[0]) for c, s in terms] + ([(-rhs, unit())] if rhs else [])
                return _plain_lengths(plain, loc)
            raise Unsupported("goal lequation of products of lengths that are not squared")
        squares.append((coef, [s for s, c in count.items() for _ in range(c // 2)]))
    if rhs:
        squares.append((-rhs, []))
    top = max(len(s) for _, s in squares)
    return [_squared_lengths([(c, s + [unit()] * (top - len(s))) for c, s in squares], loc)]


def _squared_lengths(terms: Sequence[tuple[Fraction, Sequence]], loc) -> Goal:
    """The bracket goal ``sum c prod |seg|^2 = 0`` (rational ``c``, cleared)."""
    scale = math.lcm(*(c.denominator for c, _ in terms))
    parts = []
    for coef, segs in terms:
        c = coef * scale
        if c == 0:
            continue
        factors = " ".join(f"{_ij(x, y, 'I')} {_ij(x, y, 'J')}" for x, y in segs)
        parts.append(("- " if c < 0 else "+ ") + f"{abs(c.numerator)} {factors}".strip())
    if not parts:
        raise InputError("lequation has no non-zero term", loc)
    return Goal("bracket", (), " ".join(parts).lstrip("+ "), loc)


def _plain_lengths(terms: Sequence[tuple[Fraction, tuple[str, str]]], loc) -> list[Goal]:
    """``sum k_i L_i = 0`` for lengths ``L_i = sqrt(S_i)``, up to three non-zero terms.  Two:
    ``k1^2 S1 = k2^2 S2`` with ``k1 k2 < 0``.  Three: take ``i, j`` with ``k_i k_j > 0`` and
    ``k_m`` of the other sign (else only zero lengths fit: reported); then the relation is
    ``2 k_i k_j L_i L_j = R``, ``R = k_m^2 S_m - k_i^2 S_i - k_j^2 S_j``, i.e. ``R^2 = 4
    k_i^2 k_j^2 S_i S_j`` (an equality) and ``R >= 0`` (a sign goal)."""
    terms = [(c, s) for c, s in terms if c]
    signs = [c > 0 for c, _ in terms]
    if len(terms) == 2 and signs[0] != signs[1]:
        (k1, s1), (k2, s2) = terms
        return [_squared_lengths([(k1 * k1, [s1]), (-k2 * k2, [s2])], loc)]
    if len(terms) != 3 or all(signs) or not any(signs):
        raise Unsupported("goal lequation of plain lengths (other than 2 or 3 terms of mixed sign)")
    m = next(t for t in range(3) if signs.count(signs[t]) == 1)
    (ki, si), (kj, sj) = [terms[t] for t in range(3) if t != m]
    km, sm = terms[m]
    r = [(km * km, sm), (-ki * ki, si), (-kj * kj, sj)]
    square = [(a * b, [s, t]) for a, s in r for b, t in r]
    equality = _squared_lengths(square + [(-4 * ki * ki * kj * kj, [si, sj])], loc)
    scale = math.lcm(*(c.denominator for c, _ in r))
    parts = []
    for c, (x, y) in r:  # |xy|^2 = Q(x, x) - 2 Q(x, y) + Q(y, y), with no circular points
        c = c * scale
        for k, form in ((c, f"Q({x}, {x})"), (-2 * c, f"Q({x}, {y})"), (c, f"Q({y}, {y})")):
            parts.append(("- " if k < 0 else "+ ") + f"{abs(k.numerator)} {form}")
    text = " ".join(parts).lstrip("+ ")
    return [equality, Goal("nonnegative", (), text, loc)]


def _goals(
    term: Term, unit: Callable[[], tuple[str, str]], points: Sequence[str] = ()
) -> list[Goal]:
    k, a = term.name, term.args
    loc = term.location
    if k not in _GOAL_ARITY:
        raise Unsupported(f"goal {k}")
    if k == "lequation":
        return _lequation(term, unit, points)
    n = _GOAL_ARITY[k]
    if k == "rconst" and len(a) == 6:  # ag_defs.txt writes the ratio as "1 2"
        a = a[:4] + (f"{a[4]}/{a[5]}",)
    if (n is None and len(a) < 3) or (n is not None and len(a) != n):
        raise InputError(f"goal {k} expects {n if n else 'at least 3'} points, got {len(a)}", loc)
    simple = {
        "coll": "collinear",
        "para": "parallel",
        "perp": "perpendicular",
        "cong": "equal_distance",
        "midp": "midpoint",
    }
    if k in simple:
        return [Goal(simple[k], a, str(term), loc)]
    if k in _INEQUALITY_GOALS:
        return [Goal(_INEQUALITY_GOALS[k], a, str(term), loc)]
    if k == "cyclic":
        return [Goal("concyclic", a, str(term), loc)]
    if k == "circle":  # o is the centre of the circle through a, b, c
        o, *rest = a
        return [Goal("equal_distance", (o, rest[0], o, q), str(term), loc) for q in rest[1:]]
    if k == "lconst":  # |xa| = l units
        return [Goal("bracket", (), rconst_bracket(*a[:2], *unit(), _fraction(a[2], loc)), loc)]
    if k == "eqangle":
        return [Goal("bracket", (), eqangle_bracket(*a), loc)]
    if k == "eqratio":
        return [Goal("bracket", (), eqratio_bracket(*a), loc)]
    if k == "rconst":
        return [Goal("bracket", (), rconst_bracket(*a[:4], _fraction(a[4], loc)), loc)]
    if k == "r2const":  # (|ab| / |cd|)^2 = p / q
        p, q = _fraction(a[4], loc)
        text = f"{q} {_ij(a[0], a[1], 'I')} {_ij(a[0], a[1], 'J')} - "
        text += f"{p} {_ij(a[2], a[3], 'I')} {_ij(a[2], a[3], 'J')}"
        return [Goal("bracket", (), text, loc)]
    reflect = k.endswith("r")
    out = [Goal("bracket", (), simtri_bracket(*a, reflect=reflect), loc)]
    if k.startswith("contri"):
        out.append(Goal("equal_distance", (a[0], a[1], a[3], a[4]), str(term), loc))
    return out


# where the new points sit in a signature, when not first (``parallelogram a b c x``)
