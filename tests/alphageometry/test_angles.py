"""Fixed angles in AlphaGeometry problems: ``s_angle``, ``aconst``, ``acompute``,
``aequation``.

Oracles: ``math.tan`` for the exact constants; the directed angle of complex numbers
(``cmath.phase``) for the bracket form; exact values mod p at random instances for the
constructions (the tangent of the constructed angle against the frame's own ``J`` and
``sqrt 3``); classical facts (angle sum, inscribed angle, 30-60-90 and 45-45-90 triangles)
whose expected angle is computed numerically; and an independent floating-point drawing of
the problems' real diagrams (:func:`_draw`) for every benchmark problem we prove.
"""

from __future__ import annotations

import cmath
import math
import random
from fractions import Fraction

import flint
import pytest

from bracketalg.alphageometry import (
    angle_bracket,
    construction_points,
    make_prover,
    parse_problem,
    prove_problem,
    read_problems,
    translate,
)
from bracketalg.alphageometry.angles import _TAN15, _angle_degrees
from bracketalg.geometry.brackets import parse_bracket_expression

DSL = "benchmarks/alphageometry-dsl"


def _line_angle(u: complex, v: complex) -> float:
    """The directed angle from a line of direction u to one of direction v, in degrees
    mod 180."""
    return math.degrees(cmath.phase(v / u)) % 180


def _close(x: float, y: float, tol: float = 1e-6) -> bool:
    d = (x - y) % 180
    return min(d, 180 - d) < tol


# ----------------------------------------------------------------------------- constants


@pytest.mark.parametrize(
    "text, degrees",
    [("1pi/3", 60), ("5pi/6", 150), ("2pi/3", 120), ("1pi/2", 90), ("pi", 0), ("63o", 63),
     ("180o", 0), ("200o", 20), ("30", 30), ("4pi/9", 80), ("-30o", 150)],
)
def test_angle_constants_in_degrees_mod_180(text, degrees):
    assert _angle_degrees(text, None) == degrees


def test_exact_tangents_of_multiples_of_15_degrees():
    for k, (q, a, b) in _TAN15.items():
        assert math.isclose((a + b * math.sqrt(3)) / q, math.tan(math.radians(k)), rel_tol=1e-12)
    assert sorted(_TAN15) == [k for k in range(15, 180, 15) if k != 90]


def _value(expr: str, pts: dict[str, complex]) -> complex:
    """The bracket expression at Gaussian-integer points, exactly (reduced by i^2 = -1)."""
    homog = {n: (flint.fmpq(int(z.real)), flint.fmpq(int(z.imag)), 1) for n, z in pts.items()}
    ring = flint.fmpq_mpoly_ctx.get(("i",), "lex")
    v = parse_bracket_expression(expr).evaluate(homog, 2, ring.gens()[0])
    return sum(int(c) * (1j ** int(k[0])) for k, c in v.to_dict().items())


def _gauss(rng: random.Random) -> complex:
    return complex(rng.randint(-5, 5), rng.randint(-5, 5))


def test_angle_bracket_is_the_directed_angle_relation():
    """``k1 angle(ab, cd) + k2 angle(ab, pq) = 0`` (or 90): ``q - p`` is ``b - a`` turned by
    ``-k1 angle(ab, cd) / k2`` (and 90 / k2), as Gaussian integers."""
    rng = random.Random(3)
    checked = 0
    while checked < 30:
        a, b, c, d, p = (_gauss(rng) for _ in range(5))
        if 0 in (b - a, d - c):
            continue
        k1, k2, right = rng.choice([1, 2, -1, 3, -2]), rng.choice([1, -1]), rng.random() < 0.5
        z1 = (d - c) * (b - a).conjugate()  # its argument is angle(ab, cd)
        turn = (z1.conjugate() if k1 > 0 else z1) ** abs(k1) * (1j if right else 1)
        q = p + (b - a) * (turn if k2 == 1 else turn.conjugate())
        pts = dict(a=a, b=b, c=c, d=d, p=p, q=q)
        total = k1 * _line_angle(b - a, d - c) + k2 * _line_angle(b - a, q - p)
        assert _close(total, 90 if right else 0)  # the oracle: phases of complex numbers
        lines = [(("a", "b"), ("c", "d"), k1), (("a", "b"), ("p", "q"), k2)]
        assert _value(angle_bracket(lines, right), pts) == 0
        assert _value(angle_bracket(lines, not right), pts) != 0
        pts["q"] = q + 1 if (q + 1 - p) * turn.conjugate() != 0 else q + 1j
        if not _close(k1 * _line_angle(b - a, d - c) + k2 * _line_angle(b - a, pts["q"] - p),
                      90 if right else 0):
            assert _value(angle_bracket(lines, right), pts) != 0
        checked += 1


# ----------------------------------------------------------------------------- constructions


def _tan(inst, x, y, z, w, p):
    """tan of the directed angle from line xy to line zw, mod p (None when 90 degrees)."""
    u = [inst[y][i] - inst[x][i] for i in range(2)]
    v = [inst[w][i] - inst[z][i] for i in range(2)]
    dot, cross = u[0] * v[0] + u[1] * v[1], u[0] * v[1] - u[1] * v[0]
    return None if dot == 0 else cross / dot


def _j_coordinate(inst, u0, u1, pt):
    """``cross(s, pt - u0) / |s|^2``, ``s = u1 - u0``: the coefficient of ``J s``."""
    v = [inst[u1][i] - inst[u0][i] for i in range(2)]
    w = [inst[pt][i] - inst[u0][i] for i in range(2)]
    return (v[0] * w[1] - v[1] * w[0]) / (v[0] ** 2 + v[1] ** 2)


@pytest.mark.parametrize("degrees", [15, 45, 60, 105, 150])  # each kind of (q, a, b)
def test_s_angle_in_the_frame_has_the_exact_tangent(degrees):
    """At random instances mod p (either root of each square root): ``u2 - u0 = e J s`` with
    ``e^2 = 1``, ``y - u0 = r J s`` with ``r^2 = 3``, and the constructed angle's tangent is
    ``tan(degrees) = (a + b sqrt 3) / q`` read with ``J -> e J`` and ``sqrt 3 -> r / e``:
    ``(a e + b r) / q``."""
    # a 45 degrees angle too: the frame with J (else multiples of 30 use the Eisenstein one)
    text = f"a b = segment a b; x = s_angle a b x {degrees}o; y = s_angle a b y 45o ? coll a b x"
    tr = translate(parse_problem(text), "frame")
    prover = make_prover(tr, seed=5)
    u0, u1, u2, y = _frame_points(tr)
    q, a, b = _TAN15[degrees]
    for inst in prover.instances(4):
        e = _j_coordinate(inst, u0, u1, u2)
        assert e * e == 1
        r = _j_coordinate(inst, u0, u1, y) if b else flint.nmod(0, prover.p)
        assert b == 0 or r * r == 3
        assert _tan(inst, "a", "b", "b", "x", prover.p) == (a * e + b * r) / q


@pytest.mark.parametrize("degrees", [30, 60, 120, 150])
def test_s_angle_in_the_eisenstein_frame_has_the_exact_tangent(degrees):
    """Multiples of 30 degrees only: ``u2 - u0 = omega s``, ``omega = 1/2 + h J`` with
    ``h^2 = 3/4`` (either root), and ``e^{i psi}`` is proportional to ``mu = a + c omega``, so
    the constructed angle's tangent is ``c h / (a + c / 2)``."""
    from bracketalg.alphageometry.angles import _EISENSTEIN

    text = f"a b = segment a b; x = s_angle a b x {degrees}o ? coll a b x"
    tr = translate(parse_problem(text), "frame")
    cons = tr.config.constraints
    u2, u0, _, u1 = next(c.args for c in cons if c.kind == "equal_distance" and c.args[0] == "_a3")
    prover = make_prover(tr, seed=5)
    a, c = _EISENSTEIN[degrees]
    for inst in prover.instances(4):
        h = _j_coordinate(inst, u0, u1, u2)
        assert 4 * h * h == 3
        assert _tan(inst, "a", "b", "b", "x", prover.p) == 2 * c * h / (2 * a + c)


def _frame_points(tr):
    """``u0, u1, u2, y`` of the frame, found by their constraints."""
    cons = tr.config.constraints
    u2, u0, _, u1 = next(c.args for c in cons if c.kind == "perpendicular" and c.args[0] == "_a3")
    on_axis = {c.args[0] for c in cons if c.kind == "collinear" and c.args[1:] == (u0, u2)}
    roots = [c.args[1] for c in cons if c.kind == "equal_distance" and c.args[1] in on_axis]
    return u0, u1, u2, roots[0] if roots else None  # no sqrt 3 for multiples of 45


def test_free_angles_differing_by_a_right_angle_share_a_generator():
    text = "a b = segment a b; x = s_angle a b x 63o; c d = segment c d; y = s_angle c d y 153o"
    tr = translate(parse_problem(text + " ? coll a b x"))
    assert len(tr.free_angles) == 1
    prover = make_prover(tr, seed=2)
    for inst in prover.instances(3):
        t1, t2 = _tan(inst, "a", "b", "b", "x", prover.p), _tan(inst, "c", "d", "d", "y", prover.p)
        assert t1 * t2 == -1  # tan(phi + 90) = -1 / tan(phi)


# ----------------------------------------------------------------------------- classical facts


def _triangle_angles(alpha: float, beta: float) -> dict[str, complex]:
    """a = 0, b = 1, c with angle(ba, ac) = alpha and angle(ab, bc) = beta (s_angle b a c
    alpha, s_angle a b c beta), by intersecting the two lines."""
    a, b = 0j, 1 + 0j
    da = (a - b) * cmath.exp(1j * math.radians(alpha))  # direction of line ac
    db = (b - a) * cmath.exp(1j * math.radians(beta))
    t = ((b - a) * db.conjugate()).imag / (da * db.conjugate()).imag
    return {"a": a, "b": b, "c": a + t * da}


@pytest.mark.parametrize("alpha, beta", [(40, 110), (25, 70), (63, 143)])
def test_angle_sum_of_a_triangle(alpha, beta):
    pts = _triangle_angles(alpha, beta)
    gamma = _line_angle(pts["a"] - pts["c"], pts["b"] - pts["c"])  # angle(ca, cb)
    assert _close(gamma, (beta - alpha) % 180)  # the oracle's own check of the sum
    text = f"a b = segment a b; c = s_angle b a c {alpha}o, s_angle a b c {beta}o ? aconst c a c b "
    assert prove_problem(parse_problem(text + f"{round(gamma)}o")).status == "proved"
    wrong = prove_problem(parse_problem(text + f"{round(gamma) + 10}o"))
    assert wrong.status == "undecided"  # free angles: a failure is not a refutation


def test_inscribed_angle_theorem():
    pts = _triangle_angles(40, 115)
    gamma = _line_angle(pts["a"] - pts["c"], pts["b"] - pts["c"])
    central = (2 * gamma) % 180  # angle(oa, ob) = 2 angle(ca, cb) mod 180
    text = "a b = segment a b; c = s_angle b a c 40o, s_angle a b c 115o; o = circle o a b c"
    res = prove_problem(parse_problem(f"{text} ? aconst o a o b {round(central)}o"))
    assert res.status == "proved", res
    # the angle between the tangent-free chord and a radius: aequation (r88-like)
    res = prove_problem(parse_problem(
        "a b c = triangle a b c; o = circle o a b c ? aequation 1/1 a b b c 1/1 c a a o 90o"))
    assert res.status == "proved"
    res = prove_problem(parse_problem(
        "a b c = triangle a b c; o = circle o a b c ? aequation 1/1 a b b c 1/1 c a a o 60o"))
    assert res.status != "proved"


@pytest.mark.parametrize(
    "text, status",
    [
        # 30-60-90: the side opposite 30 degrees is half the hypotenuse
        ("a b = segment a b; c = s_angle a b c 30o, on_tline c a a b ? rconst b c a c 2/1",
         "proved"),
        ("a b = segment a b; c = s_angle a b c 30o, on_tline c a a b ? rconst b c a c 3/1",
         "not proved"),  # false at the real angle: refuted or undecided
        # 45-45-90 and the equilateral triangle
        ("a b = segment a b; c = s_angle a b c 45o, on_tline c a a b ? cong a b a c", "proved"),
        ("a b = segment a b; c = s_angle a b c 50o, eqdistance c b a b ? cong a c a b",
         "not proved"),
        ("a b = segment a b; c = s_angle a b c 45o, on_tline c a a b ? aconst b c a c 45o",
         "proved"),
        ("a b = segment a b; c = s_angle a b c 45o, on_tline c a a b ? aconst b c a c 135o",
         "not proved"),
        ("a b = segment a b; c = s_angle a b c 45o, on_tline c a a b ? acompute b c a c",
         "proved"),
    ],
)
def test_exact_angles_in_the_frame(text, status):
    res = prove_problem(parse_problem(text), exact=False)  # the exact reductions are slow
    if status == "not proved":  # never a proof; a refutation only in the exact frame
        assert res.status in ("undecided", "refuted"), res
    else:
        assert res.status == status, res


@pytest.mark.parametrize(
    "alpha, beta, goal",
    [(120, 60, "cong a c a b"), (150, 105, "r2const b c a b 1/2")],
)
def test_triangles_with_exact_angles(alpha, beta, goal):
    """The equilateral triangle (angles 60, 60) and the triangle with angles 30, 105, 45
    (``|bc| / |ab| = sin 30 / sin 45``): checked on the drawn triangle, then proved with
    the exact frame (as free angles they are no identity)."""
    pts = _triangle_angles(alpha, beta)
    ab, ac, bc = (abs(pts[y] - pts[x]) for x, y in ("ab", "ac", "bc"))
    assert math.isclose(ac, ab) if goal.startswith("cong") else math.isclose(bc**2 / ab**2, 0.5)
    text = f"a b = segment a b; c = s_angle b a c {alpha}o, s_angle a b c {beta}o ? {goal}"
    assert prove_problem(parse_problem(text), angles="free").status == "undecided"
    assert prove_problem(parse_problem(text), exact=False).status == "proved"


def test_free_angle_failure_is_never_a_refutation():
    problem = parse_problem("a b = segment a b; x = s_angle a b x 30 ? perp a b a x")
    assert prove_problem(problem, angles="free").status == "undecided"
    assert translate(problem, "free").free_angles  # 30 degrees read as a free angle
    assert prove_problem(problem, exact=False).status in ("undecided", "refuted")  # the frame
    res = prove_problem(parse_problem("a b c = triangle a b c ? aconst a b b c 1pi/3"))
    assert res.status in ("undecided", "refuted")  # a generic triangle: false


# ----------------------------------------------------------------------------- benchmarks


def _circle3(a, b, c):
    """Centre of the circle through a, b, c."""
    num = abs(a) ** 2 * (b - c) + abs(b) ** 2 * (c - a) + abs(c) ** 2 * (a - b)
    return num / (a.conjugate() * (b - c) + b.conjugate() * (c - a) + c.conjugate() * (a - b))


def _meet(l1, l2, rng, avoid):
    """A real intersection point of two loci ``("line", p, d)`` / ``("circle", o, r)``."""
    if l1[0] == "circle" and l2[0] == "line":
        l1, l2 = l2, l1
    if l1[0] == "line" and l2[0] == "line":
        (_, p, d), (_, q, e) = l1, l2
        t = ((q - p) * e.conjugate()).imag / (d * e.conjugate()).imag
        return [p + t * d]
    if l1[0] == "line":
        (_, p, d), (_, o, r) = l1, l2
        d = d / abs(d)
        w = p - o
        bq = (w * d.conjugate()).real
        disc = bq * bq - (abs(w) ** 2 - r * r)
        roots = [] if disc < 0 else [-bq + s * math.sqrt(disc) for s in (1, -1)]
        pts = [p + t * d for t in roots]
    else:
        (_, o1, r1), (_, o2, r2) = l1, l2
        dd = abs(o2 - o1)
        x = (dd * dd + r1 * r1 - r2 * r2) / (2 * dd)
        h2 = r1 * r1 - x * x
        u = (o2 - o1) / dd
        pts = [] if h2 < 0 else [o1 + u * (x + s * 1j * math.sqrt(h2)) for s in (1, -1)]
    pts = [z for z in pts if all(abs(z - q) > 1e-6 * (1 + abs(q)) for q in avoid)]
    rng.shuffle(pts)
    return pts


def _locus(name, args, p, rng):
    """The locus (or the point) of one construction at the drawn points ``p``."""
    g = lambda i: p[args[i]]  # noqa: E731
    if name == "s_angle":
        a, b = g(0), g(1)
        theta = math.radians(float(_angle_degrees(args[3], None)))
        return ("line", b, (b - a) * cmath.exp(1j * theta))
    if name == "on_line":
        return ("line", g(1), g(2) - g(1))
    if name == "on_pline":
        return ("line", g(1), g(3) - g(2))
    if name == "on_tline":
        return ("line", g(1), 1j * (g(3) - g(2)))
    if name == "eqdistance":
        return ("circle", g(1), abs(g(3) - g(2)))
    if name == "on_circle":
        return ("circle", g(1), abs(g(2) - g(1)))
    if name == "on_circum":
        o = _circle3(g(1), g(2), g(3))
        return ("circle", o, abs(g(1) - o))
    if name == "lconst":
        return ("circle", g(1), float(Fraction(args[2])))
    if name == "midpoint":
        return ("point", (g(1) + g(2)) / 2)
    if name == "circle":
        return ("point", _circle3(g(1), g(2), g(3)))
    if name == "orthocenter":
        a, b, c = g(1), g(2), g(3)
        return ("point", a + b + c - 2 * _circle3(a, b, c))
    if name == "eq_triangle":
        b, c = g(1), g(2)
        return ("point", b + (c - b) * cmath.exp(1j * math.pi / 3 * rng.choice([1, -1])))
    raise KeyError(name)


def _draw(problem, rng) -> dict[str, complex] | None:
    """The problem's diagram in floating point, from its own definitions (not from our
    translation): random free points, loci intersected, a random real root (None when a
    step has none)."""
    p: dict[str, complex] = {}
    for clause in problem.clauses:
        loci = []
        for t in clause.terms:
            if t.name in ("segment", "triangle", "free"):
                for x in clause.outputs:
                    p[x] = complex(rng.uniform(-4, 4), rng.uniform(-4, 4))
                continue
            loci.append(_locus(t.name, construction_points(t, clause.outputs), p, rng))
        if not loci:
            continue
        (x,) = clause.outputs
        if loci[0][0] == "point":
            p[x] = loci[0][1]
        elif len(loci) == 1:
            kind, c, d = loci[0]
            s = rng.uniform(-2, 2)
            p[x] = c + s * d if kind == "line" else c + d * cmath.exp(1j * s)
        else:
            pts = _meet(loci[0], loci[1], rng, list(p.values()))
            if not pts:
                return None
            p[x] = pts[0]
    return p


def _holds(goal, p) -> bool:
    g = [p.get(x) for x in goal.args]
    dist = lambda i, j: abs(g[j] - g[i])  # noqa: E731
    scale = max(abs(z) for z in p.values())
    if goal.name == "perp":
        return abs(((g[1] - g[0]) * (g[3] - g[2]).conjugate()).real) < 1e-7 * scale**2
    if goal.name == "cong":
        return abs(dist(0, 1) - dist(2, 3)) < 1e-7 * scale
    if goal.name == "rconst":
        return abs(dist(0, 1) / dist(2, 3) - float(Fraction(goal.args[4]))) < 1e-7
    if goal.name == "lconst":
        return abs(dist(0, 1) - float(Fraction(goal.args[2]))) < 1e-7 * scale
    if goal.name == "aconst":
        angle = _line_angle(g[1] - g[0], g[3] - g[2])
        return _close(angle, float(_angle_degrees(goal.args[4], None)), 1e-6)
    raise KeyError(goal.name)


ANGLE_PROBLEMS = [  # proved
    ("newclid_examples.txt", "angles_in_triangle"),
    ("newclid_examples.txt", "suplementary_angles"),
    ("newclid_examples.txt", "ar_two_triangles_angle_chasing"),
    ("newclid_examples.txt", "ar_three_triangles_angle_chasing"),
    ("newclid_examples.txt", "ar_construction_tester"),
    ("newclid_large_examples.txt", "worlds_hardest_easy_geometry_problem1_with_construction"),
    ("newclid_large_examples.txt", "two_goals_perp_cong"),
    ("newclid_large_examples.txt", "1995_p1"),
]
TRUE_ON_A_BRANCH = [  # a line or circle meets a circle twice: the goal holds for one point
    ("newclid_examples.txt", "angles_eq_triangle"),
    ("newclid_examples.txt", "regular_triangle_side"),
    ("newclid_large_examples.txt", "regular_pentagon"),
    ("newclid_large_examples.txt", "regular_hexagon"),
]


def _problem(shared_dir, file, name):
    return next(p for p in read_problems(shared_dir / DSL / file) if p.name == name)


def _share_true(problem, draws: int = 40) -> tuple[int, int]:
    """(drawings where every goal holds, drawings)."""
    rng = random.Random(11)
    drawings = [p for p in (_draw(problem, rng) for _ in range(draws)) if p is not None]
    return sum(all(_holds(g, p) for g in problem.goals) for p in drawings), len(drawings)


@pytest.mark.parametrize("file, name", ANGLE_PROBLEMS + TRUE_ON_A_BRANCH)
def test_benchmark_angle_problems_are_true_in_the_drawing(shared_dir, file, name):
    """The real diagram, drawn from the problem's own definitions: every goal holds on every
    drawing, or (TRUE_ON_A_BRANCH) on a good share of them -- a false goal holds on none."""
    good, total = _share_true(_problem(shared_dir, file, name))
    assert total >= 10
    assert good == total if (file, name) not in TRUE_ON_A_BRANCH else good >= total // 5


@pytest.mark.parametrize("file, name", ANGLE_PROBLEMS)
def test_benchmark_angle_problems_are_proved(shared_dir, file, name):
    res = prove_problem(_problem(shared_dir, file, name), exact=False)
    assert res.status == "proved", res


def test_malformed_angle_goals_give_located_errors():
    from bracketalg.errors import InputError

    for text, column in [
        ("a b c = triangle a b c ? aconst a b c 1pi/3", 26),
        ("a b c = triangle a b c ? aconst a b b c 1pi/0", 26),
        ("a b c = triangle a b c ? aequation 1/1 a b b c", 26),
    ]:
        with pytest.raises(InputError) as err:
            translate(parse_problem(text))
        assert err.value.location.column == column
