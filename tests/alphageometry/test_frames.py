"""The exact angle frames of the AlphaGeometry reader: multiples of 36 degrees read off the
regular-pentagon frame (``rho = e^{i pi / 5}``).  Oracle: classical facts of the regular
pentagon (it closes after five equal sides turning by 72 degrees; each diagonal is parallel
to a side), and false variants of them that must not be proved."""

from fractions import Fraction

import pytest

from bracketalg.alphageometry import (
    parse_problems,
    prove_problem,
    prove_with_timeout,
    translate,
)

# a b c d e: a regular pentagon (clockwise: the directed angle from line ab to line bc is
# 108 = -72 degrees, and from line ba to the diagonal ac is -36 degrees), by lines only
PENTAGON = (
    "a b = segment a b; c = s_angle a b c 108o, s_angle b a c -36o; "
    "d = s_angle b c d 108o, s_angle c b d -36o; e = s_angle c d e 108o, s_angle d c e -36o"
)


def _problem(goal: str, name: str = "pentagon"):
    return parse_problems(f"{name}\n{PENTAGON} ? {goal}\n")[0]


def test_pentagon_frame_is_used_for_multiples_of_36():
    tr = translate(_problem("para b d e a"), "frame")
    assert tr.config is not None and not tr.free_angles  # 108 and -36 = 144: exact


def test_pentagon_frame_points_are_the_tenth_roots_of_unity():
    """``w_k - u0 = rho^k (u1 - u0)`` at a planner instance (over its field), with ``rho``
    a primitive 10th root of unity: ``|rho| = 1``, ``rho^5 = -1`` and ``c = 2 Re rho`` a root
    of ``c^2 - c - 1`` (``2 cos 36`` or ``2 cos 108``, not -2)."""
    from bracketalg.alphageometry.angles import _Angles
    from bracketalg.alphageometry.builder import _Builder
    from bracketalg.geometry.config import Configuration, GeoObject
    from bracketalg.geometry.planner import plan

    b = _Builder()
    b.angles = ang = _Angles(b, "frame", pentagon=True)
    w = [ang.power(k) for k in range(5)]
    u0, _ = b.unit()
    objects = [GeoObject(n, "point", auxiliary=True) for n in b.points]
    values = plan(Configuration(2, tuple(objects), tuple(b.cons)), seed=3).realization

    def mul(p, q):  # complex product
        return (p[0] * q[0] - p[1] * q[1], p[0] * q[1] + p[1] * q[0])

    v = [(values[x][0] - values[u0][0], values[x][1] - values[u0][1]) for x in w]
    n0 = v[0][0] * v[0][0] + v[0][1] * v[0][1]
    rho = mul(v[1], (v[0][0] / n0, -v[0][1] / n0))
    power = v[0]
    for k in range(1, 5):
        power = mul(power, rho)
        assert power == v[k]
    assert mul(power, rho) == (-v[0][0], -v[0][1])  # rho^5 = -1
    assert rho[0] * rho[0] + rho[1] * rho[1] == 1
    c = 2 * rho[0]
    assert c * c - c - 1 == 0


def test_regular_pentagon_diagonal_parallel_to_side():
    r = prove_problem(_problem("para b d e a"), seed=0, angles="frame", exact=False)
    assert r.status == "proved", r.note


def test_regular_pentagon_closes():
    r = prove_problem(_problem("cong e a a b"), seed=0, angles="frame", exact=False)
    assert r.status == "proved", r.note


@pytest.mark.parametrize("goal", ["para b d a c", "aconst e a a b 72o"])
def test_false_pentagon_facts_not_proved(goal):
    r = prove_with_timeout((_problem(goal), 3, 0))
    assert r.status != "proved"


def test_angle_frame_step():
    from bracketalg.alphageometry.angles import _Angles
    from bracketalg.alphageometry.builder import _Builder

    b = _Builder()
    ang = _Angles(b, "frame", pentagon=True)
    assert ang.step == 36 and ang.exact(Fraction(108)) and ang.exact(Fraction(90))
    assert not ang.exact(Fraction(60))


# -- rotations: ``x = s_angle a v x theta, on_circle x v a`` as the rotation of a about v ----
# Oracle: complex arithmetic at a planner instance (over its prime field): the ratio
# (x - v) / (a - v) is e^{i theta} -- |ratio| = 1 and Re ratio = cos theta, checked through
# the minimal polynomial of cos theta (the frame's roots are read as one of their
# conjugates) -- and classical facts of the regular hexagon and triangle.

HEXAGON = "o = free o; a = free a; " + "; ".join(
    f"{q} = s_angle {p} o {q} 60o, on_circle {q} o a" for p, q in zip("abcde", "bcdef")
)


def _mul(p, q):
    return (p[0] * q[0] - p[1] * q[1], p[0] * q[1] + p[1] * q[0])


def _ratio(values, x, v, a):
    """``(x - v) / (a - v)`` as a pair (re, im) over the instance's field."""
    p = (values[x][0] - values[v][0], values[x][1] - values[v][1])
    q = (values[a][0] - values[v][0], values[a][1] - values[v][1])
    n = q[0] * q[0] + q[1] * q[1]
    return _mul(p, (q[0] / n, -q[1] / n))


def _instance(text: str, seed: int = 0):
    from bracketalg.alphageometry import make_prover

    tr = translate(parse_problems(f"rotations\n{text}\n")[0], "frame")
    prover = make_prover(tr, seed)
    return tr, prover, prover.plan.realization


@pytest.mark.parametrize("seed", [0, 5])
def test_hexagon_vertices_are_rotations_by_60_degrees(seed):
    """``(v_k - o) / (a - o) = omega^k``, ``omega = e^{i pi / 3}`` (``Re omega = 1/2``,
    ``|omega| = 1``): the ray reading, as one rotation (not ``-omega``, the line's other
    point on the circle); the vertices after the first are rational (only the frame's apex
    is a square root)."""
    tr, prover, values = _instance(HEXAGON + " ? cong a b o a", seed)
    omega = _ratio(values, "b", "o", "a")
    assert 2 * omega[0] == 1 and omega[0] ** 2 + omega[1] ** 2 == 1
    power = omega
    for q in "cdef":
        power = _mul(power, omega)
        assert _ratio(values, q, "o", "a") == power
    assert _mul(power, omega) == (1, 0)  # omega^6 = 1: the hexagon closes
    assert set(tr.rotations) == set("bcef")  # d = 2 o - a: a point reflection
    assert {prover.reductor.rules[q].kind for q in "cdef"} == {"rational"}


@pytest.mark.parametrize("goal", ["cong a b o a", "para a b e d", "coll a o d", "cong b f c e"])
def test_regular_hexagon_facts_proved_exactly(goal):
    """Side = radius, opposite sides parallel, a long diagonal through the centre, two
    parallel short diagonals of equal length."""
    r = prove_problem(parse_problems(f"hexagon\n{HEXAGON} ? {goal}\n")[0], seed=0)
    assert r.status == "proved", r.note
    assert "exact" in r.method


@pytest.mark.parametrize("goal", ["cong a c o a", "para a b b c", "perp a b b c", "coll a o c"])
def test_false_hexagon_facts_not_proved(goal):
    """|ac| = sqrt 3 |oa|; consecutive sides meet at 120 degrees; c is off line ao: each
    fails on every branch (undecided, not refuted: the ray reading chose the branch)."""
    r = prove_with_timeout((parse_problems(f"hexagon\n{HEXAGON} ? {goal}\n")[0], 10, 0))
    assert r.status == "undecided" and "fails on every" in r.note, r.note


def test_rotation_reads_the_ray_angle():
    """``s_angle`` by 240 degrees with the circle is the mirror of the 60 degree point in
    the centre (its line is the same: only the ray tells them apart)."""
    text = (
        "o = free o; a = free a; b = s_angle a o b 60o, on_circle b o a; "
        "c = s_angle a o c 240o, on_circle c o a"
    )
    assert prove_problem(parse_problems(f"h\n{text} ? midp o b c\n")[0], seed=0).status == (
        "proved"
    )
    r = prove_with_timeout((parse_problems(f"h\n{text} ? cong b c o a\n")[0], 10, 0))
    assert r.status != "proved"


def test_equilateral_triangle_by_eqdistance():
    """``c = s_angle a b c 60o, eqdistance c b a b``: the apex of the equilateral triangle
    on ab (|ac| = |ab|), and not the other point of the line (there |ac| = sqrt 3 |ab|)."""
    text = "a b = segment a b; c = s_angle a b c 60o, eqdistance c b a b"
    _, _, values = _instance(text)
    omega = _ratio(values, "c", "b", "a")
    assert 2 * omega[0] == 1 and omega[0] ** 2 + omega[1] ** 2 == 1
    r = prove_problem(parse_problems(f"t\n{text} ? cong a c a b\n")[0], seed=0)
    assert r.status == "proved" and "exact" in r.method, r.note


def test_rotation_in_the_15_degree_frame():
    """A 45 degree angle elsewhere draws the 15 degree frame, where the turn by 60 degrees
    is ``1 + sqrt 3 J = 2 e^{i pi / 3}``: the rotation halves it."""
    text = (
        "o = free o; a = free a; b = s_angle a o b 60o, on_circle b o a; "
        "c = s_angle b o c 60o, on_circle c o a; x = s_angle a o x 45o"
    )
    tr, _, values = _instance(text)
    assert tr.rotations == ("b", "c")  # c: 120 degrees from a, 1 - sqrt 3 J = -2 e^{i 120}
    omega = _ratio(values, "b", "o", "a")
    assert 2 * omega[0] == 1 and omega[0] ** 2 + omega[1] ** 2 == 1
    assert _ratio(values, "c", "o", "a") == _mul(omega, omega)


def test_rotations_about_a_second_centre():
    """Rotations about a point off the adopted frame go through the frame's turn:
    ``(q - p) / (a - p) = e^{i 120}`` (Eisenstein: ``Re = -1/2``) and, in the pentagon
    frame, ``e^{i 36}`` (``cos 36`` a root of ``4 x^2 - 2 x - 1``, ``|.| = 1``)."""
    text = (
        "o = free o; a = free a; b = s_angle a o b 60o, on_circle b o a; p = free p; "
        "q = s_angle a p q 120o, on_circle q p a"
    )
    tr, _, values = _instance(text)
    assert set(tr.rotations) == {"b", "q"}
    w = _ratio(values, "q", "p", "a")
    assert 2 * w[0] == -1 and w[0] ** 2 + w[1] ** 2 == 1
    omega = _ratio(values, "b", "o", "a")
    assert _mul(omega, omega) == w  # one orientation for both
    text = (
        "a b = segment a b; c = s_angle a b c 108o, eqdistance c b a b; p = free p; "
        "q = s_angle c p q 36o, on_circle q p c"
    )
    tr, _, values = _instance(text)
    assert set(tr.rotations) == {"c", "q"}
    rho = _ratio(values, "q", "p", "c")
    assert rho[0] ** 2 + rho[1] ** 2 == 1 and 4 * rho[0] ** 2 - 2 * rho[0] - 1 == 0
    assert _mul(rho, _mul(rho, rho)) == _ratio(values, "c", "b", "a")


def test_rotation_in_the_pentagon_frame():
    """``c = s_angle a b c 108o, eqdistance c b a b``: ``(c - b) / (a - b) = e^{i 108}``,
    ``|.| = 1`` and ``cos 108 = (1 - sqrt 5) / 4`` a root of ``4 x^2 - 2 x - 1`` (with its
    conjugate cos 36; the other point of the line has ``-cos 108``, a root of ``4 x^2 + 2 x
    - 1``)."""
    text = "a b = segment a b; c = s_angle a b c 108o, eqdistance c b a b"
    tr, _, values = _instance(text)
    assert tr.rotations == ("c",)
    rho3 = _ratio(values, "c", "b", "a")
    assert rho3[0] ** 2 + rho3[1] ** 2 == 1
    assert 4 * rho3[0] ** 2 - 2 * rho3[0] - 1 == 0


def test_pentagon_by_rotations_about_its_centre():
    """Five points turned by 72 degrees about o: ``(v_k - o) / (a - o) = rho^{2k}`` with
    ``|rho^2| = 1``, ``cos 72 = (sqrt 5 - 1) / 4`` a root of ``4 x^2 + 2 x - 1`` (with its
    conjugate cos 144) and ``rho^{10} = 1`` (the pentagon closes); a diagonal is parallel
    to the opposite side."""
    text = "o = free o; a = free a; " + "; ".join(
        f"{q} = s_angle {p} o {q} 72o, on_circle {q} o a" for p, q in zip("abcd", "bcde")
    )
    _, _, values = _instance(text)
    rho2 = _ratio(values, "b", "o", "a")
    assert rho2[0] ** 2 + rho2[1] ** 2 == 1 and 4 * rho2[0] ** 2 + 2 * rho2[0] - 1 == 0
    power = rho2
    for q in "cde":
        power = _mul(power, rho2)
        assert _ratio(values, q, "o", "a") == power
    assert _mul(power, rho2) == (1, 0)
    r = prove_problem(parse_problems(f"p\n{text} ? para b e c d\n")[0], seed=0)
    assert r.status == "proved" and "exact" in r.method, r.note


def test_obm_hexagon_problem_proved_exactly(shared_dir):
    """obm_phase1_2016_p10 (regular hexagon of radius 1, lines through a at 45 degrees to
    ad): |rs| = 1, by exact reduction."""
    from bracketalg.alphageometry import find_problem, read_problems

    path = shared_dir / "benchmarks" / "alphageometry-dsl" / "newclid_large_examples.txt"
    problem = find_problem(read_problems(path), "obm_phase1_2016_p10")
    r = prove_problem(problem, seed=0)
    assert r.status == "proved" and "exact" in r.method, r.note
    false = parse_problems(f"f\n{problem.text.split('?')[0]}? lconst r t 1\n")[0]
    assert prove_with_timeout((false, 10, 0)).status != "proved"


def test_first_unit_length_is_the_unit():
    """``b = lconst b a 1`` first: the unit is the segment ab itself (any segment of that
    length serves: lengths are similarity invariant, the frame depends on the orientation
    only), so b is free; other lengths are multiples of |ab| (oracle: the stated lengths)."""
    text = "a = free a; b = lconst b a 1; c = free c; d = lconst d c 1; e = lconst e c 2"
    from bracketalg.alphageometry import make_prover

    prover = make_prover(translate(parse_problems(f"u\n{text} ? cong a b c d\n")[0]))
    red = prover.reductor  # b is free: a parameter, or a gauged point (geometry.gauge)
    assert red.rules["b"].kind == "free" or "b" in red.gauge.points
    for goal in ("cong a b c d", "lconst c e 2", "lconst a b 1"):
        r = prove_problem(parse_problems(f"u\n{text} ? {goal}\n")[0], seed=0)
        assert r.status == "proved" and "exact" in r.method, (goal, r.note)
    for goal in ("cong a b c e", "lconst c d 2", "cong a b a d"):
        r = prove_with_timeout((parse_problems(f"u\n{text} ? {goal}\n")[0], 10, 0))
        assert r.status != "proved", goal
