"""Branches of reductor sets with quadratic rules, against numeric constructions done here
directly (complex numbers), independent of the translation and the reductor."""

import cmath
import random

import flint
import pytest

from bracketalg.alphageometry import (
    branch_setting,
    goal_polys,
    make_prover,
    parse_problem,
    prove_problem,
    translate,
)
from bracketalg.geometry.components import (
    UndefinedOnBranch,
    _substitute,
    branches,
    decide,
    instantiate,
    to_parameters,
)
from tests.geometry._oracles import eqangle


def _decide(text: str):
    tr = translate(parse_problem(text))
    prover = make_prover(tr, 0)
    red = prover.reductor
    return red, decide(red, goal_polys(prover, tr.goals), **branch_setting(tr, prover), seed=0)


def _line_circle(a: complex, u: complex, c: complex, r: float) -> list[complex]:
    """The points a + t u (|u| = 1) at distance r from c."""
    w = a - c
    b = (w * u.conjugate()).real
    disc = b * b - (abs(w) ** 2 - r * r)
    return [a + (-b + s * disc**0.5) * u for s in (1, -1)]


R91 = (
    "a b = segment a b; c = free c; d = on_pline d a b c, eqdistance d c a b "
    "? eqangle c a c b b c b d"
)


def test_parallelogram_and_trapezoid_roots():
    # numerically: of the two points d (line through a parallel to bc, |cd| = |ab|) the
    # goal holds at the isosceles trapezoid's and fails at the parallelogram's d = a + c - b
    rng = random.Random(5)
    a, b, c = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(3))
    roots = _line_circle(a, (c - b) / abs(c - b), c, abs(a - b))
    holds = {abs(d - (a + c - b)) < 1e-9: eqangle(c, a, c, b, b, c, b, d) for d in roots}
    assert holds == {True: False, False: True}
    # exactly: the implicit rule of d splits, the goal holds on one branch and fails on the
    # other, and the branch where it holds is not the parallelogram
    red, dec = _decide(R91)
    assert dec.status == "holds" and dec.exact
    statuses = sorted(v.status for v in dec.verdicts)
    assert statuses == ["fails", "holds"]
    pt = dec.branch.point
    val = {n: [pt[red.index[x]] for x in red.coords[n]] for n in "abcd"}
    assert any((val["a"][k] + val["c"][k] - val["b"][k] - val["d"][k]) % red.p for k in range(2))
    assert prove_problem(parse_problem(R91)).status == "proved"


R27 = (
    "o = free o; a = free a; b = free b; c = on_line c a o; "
    "d = eqratio d o a a c o b b, on_line d o b ? para a b c d"
)


def test_thales_point_on_the_drawn_circle():
    # |oa| / |ac| = |ob| / |bd| with d on line ob: d = o + t (b - o)/|b - o|,
    # t = |ob| +- |ob||ac|/|oa|; the intercept theorem holds at exactly one of them
    rng = random.Random(7)
    o, a, b = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(3))
    c = a + rng.uniform(0.2, 0.8) * (o - a)
    r = abs(o - b) * abs(a - c) / abs(o - a)
    par = [
        abs(((b - a) * (d - c).conjugate()).imag) < 1e-9
        for d in _line_circle(o, (b - o) / abs(b - o), b, r)
    ]
    assert sorted(par) == [False, True]
    red, dec = _decide(R27)
    assert dec.status == "holds" and dec.exact
    assert " = _a" in dec.branch.describe()  # the circle's own auxiliary point
    assert sorted(v.status for v in dec.verdicts) == ["fails", "holds"]


CC = "a b = segment a b; o = free o; q = free q; x = on_circle x o a, on_circle x q b ? {}"


def test_conjugate_intersections_of_two_circles():
    # two general circles: the intersection is irreducible (one closed branch); a goal holds
    # at both conjugate points or at neither
    rng = random.Random(3)
    a, b, o, q = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(4))
    r1, r2 = abs(a - o), abs(b - q)
    d = abs(q - o)
    along = (d * d + r1 * r1 - r2 * r2) / (2 * d)
    h = (r1 * r1 - along * along) ** 0.5
    u = (q - o) / d
    xs = [o + along * u + s * h * 1j * u for s in (1, -1)]
    for x in xs:  # the common chord is perpendicular to the centre line; x o is not
        assert abs(((x - xs[0] + xs[1] - x) * (q - o).conjugate()).real) < 1e-9
        assert abs(((x - o) * (q - o).conjugate()).real) > 1e-6
    red, dec = _decide(CC.format("cong o x o a"))
    assert dec.status == "holds" and dec.exact
    # (the planner may also build x rationally; an implicit x must stay one closed branch)
    assert len(dec.verdicts) == 1 and dec.branch.closed
    red, dec = _decide(CC.format("perp x o o q"))
    assert dec.status == "fails"


def test_discriminant_in_the_parameters_matches_an_instance():
    # the fraction that to_parameters gives agrees with the forward evaluation mod p
    red, dec = _decide(R91)
    br = branches(red)[0]
    inst = instantiate(red, [br], named=["a", "b", "c", "d"])[0]
    g = {n: [red.gens[x] for x in red.coords[n]] for n in "acd"}
    poly = g["d"][0] * g["c"][1] - g["a"][0]
    p, q = to_parameters(red, br.rules, poly)
    v = int(poly(*inst.point)) % red.p
    assert (int(p(*inst.point)) - v * int(q(*inst.point))) % red.p == 0


@pytest.mark.parametrize("name", ["r91", "r27"])
def test_shared_problems_flip(shared_dir, name):
    from bracketalg.alphageometry import find_problem, read_problems

    path = shared_dir / "benchmarks" / "alphageometry-dsl" / "newclid_testing_minimal_rules.txt"
    res = prove_problem(find_problem(read_problems(path, strict=False), name))
    assert res.status == "proved" and res.method == "probabilistic+exact"


def test_tangent_circles_give_a_double_root():
    # |cd| = |ab| = the diameter of the circle on ab: d is the antipode 2 o - c of c (the
    # triangle inequality |cd| <= |co| + |od| is an equality only on line c o)
    rng = random.Random(11)
    a, b = (complex(rng.uniform(-2, 2), rng.uniform(-2, 2)) for _ in range(2))
    o = (a + b) / 2
    c = o + abs(a - o) * cmath.exp(1j * rng.uniform(0, 6))
    d = 2 * o - c
    assert abs(abs(c - d) - abs(a - b)) < 1e-12 and abs(abs(d - o) - abs(a - o)) < 1e-12
    text = (
        "a b = segment a b; o = midpoint o a b; c = on_circle c o a; "
        "d = on_circum d a b c, eqdistance d c a b ? coll o c d"
    )
    red, dec = _decide(text)
    assert dec.status == "holds" and dec.exact
    res = prove_problem(parse_problem(text))
    assert res.status == "proved" and res.method == "probabilistic+exact"


@pytest.mark.slow
def test_roots_in_the_field_of_an_earlier_root(shared_dir, monkeypatch):
    # ISL 2013 G2: y (circle ANT and the perpendicular bisector of AB) has both roots in
    # K(t), t the irrational arc midpoint: each branch's rule must satisfy y's own quadratic
    import bracketalg.geometry.components as comp
    from bracketalg.alphageometry import find_problem, read_problems

    monkeypatch.setattr(comp, "MAX_TERMS", 200_000)
    path = shared_dir / "benchmarks" / "alphageometry-dsl" / "newclid_old_newclid_benchmark_50.txt"
    tr = translate(find_problem(read_problems(path, strict=False), "2013_sl_g2"))
    red = make_prover(tr, 0).reductor
    if red.rules["y"].kind != "implicit":
        pytest.skip("the planner built y rationally")
    brs = [b for b in branches(red) if any("field of" in c for c in b.choices)]
    # 2 without the gauge (y's roots); on the gauge's slice x's roots are in K(t) as well
    assert len(brs) == (4 if len(red.gauge.points) == 2 else 2)
    for br in instantiate(red, brs, named=["a", "b", "c", "t", "x", "y"]):
        assert int(red.rules["y"].implicit(*br.point)) % red.p == 0


def test_substituting_into_a_fraction_agrees_with_evaluation_and_keeps_zero():
    # (x^2 y + 1) / (x + y) with x = (y + 3) / (2 y - 1), against evaluating both at y = 5;
    # a zero numerator (degree -1 in flint) stays zero (2016 ISL G6 met it in a branch split)
    ctx = flint.fmpz_mpoly_ctx.get(("x", "y"), "lex")
    x, y = ctx.gens()
    p, q = _substitute((x**2 * y + 1, x + y), 0, y + 3, 2 * y - 1)
    assert p.degrees()[0] == q.degrees()[0] == 0
    xv = flint.fmpq(5 + 3, 2 * 5 - 1)
    assert flint.fmpq(p(0, 5)) / q(0, 5) == (xv**2 * 5 + 1) / (xv + 5)
    zero = ctx.from_dict({})
    assert _substitute((zero, x + 1), 0, y, y + 2)[0].is_zero()
    # a denominator that vanishes identically at x = 1 / y: undefined, not a zero division
    with pytest.raises(UndefinedOnBranch):
        _substitute((x + 2, x * y - 1), 0, ctx.constant(1), y)
