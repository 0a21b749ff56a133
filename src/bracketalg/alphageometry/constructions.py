"""The constructions table: each AlphaGeometry/Newclid construction as our constraints.

``CONSTRUCTIONS`` maps a name to ``(signature length, outputs, builder)``; angle
constructions are rewritten with auxiliary points into rational ones (bisectors through the
point of the ray at equal distance, angle copies through inscribed angles, ...; see
docs/alphageometry.md).  ``UNSUPPORTED`` names what we cannot express yet, and why.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction

from bracketalg.alphageometry.angles import _eqangle2, _s_angle
from bracketalg.alphageometry.builder import (
    Unsupported,
    _c,
    _fraction,
    _none,
    _seq,
    _translate_to,
)
from bracketalg.alphageometry.syntax import Term
from bracketalg.errors import InputError

__all__ = [
    "CONSTRUCTIONS",
    "NUMERIC_LAST",
    "UNSUPPORTED",
    "construction_points",
    "output_positions",
]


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


_OUTPUT_POSITIONS = {"parallelogram": (3,), "square": (2, 3), "rconst": (3,), "s_angle": (2,)}
