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
Fixed angles (``s_angle``, ``aconst``, ``acompute``, ``aequation``) are free angles (an
identity in them holds at their real values) or, for multiples of 15 degrees, exact angles
read off an auxiliary frame with the plane's orientation and ``sqrt 3`` (for multiples of 36
degrees: a regular-pentagon frame, ``sqrt 5`` and ``sin 36``; :class:`_Angles`).
Constructions we cannot express (trisections, common tangents, ...) are reported by name in
:attr:`Translation.unsupported`.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path

from bracketalg.errors import InfeasibleError, InputError, SourceLocation
from bracketalg.geometry.config import Configuration, Constraint, GeoObject, Goal
from bracketalg.geometry.goals import is_inequality_goal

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
        # x -> (v, a, theta): x = v + e^{i theta} (a - v), drawn as a rotation (_rotated)
        self.rotations: dict[str, tuple[str, str, Fraction]] = {}
        self.angles = _Angles(self)  # fixed angles: free ones, or the exact frame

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

    def equal_known(self, s: tuple[str, str], t: tuple[str, str]) -> bool:
        """``|s| = |t|`` by a chain of stated ``equal_distance`` constraints (and of the
        radii of :attr:`rotations`)."""
        stated = [c.args for c in self.cons if c.kind == "equal_distance"]
        stated += [(v, x, v, a) for x, (v, a, _) in self.rotations.items()]
        reached, todo = {frozenset(s)}, [frozenset(s)]
        while todo:
            u = todo.pop()
            for args in stated:
                pair = (frozenset(args[:2]), frozenset(args[2:]))
                if u in pair:
                    v = pair[1] if pair[0] == u else pair[0]
                    if v not in reached:
                        reached.add(v)
                        todo.append(v)
        return frozenset(t) in reached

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
        if key not in self._bisector and self.equal_known((b, a), (b, c)):
            self._bisector[key] = self.midpoint(a, c)  # |ba| = |bc|: d is c itself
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


def _on_diameter(b, x, a, c):
    """Angle ``a x c`` is right: ``x`` on the circle with diameter ``a c`` (a circle, not two
    perpendicular lines through the unknown ``x``, which the planner cannot build before
    ``x``)."""
    m = b.midpoint(a, c)
    b.add("equal_distance", m, x, m, a)


def _on_dia(b, p):  # x a b
    _on_diameter(b, *p)


def _tangent(b, p):  # x y a o b: tangents from a to the circle (o, |ob|)
    x, y, a, o, bb = p
    for t in (x, y):
        b.add("equal_distance", o, t, o, bb)
        _on_diameter(b, t, a, o)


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


def _eqratio6(b, p):  # x a c e f g h: |ax| / |cx| = |ef| / |gh|
    """The Apollonius circle of ``a, c`` for the ratio ``k = |ef| / |gh|`` (a line when the
    segments are one): with ``C = c - a``, ``E = f - e``, ``G = h - g`` as complex numbers,
    ``z = a + C E / (E + G)`` and ``z' = a + C E / (E - G)`` are on it (``z - c = -C G /
    (E + G)``, so ``|za| / |zc| = |E| / |G|``), and its centre is on line ``a c``: all
    rational, although ``k`` is not.  When ``e f g h`` are on one stated line, ``E / (E + G)``
    is real and ``z, z'`` divide ``a c`` (intercept theorem); when ``E - G`` is ``+-C`` by the
    names, ``z' = a +- E``."""
    x, a, c, e, f, g, h = p
    if {e, f} == {g, h}:
        b.add("equal_distance", x, a, x, c)
        return
    zs = []
    for sign, top in ((1, b.translate(f, g, h)), (-1, b.translate(f, h, g))):  # e + E +- G
        direct = _parallel_by_names((e, f), (g, h), sign, (a, c))
        if direct is not None:  # E +- G = direct * C: z = a + direct * E
            zs.append(b.translate(a, e, f) if direct > 0 else b.translate(a, f, e))
        elif b.collinear_known(e, f, g, h):
            zs.append(b._ratio_point(a, c, e, top, f))
        else:
            zs.append(b.similar(a, c, (e, top), (e, f)))
    o = b.new()
    b.add("collinear", o, a, c)
    b.add("equal_distance", o, zs[0], o, zs[1])
    b.circle_point(x, o, zs[0])


def _parallel_by_names(u, v, sign, w) -> int | None:
    """``s`` when ``(u1 - u0) + sign (v1 - v0) = s (w1 - w0)`` holds by the names alone
    (a shared endpoint cancels), else None."""
    (e, f), (g, h) = u, v
    if sign < 0:
        g, h = h, g
    if f == g:
        rest = (e, h)  # f - e + h - f = h - e
    elif e == h:
        rest = (g, f)  # f - e + e - g = f - g
    else:
        return None
    return 1 if rest == tuple(w) else -1 if rest == tuple(reversed(w)) else None


def _between(b, p):  # x a b: x inside segment a b
    """``x`` is the foot on ``a b`` of a point ``q`` of the circle on the diameter ``a b``: a
    rational parametrization (by the slope of ``a q``) whose real points are exactly the
    points of the segment, so that sign goals see the inequality (``|ax| |xb| = |qx|^2``)."""
    x, a, bb = p
    q = b.new()
    b.add("perpendicular", q, a, q, bb)
    b.add("perpendicular", x, q, a, bb)
    b.add("collinear", x, a, bb)


def _cc_tangents(b, p, internal: bool) -> None:  # x y z i o a w b
    """Common tangents ``x y`` and ``z i`` of the circles ``(o, |oa|)`` and ``(w, |wb|)``.

    A free ``b`` is placed last: ``x`` on the first circle, ``y`` the foot of ``w`` on the
    tangent at ``x``, ``b`` on the circle ``(w, |wy|)`` and ``z i`` the mirror image of
    ``x y`` in ``o w`` -- all rational (either pair: the sense is not polynomial).  Else the
    radii are fixed and the tangents go through the homothety centre ``h``:
    ``q = w + (r_w / r_o)(a - o)`` (``-`` for the internal pair) is on the line through ``w``
    parallel to ``o a`` and on the circle ``(w, |wb|)``, on the ray from ``w`` through
    ``w +- (a - o)``; ``h = ow . aq``; ``x, z`` are the points of contact of the tangents from
    ``h`` (the circle ``(o, |oa|)`` meets the circle on the diameter ``h o``) and ``y, i``
    their images (``wy // ox`` on ``h x``): one square root each for ``q`` and ``x``, as the
    tangent direction needs ``r_o r_w``."""
    x, y, z, i, o, a, w, bb = p
    if bb in b.free:
        b.add("equal_distance", o, x, o, a)
        b.add("perpendicular", o, x, x, y)
        b.add("perpendicular", w, y, x, y)
        b.add("equal_distance", w, y, w, bb)
        _reflect(b, (z, x, o, w))
        _reflect(b, (i, y, o, w))
        return
    t = b.translate(w, a, o) if internal else b.translate(w, o, a)
    q = b.new()
    b.add("parallel", w, q, o, a)
    b.add("equal_distance", w, q, w, bb)
    b.ray[q] = (w, bb, t)
    h = b.new()
    b.add("collinear", h, o, w)
    b.add("collinear", h, a, q)
    for u, v in ((x, y), (z, i)):
        b.add("equal_distance", o, u, o, a)
        _on_diameter(b, u, h, o)
        b.add("parallel", w, v, o, u)
        b.add("collinear", v, h, u)


def _cc_tangent(b, p):  # x y z i o a w b: the external common tangents
    _cc_tangents(b, p, internal=False)


def _cc_itangent(b, p):  # x y z i o a w b: the internal common tangents
    _cc_tangents(b, p, internal=True)


def _2l1c(b, p):  # x y z i a b c o: circle (i) tangent to lines ca, cb and to circle (o, a)
    """With ``c`` on the circle ``(o, |oa|)`` (so is ``b``: ``abc`` inscribed), the circle is
    the mixtilinear incircle at ``c``: ``x y`` is the chord through the incentre ``n`` of
    ``abc`` perpendicular to ``c n``, with ``n`` its midpoint; ``i`` on ``c n`` above ``x``;
    ``z`` the second point of the circle on ``q x``, ``q`` the midpoint of the arc ``c a``
    (the second point of the circle on ``b n``) -- rational once ``n`` is built (the bisector
    rays choose the incentre; the other tangent circles are other components).  Else the
    definition's predicates as they are: ``x``, ``y`` the feet of ``i`` on ``c a``, ``c b`` at
    equal distances, ``z`` on the circle ``(o, |oa|)`` and the line ``o i`` at the same
    distance (8 solutions in general, degree 8 over the given points)."""
    x, y, z, i, a, bb, c, o = p
    if b.equal_known((o, a), (o, c)):
        n = b.new()
        _incenter_at(b, n, a, bb, c)
        b.add("collinear", x, a, c)
        b.add("perpendicular", x, n, c, n)
        b.add("midpoint", n, x, y)
        b.add("collinear", i, c, n)
        b.add("perpendicular", i, x, a, c)
        q = b.new()
        b.add("collinear", q, bb, n)
        b.add("equal_distance", o, q, o, a)
        b.add("collinear", z, q, x)
        b.add("equal_distance", o, z, o, a)
        return
    for f, u in ((x, a), (y, bb)):  # the feet on the two lines
        b.add("collinear", f, u, c)
        b.add("perpendicular", i, f, u, c)
    b.add("equal_distance", i, x, i, y)
    b.add("collinear", z, o, i)  # the tangency point: on the line of centres
    b.add("equal_distance", o, z, o, a)
    b.add("equal_distance", i, z, i, y)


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
    if b._unit is None and Fraction(*_fraction(length, b.location)) == 1:
        # the unit is any segment of its length (an isometry of the unit alone: the frame
        # drawn on it depends on its orientation only), so this one: then |ax| = 1 holds
        # and x is free unless the clause constrains it further
        b._unit = (a, x)
        return
    b.circle_point(x, a, b.scaled(a, *b.unit(), Fraction(*_fraction(length, b.location))))


def _ray_degrees(text: str, loc) -> Fraction:
    """An angle ``m pi/n``, ``m pi`` or ``R o`` / ``R`` (degrees) in degrees, mod 360 (the
    counterclockwise turn of a ray)."""
    m = re.fullmatch(r"(-?\d*)pi(?:/(\d+))?|(-?\d+)o?", text)
    if m is None or m.group(2) == "0":
        raise InputError(f"expected an angle like 1pi/3 or 60o, found {text!r}", loc)
    if m.group(3) is not None:
        return Fraction(int(m.group(3))) % 360
    num = {"": 1, "-": -1}.get(m.group(1)) or int(m.group(1))
    return Fraction(180 * num, int(m.group(2) or 1)) % 360


def _angle_degrees(text: str, loc) -> Fraction:
    """:func:`_ray_degrees` mod 180 (the angles between lines are directed and taken mod
    pi)."""
    return _ray_degrees(text, loc) % 180


# tan of the multiples of 15 degrees that are not right angles: (q, a, b) with
# tan = (a + b sqrt 3) / q (the direction q v + (a + b sqrt 3) J v)
_TAN15 = {
    15: (1, 2, -1),
    30: (3, 0, 1),
    45: (1, 1, 0),
    60: (1, 0, 1),
    75: (1, 2, 1),
    105: (1, -2, -1),
    120: (1, 0, -1),
    135: (1, -1, 0),
    150: (3, 0, -1),
    165: (1, -2, 1),
}

# the multiples of 30 degrees in the Eisenstein integers: e^{i psi} is proportional to
# mu = a + c omega (omega = e^{i pi / 3}, omega^2 = omega - 1): (a, c)
_EISENSTEIN = {30: (1, 1), 60: (0, 1), 90: (-1, 2), 120: (-1, 1), 150: (-2, 1)}

Line = tuple[str, str]


@dataclass(frozen=True)
class _Generator:
    """A free angle ``angle(u, v)`` standing for a fixed angle of real value ``value``
    (degrees): an identity in it holds at the real value too."""

    value: Fraction
    u: Line
    v: Line


class _Angles:
    """The fixed angles of one problem (``s_angle``, ``aconst``, ...).

    ``mode="free"``: every angle that is not a right angle is a *free* angle (one per value
    mod 90 degrees; ``150 = 60 + 90`` shares one), so what is proved is an identity in those
    angles, true at their real values; a goal angle is an integer combination of them plus 0
    or 90 degrees (:func:`_angle_goal`).  ``mode="frame"``: multiples of 15 degrees are exact,
    read off one auxiliary frame ``u0, u1, u2 = u0 + J (u1 - u0)`` (a right isosceles
    triangle: the plane's orientation) and ``y = u0 + sqrt 3 (u2 - u0)`` (a quadratic, the
    Galois conjugates ``+-sqrt 3``); other angles stay free, one per value mod 15.  The frame's
    two square roots change nothing: a reflection of the plane swaps ``J`` and ``-J`` with
    every angle negated, and ``sqrt 3 -> -sqrt 3`` is a field automorphism over the free
    parameters, so a goal (written in the frame) holds on one choice of the roots iff on all.
    When every exact angle is a multiple of 30 degrees (``fine`` false) the frame is the
    equilateral triangle ``u0, u1, u2`` alone (Eisenstein integers, one square root).
    With ``pentagon`` (the problem's exact angles are multiples of 36 degrees, none of 15)
    multiples of 36 degrees are exact instead, read off ``w_k = u0 + rho^k s`` (``rho =
    e^{i pi / 5}``, :meth:`pentagon`): the frame field is ``Q(cos 36, sin 36)`` over the free
    parameters, of degree 4, whose conjugates ``rho -> rho^{+-1}, rho^{+-3}`` are all real,
    so again a goal written in the frame holds on one choice of the roots iff on all.
    """

    def __init__(
        self, builder: _Builder, mode: str = "free", fine: bool = True, pentagon: bool = False
    ) -> None:
        if mode not in ("free", "frame"):
            raise ValueError(f"unknown angle mode {mode!r}")
        self.b, self.mode = builder, mode
        # multiples of 30 degrees only: the Eisenstein frame (one square root)
        self.pentagon = mode == "frame" and pentagon
        self.eisenstein = mode == "frame" and not fine and not self.pentagon
        self.step = Fraction(
            90 if mode == "free" else 36 if self.pentagon else 30 if self.eisenstein else 15
        )
        self.generators: list[_Generator] = []
        self._memo: dict[tuple, object] = {}
        # the frame's u0, u1 when not the unit: see adopt
        self._base: Line | None = None
        self._apex: str | None = None

    @property
    def used_frame(self) -> bool:
        """Whether the frame or a rotation was drawn."""
        return bool(self._memo)

    def _once(self, key: tuple, make: Callable[[], object]):
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def adopt(self, base: Line, apex: str | None = None) -> bool:
        """Draw the Eisenstein or pentagon frame on the problem's own points: ``u0, u1 =
        base`` and, when given, ``u2 = apex`` (Eisenstein: which the caller builds as ``u0 +
        omega (u1 - u0)``), if no frame is drawn yet.  Any base serves (a rotation does not
        depend on the frame's position, size or direction, only on its orientation, either
        one), and rotations of ``u1`` about ``u0`` are then of degree one in the frame
        (:func:`_rotated`)."""
        if not (self.eisenstein or self.pentagon and apex is None) or ("frame",) in self._memo:
            return False
        self._base, self._apex = base, apex
        self.frame()
        return True

    def frame(self) -> tuple[str, str, str]:
        """``u0, u1`` (the numeric unit, or the base of :meth:`adopt`) and ``u2 = u0 + J (u1
        - u0)``, either orientation; in the Eisenstein frame ``u2 = u0 + omega (u1 - u0)``,
        ``omega = e^{+-i pi / 3}`` (the apex of an equilateral triangle: one irreducible
        quadratic, its two roots Galois conjugate)."""

        def make():
            u0, u1 = self._base or self.b.unit()
            u2 = self._apex or self.b.new()
            if self.eisenstein:
                self.b.add("equal_distance", u2, u0, u0, u1)
                self.b.add("equal_distance", u2, u1, u0, u1)
            else:
                self.b.add("perpendicular", u2, u0, u0, u1)
                self.b.add("equal_distance", u0, u2, u0, u1)
            return u0, u1, u2

        return self._once(("frame",), make)

    def root3(self) -> str:
        """``y = u0 + lambda (u2 - u0)`` with ``lambda^2 = 3``: on line ``u0 u2`` with
        ``|u1 y| = 2 |u0 u1|`` (``far = u0 + 3 (u1 - u0)``, also a point of the 30 degrees
        direction)."""

        def make():
            u0, u1, u2 = self.frame()
            far = self.b.scaled(u0, u0, u1, Fraction(3))
            y = self.b.new()
            self.b.add("collinear", y, u0, u2)
            self.b.add("equal_distance", u1, y, u1, far)
            return y

        return self._once(("root3",), make)

    def golden(self) -> str:
        """``g = u0 + c s`` on line ``u0 u1`` with ``|m g| = |m u2|`` (``m`` the midpoint of
        ``u0 u1``): ``(c - 1/2)^2 = 5/4``, so ``c = 2 cos 36`` or ``2 cos 108`` degrees."""

        def make():
            u0, u1, u2 = self.frame()
            m = self.b.midpoint(u0, u1)  # first: the problem's order
            g = self.b.new()
            self.b.add("collinear", g, u0, u1)
            self.b.add("equal_distance", m, g, m, u2)
            return g

        return self._once(("golden",), make)

    @property
    def base(self) -> Line | None:
        """The frame's ``u0, u1`` when :meth:`adopt` drew it on the problem's points."""
        return self._base if ("frame",) in self._memo else None

    def power(self, k: int, into: str | None = None) -> str:
        """``w_k = u0 + rho^k s`` (``k`` from 0 to 4): ``w1`` on the circle of centre ``u0``
        through ``u1`` above the midpoint of ``u0 g`` (``rho + 1 / rho = c``), then
        ``w_{k+1} = c w_k - w_{k-1}`` (``c w_k`` by a parallel, :meth:`golden`); drawn as the
        point ``into`` when given (and not drawn yet)."""
        u0, u1 = self._base or self.b.unit()
        if k == 0:
            return u1

        def times_c(j: int) -> str:  # u0 + c (w_j - u0)
            if j == 0:
                return self.golden()
            w, g = self.power(j), self.golden()  # first: the problem's order
            p = self.b.new()
            self.b.add("collinear", p, u0, w)
            self.b.add("parallel", p, g, w, u1)
            return p

        def make():
            if k == 1:
                h = self.b.midpoint(u0, self.golden())  # first: the problem's order
                w = into or self.b.new()
                self.b.add("perpendicular", w, h, u0, u1)
                self.b.add("equal_distance", u0, w, u0, u1)
                return w
            if into is not None:
                _translate_to(0, 1, 2, 3)(self.b, (into, times_c(k - 1), self.power(k - 2), u0))
                return into
            return self.b.translate(times_c(k - 1), self.power(k - 2), u0)

        return self._once(("power", k), make)

    def basis(self) -> tuple[str, str, str]:
        """``u0, u1`` and the second basis point of the plane's rotations: ``u2`` (``J s`` or
        ``omega s``), or ``w1`` (``rho s``) in the pentagon frame."""
        u0, u1, u2 = self.frame()
        return (u0, u1, self.power(1)) if self.pentagon else (u0, u1, u2)

    def root3_turned(self) -> str:
        """``w = u0 + lambda (u1 - u0)``: on line ``u0 u1``, ``y w`` parallel to ``u2 u1``."""

        def make():
            u0, u1, u2 = self.frame()
            w = self.b.new()
            self.b.add("collinear", w, u0, u1)
            self.b.add("parallel", w, self.root3(), u1, u2)
            return w

        return self._once(("root3_turned",), make)

    def _combination(self, coefficients: Sequence[int]) -> str:
        """``u0 + c1 s + c2 J s + c3 lambda s + c4 lambda J s`` (``s = u1 - u0``, ``J s =
        u2 - u0``) by rational multiples (:meth:`_Builder.scaled`)."""
        u0, u1, u2 = self.frame()
        axes = [lambda: u1, lambda: u2, self.root3_turned, self.root3]
        point = u0
        for c, axis in zip(coefficients, axes[: len(coefficients)], strict=True):
            if c:
                point = self.b.scaled(point, u0, axis(), Fraction(c))
        return point

    def rotation(self, psi: Fraction) -> tuple[Line, list[tuple[int, Line]]]:
        """``(s, [(c_i, w_i)])``: the vector ``sum c_i w_i = q s + (a + b lambda) J s`` (or
        ``mu s``, :data:`_EISENSTEIN`) at the exact angle ``psi`` from ``s = u1 - u0`` (no new
        point; see :func:`angle_bracket`)."""
        u0, u1, u2 = self.frame()
        if self.pentagon:
            return (u0, u1), [(1, (u0, self.power(int(psi) % 180 // 36)))]
        if self.eisenstein:
            a, c = _EISENSTEIN[int(psi) % 180]
            return (u0, u1), [(a, (u0, u1)), (c, (u0, u2))]
        q, a, c = _TAN15[int(psi) % 180]
        parts = [(q, (u0, u1)), (a, (u0, u2))] + ([(c, (u0, self.root3()))] if c else [])
        return (u0, u1), parts

    def turned(self, psi: Fraction) -> tuple[str, str]:
        """``(u0 + r, u0 + J r)``: the images of ``u1`` and ``u2`` under the rotation (and
        dilation) by the exact angle ``psi`` (not a right angle), ``r = q s + (a + b lambda)
        J s`` for ``tan psi = (a + b sqrt 3) / q``."""
        k = int(psi) % 180

        def make():
            if self.pentagon:  # rho^2: s -> rho^2 s, rho s -> rho^3 s
                return self.power(2), self.power(3)
            if self.eisenstein:  # mu = a + c omega: s -> a s + c t, t -> -c s + (a + c) t
                a, c = _EISENSTEIN[k]
                return self._combination((a, c)), self._combination((-c, a + c))
            q, a, c = _TAN15[k]
            return self._combination((q, a, 0, c)), self._combination((-a, q, -c, 0))

        return self._once(("turned", k), make)

    def turn(self, line: Line, psi: Fraction) -> Line:
        """A line ``(u0, t)`` at the exact angle ``psi`` from ``line``: ``t - u0`` is the image
        of ``line[1] - line[0]`` under the rotation by ``psi``, an affine map of the frame
        (``u1 -> u0 + r``, ``u2 -> u0 + J r``; in the basis :meth:`basis`) drawn with
        parallels only."""
        if self.pentagon and int(psi) % 180 != 72:
            # by turns of 72 degrees (n 72 = psi mod 180 for n = 3, 1, 4, 2): for rho^3 the
            # line u2 e below would be parallel to s, for rho the point d would be u2
            return self.turn(self.turn(line, Fraction(72)), psi - 72)
        u0, u1, u2 = self.basis()
        o, p = line
        if line == (u0, u1):  # p - o = s: its image r (no axes: they would be u1 and u0)
            return u0, self.turned(psi)[0]

        def axes():  # p - o = alpha s + beta J s: the points u0 + alpha s, u0 + beta J s
            moved = self.b.translate(u0, o, p)
            f1, f2 = self.b.new(), self.b.new()
            self.b.add("collinear", f1, u0, u1)
            self.b.add("parallel", f1, moved, u0, u2)
            self.b.add("collinear", f2, u0, u2)
            self.b.add("parallel", f2, moved, u0, u1)
            return f1, f2

        def make():
            f1, f2 = self._once(("axes", line), axes)
            d, e = self.turned(psi)
            g1, g2 = self.b.new(), self.b.new()  # u0 + alpha r, u0 + beta J r
            self.b.add("collinear", g1, u0, d)
            self.b.add("parallel", g1, f1, u1, d)
            self.b.add("collinear", g2, u0, e)
            self.b.add("parallel", g2, f2, u2, e)
            return u0, self.b.translate(g1, u0, g2)

        return self._once(("turn", line, int(psi) % 180), make)

    def turn_factor(self, theta: Fraction) -> int | None:
        """The real ``kappa`` with :meth:`turn` by ``theta mod 180`` drawing ``kappa e^{i
        theta} (p - o)``, ``theta`` the counterclockwise turn of a ray (degrees mod 360), when
        ``kappa`` is rational; None otherwise (then a rotation by ``theta`` is no affine map
        of the frame).  Eisenstein frame: ``mu = omega, omega^2`` at 60, 120 degrees (unit);
        the 15-degree frame: ``1 +- lambda J = 2 e^{+-i 60}``; pentagon frame: ``rho^{2n}``
        (:meth:`turn` by ``n`` turns of 72 degrees), ``rho^{2n - m} = +-1`` at ``theta = 36
        m`` degrees.  (The roots ``lambda``, ``omega``, ``rho`` are read as their first
        conjugates: a goal holds on one choice iff on all, see the class.)"""
        if self.mode != "frame" or theta % 90 == 0 or theta % self.step:
            return None
        psi, m = int(theta) % 180, int(theta) % 360
        sign = 1 if m < 180 else -1
        if self.pentagon:
            n = 3 * (m // 36) % 5  # 2 n = m mod 5
            return -1 if (2 * n - m // 36) // 5 % 2 else 1
        if psi not in (60, 120):
            return None
        if self.eisenstein:
            return sign
        return 2 * sign if psi == 60 else -2 * sign

    def exact(self, theta: Fraction) -> bool:
        return theta % self.step == 0 or theta % 90 == 0

    def split(self, theta: Fraction, avoid: str | None = None) -> tuple[int | None, Fraction]:
        """``theta = generators[j] + psi`` with ``psi`` a multiple of ``step``: ``(j, psi)``;
        ``(None, theta)`` when ``theta`` is exact or has no generator yet (a generator drawn
        through the point ``avoid`` does not count: it cannot define that point)."""
        if not self.exact(theta):
            for j, g in enumerate(self.generators):
                if avoid not in g.u + g.v and (theta - g.value) % self.step == 0:
                    return j, (theta - g.value) % 180
        return None, theta

    def rotate(self, line: Line, psi: Fraction) -> Line:
        """A line through ``line[0]`` at the exact angle ``psi`` from ``line``."""
        k = int(psi) % 180
        if k == 0:
            return line

        if k != 90:
            return self.turn(line, psi)

        def make():
            o, p = line
            q = self.b.new()
            self.b.add("perpendicular", q, o, o, p)
            return o, q

        return self._once(("rotate", line, k), make)

    def reference(self, theta: Fraction, avoid: str | None = None) -> tuple[Line, Line] | None:
        """Two lines at the free angle ``theta`` (a generator, turned by an exact angle), or
        None when ``theta`` needs a new generator."""
        j, psi = self.split(theta, avoid)
        if j is None:
            return None
        g = self.generators[j]
        return g.u, self.rotate(g.v, psi)

    def line_at(self, vertex: str, base: str, theta: Fraction, new: str) -> Line | None:
        """A line parallel to the one through ``vertex`` at the angle ``theta`` from line
        ``vertex base``, for the new point ``new`` (exact angles: by :meth:`turn`; free ones:
        an angle copy); None when ``theta`` needs a new generator."""
        if self.exact(theta) and theta % 90:
            return self.turn((vertex, base), theta)
        ref = self.reference(theta, new)
        return None if ref is None else (vertex, self.b.angle_copy(vertex, base, *ref))

    def describe(self) -> tuple[str, ...]:
        return tuple(
            f"{g.value}o as angle({' '.join(g.u)}, {' '.join(g.v)})" for g in self.generators
        )


def _s_angle(b, p):  # a b x y: the directed angle from line ab to line bx is y
    a, bb, x, angle = p
    theta = _angle_degrees(angle, b.location)
    if a in b.rotations and b.rotations[a][0] == bb:  # a = R_phi(base) about b: from line b base
        a, theta = b.rotations[a][1], (theta + b.rotations[a][2]) % 180
    if theta % 90 == 0:
        b.add("perpendicular" if theta else "collinear", *((x, bb, a, bb) if theta else (x, a, bb)))
        return
    line = b.angles.line_at(bb, a, theta, x)
    if line is None:  # a new free angle: the line bx itself (no constraint)
        b.angles.generators.append(_Generator(theta, (bb, a), (bb, x)))
    elif line[0] == bb:
        b.add("collinear", x, *line)
    else:
        b.add("parallel", x, bb, *line)


def _circle_of(term: Term, p: Sequence[str]) -> tuple[str, str, str] | None:
    """``(x, centre, through)`` when ``term`` (signature ``p``) puts its output ``x`` on the
    circle of ``centre`` through a named point."""
    if term.name == "on_circle":
        return p[0], p[1], p[2]
    if term.name == "eqdistance" and p[1] in p[2:]:  # |xa| = |a c| or |c a|
        return p[0], p[1], p[3] if p[2] == p[1] else p[2]
    return None


def _rotation_terms(b: _Builder, clause: Clause) -> tuple[int, int, tuple] | None:
    """``(i, j, rotation)`` when term ``i`` is ``s_angle a v x theta`` and term ``j`` puts
    ``x`` on the circle of centre ``v`` through a point at the distance ``|va|``, with the
    rotation about ``v`` by ``theta`` drawn exactly (:func:`_rotation`): then ``x`` is the
    image of ``a`` under it (the ray reading of ``s_angle``: its line meets the circle there
    and at the mirror point ``2 v - x``, the other branch, which is dropped)."""
    if len(clause.outputs) != 1 or len(clause.terms) != 2:
        return None
    sides = []
    for term in clause.terms:
        if term.name not in CONSTRUCTIONS or term.name in UNSUPPORTED:
            return None
        sides.append(construction_points(term, clause.outputs))
    for i, j in ((0, 1), (1, 0)):
        circle = _circle_of(clause.terms[j], sides[j])
        if clause.terms[i].name != "s_angle" or circle is None:
            continue
        a, v, x, angle = sides[i]
        if circle[:2] != (x, v) or not b.equal_known((v, circle[2]), (v, a)):
            continue
        rotation = _rotation(b, a, v, _ray_degrees(angle, clause.terms[i].location))
        if rotation is not None:
            return i, j, rotation
    return None


def _rotation(b: _Builder, a: str, v: str, theta: Fraction) -> tuple | None:
    """``(base, total, kappa)``: the image of ``a`` under the rotation about ``v`` by
    ``theta`` is that of ``base`` by ``total`` (composed with the rotation that drew ``a``,
    so that a chain of rotations stays of low degree), drawn as the point reflection in
    ``v`` (``total`` 180 degrees, ``kappa`` None) or by the frame's turn (``kappa``,
    :meth:`_Angles.turn_factor`); None when it is not exact (or the identity)."""
    base, total = a, theta % 360
    if a in b.rotations and b.rotations[a][0] == v:
        base, total = b.rotations[a][1], (total + b.rotations[a][2]) % 360
    if total == 180:
        return base, total, None
    kappa = b.angles.turn_factor(total) if total else None
    return None if kappa is None else (base, total, kappa)


def _rotated(b: _Builder, v: str, x: str, rotation: tuple) -> None:
    """``x = v + e^{i theta} (a - v)`` for ``rotation = (a, theta, kappa)``
    (:func:`_rotation`): ``2 v - a``; the apex of the Eisenstein frame adopted on ``(v, a)``
    (60 degrees, no frame yet); ``(1 - p - q) v + p a + q u2`` on that frame (``e^{i theta}
    = p + q omega``); ``w_m`` (or ``2 v - w_{m - 5}``) on the adopted pentagon frame
    (``e^{i theta} = rho^m``, :meth:`_Angles.power`); else ``v + (t - u0) / kappa`` for the
    frame's turn ``t - u0 = kappa e^{i theta} (a - v)`` (:meth:`_Angles.turn`), a
    parallelogram after halving ``t - u0`` when ``|kappa| = 2``."""
    a, theta, kappa = rotation
    ang = b.angles
    b.rotations[x] = (v, a, theta)
    if kappa is None:
        b.add("midpoint", v, a, x)
        return
    apex = theta == 60 and ang.eisenstein
    if ang.adopt((v, a), x if apex else None) and apex:
        return
    m = int(theta) // 36 % 10  # pentagon: e^{i theta} = rho^m, rho^5 = -1
    if ang.pentagon and ang.base == (v, a) and (m > 5 or ("power", m) not in ang._memo):
        if m < 5:
            ang.power(m, x)
        else:
            b.add("midpoint", v, ang.power(m - 5), x)
        return
    if ang.eisenstein and ang.base == (v, a):
        u2 = ang.frame()[2]
        p, q = (kappa * c for c in _EISENSTEIN[int(theta) % 180])
        weights = {v: 1 - p - q, a: p, u2: q}  # two +1 and one -1 (|p|, |q| <= 1)
        plus = [n for n, c in weights.items() for _ in range(max(c, 0))]
        minus = [n for n, c in weights.items() if c < 0]
        _translate_to(0, 1, 2, 3)(b, (x, plus[0], minus[0], plus[1]))
        return
    u0, t = ang.turn((v, a), theta % 180)
    w0, w1 = (u0, t) if kappa > 0 else (t, u0)
    if abs(kappa) == 2:  # (w1 - w0) / 2 = w1 - h, h the midpoint
        w0 = b.midpoint(u0, t)
    elif abs(kappa) != 1:
        raise ValueError(f"no rotation with the factor {kappa}")
    b.add("midpoint", b.midpoint(v, w1), w0, x)


def _eqangle2(b, p):  # x a b c: angle(ab, ax) = angle(cx, cb), a conic through a and c
    x, a, bb, c = p
    t = b.new()  # x on a line through a of free direction, and on its angle copy at c
    b.add("collinear", x, a, t)
    b.add("collinear", x, c, b.angle_copy(c, bb, (a, t), (a, bb)))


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


def _signed_fraction(text: str, loc) -> tuple[int, int]:
    m = re.fullmatch(r"(-?\d+)(?:/(\d+))?", text)
    if m is None or int(m.group(2) or 1) == 0:
        raise InputError(f"expected a coefficient p/q, found {text!r}", loc)
    return int(m.group(1)), int(m.group(2) or 1)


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
    "on_dia": (3, 1, _on_dia),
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
    "between": (3, 3, _between),
    "between_bound": (3, 1, _between),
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
    "eqratio6": (7, 1, _eqratio6),
    "cc_tangent": (8, 4, _cc_tangent),
    "cc_itangent": (8, 4, _cc_itangent),
    "2l1c": (8, 4, _2l1c),
    "rconst": (5, 1, _rconst),
    "rconst2": (4, 1, _rconst2),
    "lconst": (3, 1, _lconst),
    "l2const": (3, 1, _l2const),
    "s_angle": (4, 1, _s_angle),
    "eqangle2": (4, 1, _eqangle2),
}

# constructions whose last argument is a number (a ratio m/n or a length), not a point
NUMERIC_LAST = frozenset({"rconst", "rconst2", "lconst", "l2const", "s_angle"})

# ag_defs.txt constructions not expressible yet, and why (reported, never skipped)
UNSUPPORTED: dict[str, str] = {
    "e5128": "a compound of tangencies (square roots)",
    "3peq": "three-point equal-segment locus (square roots)",
    "trisect": "angle trisection (a cubic)",
    "cc_tangent0": "common tangents of two circles (square roots)",
}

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
    # angle goals: (index in goals, candidate goals), one of which is chosen by choose_goals
    choices: tuple[tuple[int, tuple[Goal, ...]], ...] = ()
    free_angles: tuple[str, ...] = ()  # fixed angles read as free ones: a failure is no refutation
    # the problem's order first (the angle frame's parallels: the planner's own order tends
    # to build them from the wrong end, and fails after its backtracks)
    problem_order_first: bool = False
    rays: tuple[tuple[str, str, str, str], ...] = ()  # (d, b, a, c): bisector point d on ray b c
    # points drawn as rotations by the frame (not point reflections): rational, see _rotated
    rotations: tuple[str, ...] = ()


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


def translate(problem: Problem, angles: str = "free") -> Translation:
    """Our configuration and goals for ``problem``; ``unsupported`` names what we cannot
    express (then ``config`` is None).  ``angles``: how fixed angles are read (``"free"`` or
    ``"frame"``, see :class:`_Angles`)."""
    b = _Builder()
    values = _angle_values(problem)
    fine = any(v % 30 for v in values if v % 15 == 0) or not values
    exact = [v for v in values if v % 90]
    pentagon = any(v % 36 == 0 for v in exact) and not any(v % 15 == 0 for v in exact)
    b.angles = _Angles(b, angles, fine, pentagon)
    missing: list[str] = []
    for clause in problem.clauses:
        for o in clause.outputs:
            if o in b.points and o not in b.aux:
                raise InputError(f"point {o} is constructed twice", clause.location)
        rotation = _rotation_terms(b, clause)
        for i, term in enumerate(clause.terms):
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
            if rotation is not None and i in rotation[:2]:  # both terms: one rotation
                if i == rotation[0]:
                    _rotated(b, pts[1], pts[2], rotation[2])
                continue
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
    choices: list[tuple[int, tuple[Goal, ...]]] = []
    for g in problem.goals:
        if g.name in ("aconst", "acompute", "aequation"):
            b.location = g.location
            try:
                alternatives = _angle_goals(g, b)
            except Unsupported as exc:
                missing.append(f"goal {g.name} ({exc})")
                continue
            if len(alternatives) > 1:
                choices.append((len(goals), tuple(alternatives)))
            goals.append(alternatives[0])
            continue
        if g.name not in _GOAL_ARITY:
            missing.append(f"goal {g.name}")
            continue
        where = {"rconst": 4, "r2const": 4, "aconst": 4, "lconst": 2, "lequation": 0}
        for x in g.args[: where.get(g.name)]:
            if x not in b.points or x in b.aux:
                raise InputError(f"goal names an unknown point {x!r}", g.location)
        try:
            goals.extend(_goals(g, b.unit, b.points))
        except Unsupported as exc:
            missing.append(str(exc))
    if missing:
        return Translation(problem, None, (), tuple(dict.fromkeys(missing)))
    # points made by goals (a unit, the angle frame: built from the unit only) come last
    b.sequence.extend(q for q in b.points if q not in b.sequence)
    for d in b.first:  # build d before c when a and b come first: the bisector is rational
        vertex, a, c = b.ray[d]
        seq = b.sequence
        if c in b.free and max(seq.index(vertex), seq.index(a)) < seq.index(c):
            seq.remove(d)
            seq.insert(seq.index(c), d)
    objects = [GeoObject(n, "point", auxiliary=n in b.aux) for n in b.points]
    equalities = tuple(g for g in goals if not is_inequality_goal(g))  # signs: checked apart
    config = Configuration(2, tuple(objects), tuple(b.cons), equalities, problem.name)
    prefer = [p for p in b.free if p not in b.deferred] + b.first if b.first else []
    return Translation(
        problem,
        config,
        tuple(goals),
        (),
        tuple(dict.fromkeys(prefer)),
        tuple(b.sequence),
        frozenset(b.through),
        tuple(choices),
        b.angles.describe(),
        rays=tuple((d, *v) for d, v in b.ray.items()),
        problem_order_first=b.angles.used_frame,
        rotations=tuple(x for x, (_, _, theta) in b.rotations.items() if theta % 180),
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
_STRENGTH = {"exact": 0, "probabilistic+exact": 1, "probabilistic": 2, "diagram": 3}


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
    (trying the preferred points first), else the problem's own construction order, at each
    seed in turn.  A square root (an implicit rule) exists mod p for about half of the
    instances: each order is retried with ``attempts`` seeds before giving up.  Only when
    every attempt fails are auxiliary objects identified with others
    (``plan(identify=True)``), in the attempts that met two equal objects."""
    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.prove import Prover
    from bracketalg.geometry.realize import NO_POINT

    def prover(given, k: int, identify: bool):
        pl = plan(tr.config, seed=seed + k, prefer=tr.prefer, order=given, max_backtracks=200,
                  identify=identify)
        return Prover(tr.config, seed=seed + k, plan=pl)

    failed: list[tuple] = []
    orders = [None, construction_order(tr.config, tr.sequence)]
    # seed by seed, both orders; an order whose objects coincide is not retried: only the
    # random values change with the seed, and a coincidence is met at every candidate value
    structural: set[int] = set()
    for k in range(attempts):
        for j, given in enumerate(orders[::-1] if tr.problem_order_first else orders):
            if j in structural:
                continue
            try:
                return prover(given, k, identify=False)
            except InfeasibleError as exc:
                failed.append((given, k, exc))
                if getattr(exc, "coincided", False) and NO_POINT not in str(exc):
                    structural.add(j)
    for given, k, exc in failed:  # the attempts with identification, in the same order
        if getattr(exc, "coincided", False):
            try:
                return prover(given, k, identify=True)
            except InfeasibleError:
                pass
    raise failed[-1][2]


def prove_problem(
    problem: Problem,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    progress: Callable[[ProblemResult], None] | None = None,
    angles: str | None = None,
    skip_inequalities: bool = False,
    _single: bool = False,
) -> ProblemResult:
    """Translate ``problem`` and check its goals with :class:`bracketalg.geometry.prove.Prover`.

    ``progress`` receives the provisional (probabilistic) result before the exact reductions.
    ``angles``: how fixed angles are read (:class:`_Angles`); None tries the free angles
    first, then the exact frame (:func:`_prove_fixed_angles`, which calls back with
    ``_single``: one reading).
    """
    import time


    t0 = time.perf_counter()
    if problem.error:
        return ProblemResult(
            problem.name, "unsupported", 0.0, unsupported=(f"reading error: {problem.error}",)
        )
    if not _single:
        return _prove_fixed_angles(
            problem, seed, trials, exact, progress, angles, skip_inequalities
        )
    tr = translate(problem, angles)
    if tr.unsupported:
        return ProblemResult(
            problem.name, "unsupported", time.perf_counter() - t0, unsupported=tr.unsupported
        )
    if skip_inequalities:  # checked by _prove_with_inequalities
        tr = replace(tr, goals=tuple(g for g in tr.goals if not is_inequality_goal(g)))
    if not tr.goals:
        raise InputError(f"problem {problem.name!r} has no goal ('? predicate ...')")
    if any(is_inequality_goal(g) for g in tr.goals):
        return _prove_with_inequalities(problem, tr, seed, trials, exact, t0, angles)
    try:
        prover = make_prover(tr, seed)
    except InfeasibleError as exc:
        return ProblemResult(
            problem.name,
            "undecided",
            time.perf_counter() - t0,
            note=f"no constructive order: {exc}",
        )
    tr = choose_goals(tr, prover)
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
        if implicit and method == "probabilistic" and exact is not False:
            if not any(_CUT in r.note for r in results):  # the reduction was inconclusive
                found = _on_components(tr, prover, results, seed, t0, exact_only=True)
                if found is not None and found.status == "proved":
                    return found
        return ProblemResult(problem.name, "proved", seconds, method, (), results, note)
    if implicit or _has_branches(tr, prover):
        found = _on_components(tr, prover, results, seed, t0, exact=exact is not False)
        if found is not None and (found.status == "proved" or _CUT in found.note):
            return found
    return _confirm_in_problem_order(tr, results, seed, trials, exact, t0)


def _has_branches(tr: Translation, prover) -> bool:
    """Whether a point fixed by two loci is a second intersection through a point of which
    one of the two is auxiliary: ``x = Y`` is then a branch of its own."""
    aux = branch_setting(tr, prover)["auxiliary"]
    red = prover.reductor
    return any(not red.rules[n].free and {n, y} & aux for n, y in red.known.items() if y)


def branch_setting(tr: Translation, prover) -> dict:
    """The keywords of :func:`bracketalg.geometry.components.instantiate` / ``decide`` for
    the problem: its named and auxiliary points, and the bisectors' rays."""
    points = [o for o in prover.norm.objects if o.kind == "point"]
    aux = frozenset(o.name for o in points if o.auxiliary or o.name.startswith("_"))
    return {
        "named": [o.name for o in points if o.name not in aux],
        "auxiliary": aux,
        "rays": {d: (b, a, c) for d, b, a, c in tr.rays},
    }


def goal_polys(prover, goals) -> list[list]:
    """Each goal's polynomials in the prover's reductor ring (coordinates and ``i``)."""
    from bracketalg.geometry.goals import goal_polynomials
    from bracketalg.geometry.reductor import I_UNIT

    red = prover.reductor
    return [[red.as_poly(q) for q in goal_polynomials(prover.norm, g, red.symbols,
                                                      red.gens[I_UNIT])] for g in goals]


def _on_components(tr, prover, results, seed, t0, *, exact=True, exact_only=False):
    """The goals decided branch by branch (:func:`bracketalg.geometry.components.decide`):
    ``proved`` on a non-degenerate branch with a real instance (the bisectors' points on
    their rays), ``refuted`` when every non-degenerate branch fails at every point (only
    coincidences of named points excluded), else ``undecided``; None when the branches
    could not be enumerated.  ``exact_only``: None unless the proof is exact."""
    import time

    from bracketalg.errors import TooExpensiveError
    from bracketalg.geometry.components import confirm, decide

    red = prover.reductor
    polys = goal_polys(prover, tr.goals)
    kw = dict(branch_setting(tr, prover), seed=seed)
    name = tr.problem.name
    try:
        dec = decide(red, polys, exact=False, **kw)
    except TooExpensiveError:
        return None
    except _Alarm:
        if exact_only:
            return None
        return ProblemResult(name, "undecided", time.perf_counter() - t0, "", (), results,
                             f"a goal fails at the plan's instance; {_CUT} while the "
                             "components were enumerated")
    cut = False
    if exact and dec.status != "fails":
        try:
            dec = confirm(red, dec, polys)
        except TooExpensiveError:  # the screening at instances mod p stands
            pass
        except _Alarm:
            cut = True
    if exact_only and not (dec.status == "holds" and dec.exact):
        return None
    seconds = time.perf_counter() - t0
    if dec.status == "holds":
        method = "probabilistic+exact" if dec.exact else "probabilistic"
        how = "reduces to zero" if dec.exact else "vanishes at an instance mod p"
        goals = tuple(
            replace(r, holds=True, method=method, failure_probability=dec.failure_probability,
                    counterexample=None,
                    note=f"{how} on the branch {dec.branch.describe()}")
            for r in results
        )
        return ProblemResult(name, "proved", seconds, method, (), goals, dec.note)
    degenerate = [v for v in dec.verdicts if v.status == "degenerate"]
    if dec.status == "fails" and all(" = " in v.detail for v in degenerate):
        return ProblemResult(name, "refuted", seconds, "exact", (), results, dec.note)
    why = f"; {_CUT} on the branches" if cut else ""
    return ProblemResult(name, "undecided", seconds, "", (), results,
                         f"no branch on which every goal holds{why}: {dec.note}")


def _angle_values(problem: Problem) -> list[Fraction]:
    """The fixed angles that the problem states (degrees mod 180)."""
    out = []
    for t in [t for c in problem.clauses for t in c.terms] + list(problem.goals):
        if t.args and t.name in ("s_angle", "aconst", "aequation"):
            out.append(_angle_degrees(t.args[-1], t.location))
    return out


def _prove_fixed_angles(
    problem, seed, trials, exact, progress, angles=None, skip_inequalities=False
) -> ProblemResult:
    """:func:`prove_problem` with the fixed angles free (an identity in free angles holds at
    their real values), then, unless proved and when some angle is a multiple of 15 or 36
    degrees (or is computed), with the exact frame (``angles`` given: that reading only); the
    frame first where it draws rotations (:func:`_rotated`).  A goal that fails while some
    angle is free is undecided, not refuted: it may need the angle's real value; one that the
    frame refutes is not tried again, and is undecided when the ray reading of ``s_angle``
    chose the branch."""
    import time

    t0 = time.perf_counter()
    values = _angle_values(problem) if not problem.error else []
    exact15 = any(v % 90 and (v % 15 == 0 or v % 36 == 0) for v in values)
    modes = ["free"]
    if exact15 or any(t.name == "acompute" for t in problem.goals):
        # the frame first where it draws points as rotations: then they are rational, while
        # the free reading has them on circles (quadratic) and needs the values anyway
        # when the rotations close up (a regular polygon)
        rotations = exact15 and not problem.error and translate(problem, "frame").rotations
        modes = ["frame", "free"] if rotations else ["free", "frame"]
    if angles is not None:
        modes = [angles]
    result = None
    for mode in modes:
        res = prove_problem(
            problem, seed=seed, trials=trials, exact=exact, progress=progress, angles=mode,
            skip_inequalities=skip_inequalities, _single=True,
        )
        if not values and len(modes) == 1:  # no fixed angle
            return res
        res = replace(res, seconds=time.perf_counter() - t0)
        reading = translate(problem, mode)
        free = reading.free_angles
        if res.status == "refuted" and free:
            why = f"the goal fails with free angles {', '.join(free)}: it may need their values"
            res = replace(res, status="undecided", note=why)
        if res.status == "refuted" and mode == "frame":  # the free reading cannot prove it
            if reading.rotations:  # but the ray reading dropped a branch
                why = (f"the goal fails with {', '.join(reading.rotations)} the rotations of "
                       "their s_angle (ray reading): the line's other point may be meant")
                res = replace(res, status="undecided", note=f"{res.note}; {why}")
            return res
        if res.status == "proved":
            if free:
                why = f"an identity in the free angles {', '.join(free)}"
                res = replace(res, note="; ".join(filter(None, (res.note, why))))
            return res
        usable = res.status != "unsupported"
        if result is None or (usable and (mode != "free" or result.status == "unsupported")):
            result = res  # the frame's verdict where both readings fail
    return result


def choose_goals(tr: Translation, prover) -> Translation:
    """Each angle goal with several candidates (:func:`_angle_goal`) replaced by the first one
    that vanishes at the prover's first random instance (every candidate equals the stated
    angle at the real values; a false one vanishes there with probability about d / p)."""
    from bracketalg.geometry.goals import goal_polynomials

    if not tr.choices:
        return tr
    inst = prover.instances(1)[0]
    goals = list(tr.goals)
    for i, alternatives in tr.choices:
        for g in alternatives:
            if all(v == 0 for v in goal_polynomials(prover.norm, g, inst, prover.i_unit)):
                goals[i] = g
                break
    return replace(tr, goals=tuple(goals))


def _prove_with_inequalities(problem, tr, seed, trials, exact, t0, angles) -> ProblemResult:
    """The sign and non-degeneracy goals by :func:`bracketalg.geometry.signs.check_inequality`,
    then the equality goals by :func:`prove_problem` (without the inequalities) unless an
    inequality is refuted, or is undecided with implicit rules or second intersections through
    auxiliary points (the verdict is undecided then anyway).  A sign refutation stands only
    along rational rules, and not when a point is the second intersection through an
    auxiliary point (that point may be the intended one, as for refutations of equalities)."""
    import time

    from bracketalg.geometry.signs import check_inequality

    name = problem.name
    try:
        prover = make_prover(tr, seed)
    except InfeasibleError as exc:
        return ProblemResult(
            name, "undecided", time.perf_counter() - t0, note=f"no constructive order: {exc}"
        )
    signs = tuple(check_inequality(prover, g, trials=trials) for g in tr.goals
                  if is_inequality_goal(g))
    verdicts = "; ".join(
        f"{r.goal}: {r.status} ({r.note if r.status == 'undecided' else r.method})" for r in signs
    )
    rules = prover.reductor.rules
    implicit = [n for n, r in rules.items() if r.kind == "implicit"]
    through = [n for n, y in prover.reductor.known.items() if y in tr.through and not rules[n].free]
    why = ""
    if implicit or through:
        why = f" (implicit rules: {', '.join(implicit) or 'none'}; second intersections"
        why += f" through auxiliary points: {', '.join(through) or 'none'})"
    if any(r.status == "refuted" for r in signs):
        seconds = time.perf_counter() - t0
        if implicit or through:  # the other root may be the intended point
            return ProblemResult(name, "undecided", seconds, "", (), signs, verdicts + why)
        return ProblemResult(name, "refuted", seconds, "exact", (), signs, verdicts)
    base = None
    if not all(r.holds for r in signs) and (implicit or through):
        try:
            found = _signs_on_branches(tr, prover, seed, signs, t0)
        except _Alarm:
            found = None
        if found is not None:
            return found
        # the verdict stays undecided (the other root may be the intended one): no time on
        # the equalities, which could not be refuted either
        note = verdicts + why + "; the equality goals were not checked"
        return ProblemResult(name, "undecided", time.perf_counter() - t0, "", (), signs, note)
    if not all(is_inequality_goal(g) for g in tr.goals):
        # no progress callback: a partial "proved" must not skip the inequalities
        base = prove_problem(
            problem, seed=seed, trials=trials, exact=exact, angles=angles, skip_inequalities=True
        )
        if base.status != "proved":
            note = "; ".join(filter(None, (base.note, verdicts)))
            return replace(base, seconds=time.perf_counter() - t0, note=note,
                           goals=base.goals + signs)
    goals = (base.goals if base else ()) + signs
    note = "; ".join(filter(None, (base.note if base else "", verdicts)))
    seconds = time.perf_counter() - t0
    if not all(r.holds for r in signs):
        from bracketalg.geometry.components import Branch, instantiate

        setting = branch_setting(tr, prover)
        generic = instantiate(prover.reductor, [Branch(prover.reductor.rules, (), (), True)],
                              named=setting["named"], rays=setting["rays"], seed=seed)
        found = (_signs_by_ratios(tr, prover, seed, signs, t0, base)
                 or _signs_on_diagram(tr, prover, seed, signs, t0, generic, base))
        if found is not None:
            return found
        return ProblemResult(name, "undecided", seconds, "", (), goals, note + why)
    weakest = {"exact-sign": "exact", "exact": "exact", "witness": "probabilistic",
               "diagram": "diagram"}
    methods = [weakest[r.method] for r in signs] + ([base.method] if base else [])
    method = max(methods, key=_STRENGTH.__getitem__)
    return ProblemResult(name, "proved", seconds, method, (), goals, note)


#: seconds for the sign certificates on all branches of one problem together
SIGN_SECONDS = 3.0


def _signs_on_branches(tr, prover, seed, signs, t0) -> ProblemResult | None:
    """All goals on one branch of the quadratic rules (:mod:`bracketalg.geometry.components`):
    the equalities reduce to zero there and each sign goal has a positive certificate along
    the branch's (rational) rules, so every goal holds on the real points of that component
    -- AlphaGeometry's reading, whose diagram is resampled until the goals hold.  None when no
    branch qualifies (the undecided verdict stands)."""
    import time

    from bracketalg.errors import TooExpensiveError
    from bracketalg.geometry.components import branches, instantiate, reduce_on_branch
    from bracketalg.geometry.goals import sign_polynomial
    from bracketalg.geometry.prove import ProofResult
    from bracketalg.geometry.signs import TOO_LARGE, SignResult, sign_certificate

    red = prover.reductor
    setting = branch_setting(tr, prover)
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    undecided = [(k, g) for k, (g, r) in enumerate(
        zip([g for g in tr.goals if is_inequality_goal(g)], signs, strict=True)) if not r.holds]
    polys = [q for qs in goal_polys(prover, equalities) for q in qs]
    try:
        brs = instantiate(red, branches(red, setting["auxiliary"]), named=setting["named"],
                          rays=setting["rays"], seed=seed)
    except TooExpensiveError:
        return None
    budget = time.perf_counter() + SIGN_SECONDS  # for the certificates on all branches
    # a certificate too large on the generic component is larger still along split roots
    hopeless = all(f"({TOO_LARGE}" in signs[k].note for k, _ in undecided)
    for br in [] if hopeless else brs:
        if br.point is None or not br.real or br.unsplit:
            continue  # degenerate, no real instance, or roots left quadratic
        if time.perf_counter() > budget:
            break
        if polys and reduce_on_branch(red, br, polys)[0] != "holds":
            continue
        sub = red.on_branch(br.rules, br.point)
        proved = list(signs)
        for k, g in undecided:
            poly, strict = sign_polynomial(g, sub.symbols)
            try:
                left = budget - time.perf_counter()
                if left <= 0:
                    break
                cert = sign_certificate(sub, poly, seconds=left)
            except TooExpensiveError:
                break
            if cert.sign is None or cert.sign < 0 or (cert.sign == 0 and strict):
                break
            proved[k] = SignResult(
                proved[k].goal, "proved", "exact-sign", proved[k].seconds, cert.conditions,
                f"exact sign certificate on the branch {br.describe()}", seed=seed)
        else:
            seconds = time.perf_counter() - t0
            note = (f"every goal holds on the branch {br.describe()}: the equalities reduce to "
                    "zero there and the signs have exact certificates along its rules")
            eq = tuple(ProofResult(str(g), True, "exact", (), seconds, 0.0, seed, None,
                                   f"reduces to zero on the branch {br.describe()}")
                       for g in equalities)
            return ProblemResult(tr.problem.name, "proved", seconds, "exact", (),
                                 eq + tuple(proved), note)
    return (_signs_by_ratios(tr, prover, seed, signs, t0, brs=brs)
            or _signs_on_diagram(tr, prover, seed, signs, t0, brs))


def _signs_by_ratios(tr, prover, seed, signs, t0, base=None, brs=None) -> ProblemResult | None:
    """The orientation goals without a certificate proved on the component of the equality
    goals by a ratio identity that holds there too
    (:func:`bracketalg.geometry.goals.orientation_ratios`: ``[xyz] s = [abc] t``, so
    ``[abc][xyz] = [abc]^2 t / s > 0``): one candidate per goal that vanishes at the
    component's instance mod p is decided together with the equalities (``decide`` and the
    exact ``confirm`` of :mod:`bracketalg.geometry.components`), so the signs are proved as
    strongly as the identity.  ``base``: the equalities' results when already proved on the
    generic component; ``brs``: the instantiated branches, when the caller has them.  None
    when some open sign goal is not an orientation, or no identity holds."""
    import time

    from bracketalg.errors import TooExpensiveError
    from bracketalg.geometry.components import branches, confirm, decide, instantiate
    from bracketalg.geometry.goals import orientation_ratios
    from bracketalg.geometry.prove import ProofResult
    from bracketalg.geometry.signs import SignResult

    red = prover.reductor
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    inequalities = [g for g in tr.goals if is_inequality_goal(g)]
    open_signs = [k for k, r in enumerate(signs) if not r.holds]
    if not equalities or any(inequalities[k].kind != "same_orientation" for k in open_signs):
        return None
    polys = goal_polys(prover, equalities)
    kw = dict(branch_setting(tr, prover), seed=seed)
    try:
        if brs is None:  # computed once for both decisions
            brs = instantiate(red, branches(red, kw["auxiliary"]), named=kw["named"],
                              rays=kw["rays"], seed=seed)
        dec = decide(red, polys, exact=False, brs=brs, **kw)
        if dec.status != "holds" or dec.branch.point is None:
            return None
        point, chosen = dec.branch.point, []
        for k in open_signs:
            found = [(red.as_poly(q), text) for q, text in
                     orientation_ratios(inequalities[k], red.symbols)]
            found = [(q, text) for q, text in found if q != 0 and int(q(*point)) % red.p == 0]
            if not found:
                return None
            chosen.append((k, *found[0]))
        both = polys + [[q] for _, q, _ in chosen]
        dec = decide(red, both, exact=False, brs=brs, **kw)
        if dec.status != "holds":
            return None
        try:
            dec = confirm(red, dec, both)
        except (TooExpensiveError, _Alarm):  # the screening at instances mod p stands
            pass
    except TooExpensiveError:
        return None
    if dec.status != "holds":
        return None
    seconds = time.perf_counter() - t0
    method = "exact" if dec.exact else "probabilistic"
    where = f"the branch {dec.branch.describe()}"
    proved = list(signs)
    for k, _, text in chosen:
        a = " ".join(inequalities[k].args[:3])
        proved[k] = SignResult(
            signs[k].goal, "proved", method, signs[k].seconds,
            (f"{a} is not flat", "the sides in the identity are not zero"),
            f"on {where}, where the equality goals hold, {text} holds too "
            f"({'reduces to zero' if dec.exact else 'vanishes at instances mod p'}), so the "
            "product of the two orientations is a square times a ratio of squared lengths",
            seed=seed, failure_probability=dec.failure_probability)
    if base is not None:
        eq, method = base.goals, max((method, base.method), key=_STRENGTH.__getitem__)
    else:
        eq = tuple(ProofResult(str(g), True, method, (), seconds, dec.failure_probability,
                               seed, None, f"on {where}: {dec.note}") for g in equalities)
    note = (f"the equality goals and the orientation identities "
            f"({'; '.join(text for _, _, text in chosen)}) hold on {where}")
    return ProblemResult(tr.problem.name, "proved", seconds, method, (),
                         tuple(eq) + tuple(proved), note)


def _signs_on_diagram(tr, prover, seed, signs, t0, brs, base=None) -> ProblemResult | None:
    """The sign goals without a certificate checked on the diagram
    (:data:`bracketalg.geometry.signs.DIAGRAM`): a branch of ``brs`` with a component on which
    the equality goals hold (every choice of the unsplit roots tried at instances mod p,
    :func:`bracketalg.geometry.components.enumerate_roots`) and a real instance of it where
    every sign goal holds too.  ``base``: the equality goals' results when already proved on
    the generic component (rational rules).  None when no branch has such a diagram, and
    for a problem whose goals are all inequalities: a diagram where the signs hold exists for
    any sign that is not identically violated, so without an equality goal whose component
    it selects it shows nothing."""
    import time

    from bracketalg.geometry.components import enumerate_roots
    from bracketalg.geometry.goals import sign_polynomial
    from bracketalg.geometry.prove import ProofResult
    from bracketalg.geometry.signs import DIAGRAM, DIAGRAM_MEANING, SignResult

    red = prover.reductor
    setting = branch_setting(tr, prover)
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    if not equalities:
        return None
    inequalities = [g for g in tr.goals if is_inequality_goal(g)]
    open_signs = [k for k, r in enumerate(signs) if not r.holds]
    positive = [sign_polynomial(inequalities[k], red.symbols) for k in open_signs]
    polys = goal_polys(prover, equalities)
    for br in brs:
        if br.point is None:
            continue
        found = enumerate_roots(red, br, polys, named=setting["named"], rays=setting["rays"],
                                positive=positive, seed=seed)
        if found.status != "holds" or not found.real:
            continue
        seconds = time.perf_counter() - t0
        where = f"the branch {br.describe()}" if br.choices else "the configuration"
        proved = list(signs)
        for k in open_signs:
            proved[k] = SignResult(signs[k].goal, DIAGRAM, "diagram", signs[k].seconds,
                                   signs[k].nondegeneracy,
                                   f"{DIAGRAM_MEANING}; on {where}: {found.detail}", seed=seed)
        if base is not None:
            eq = base.goals
        else:
            eq = tuple(ProofResult(str(g), True, "probabilistic", (), seconds,
                                   found.failure_probability, seed, None,
                                   f"on {where}, {found.detail}") for g in equalities)
        names = ", ".join(inequalities[k].text or str(inequalities[k]) for k in open_signs)
        note = (f"the equality goals hold on a component of {where}; the sign goals without a "
                f"certificate ({names}) hold on its diagram only")
        return ProblemResult(tr.problem.name, "proved", seconds, "diagram", (),
                             tuple(eq) + tuple(proved), note)
    return None


def _confirm_in_problem_order(tr, results, seed, trials, exact, t0) -> ProblemResult:
    """The planner's order may reach a degenerate component of the problem (e.g. two
    perpendicular bisectors that coincide); a refutation stands only in the problem's own
    construction order, which follows its non-degeneracy conditions."""
    import time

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

    def verdict(status: str, note: str) -> ProblemResult:
        return ProblemResult(name, status, seconds, method, (), again, note)

    if all(r.holds for r in again):
        return verdict("proved", "proved in the problem's construction order (the planner's "
                                 "order reached a degenerate component)")
    if implicit or _has_branches(tr, prover):
        found = _on_components(tr, prover, again, seed, t0, exact=exact is not False)
        if found is not None and found.status == "proved":
            return replace(found, note=f"in the problem's construction order: {found.note}")
        if found is None or found.status == "undecided" or pl.identified:
            return verdict("undecided",
                           "a goal fails in both orders, at random roots of implicit rules"
                           + (f"; {found.note}" if found is not None else ""))
        return found
    through = sorted(
        f"{n} (through {y})"
        for n, y in prover.reductor.known.items()
        if y in tr.through and not prover.reductor.rules[n].free
    )
    if through:  # a point fixed by two loci: the auxiliary one may be the intended one
        return verdict("undecided", "a goal fails at the second intersections of "
                                    f"{', '.join(through)}: the auxiliary point is also on "
                                    "both loci")
    if pl.identified:  # an auxiliary object put on another may be a degenerate component
        same = ", ".join(f"{n} = {m}" for n, m in pl.identified)
        return verdict("undecided",
                       f"a goal fails where auxiliary objects coincide with others ({same})")
    return verdict("refuted", "a goal is false on the generic component of the problem's order")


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
    except InfeasibleError as exc:  # e.g. no instance off a degenerate case (touching circles)
        return ProblemResult(problem.name, "undecided", 0.0, note=f"no generic instance: {exc}")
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

    # the prover's modules (networkx, flint, ...) imported before the fork, once per worker
    # process: not on every problem's clock
    import bracketalg.geometry.components  # noqa: F401
    import bracketalg.geometry.prove  # noqa: F401
    import bracketalg.geometry.signs  # noqa: F401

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
    problems: Sequence[Problem],
    *,
    timeout: float | None = 10.0,
    seed: int = 0,
    executor=None,
    progress: Callable[[int, ProblemResult], None] | None = None,
) -> list[ProblemResult]:
    """Every problem's result, in file order (``executor``: any ``concurrent.futures``
    executor; serial by default); ``progress(index, result)`` is called as each finishes."""
    from bracketalg.parallel import map_unordered

    out: list[ProblemResult | None] = [None] * len(problems)
    jobs = [(p, timeout, seed) for p in problems]
    for i, res in map_unordered(prove_with_timeout, jobs, executor):
        out[i] = res
        if progress is not None:
            progress(i, res)
    return out  # type: ignore[return-value]


def summarize(results: Sequence[ProblemResult]) -> dict:
    """Counts by status, the proved ones by method, the unsupported constructions
    (name -> problems), and the median and maximum seconds of the proved problems."""
    import statistics

    counts = {s: sum(r.status == s for r in results) for s in STATUSES}
    missing: dict[str, int] = {}
    for r in results:
        for u in r.unsupported:
            missing[u] = missing.get(u, 0) + 1
    times = [r.seconds for r in results if r.status == "proved"]
    methods = {m: sum(r.status == "proved" and r.method == m for r in results) for m in _STRENGTH}
    return {
        "problems": len(results),
        **counts,
        "proved_by_method": methods,
        "unsupported_constructions": dict(sorted(missing.items(), key=lambda kv: -kv[1])),
        "median_seconds": statistics.median(times) if times else None,
        "max_seconds": max(times) if times else None,
    }
