"""An independent evaluator of Grassmann–Cayley expressions, for the tests.

It works in coordinates, not brackets: planar lines are cross products of points and meets
are cross products of lines; in space a plane is the cofactor covector of three points
(``π·x = det[a, b, c, x]``), a line meets a plane in ``(π·a) b - (π·b) a``, and the point
``H ∧ Q(u) ∧ Q(v)`` is the generalized cross product of three covectors.  Midpoints and
harmonic conjugates use their defining coordinates.  The circular points are
``(1, ±i, 0)`` with ``i`` a variable reduced modulo ``i^2 + 1`` at the end.

The values agree with :func:`bracketalg.geometry.cayley.expand` up to one sign per
expression shape (the orientation conventions of meets), the same at every point.
"""

from __future__ import annotations

import random
from fractions import Fraction

import flint

from bracketalg.geometry.cayley.expressions import (
    Bracketed,
    CayleyProduct,
    Harmonic,
    Infinity,
    Join,
    LineMetric,
    Meet,
    Metric,
    Midpoint,
    Point,
    Polar,
)

CTX = flint.fmpq_mpoly_ctx.get(("i",), "lex")
(I_VAR,) = CTX.gens()
ONE = CTX.from_dict({(0,): 1})


def _det(rows):
    n = len(rows)
    if n == 1:
        return rows[0][0]
    total = 0 * ONE
    for j in range(n):
        minor = [r[:j] + r[j + 1:] for r in rows[1:]]
        term = rows[0][j] * _det(minor)
        total = total + term if j % 2 == 0 else total - term
    return total


def _cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _dot(u, v):
    return sum((a * b for a, b in zip(u, v, strict=True)), 0 * ONE)


def _cofactor(rows, n):
    """The covector c with c·x = det(rows + [x])."""
    out = []
    for j in range(n):
        e = [ONE if k == j else 0 * ONE for k in range(n)]
        out.append(_det(list(rows) + [e]))
    return out


class Oracle:
    def __init__(self, points: dict, dimension: int):
        self.n = dimension + 1
        self.pts = {k: [ONE * int(x) for x in v] for k, v in points.items()}
        self.pts["I"] = [ONE, I_VAR, 0 * ONE]
        self.pts["J"] = [ONE, -I_VAR, 0 * ONE]

    # an extensor: ("pt", vector) / ("line", covector in the plane) / ("plane", covector) /
    # ("line3", (point, point)) in space
    def node(self, node):
        n = self.n
        if isinstance(node, Point):
            return ("pt", self.pts[node.name])
        if isinstance(node, Midpoint):
            a, b = self.pts[node.first], self.pts[node.second]
            ha, hb = a[n - 1], b[n - 1]
            if node.circular:
                ha = _det([a, self.pts["I"], self.pts["J"]])
                hb = _det([b, self.pts["I"], self.pts["J"]])
            return ("pt", [hb * x + ha * y for x, y in zip(a, b, strict=True)])
        if isinstance(node, Harmonic):
            _, ln = self.node(node.line)
            p, q = self.pts[node.first], self.pts[node.second]
            return ("pt", [_dot(ln, q) * x + _dot(ln, p) * y for x, y in zip(p, q, strict=True)])
        if isinstance(node, Infinity):
            if n == 3:
                return ("line", [0 * ONE, 0 * ONE, ONE])
            return ("plane", [0 * ONE] * 3 + [ONE])
        if isinstance(node, Join):
            parts = [self.node(p) for p in node.parts]
            assert all(k == "pt" for k, _ in parts), "joins of points only"
            vecs = [v for _, v in parts]
            if len(vecs) == 2 and n == 3:
                return ("line", _cross(*vecs))
            if len(vecs) == 2:
                return ("line3", tuple(vecs))
            if len(vecs) == 3 and n == 4:
                return ("plane", _cofactor(vecs, 4))
            if len(vecs) == n:
                return ("scalar", _det(vecs))
            raise AssertionError(f"join of {len(vecs)}")
        if isinstance(node, Meet):
            if all(isinstance(p, (Infinity, Polar)) for p in node.parts):
                forms = [self._covector(p) for p in node.parts]
                return ("pt", _cofactor(forms, n))
            acc = self.node(node.parts[0])
            for p in node.parts[1:]:
                acc = self.meet(acc, self.node(p))
            return acc
        raise AssertionError(f"no oracle for {node!r}")

    def _covector(self, node):
        if isinstance(node, Infinity):
            return [0 * ONE] * (self.n - 1) + [ONE]
        return self.pts[node.point][:self.n - 1] + [0 * ONE]

    def meet(self, a, b):
        (ka, va), (kb, vb) = a, b
        if self.n == 3:
            if ka == kb == "line":
                return ("pt", _cross(va, vb))
            if {ka, kb} == {"pt", "line"}:
                p, ln = (va, vb) if ka == "pt" else (vb, va)
                return ("scalar", _dot(p, ln))
        else:
            if {ka, kb} == {"line3", "plane"}:
                (p, q), pi = (va, vb) if ka == "line3" else (vb, va)
                return ("pt", [_dot(pi, p) * y - _dot(pi, q) * x
                               for x, y in zip(p, q, strict=True)])
            if {ka, kb} == {"pt", "plane"}:
                p, pi = (va, vb) if ka == "pt" else (vb, va)
                return ("scalar", _dot(p, pi))
            if ka == kb == "line3":
                return ("scalar", _det(list(va) + list(vb)))
        raise AssertionError(f"no oracle meet for {ka}, {kb}")

    def value(self, expr):
        if isinstance(expr, CayleyProduct):
            out = ONE
            for f in expr.factors:
                out = out * self.value(f)
            return out % (I_VAR * I_VAR + 1)
        if isinstance(expr, Bracketed):
            node = expr.node
            if isinstance(node, Meet) and len(node.parts) == 2 and self.n == 4:
                a, b = self.node(node.parts[0]), self.node(node.parts[1])
                if a[0] == "plane" and b[0] == "pt":
                    return _dot(a[1], b[1]) % (I_VAR * I_VAR + 1)
            kind, v = self.node(node)
            if kind == "pt":  # H(x) written as a meet of a point with Infinity
                raise AssertionError("not a scalar")
            return v % (I_VAR * I_VAR + 1)
        if isinstance(expr, Metric):
            (_, u), (_, v) = self.node(expr.first), self.node(expr.second)
            return _dot(u[:self.n - 1], v[:self.n - 1]) % (I_VAR * I_VAR + 1)
        if isinstance(expr, LineMetric):
            (_, l1), (_, l2) = self.node(expr.first), self.node(expr.second)
            return (2 * (l1[0] * l2[0] + l1[1] * l2[1])) % (I_VAR * I_VAR + 1)
        raise AssertionError(f"no oracle for {expr!r}")


def random_points(names, dimension: int, seed: int) -> dict:
    rng = random.Random(seed)
    return {x: tuple(rng.randint(-30, 30) for _ in range(dimension)) + (rng.randint(1, 9),)
            for x in names}


def assert_matches(expr, expansion, dimension: int, ratio: Fraction = Fraction(1), seeds=(1, 2, 3)):
    """``oracle(expr) = ±ratio * expansion`` at random points, one sign for all of them."""
    names = sorted(expansion.points)
    signs = set()
    for seed in seeds:
        pts = random_points(names, dimension, seed)
        oracle = Oracle(pts, dimension).value(expr)
        homog = {k: [ONE * int(x) for x in v] for k, v in pts.items()}
        value = expansion.evaluate(homog, dimension, I_VAR) % (I_VAR * I_VAR + 1)
        value = value * flint.fmpq(ratio.numerator, ratio.denominator)
        assert value != 0, "degenerate sample"
        if oracle == value:
            signs.add(1)
        elif oracle == -value:
            signs.add(-1)
        else:
            raise AssertionError(f"{expr}: oracle {oracle} != ±{value}")
    assert len(signs) == 1
