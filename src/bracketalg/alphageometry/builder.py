"""The builder of one translated problem: points, auxiliary points and constraints.

:class:`_Builder` collects the points and :mod:`bracketalg.geometry.config` constraints that
the constructions (:mod:`bracketalg.alphageometry.constructions`) produce, with auxiliary
points named ``_a1``, ``_a2``...; similar triangles, scaled segments and circles through
points are built rationally here.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING

from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.config import Constraint

if TYPE_CHECKING:  # the builder's angle reading (set by translate)
    from bracketalg.alphageometry.angles import _Angles

__all__ = [
    "Line",
    "Unsupported",
]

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
        self.angles: _Angles | None = None  # fixed angles (set by translate): free or a frame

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


def _translate_to(x, a, bb, c):
    """``x = a + c - b`` for named ``x``."""

    def build(b, p):
        m = p[a] if p[a] == p[c] else b.midpoint(p[a], p[c])
        b.add("midpoint", m, p[bb], p[x])

    return build


def _fraction(text: str, loc) -> tuple[int, int]:
    m = re.fullmatch(r"(\d+)(?:/(\d+))?", text)
    if m is None or int(m.group(2) or 1) == 0:
        raise InputError(f"expected a positive ratio p/q, found {text!r}", loc)
    return int(m.group(1)), int(m.group(2) or 1)


Line = tuple[str, str]


def _signed_fraction(text: str, loc) -> tuple[int, int]:
    m = re.fullmatch(r"(-?\d+)(?:/(\d+))?", text)
    if m is None or int(m.group(2) or 1) == 0:
        raise InputError(f"expected a coefficient p/q, found {text!r}", loc)
    return int(m.group(1)), int(m.group(2) or 1)
