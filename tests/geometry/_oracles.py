"""Numeric oracles shared by the geometry tests: plane geometry in complex numbers, computed
here directly (independent of the translation, the reductor and the prover)."""

import cmath


def line_angle(p: complex, q: complex) -> float:
    """The direction of line pq, mod pi."""
    return cmath.phase(q - p) % cmath.pi


def eqangle(a, b, c, d, p, q, u, v) -> bool:
    """angle(ab, cd) = angle(pq, uv) for directed lines, mod pi."""
    x = (line_angle(c, d) - line_angle(a, b)) % cmath.pi
    y = (line_angle(u, v) - line_angle(p, q)) % cmath.pi
    return min(abs(x - y), cmath.pi - abs(x - y)) < 1e-9
