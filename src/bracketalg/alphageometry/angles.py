"""Fixed angles: free angles, or exact frames (``sqrt 3``, the regular pentagon).

An identity in free angles holds at their real values; multiples of 15 degrees are read
off an auxiliary frame with the plane's orientation and ``sqrt 3``, multiples of 36 degrees
off a regular-pentagon frame (:class:`_Angles`); ``s_angle`` rotations are drawn rationally
(:func:`_rotated`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

from bracketalg.alphageometry.builder import Line, _Builder, _translate_to
from bracketalg.alphageometry.syntax import Problem
from bracketalg.errors import InputError

__all__: list[str] = []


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


def _angle_values(problem: Problem) -> list[Fraction]:
    """The fixed angles that the problem states (degrees mod 180)."""
    out = []
    for t in [t for c in problem.clauses for t in c.terms] + list(problem.goals):
        if t.args and t.name in ("s_angle", "aconst", "aequation"):
            out.append(_angle_degrees(t.args[-1], t.location))
    return out
