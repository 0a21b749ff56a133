"""The exact angle frames of the AlphaGeometry reader: multiples of 36 degrees read off the
regular-pentagon frame (``rho = e^{i pi / 5}``).  Oracle: classical facts of the regular
pentagon (it closes after five equal sides turning by 72 degrees; each diagonal is parallel
to a side), and false variants of them that must not be proved."""

from fractions import Fraction

import pytest

from bracketalg.geometry.formats.alphageometry import (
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
    from bracketalg.geometry.config import Configuration, GeoObject
    from bracketalg.geometry.formats.alphageometry import _Angles, _Builder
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
    from bracketalg.geometry.formats.alphageometry import _Angles, _Builder

    b = _Builder()
    ang = _Angles(b, "frame", pentagon=True)
    assert ang.step == 36 and ang.exact(Fraction(108)) and ang.exact(Fraction(90))
    assert not ang.exact(Fraction(60))
