"""Problems in AlphaGeometry's construction language, read into our configurations.

A problem line is ``clause; clause; ... ? goal``; a clause is ``outputs = construction[,
construction]`` (two loci: the outputs lie on both), e.g.
``a b c = triangle a b c; h = on_tline h b a c, on_tline h c a b ? perp a h b c``.  A
construction may omit its output points (``h = on_tline b a c``).

Each construction becomes points and constraints of :mod:`bracketalg.geometry.config`
(``collinear``, ``parallel``, ``perpendicular``, ``midpoint``, ``equal_distance``,
``concyclic``); angle constructions are rewritten with auxiliary points (named ``_...``)
into *rational* ones, so that the planner finds a constructive order without square roots
and with the right component:

* the internal bisector of angle ``a b c`` is the line from ``b`` to the midpoint of ``a``
  and the point ``d`` of ray ``b c`` with ``|bd| = |ba|``; the planner builds ``d`` on the
  circle (centre ``b``, through ``a``) first and ``c`` on line ``b d`` after (the reordering
  that makes incentres and excentres rational: a polynomial identity on the region where
  ``d`` is on the ray holds everywhere, so the component is the right one);
* an angle is copied through inscribed angles: on a circle through ``a``, the chords cut by
  lines through ``a`` in directions ``u, v, w, x`` satisfy ``angle(u, v) = angle(w, x)``
  iff ``P_u P_x`` is parallel to ``P_v P_w`` -- every point is a second intersection;
* ``eqdistance x a b c`` is the circle of centre ``a`` through ``a + c - b``.

Goals become our goals; ``eqangle`` and ``eqratio`` are bracket relations through the
circular points: with ``|X Y I| = i (Y - X)`` as a complex number and ``|X Y J|`` its
conjugate (times ``-i``), ``angle(AB, CD) = angle(PQ, UV)`` (directed, mod pi) is Laguerre's
``|C D I| |A B J| |P Q I| |U V J| - |C D J| |A B I| |P Q J| |U V I| = 0`` and
``|AB|^2 = |A B I| |A B J|``.  Newclid's ratio and similarity constructions (``simtri``,
``contri``, ``eqratio``, ``rconst``, ``rconst2``) and numeric lengths (``lconst``, in a free
auxiliary unit) are rational as well (:meth:`_Builder.similar`, :meth:`_Builder.scaled`).
Constructions we cannot express (angles other than multiples of 90 degrees, trisections,
common tangents, ...) are reported by name in :attr:`Translation.unsupported`.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.config import Configuration, Constraint, GeoObject, Goal

# ----------------------------------------------------------------------------- syntax


@dataclass(frozen=True)
class Term:
    """``name arg ...`` (a construction or a predicate) with its location."""

    name: str
    args: tuple[str, ...]
    location: SourceLocation | None = None

    def __str__(self) -> str:
        return " ".join((self.name,) + self.args)


@dataclass(frozen=True)
class Clause:
    """``outputs = term, term``: new points on all the terms' loci."""

    outputs: tuple[str, ...]
    terms: tuple[Term, ...]
    location: SourceLocation | None = None


@dataclass(frozen=True)
class Problem:
    """One named problem: its clauses in construction order and its goal(s)."""

    name: str
    clauses: tuple[Clause, ...]
    goals: tuple[Term, ...]
    text: str = ""
    error: str = ""  # a reading error (``parse_problems(..., strict=False)``)


# words include Newclid's numeric hints (``t@0.58_0.55``) and goal coefficients (``-1/1``)
_LEX = re.compile(r"(?P<ws>\s+)|(?P<word>[A-Za-z0-9_.'/@*+-]+)|(?P<sym>[=;,?])")


def _tokens(text: str, source: str, line: int) -> list[tuple[str, str, SourceLocation]]:
    out, pos = [], 0
    while pos < len(text):
        m = _LEX.match(text, pos)
        if m is None:
            raise InputError(
                f"unexpected character {text[pos]!r}; expected a name or one of = ; , ?",
                SourceLocation(source, line, pos + 1),
            )
        if m.lastgroup != "ws":
            out.append((m.lastgroup, m.group(), SourceLocation(source, line, pos + 1)))
        pos = m.end()
    return out


def parse_problem(
    text: str, name: str = "problem", source: str = "<string>", line: int = 1
) -> Problem:
    """Parse one problem line (``clauses ? goal``); errors give file, line and column."""
    toks = _tokens(text, source, line)
    end = SourceLocation(source, line, len(text) + 1)
    i = 0

    def peek():
        return toks[i] if i < len(toks) else ("eof", "end of line", end)

    def expect_word(what: str):
        nonlocal i
        kind, val, loc = peek()
        if kind != "word":
            raise InputError(f"expected {what}, found {val!r}", loc)
        i += 1
        return val, loc

    clauses: list[Clause] = []
    while True:
        kind, val, loc = peek()
        if kind == "sym" and val == "?" or kind == "eof":
            break
        outputs = []
        while peek()[0] == "word":
            outputs.append(expect_word("a point name")[0].split("@", 1)[0])
        kind, val, loc2 = peek()
        if not outputs or val != "=":
            raise InputError(
                f"expected {'point names then ' if not outputs else ''}'=', found {val!r}", loc2
            )
        i += 1
        terms = []
        while True:
            cname, cloc = expect_word("a construction name")
            args = []
            while peek()[0] == "word":
                args.append(expect_word("a point name")[0])
            terms.append(Term(cname, tuple(args), cloc))
            kind, val, loc3 = peek()
            if val == ",":
                i += 1
                continue
            if val in (";", "?") or kind == "eof":
                break
            raise InputError(f"expected ',', ';' or '?', found {val!r}", loc3)
        clauses.append(Clause(tuple(outputs), tuple(terms), loc))
        if peek()[1] == ";":
            i += 1
    if not clauses:
        raise InputError("expected a clause 'points = construction'", peek()[2])
    goals = []
    if peek()[1] == "?":
        i += 1
        while True:
            gname, gloc = expect_word("a goal predicate (coll, para, perp, cong, ...)")
            args = []
            while peek()[0] == "word":
                args.append(expect_word("a point name")[0])
            goals.append(Term(gname, tuple(args), gloc))
            if peek()[1] in (";", ","):
                i += 1
                continue
            if peek()[0] != "eof":
                raise InputError(f"expected the end of the line, found {peek()[1]!r}", peek()[2])
            break
    return Problem(name, tuple(clauses), tuple(goals), text)


def parse_problems(text: str, source: str = "<string>", strict: bool = True) -> list[Problem]:
    """A problem file: a name line followed by a problem line, repeatedly (blank lines and
    ``#`` comments skipped).  Unless ``strict``, a line that cannot be read gives a problem
    without clauses whose ``error`` says why (benchmarks report it and go on)."""
    lines = [
        (k + 1, ln.strip())
        for k, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if len(lines) % 2:
        k, ln = lines[-1]
        raise InputError(
            f"a name line without a problem line: {ln!r}", SourceLocation(source, k, 1)
        )
    out = []
    for (_, name), (k, body) in zip(lines[::2], lines[1::2], strict=True):
        try:
            out.append(parse_problem(body, name, source, k))
        except InputError as exc:
            if strict:
                raise
            out.append(Problem(name, (), (), body, str(exc)))
    return out


def read_problems(path: str | os.PathLike[str], strict: bool = True) -> list[Problem]:
    """Read a problem file (see :func:`parse_problems`)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror}") from exc
    return parse_problems(text, str(path), strict)


def find_problem(problems: Sequence[Problem], name: str | None) -> Problem:
    """The problem called ``name`` (the only one when ``name`` is None)."""
    if name is None:
        if len(problems) != 1:
            raise InputError(
                f"the file holds {len(problems)} problems; choose one with --name "
                f"({', '.join(p.name for p in problems[:8])}{', ...' if len(problems) > 8 else ''})"
            )
        return problems[0]
    for p in problems:
        if p.name == name:
            return p
    raise InputError(f"no problem named {name!r}")


# ----------------------------------------------------------------------------- translation


class Unsupported(Exception):
    """A construction or goal we cannot express yet (reported by name)."""


class _Builder:
    """Points and constraints of one problem, with auxiliary points named ``_a1``, ``_a2``..."""

    def __init__(self) -> None:
        self.points: list[str] = []
        self.aux: set[str] = set()
        self.cons: list[Constraint] = []
        self._bisector: dict[tuple[str, frozenset[str]], str] = {}
        self._lines: dict[tuple[str, frozenset[str]], list[list[str]]] = {}
        self._count = 0
        self.location: SourceLocation | None = None
        self.free: list[str] = []  # outputs of free shapes
        self.first: list[str] = []  # points the planner should build early (bisector rays)
        self.deferred: set[str] = set()  # points better built after them
        self.sequence: list[str] = []  # points in the problem's construction order
        self.ray: dict[str, tuple[str, str, str]] = {}  # bisector point d -> (b, a, c)
        self._unit: tuple[str, str] | None = None
        self._made: dict[tuple, str] = {}
        self.through: set[str] = set()  # auxiliary points drawn circles pass through

    def point(self, name: str) -> str:
        if name not in self.points:
            self.points.append(name)
        return name

    def new(self) -> str:
        self._count += 1
        name = f"_a{self._count}"
        self.aux.add(name)
        return self.point(name)

    def add(self, kind: str, *args: str) -> None:
        if kind in ("parallel", "perpendicular") and len(args) == 4:
            # the line through a point parallel/perpendicular to bc is unique: a second
            # description of it must say so (else the configuration has two equal lines)
            x, a, *base = args
            if kind == "parallel" and {x, a} & set(base):  # the line through x, a is the base
                extra = [q for q in (x, a) if q not in base]
                if extra:
                    self.cons.append(Constraint("collinear", (*base, *extra), self.location))
                return
            lines = self._lines.setdefault((kind, frozenset(base)), [])
            line = next((ln for ln in lines if x in ln or a in ln), None)
            if line is not None:
                for q in (x, a):
                    if q not in line:
                        self.cons.append(Constraint("collinear", (q, *line[:2]), self.location))
                        line.append(q)
                return
            lines.append([x, a])
        self.cons.append(Constraint(kind, tuple(args), self.location))

    # reusable rational constructions -------------------------------------------------
    def _memo(self, key: tuple, make: Callable[[], str]) -> str:
        """One auxiliary point per derived point: two equal points would be a degenerate
        configuration."""
        if key not in self._made:
            self._made[key] = make()
        return self._made[key]

    def midpoint(self, a: str, b: str) -> str:
        def make() -> str:
            m = self.new()
            self.add("midpoint", m, a, b)
            return m

        return self._memo(("midpoint", frozenset((a, b))), make)

    def collinear_known(self, *pts: str) -> bool:
        """``pts`` lie on one line by a stated ``collinear`` constraint (or repeat)."""
        s = set(pts)
        return len(s) <= 2 or any(c.kind == "collinear" and s <= set(c.args) for c in self.cons)

    def translate(self, a: str, b: str, c: str) -> str:
        """The point ``a + c - b`` (``a b c x`` a parallelogram)."""
        if b in (a, c):
            return c if b == a else a

        def make() -> str:
            m = a if a == c else self.midpoint(a, c)  # created first: the problem's order
            x = self.new()
            self.add("midpoint", m, b, x)
            return x

        return self._memo(("translate", frozenset((a, c)), b), make)

    def foot(self, a: str, b: str, c: str) -> str:
        def make() -> str:
            f = self.new()
            self.add("perpendicular", f, a, b, c)
            self.add("collinear", f, b, c)
            return f

        return self._memo(("foot", a, frozenset((b, c))), make)

    def bisector_point(self, b: str, a: str, c: str) -> str:
        """A point ``m`` with ``b m`` the internal bisector of angle ``a b c`` (cached, so that
        the incentre and the excentres share it)."""
        key = (b, frozenset((a, c)))
        if key not in self._bisector:
            d = self.new()  # on ray b c with |bd| = |ba|
            self.first.append(d)
            self.deferred.add(c)
            self.ray[d] = (b, a, c)
            self.add("equal_distance", b, a, b, d)
            self.add("collinear", b, c, d)
            self._bisector[key] = self.midpoint(a, d)
        return self._bisector[key]

    def angle_copy(self, a: str, b: str, u: tuple[str, str], v: tuple[str, str]) -> str:
        """A point ``x`` with ``angle(a b, a x) = angle(u, v)`` (directed lines, mod pi)."""
        z = self.new()
        chord = []
        for w in (u, v):  # the second point of the line through a parallel to w on the circle
            if set(w) == {a, b}:
                chord.append(b)
                continue
            pw = self.new()
            self.add("parallel", a, pw, *w)
            self.add("concyclic", a, b, z, pw)
            chord.append(pw)
        pu, pv = chord
        if pv == b:  # angle(ab, ax) = angle(u, ab): x is the mirror of P_u in line ab
            if pu == b:
                raise Unsupported("a zero angle copy")
            f = self.foot(pu, a, b)  # before x: the problem's order builds x from it
            x = self.new()
            self.add("midpoint", f, pu, x)
            return x
        x = self.new()  # P_u x // P_v b
        self.add("parallel", pu, x, pv, b)
        self.add("concyclic", a, b, z, x)
        return x

    def circle_point(self, x: str, o: str, through: str) -> None:
        """``x`` on the circle of centre ``o`` through ``through``; an auxiliary
        ``through`` is recorded, for it may itself be where ``x`` is meant to be."""
        if through in self.aux:
            self.through.add(through)
        self.add("equal_distance", o, x, o, through)

    def _mirror(self, p: str, x: str) -> str:
        """The new point ``2 x - p`` (``p`` mirrored in ``x``)."""
        y = self.new()
        self.add("midpoint", x, p, y)
        return y

    def scaled(self, p: str, a: str, b: str, t: Fraction) -> str:
        """The point ``p + t (b - a)`` for a rational ``t``, one auxiliary point per value
        (equal points would be degenerate): ``n / m`` as the mirror of ``(n - 2) / m`` in
        ``(n - 1) / m``, halvings by midpoints, and ``1 / m`` for an
        odd ``m`` by the homothety of centre ``p`` that maps ``p + m (z - p)``, ``z`` a free
        auxiliary point, back to ``z``."""
        if t < 0:
            a, b, t = b, a, -t
        if t == 0:
            return p
        if t == 1:
            return self.translate(p, a, b)
        n, m = t.numerator, t.denominator

        def make() -> str:
            if n > 1:  # the mirror of (n - 2) / m in (n - 1) / m
                step = Fraction(1, m)
                back = self.scaled(p, a, b, t - 2 * step)
                return self._mirror(back, self.scaled(p, a, b, t - step))
            if m % 2 == 0:
                return self.midpoint(p, self.scaled(p, a, b, 2 * t))
            z = self.new()
            zm, one = self.scaled(p, p, z, Fraction(m)), self.scaled(p, a, b, Fraction(1))
            y = self.new()  # on line p one (line a b itself when p is a or b), z y // zm one
            self.add("collinear", y, *((a, b) if p in (a, b) else (p, one)))
            self.add("parallel", y, z, one, zm)
            return y

        return self._memo(("scaled", p, a, b, t), make)

    def unit(self) -> tuple[str, str]:
        """Two free auxiliary points whose distance is the unit of Newclid's numeric lengths
        (the statements are similarity invariant, so a generic unit is no loss)."""
        if self._unit is None:
            self._unit = (self.new(), self.new())
        return self._unit

    def similar(
        self,
        p: str,
        q: str,
        u: tuple[str, str],
        v: tuple[str, str],
        y: str | None = None,
        reflect: bool = False,
    ) -> str:
        """The point ``y`` with ``(y - p) / (q - p) = (d - c) / (b - a)`` as complex numbers,
        ``u = (a, b)``, ``v = (c, d)`` (its conjugate when ``reflect``): on the line through
        ``p`` with ``angle(pq, py) = angle(u, v)`` (an angle copy; ``-angle`` when
        ``reflect``) and on the perpendicular to ``pq`` at ``g = p + t (q - p)``,
        ``t = (d - c).(b - a) / |b - a|^2``, ``f = a + t (b - a)`` being the foot of
        ``a + d - c`` on ``u`` (see :meth:`_ratio_point`).  When ``u`` and ``v`` are one
        stated line, ``y = g``."""
        a, b = u
        d2 = self.translate(a, v[0], v[1])
        if self.collinear_known(a, b, *v):  # a zero angle: y is g, on line p q
            f = d2
            if (p, q) == (a, b):
                if y is None:
                    return f
                raise Unsupported("a degenerate similar triangle")
            return self._ratio_point(p, q, a, b, f, y)
        x1 = self.angle_copy(p, q, *((v, u) if reflect else (u, v)))
        f = self.foot(d2, a, b)
        g = f if (p, q) == (a, b) else self._ratio_point(p, q, a, b, f)
        y = y or self.new()
        self.add("collinear", y, p, x1)
        self.add("perpendicular", y, g, p, q)
        return y

    def _ratio_point(self, p: str, q: str, a: str, b: str, f: str, g: str | None = None) -> str:
        """``g = p + t (q - p)`` for ``f = a + t (b - a)``: ``g`` on line ``p q`` with
        ``g f2`` parallel to ``q b2``, ``b2 = p + b - a``, ``f2 = p + f - a``."""
        b2, f2 = self.translate(p, a, b), self.translate(p, a, f)
        g = g or self.new()  # after b2, f2: the problem's order builds g from them
        self.add("collinear", g, p, q)
        self.add("parallel", g, f2, q, b2)
        return g

    def angle_arc(self, a: str, b: str, u: tuple[str, str], v: tuple[str, str]) -> str:
        """A point ``y`` with ``angle(y a, y b) = angle(u, v)``: the arc through a, b, y."""
        common = set(u) & set(v)
        if a in u and b in v and len(common) == 1 and not common & {a, b}:
            return common.pop()  # u = (y, a), v = (y, b): y itself
        y = self.new()
        self.add("parallel", y, a, *u)
        self.add("parallel", y, b, *v)
        return y


def _c(kind: str, *args: int) -> Callable:
    """A construction that is a single constraint on the signature's points (by position)."""

    def build(b: _Builder, p: Sequence[str]) -> None:
        b.add(kind, *(p[i] for i in args))

    return build


def _seq(*steps: Callable) -> Callable:
    def build(b: _Builder, p: Sequence[str]) -> None:
        for s in steps:
            s(b, p)

    return build


def _none(b: _Builder, p: Sequence[str]) -> None:
    """A free shape: no constraint."""


def _angle_bisector(b, p):  # x a b c
    b.add("collinear", p[0], p[2], b.bisector_point(p[2], p[1], p[3]))


def _angle_mirror(b, p):  # x a b c: line bx is the mirror of ba in bc
    f = b.foot(p[1], p[2], p[3])  # before a2: the problem's order builds a2 from it
    a2 = b.new()
    b.add("midpoint", f, p[1], a2)
    b.add("collinear", p[0], p[2], a2)


def _incenter_at(b, x, a, bb, c):
    b.add("collinear", x, a, b.bisector_point(a, bb, c))
    b.add("collinear", x, bb, b.bisector_point(bb, a, c))


def _incenter(b, p):  # x a b c
    _incenter_at(b, *p)


def _excenter_at(b, x, a, bb, c):  # opposite a: internal at a, external at b
    b.add("collinear", x, a, b.bisector_point(a, bb, c))
    b.add("perpendicular", x, bb, bb, b.bisector_point(bb, a, c))


def _excenter(b, p):
    _excenter_at(b, *p)


def _with_feet(centre: Callable) -> Callable:
    def build(b, p):  # x y z i a b c
        x, y, z, i, a, bb, c = p
        centre(b, i, a, bb, c)
        for f, (u, v) in ((x, (bb, c)), (y, (c, a)), (z, (a, bb))):
            b.add("perpendicular", f, i, u, v)
            b.add("collinear", f, u, v)

    return build


def _centroid(b, p):  # x y z i a b c
    x, y, z, i, a, bb, c = p
    b.add("midpoint", x, bb, c)
    b.add("midpoint", y, c, a)
    b.add("midpoint", z, a, bb)
    b.add("collinear", i, a, x)
    b.add("collinear", i, bb, y)


def _ninepoints(b, p):
    x, y, z, i, a, bb, c = p
    b.add("midpoint", x, bb, c)
    b.add("midpoint", y, c, a)
    b.add("midpoint", z, a, bb)
    b.add("equal_distance", i, x, i, y)
    b.add("equal_distance", i, y, i, z)


def _eqdistance(b, p):  # x a b c: |xa| = |bc|
    x, a, bb, c = p
    through = c if a == bb else bb if a == c else b.translate(a, bb, c)
    b.circle_point(x, a, through)


def _translate_to(x, a, bb, c):
    """``x = a + c - b`` for named ``x``."""

    def build(b, p):
        m = p[a] if p[a] == p[c] else b.midpoint(p[a], p[c])
        b.add("midpoint", m, p[bb], p[x])

    return build


def _reflect(b, p):  # x a b c: mirror of a in line bc
    b.add("midpoint", b.foot(p[1], p[2], p[3]), p[1], p[0])


def _eq_trapezoid(b, p):  # a b c d: d is the mirror of c in the perpendicular bisector of ab
    a, bb, c, d = p
    m = b.midpoint(a, bb)
    f = b.new()
    b.add("perpendicular", m, f, a, bb)
    b.add("parallel", c, f, a, bb)
    b.add("midpoint", f, c, d)


def _eq_quadrangle(b, p):  # a b c d: |da| = |bc|
    a, bb, c, d = p
    b.add("equal_distance", a, d, a, b.translate(a, bb, c))


def _eqdia_quadrangle(b, p):  # a b c d: |db| = |ac|
    a, bb, c, d = p
    b.add("equal_distance", bb, d, bb, b.translate(bb, a, c))


def _triangle12(b, p):  # a b c: |ab| : |ac| = 1 : 2
    a, bb, c = p
    e = b.new()
    b.add("midpoint", bb, a, e)
    b.add("equal_distance", a, c, a, e)


def _trisegment(b, p):  # x y a b
    x, y, a, bb = p
    b.add("midpoint", x, a, y)
    b.add("midpoint", y, x, bb)


def _on_aline(b, p):  # x a b c d e: angle(a x, a b) = angle(d c, d e)
    x, a, bb, c, d, e = p
    b.add("collinear", x, a, b.angle_copy(a, bb, (d, e), (d, c)))


def _on_aline0(b, p):  # x a b c d e f g: angle(a b, c d) = angle(e f, g x)
    x, a, bb, c, d, e, f, g = p
    if {a, bb} == {e, f}:  # angle(ef, cd) = angle(ef, gx): gx is parallel to cd
        b.add("parallel", x, g, c, d)
        return
    if g in (e, f):
        h = f if g == e else e
    else:  # a second point on the line through g parallel to e f
        h = b.new()
        b.add("parallel", h, g, e, f)
    v = (g, h) if {c, d} == {e, f} else (c, d)  # the base line itself: a mirror image
    b.add("collinear", x, g, b.angle_copy(g, h, (a, bb), v))


def _on_aline2(b, p):  # x a b c d e: angle(x a, x b) = angle(d c, d e)
    x, a, bb, c, d, e = p
    b.add("concyclic", a, bb, b.angle_arc(a, bb, (d, c), (d, e)), x)


def _eqangle3(b, p):  # x a b d e f: angle(x a, x b) = angle(d e, d f)
    x, a, bb, d, e, f = p
    b.add("concyclic", a, bb, b.angle_arc(a, bb, (d, e), (d, f)), x)


def _tangent(b, p):  # x y a o b: tangents from a to the circle (o, |ob|)
    x, y, a, o, bb = p
    for t in (x, y):
        b.add("equal_distance", o, t, o, bb)
        b.add("perpendicular", a, t, o, t)


def _simtri(reflect: bool) -> Callable:
    def build(b, p):  # r a b c p q: triangle a b c similar to p q r (reflected)
        r, a, bb, c, pp, q = p
        b.similar(pp, q, (a, bb), (a, c), r, reflect)

    return build


def _contri(reflect: bool) -> Callable:
    def build(b, p):  # q r a b c p: triangle a b c congruent to p q r (reflected)
        q, r, a, bb, c, pp = p
        b.add("equal_distance", pp, q, pp, b.translate(pp, a, bb))
        b.sequence.extend([x for x in b.points if x in b.aux and x not in b.sequence] + [q])
        b.similar(pp, q, (a, bb), (a, c), r, reflect)

    return build


def _eqratio(b, p):  # x a b c d e f g: |ab| / |cd| = |ef| / |gx|
    x, a, bb, c, d, e, f, g = p
    y = b.similar(e, f, (a, bb), (c, d))  # y - e = (f - e)(d - c)/(b - a)
    b.circle_point(x, g, b.translate(g, e, y))


def _rconst(b, p):  # a b c x r: |ab| / |cx| = r, i.e. |cx| = |ab| / r
    a, bb, c, x, r = p
    b.circle_point(x, c, b.scaled(c, a, bb, 1 / Fraction(*_fraction(r, b.location))))


def _rconst2(b, p):  # x a b r: |ax| / |bx| = r, the Apollonius circle
    x, a, bb, r = p
    k = Fraction(*_fraction(r, b.location))
    if k == 1:
        b.add("equal_distance", x, a, x, bb)
        return
    # a + t (b - a) with t = k / (1 + k) and k / (k - 1) divide ab in the ratio k (inside
    # and outside): the circle on them as a diameter
    inner, outer = k / (1 + k), k / (k - 1)
    b.circle_point(x, b.scaled(a, a, bb, (inner + outer) / 2), b.scaled(a, a, bb, inner))


def _lconst(b, p):  # x a l: |ax| = l units
    x, a, length = p
    b.circle_point(x, a, b.scaled(a, *b.unit(), Fraction(*_fraction(length, b.location))))


def _right_angles(text: str, loc) -> int | None:
    """An angle ``m pi/n``, ``m pi`` or ``R o`` / ``R`` (degrees) as a number of right
    angles mod 2, or None when it is not a multiple of a right angle."""
    m = re.fullmatch(r"(\d*)pi(?:/(\d+))?|(\d+)o?", text)
    if m is None:
        raise InputError(f"expected an angle like 1pi/3 or 60o, found {text!r}", loc)
    if m.group(3) is not None:
        t = Fraction(int(m.group(3)), 90)
    else:
        t = Fraction(2 * int(m.group(1) or 1), int(m.group(2) or 1))
    return int(t) % 2 if t.denominator == 1 else None


def _s_angle(b, p):  # a b x y: the angle from line ab to line bx is y
    a, bb, x, angle = p
    k = _right_angles(angle, b.location)
    if k is None:
        raise Unsupported("a fixed angle that is not a multiple of 90 degrees")
    b.add("perpendicular" if k else "collinear", *((x, bb, a, bb) if k else (x, a, bb)))


def _l2const(b, p):  # x a l: |ax|^2 = l units^2
    x, a, square = p
    m, n = _fraction(square, b.location)
    root = (math.isqrt(m), math.isqrt(n))
    if root[0] ** 2 != m or root[1] ** 2 != n:
        raise Unsupported("a length that is not rational")
    b.circle_point(x, a, b.scaled(a, *b.unit(), Fraction(*root)))


def _square_rest(b, p, a, bb, x, y):
    """Given a b x with x = b + rot(b - a): y = a + x - b."""
    b.add("perpendicular", p[a], p[bb], p[bb], p[x])
    b.add("equal_distance", p[a], p[bb], p[bb], p[x])
    _translate_to(y, a, bb, x)(b, p)


# name -> (signature length, outputs in the signature, builder).  The signature is that of
# ag_defs.txt (and Newclid's definitions); its first ``outputs`` points are the new ones.
CONSTRUCTIONS: dict[str, tuple[int, int, Callable]] = {
    "angle_bisector": (4, 1, _angle_bisector),
    "angle_mirror": (4, 1, _angle_mirror),
    "circle": (4, 1, _seq(_c("equal_distance", 0, 1, 0, 2), _c("equal_distance", 0, 2, 0, 3))),
    "circumcenter": (
        4,
        1,
        _seq(_c("equal_distance", 0, 1, 0, 2), _c("equal_distance", 0, 2, 0, 3)),
    ),
    "eq_quadrangle": (4, 4, _eq_quadrangle),
    "eq_trapezoid": (4, 4, _eq_trapezoid),
    "eq_triangle": (
        3,
        1,
        _seq(_c("equal_distance", 0, 1, 1, 2), _c("equal_distance", 0, 2, 1, 2)),
    ),
    "eqdia_quadrangle": (4, 4, _eqdia_quadrangle),
    "eqdistance": (4, 1, _eqdistance),
    "foot": (4, 1, _seq(_c("perpendicular", 0, 1, 2, 3), _c("collinear", 0, 2, 3))),
    "free": (1, 1, _none),
    "incenter": (4, 1, _incenter),
    "incenter2": (7, 4, _with_feet(_incenter_at)),
    "excenter": (4, 1, _excenter),
    "excenter2": (7, 4, _with_feet(_excenter_at)),
    "centroid": (7, 4, _centroid),
    "ninepoints": (7, 4, _ninepoints),
    "intersection_cc": (
        4,
        1,
        _seq(_c("equal_distance", 1, 3, 1, 0), _c("equal_distance", 2, 3, 2, 0)),
    ),
    "intersection_lc": (4, 1, _seq(_c("collinear", 0, 1, 3), _c("equal_distance", 2, 3, 2, 0))),
    "intersection_ll": (5, 1, _seq(_c("collinear", 0, 1, 2), _c("collinear", 0, 3, 4))),
    "intersection_lp": (6, 1, _seq(_c("collinear", 0, 1, 2), _c("parallel", 3, 0, 4, 5))),
    "intersection_lt": (6, 1, _seq(_c("collinear", 0, 1, 2), _c("perpendicular", 0, 3, 4, 5))),
    "intersection_pp": (7, 1, _seq(_c("parallel", 0, 1, 2, 3), _c("parallel", 0, 4, 5, 6))),
    "intersection_tt": (
        7,
        1,
        _seq(_c("perpendicular", 0, 1, 2, 3), _c("perpendicular", 0, 4, 5, 6)),
    ),
    "iso_triangle": (3, 3, _c("equal_distance", 0, 1, 0, 2)),
    "lc_tangent": (3, 1, _c("perpendicular", 1, 0, 1, 2)),
    "midpoint": (3, 1, _c("midpoint", 0, 1, 2)),
    "mirror": (3, 1, _c("midpoint", 2, 1, 0)),
    "nsquare": (3, 1, _seq(_c("equal_distance", 0, 1, 1, 2), _c("perpendicular", 0, 1, 1, 2))),
    "psquare": (3, 1, _seq(_c("equal_distance", 0, 1, 1, 2), _c("perpendicular", 0, 1, 1, 2))),
    "on_aline": (6, 1, _on_aline),
    "on_aline2": (6, 1, _on_aline2),
    "on_bline": (3, 1, _c("equal_distance", 0, 1, 0, 2)),
    "on_circle": (3, 1, _c("equal_distance", 1, 0, 1, 2)),
    "on_line": (3, 1, _c("collinear", 0, 1, 2)),
    "on_opline": (3, 1, _c("collinear", 0, 1, 2)),
    "on_pline": (4, 1, _c("parallel", 0, 1, 2, 3)),
    "on_tline": (4, 1, _c("perpendicular", 0, 1, 2, 3)),
    "orthocenter": (
        4,
        1,
        _seq(_c("perpendicular", 0, 1, 2, 3), _c("perpendicular", 0, 2, 1, 3)),
    ),
    "parallelogram": (4, 1, _translate_to(3, 0, 1, 2)),
    "pentagon": (5, 5, _none),
    "quadrangle": (4, 4, _none),
    "r_trapezoid": (4, 4, _seq(_c("parallel", 0, 1, 2, 3), _c("perpendicular", 0, 1, 0, 3))),
    "r_triangle": (3, 3, _c("perpendicular", 0, 1, 0, 2)),
    "rectangle": (4, 4, _seq(_c("perpendicular", 0, 1, 1, 2), _translate_to(3, 0, 1, 2))),
    "reflect": (4, 1, _reflect),
    "risos": (3, 3, _seq(_c("perpendicular", 0, 1, 0, 2), _c("equal_distance", 0, 1, 0, 2))),
    "segment": (2, 2, _none),
    "shift": (4, 1, _translate_to(0, 1, 3, 2)),
    "square": (4, 2, lambda b, p: _square_rest(b, p, 0, 1, 2, 3)),
    "isquare": (4, 4, lambda b, p: _square_rest(b, p, 0, 1, 2, 3)),
    "trapezoid": (4, 4, _c("parallel", 0, 1, 2, 3)),
    "triangle": (3, 3, _none),
    "triangle12": (3, 3, _triangle12),
    "trisegment": (4, 2, _trisegment),
    "on_dia": (3, 1, _c("perpendicular", 0, 1, 0, 2)),
    "ieq_triangle": (
        3,
        3,
        _seq(_c("equal_distance", 0, 1, 1, 2), _c("equal_distance", 1, 2, 2, 0)),
    ),
    "eqangle3": (6, 1, _eqangle3),
    "tangent": (5, 2, _tangent),
    "on_circum": (4, 1, _c("concyclic", 1, 2, 3, 0)),
    # Newclid's extra constructions and names for the same loci
    "on_aline0": (8, 1, _on_aline0),
    "between": (3, 3, _c("collinear", 0, 1, 2)),  # c on segment ab: the inequality is moot
    "between_bound": (3, 1, _c("collinear", 0, 1, 2)),  # x on segment ab: likewise
    "test_r20": (4, 4, _seq(_c("midpoint", 0, 1, 3), _c("equal_distance", 0, 2, 0, 1))),
    "test_r25": (5, 5, _seq(_c("midpoint", 4, 0, 1), _c("midpoint", 4, 2, 3))),
    "on_pline0": (4, 1, _c("parallel", 0, 1, 2, 3)),
    "iso_triangle_vertex": (3, 1, _c("equal_distance", 0, 1, 0, 2)),
    "iso_triangle_vertex_angle": (3, 1, _c("equal_distance", 0, 1, 0, 2)),
    "simtri": (6, 1, _simtri(False)),
    "simtrir": (6, 1, _simtri(True)),
    "contri": (6, 2, _contri(False)),
    "contrir": (6, 2, _contri(True)),
    "eqratio": (8, 1, _eqratio),
    "rconst": (5, 1, _rconst),
    "rconst2": (4, 1, _rconst2),
    "lconst": (3, 1, _lconst),
    "l2const": (3, 1, _l2const),
    "s_angle": (4, 1, _s_angle),
}

# constructions whose last argument is a number (a ratio m/n or a length), not a point
NUMERIC_LAST = frozenset({"rconst", "rconst2", "lconst", "l2const", "s_angle"})

# ag_defs.txt constructions not expressible yet, and why (reported, never skipped)
UNSUPPORTED: dict[str, str] = {
    "eqangle2": "a conic locus (angle(ab, ax) = angle(cx, cb)), not a line or circle",
    "2l1c": "circle tangent to two lines and a circle",
    "e5128": "a compound of tangencies (square roots)",
    "3peq": "three-point equal-segment locus (square roots)",
    "trisect": "angle trisection (a cubic)",
    "cc_tangent0": "common tangents of two circles (square roots)",
    "cc_tangent": "common tangents of two circles (square roots)",
}

# goal predicate -> number of points (None: any number >= 3)
_GOAL_ARITY = {
    "coll": None,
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
    "circle": 4,
}


@dataclass(frozen=True)
class Translation:
    """A problem as our configuration and goals (empty when something is unsupported)."""

    problem: Problem
    config: Configuration | None
    goals: tuple[Goal, ...]
    unsupported: tuple[str, ...]
    prefer: tuple[str, ...] = ()
    sequence: tuple[str, ...] = ()  # the problem's construction order, auxiliary points included
    through: frozenset[str] = frozenset()  # auxiliary points that circles are drawn through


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


def _fraction(text: str, loc) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)(?:/(\d+))?", text)
    if m is None or int(m.group(2) or 1) == 0:
        raise InputError(f"expected a positive ratio p/q, found {text!r}", loc)
    return int(m.group(1)), int(m.group(2) or 1)


def simtri_bracket(a, b, c, p, q, r, reflect: bool = False) -> str:
    """``(c - a) / (b - a) = (r - p) / (q - p)`` as complex numbers (conjugated on the right
    when ``reflect``); real and imaginary parts both vanish."""
    k1, k2 = ("J", "J") if reflect else ("I", "I")
    return f"{_ij(a, c, 'I')} {_ij(p, q, k1)} - {_ij(p, r, k2)} {_ij(a, b, 'I')}"


def _goals(term: Term, unit: Callable[[], tuple[str, str]]) -> list[Goal]:
    k, a = term.name, term.args
    loc = term.location
    if k not in _GOAL_ARITY:
        raise Unsupported(f"goal {k}")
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
    if k == "aconst":  # the angle from line ab to line cd: 0 or 90 degrees mod 180
        right = _right_angles(a[4], loc)
        if right is None:
            raise Unsupported("goal aconst")
        return [Goal("perpendicular" if right else "parallel", a[:4], str(term), loc)]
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
_OUTPUT_POSITIONS = {"parallelogram": (3,), "square": (2, 3), "rconst": (3,), "s_angle": (2,)}


def output_positions(name: str) -> tuple[int, ...]:
    """Positions of the new points in the signature of construction ``name``."""
    return _OUTPUT_POSITIONS.get(name, tuple(range(CONSTRUCTIONS[name][1])))


def construction_points(term: Term, outputs: Sequence[str]) -> tuple[str, ...]:
    """The full signature of ``term``: its arguments, with the outputs inserted when omitted."""
    n, _k, _ = CONSTRUCTIONS[term.name]
    if len(term.args) == n:
        return term.args
    if len(term.args) + len(outputs) == n:
        rest, outs = iter(term.args), iter(outputs)
        where = output_positions(term.name)
        return tuple(next(outs) if i in where else next(rest) for i in range(n))
    raise InputError(
        f"{term.name} takes {n} points ({n - len(outputs)} without the outputs), "
        f"got {len(term.args)}",
        term.location,
    )


def translate(problem: Problem) -> Translation:
    """Our configuration and goals for ``problem``; ``unsupported`` names what we cannot
    express (then ``config`` is None)."""
    b = _Builder()
    missing: list[str] = []
    for clause in problem.clauses:
        for o in clause.outputs:
            if o in b.points and o not in b.aux:
                raise InputError(f"point {o} is constructed twice", clause.location)
        for term in clause.terms:
            b.location = term.location
            if term.name in UNSUPPORTED or term.name not in CONSTRUCTIONS:
                missing.append(term.name)
                continue
            pts = construction_points(term, clause.outputs)
            for x in pts[:-1] if term.name in NUMERIC_LAST else pts:
                if x not in b.points and x not in clause.outputs:
                    raise InputError(f"point {x} is used before it is constructed", term.location)
            for o in clause.outputs:
                b.point(o)
            _, k, build = CONSTRUCTIONS[term.name]
            if build is _none:
                b.free.extend(pts)
            try:
                build(b, pts)
            except Unsupported as exc:
                missing.append(f"{term.name} ({exc})")
        for o in clause.outputs:
            b.point(o)
        order = _clause_order(clause, [a for a in b.points if a in b.aux and a not in b.sequence])
        b.sequence.extend(x for x in order if x not in b.sequence)
    goals: list[Goal] = []
    for g in problem.goals:
        if g.name not in _GOAL_ARITY:
            missing.append(f"goal {g.name}")
            continue
        for x in g.args[: {"rconst": 4, "r2const": 4, "aconst": 4, "lconst": 2}.get(g.name)]:
            if x not in b.points or x in b.aux:
                raise InputError(f"goal names an unknown point {x!r}", g.location)
        try:
            goals.extend(_goals(g, b.unit))
        except Unsupported as exc:
            missing.append(str(exc))
    if missing:
        return Translation(problem, None, (), tuple(dict.fromkeys(missing)))
    b.sequence[:0] = [q for q in b.points if q not in b.sequence]  # a unit made by a goal
    for d in b.first:  # build d before c when a and b come first: the bisector is rational
        vertex, a, c = b.ray[d]
        seq = b.sequence
        if c in b.free and max(seq.index(vertex), seq.index(a)) < seq.index(c):
            seq.remove(d)
            seq.insert(seq.index(c), d)
    objects = [GeoObject(n, "point") for n in b.points]
    config = Configuration(2, tuple(objects), tuple(b.cons), tuple(goals), problem.name)
    prefer = [p for p in b.free if p not in b.deferred] + b.first if b.first else []
    return Translation(
        problem,
        config,
        tuple(goals),
        (),
        tuple(dict.fromkeys(prefer)),
        tuple(b.sequence),
        frozenset(b.through),
    )


# shapes whose last output is built from the others through auxiliary points
_LAST_FROM_AUX = {
    "parallelogram",
    "rectangle",
    "square",
    "isquare",
    "shift",
    "eq_trapezoid",
    "eq_quadrangle",
    "eqdia_quadrangle",
    "triangle12",
}


def _clause_order(clause: Clause, aux: list[str]) -> list[str]:
    """The clause's new points in construction order (as the problem builds them)."""
    outs = list(clause.outputs)
    names = {t.name for t in clause.terms}
    if names & {"incenter2", "excenter2"}:  # the centre first, then its feet
        return aux + outs[3:] + outs[:3]
    if names & _LAST_FROM_AUX:
        return outs[:-1] + aux + outs[-1:]
    return aux + outs


def construction_order(config: Configuration, sequence: Sequence[str]) -> list[str]:
    """A full order for :func:`bracketalg.geometry.planner.plan` following the problem's
    construction ``sequence``: each auxiliary line/circle of the normalized configuration is
    inserted once enough of its points (two, three for a circle, one for a line parallel or
    perpendicular to another) and the lines it refers to are placed."""
    norm = config.normalized
    on: dict[str, list[str]] = {}
    partners: dict[str, set[str]] = {}
    for c in norm.constraints:
        if c.kind == "on":
            on.setdefault(c.args[1], []).append(c.args[0])
        elif c.kind in ("parallel", "perpendicular") and len(c.args) == 2:
            partners.setdefault(c.args[0], set()).add(c.args[1])
            partners.setdefault(c.args[1], set()).add(c.args[0])
    order = list(sequence)
    pending = [o.name for o in norm.objects if o.kind != "point"]
    while pending:  # place the object with the earliest spot first (lines before their users)
        pos = {n: i for i, n in enumerate(order)}
        best: tuple[int, str] | None = None
        for name in pending:
            pts = sorted(pos[q] for q in on.get(name, []) if q in pos)
            need = 3 if norm.kind_of(name) == "circle" else 2
            spots = [pts[need - 1] + 1] if len(pts) >= need else []
            placed = [pos[r] for r in partners.get(name, ()) if r in pos]
            if pts and placed:  # through a point, parallel/perpendicular to a placed line
                spots.append(max(pts[0], min(placed)) + 1)
            if spots and (best is None or min(spots) < best[0]):
                best = (min(spots), name)
        if best is None:  # nothing placeable is left: append the rest
            order.extend(pending)
            break
        order.insert(best[0], best[1])
        pending.remove(best[1])
    return order


# ----------------------------------------------------------------------------- proving

STATUSES = ("proved", "refuted", "unsupported", "undecided", "timeout")
_STRENGTH = {"exact": 0, "probabilistic+exact": 1, "probabilistic": 2}


@dataclass(frozen=True)
class ProblemResult:
    """The verdict on one problem.

    ``status``: ``proved`` (every goal holds), ``refuted`` (a goal is false on the generic
    component: with rational rules only, that is a reading error on our side),
    ``unsupported`` (``unsupported`` names the constructions), ``undecided`` (a goal fails at
    a random root of an implicit quadratic rule, which may be the other component, or no
    constructive order was found) or ``timeout``.  ``method`` is the weakest of the goals'.
    """

    name: str
    status: str
    seconds: float
    method: str = ""
    unsupported: tuple[str, ...] = ()
    goals: tuple = ()
    note: str = ""

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "status": self.status,
            "seconds": round(self.seconds, 6),
            "method": self.method,
            "unsupported": list(self.unsupported),
            "goals": [g.to_json() for g in self.goals],
            "note": self.note,
        }


_CUT = "the exact reduction was cut off by the time limit"


def _check_goals(prover, goals, trials, exact, on_fast=None) -> tuple:
    """Every goal checked probabilistically first (``on_fast`` receives those verdicts),
    then (``exact`` not False) reduced exactly; when a time limit
    (:func:`prove_with_timeout`) cuts the exact reductions short, the probabilistic verdicts
    stand -- their ``method`` says so."""
    fast = [prover.check(g, trials=trials, exact=False) for g in goals]
    if exact is False or not all(r.holds for r in fast):
        return tuple(fast)
    if on_fast is not None:
        on_fast(tuple(replace(r, note=f"{r.note}; {_CUT}") for r in fast))
    out = []
    try:
        for g in goals:
            out.append(prover.check(g, trials=trials, exact=exact))
    except _Alarm:
        rest = [replace(r, note=f"{r.note}; {_CUT}") for r in fast[len(out) :]]
        return tuple(out + rest)
    return tuple(out)


def make_prover(tr: Translation, seed: int = 0, attempts: int = 3):
    """A :class:`~bracketalg.geometry.prove.Prover` for the translation: the planner's order
    (trying the preferred points first), else the problem's own construction order.  A
    square root (an implicit rule) exists mod p for about half of the instances: each is
    retried with ``attempts`` seeds before giving up."""
    from bracketalg.errors import InfeasibleError
    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.prove import Prover

    last: InfeasibleError | None = None
    for given in (None, construction_order(tr.config, tr.sequence)):
        for k in range(attempts):
            try:
                pl = plan(
                    tr.config, seed=seed + k, prefer=tr.prefer, order=given, max_backtracks=200
                )
                return Prover(tr.config, seed=seed + k, plan=pl)
            except InfeasibleError as exc:
                last = exc
    raise last  # type: ignore[misc]


def prove_problem(
    problem: Problem,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    progress: Callable[[ProblemResult], None] | None = None,
) -> ProblemResult:
    """Translate ``problem`` and check its goals with :class:`bracketalg.geometry.prove.Prover`.

    ``progress`` receives the provisional (probabilistic) result before the exact reductions.
    """
    import time

    from bracketalg.errors import InfeasibleError

    t0 = time.perf_counter()
    if problem.error:
        return ProblemResult(
            problem.name, "unsupported", 0.0, unsupported=(f"reading error: {problem.error}",)
        )
    tr = translate(problem)
    if tr.unsupported:
        return ProblemResult(
            problem.name, "unsupported", time.perf_counter() - t0, unsupported=tr.unsupported
        )
    if not tr.goals:
        raise InputError(f"problem {problem.name!r} has no goal ('? predicate ...')")
    try:
        prover = make_prover(tr, seed)
    except InfeasibleError as exc:
        return ProblemResult(
            problem.name,
            "undecided",
            time.perf_counter() - t0,
            note=f"no constructive order: {exc}",
        )
    implicit = [n for n, r in prover.reductor.rules.items() if r.kind == "implicit"]
    note = f"implicit (quadratic) rules for {', '.join(implicit)}" if implicit else ""

    def on_fast(fast: tuple) -> None:
        if progress is not None:
            why = "; ".join(filter(None, (note, _CUT)))
            seconds = time.perf_counter() - t0
            progress(ProblemResult(problem.name, "proved", seconds, "probabilistic", (), fast, why))

    results = _check_goals(prover, tr.goals, trials, exact, on_fast)
    method = max((r.method for r in results), key=_STRENGTH.__getitem__)
    seconds = time.perf_counter() - t0
    if all(r.holds for r in results):
        return ProblemResult(problem.name, "proved", seconds, method, (), results, note)
    if implicit:
        return ProblemResult(
            problem.name,
            "undecided",
            seconds,
            method,
            (),
            results,
            f"a goal fails at a random root of the implicit rules of {', '.join(implicit)}: "
            "that may be the other component",
        )
    return _confirm_in_problem_order(tr, results, seed, trials, exact, t0)


def _confirm_in_problem_order(tr, results, seed, trials, exact, t0) -> ProblemResult:
    """The planner's order may reach a degenerate component of the problem (e.g. two
    perpendicular bisectors that coincide); a refutation stands only in the problem's own
    construction order, which follows its non-degeneracy conditions."""
    import time

    from bracketalg.errors import InfeasibleError
    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.prove import Prover

    name = tr.problem.name
    try:
        pl = plan(tr.config, seed=seed, order=construction_order(tr.config, tr.sequence))
        prover = Prover(tr.config, seed=seed, plan=pl)
    except InfeasibleError as exc:
        return ProblemResult(
            name,
            "undecided",
            time.perf_counter() - t0,
            "",
            (),
            results,
            f"a goal fails in the planner's order, and the problem's order "
            f"is not realizable here ({exc})",
        )
    implicit = [n for n, r in prover.reductor.rules.items() if r.kind == "implicit"]
    again = _check_goals(prover, tr.goals, trials, exact)
    method = max((r.method for r in again), key=_STRENGTH.__getitem__)
    seconds = time.perf_counter() - t0
    if all(r.holds for r in again):
        return ProblemResult(
            name,
            "proved",
            seconds,
            method,
            (),
            again,
            "proved in the problem's construction order (the planner's "
            "order reached a degenerate component)",
        )
    if implicit:
        return ProblemResult(
            name,
            "undecided",
            seconds,
            method,
            (),
            again,
            "a goal fails in both orders, at random roots of implicit rules",
        )
    through = sorted(
        f"{n} (through {y})"
        for n, y in prover.reductor.known.items()
        if y in tr.through and not prover.reductor.rules[n].free
    )
    if through:  # a point fixed by two loci: the auxiliary one may be the intended one
        return ProblemResult(
            name,
            "undecided",
            seconds,
            method,
            (),
            again,
            "a goal fails at the second intersections of "
            f"{', '.join(through)}: the auxiliary point is also on both loci",
        )
    return ProblemResult(
        name,
        "refuted",
        seconds,
        method,
        (),
        again,
        "a goal is false on the generic component of the problem's order",
    )


# ----------------------------------------------------------------------------- benchmarks


class _Alarm(Exception):
    pass


def _on_alarm(signum, frame):
    raise _Alarm


def _prove_soft(problem: Problem, seed: int, soft: float | None, progress=None) -> ProblemResult:
    """``prove_problem`` with a POSIX interval timer after ``soft`` seconds: exact reductions
    still running then give way to the probabilistic verdicts (main thread only)."""
    import signal

    if soft:
        old = signal.signal(signal.SIGALRM, _on_alarm)
        signal.setitimer(signal.ITIMER_REAL, soft)
    try:
        return prove_problem(problem, seed=seed, progress=progress)
    except _Alarm:
        return ProblemResult(problem.name, "timeout", soft or 0.0, note=f"over {soft:.3g} s")
    except InputError as exc:
        return ProblemResult(
            problem.name, "unsupported", 0.0, unsupported=(f"reading error: {exc}",)
        )
    finally:
        if soft:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)


def _child(conn, problem: Problem, seed: int, soft: float | None) -> None:
    conn.send(_prove_soft(problem, seed, soft, lambda r: conn.send(("partial", r))))
    conn.close()


def prove_with_timeout(job: tuple) -> ProblemResult:
    """``prove_problem`` under a wall-clock limit (``job = (problem, timeout, seed)``).

    The problem runs in a forked child that is killed at the limit (flint's C code cannot be
    interrupted otherwise); at 80% of it, a timer inside the child lets the probabilistic
    verdicts stand for exact reductions still running.  No limit: run here.
    """
    import multiprocessing
    import time

    problem, timeout, seed = job
    if not timeout:
        return _prove_soft(problem, seed, None)
    t0 = time.perf_counter()
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(send, problem, seed, 0.8 * timeout))
    child.start()
    send.close()
    partial = None
    try:
        while True:
            left = timeout - (time.perf_counter() - t0)
            if left <= 0 or not recv.poll(left):
                break
            msg = recv.recv()
            if isinstance(msg, ProblemResult):
                return msg
            partial = msg[1]
    except EOFError:  # the child died without a final answer (e.g. out of memory)
        pass
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        recv.close()
    if partial is not None:  # the probabilistic verdicts (their time); the exact one unfinished
        return replace(partial, note=f"{partial.note} (stopped at {timeout:g} s)")
    return ProblemResult(
        problem.name, "timeout", time.perf_counter() - t0, note=f"over {timeout:g} s"
    )


def bench_problems(
    problems: Sequence[Problem], *, timeout: float | None = 10.0, seed: int = 0, executor=None
) -> list[ProblemResult]:
    """Every problem's result, in file order (``executor``: any ``concurrent.futures``
    executor; serial by default)."""
    from bracketalg.parallel import map_unordered

    out: list[ProblemResult | None] = [None] * len(problems)
    jobs = [(p, timeout, seed) for p in problems]
    for i, res in map_unordered(prove_with_timeout, jobs, executor):
        out[i] = res
    return out  # type: ignore[return-value]


def summarize(results: Sequence[ProblemResult]) -> dict:
    """Counts by status, the unsupported constructions (name -> problems), and the median
    and maximum seconds of the proved problems."""
    import statistics

    counts = {s: sum(r.status == s for r in results) for s in STATUSES}
    missing: dict[str, int] = {}
    for r in results:
        for u in r.unsupported:
            missing[u] = missing.get(u, 0) + 1
    times = [r.seconds for r in results if r.status == "proved"]
    return {
        "problems": len(results),
        **counts,
        "unsupported_constructions": dict(sorted(missing.items(), key=lambda kv: -kv[1])),
        "median_seconds": statistics.median(times) if times else None,
        "max_seconds": max(times) if times else None,
    }
