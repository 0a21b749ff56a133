"""Readings of relations: every property of the table vanishes on a coordinate construction
of that property, not on generic points, and is read back by :func:`interpret`."""

from __future__ import annotations

import random
from fractions import Fraction

import pytest

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.geometry.brackets import parse_bracket_expression, sqrt_minus_one
from bracketalg.geometry.interpret import Facts, candidate_properties, interpret

P = PRIME_1_MOD_4
I_UNIT = sqrt_minus_one(P)


def _mod(x: Fraction) -> int:
    return x.numerator * pow(x.denominator, -1, P) % P


def _pts(d: dict[str, tuple]) -> dict[str, tuple[int, ...]]:
    return {n: tuple(_mod(Fraction(c)) for c in xy) + (1,) for n, xy in d.items()}


def _value(text: str, pts, dim: int = 2) -> int:
    return parse_bracket_expression(text).evaluate(pts, dim, I_UNIT) % P


def _constructions(rng: random.Random) -> dict[str, dict]:
    """Coordinates realizing each property (plain rational geometry, no brackets)."""
    r = lambda: Fraction(rng.randint(-40, 40), rng.randint(1, 9))  # noqa: E731
    a, b, c, d = [(r(), r()) for _ in range(4)]
    o = (r(), r())
    t = [r() for _ in range(3)]
    conc = {"X": a, "Y": tuple(o[k] + t[0] * (o[k] - a[k]) for k in range(2)),
            "Z": b, "W": tuple(o[k] + t[1] * (o[k] - b[k]) for k in range(2)),
            "U": c, "V": tuple(o[k] + t[2] * (o[k] - c[k]) for k in range(2))}
    u = (b[0] - a[0], b[1] - a[1])
    par = {"X": a, "Y": b, "Z": c, "W": (c[0] + t[0] * u[0], c[1] + t[0] * u[1])}
    perp = {"X": a, "Y": b, "Z": c, "W": (c[0] - t[0] * u[1], c[1] + t[0] * u[0])}
    # harmonic: on the x-axis -1, 1, s, 1/s are harmonic; lines through them from off-axis
    s = Fraction(rng.randint(2, 9))
    harm = {"P": (-1, 0), "R": (1, 0), "X": (s, 0), "Y": (s, r() + 50),
            "Z": (1 / s, 0), "W": (r(), 3)}
    harm["W"] = (1 / s + (harm["W"][0] - 1 / s), 3)
    # concyclic: rational points of the unit circle
    circ = {}
    for name in "ABCD":
        m = Fraction(rng.randint(1, 30), rng.randint(1, 30))
        circ[name] = ((1 - m * m) / (1 + m * m), 2 * m / (1 + m * m))
    col = {"A": a, "B": b, "C": (a[0] + t[0] * u[0], a[1] + t[0] * u[1])}
    mid = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
    bis = {"P": a, "R": b, "X": c,
           "M": (c[0] + t[1] * (mid[0] - c[0]), c[1] + t[1] * (mid[1] - c[1]))}
    return {"bisects": bis, "concurrent": conc, "parallel": par, "perpendicular": perp,
            "harmonic": harm, "concyclic": circ, "collinear": col}


CASES = [
    ("collinear", "|A B C|", "collinear(A B C)"),
    ("concurrent", "|X Y W| |Z U V| - |X Y Z| |W U V|", "concurrent(X Y, Z W, U V)"),
    ("parallel", "|X Y W| H(Z) - |X Y Z| H(W)", "parallel(X Y, Z W)"),
    ("parallel", "|X Y W| |Z I J| - |X Y Z| |W I J|", "parallel(X Y, Z W)"),
    ("perpendicular", "|X Y I| |Z W J| + |X Y J| |Z W I|", "perpendicular(X Y, Z W)"),
    ("perpendicular", "H(X) H(Z) Q(Y, W) - H(X) H(W) Q(Y, Z) - H(Y) H(Z) Q(X, W)"
     " + H(Y) H(W) Q(X, Z)", "perpendicular(X Y, Z W)"),
    ("harmonic", "|X Y P| |Z W R| + |X Y R| |Z W P|", "harmonic(P R, X Y, Z W)"),
    ("bisects", "|X P M| H(R) - |X M R| H(P)", "bisects(X M, P R)"),
    ("bisects", "|X P M| |R I J| - |X M R| |P I J|", "bisects(X M, P R)"),
    ("concyclic", "|A I C| |A J D| |B I D| |B J C| - |A I D| |A J C| |B I C| |B J D|",
     "concyclic(A B C D)"),
]


@pytest.mark.parametrize("kind, text, reading", CASES)
def test_property_vanishes_on_its_construction_only(kind, text, reading):
    rng = random.Random(kind)
    for _ in range(3):
        pts = _pts(_constructions(rng)[kind])
        assert _value(text, pts) == 0
        generic = {n: (rng.randrange(P), rng.randrange(P), 1) for n in pts}
        assert _value(text, generic) != 0
    found = interpret(parse_bracket_expression(text), 2)
    name, _, args = reading.partition("(")
    groups = [frozenset(g.split()) for g in args.rstrip(")").split(", ")]
    assert found.name == name
    got = [frozenset(g) for g in found.args]
    if name in ("harmonic", "bisects"):  # the roles are ordered
        assert got[0] == groups[0] and set(got[1:]) == set(groups[1:])
    if name == "bisects":
        assert set(got[1]) == set(groups[1])
    else:
        assert set(got) == set(groups)


def test_reading_is_up_to_ring_identities_and_scale():
    # the paper's form of the median concurrency, and a Grassmann-Pluecker-rewritten multiple
    paper = parse_bracket_expression("|A C A1| |B B1 C1| - |A A1 C1| |B C B1|")
    assert str(interpret(paper, 2)) == "concurrent(A A1, B B1, C C1)"
    swapped = parse_bracket_expression("-3 |A1 C A| |B C1 B1| + 3 |C1 A A1| |B C B1|")
    assert str(interpret(swapped, 2)) == "concurrent(A A1, B B1, C C1)"
    # minus the Grassmann-Pluecker syzygy |ab c||d e f| - |ab d||c e f| + |ab e||c d f| - ...
    gp = "|A C A1| |B B1 C1| - |A C B| |A1 B1 C1| + |A C B1| |A1 B C1| - |A C C1| |A1 B B1|"
    rng = random.Random(0)
    pts = {n: (rng.randrange(P), rng.randrange(P), 1) for n in ["A", "B", "C", "A1", "B1", "C1"]}
    assert _value(gp, pts) == 0
    rewritten = parse_bracket_expression(
        "|A C B| |A1 B1 C1| - |A C B1| |A1 B C1| + |A C C1| |A1 B B1| - |A A1 C1| |B C B1|")
    assert str(interpret(rewritten, 2)) == "concurrent(A A1, B B1, C C1)"
    assert interpret(parse_bracket_expression("|A B C| |D E F|"), 2) is None


def test_midpoint_facts_turn_harmonic_into_parallel():
    rel = parse_bracket_expression("|A A1 B| |B1 C1 C| + |A A1 C| |B1 C1 B|")
    assert interpret(rel, 2).name == "harmonic"
    facts = Facts(frozenset({("A1", "B", "C")}))
    assert str(interpret(rel, 2, facts)) == "parallel(B1 C1, B C)"


def test_candidates_only_for_matching_supports():
    assert candidate_properties({"A": 1, "B": 1}, 2) == []
    perp = candidate_properties({"A": 2, "B": 1, "D": 1, "I": 1, "J": 1}, 2)
    assert {str(p) for p in perp} == {"perpendicular(A B, A D)", "parallel(A B, A D)"}


def _area(a, b, c) -> Fraction:
    """Signed area by the shoelace formula."""
    return ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])) / 2


def test_area_ratio_reading_against_the_shoelace_formula():
    from bracketalg.geometry.interpret import ratio_reading

    rel = parse_bracket_expression("|A B A1| H(B1) - 2 |A A1 B1| H(B)")
    prop = ratio_reading(rel)
    assert str(prop) == "ratio(A B A1, A A1 B1) = 2"
    rng = random.Random(9)
    a, b, c = [(Fraction(rng.randint(-30, 30)), Fraction(rng.randint(-30, 30))) for _ in range(3)]
    mid = lambda p, q: ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)  # noqa: E731
    pts = {"A": a, "B": b, "C": c, "A1": mid(b, c), "B1": mid(a, c)}
    t1, t2 = (tuple(pts[x] for x in g) for g in prop.args)
    assert _area(*t1) / _area(*t2) == Fraction(prop.value)
    # the same with |x I J| standing for H(x), and non-binomials have no ratio reading
    assert ratio_reading(parse_bracket_expression("|A B C| |D I J| + 3 |A B D| |C I J|")).value \
        == "-3"
    assert ratio_reading(parse_bracket_expression("|A B C| |D E F| - |A B D| |C E F|")) is None


def test_plane_parallel_to_line_in_space():
    # plane XYZ and the line UV with direction in that plane: |X Y Z U| H(V) = |X Y Z V| H(U)
    rng = random.Random(10)
    pts = {n: tuple(Fraction(rng.randint(-9, 9)) for _ in range(3)) for n in "XYZU"}
    x, y, z, u = (pts[n] for n in "XYZU")
    s, t = Fraction(2, 3), Fraction(-5, 7)
    pts["V"] = tuple(u[k] + s * (y[k] - x[k]) + t * (z[k] - x[k]) for k in range(3))
    text = "|X Y Z U| H(V) - |X Y Z V| H(U)"
    assert _value(text, _pts(pts), 3) == 0
    generic = {n: tuple(rng.randrange(P) for _ in range(3)) + (1,) for n in pts}
    assert _value(text, generic, 3) != 0
    assert str(interpret(parse_bracket_expression(text), 3)) == "parallel(X Y Z, U V)"
