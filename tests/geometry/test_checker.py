"""The checker's proved degree bounds and its deterministic route on configurations.

The bound of the Schwartz-Zippel failure bound against the true degree found by
interpolation along a random line of the free parameters (an independent oracle: the
reduced numerator by rational reconstruction): along rational rules of the goal itself, with
an implicit (quadratic) rule of the norm ``v(u+) v(u-)`` over the rule's two roots (in
``GF(p^2)``), whose reduced numerator divides the resultant the bound is about.  And the grid
test as the prover's route: an identity certified ``deterministic``, a false goal refused.
And the resultant degree bound against flint's resultants of random polynomials."""

from __future__ import annotations

import random
from types import SimpleNamespace

import flint
import numpy as np
import pytest

from bracketalg.algebra.grid import GridRing, GridTest, grid_prime
from bracketalg.algebra.multimodular import Bounds
from bracketalg.errors import TooExpensiveError
from bracketalg.geometry import checker
from bracketalg.geometry.checker import Prover, resultant_degree
from bracketalg.geometry.formats.geo import parse_geo
from bracketalg.geometry.goals import goal_polynomials, parse_goal
from bracketalg.geometry.reductor import I_UNIT, ReductorSet
from tests.algebra._interpolation import numerator_degree

TWO_CIRCLES = """dimension 2
point O1 O2 A P
circle c1 c2
center O1 c1
center O2 c2
on A c1
on A c2
on P c1
on P c2
prove perpendicular A P O1 O2
"""

CIRCUMCENTRE = """dimension 2
point A B C O
equal_distance O A O B
equal_distance O B O C
prove equal_distance O A O C
"""


def _prover(text: str) -> Prover:
    return Prover(parse_geo(text, "test.geo"))


def _line(red, rng, p, count):
    free = tuple(red.index[v] for v in red.free_variables)
    a = [rng.randrange(p) for _ in free]
    b = [rng.randrange(p) for _ in free]
    s = np.arange(1, count + 1, dtype=np.int64)
    return free, s, np.array([(a[j] + s * b[j]) % p for j in range(len(free))])


def _values(red, config, goal, p, free, pts, algebraic=None):
    ring = GridRing(red.ctx, p, free, pts, red.index[I_UNIT], algebraic)
    values, relations = red.goal_values(config, goal, ring, algebraic=True)
    return ring, values, relations


@pytest.mark.parametrize("goal", ["equal_distance O A O C", "equal_distance O A A C"])
def test_rational_degree_bound_against_interpolation(goal):
    pr = _prover(CIRCUMCENTRE)
    red = pr.reductor
    assert red.rational
    g = parse_goal(goal, pr.config)
    bound = red.proved_degree(pr.norm, g)
    p, rng = grid_prime(3), random.Random(5)
    k = bound + 6
    free, s, pts = _line(red, rng, p, 2 * k + 1)
    ring, values, _ = _values(red, pr.norm, g, p, free, pts)
    assert not ring.bad.any()
    degs = [numerator_degree(s.tolist(), v.re.tolist(), p, k) for v in values]
    assert max(degs) <= bound
    if goal.endswith("O C"):
        assert max(degs) == -1  # an identity: zero on the whole line
    else:
        assert max(degs) >= 1


def _sqrt(a: int, p: int) -> tuple[int, int]:
    """A square root of ``a`` in ``GF(p)[i] = GF(p^2)`` (``p = 3 mod 4``): ``(re, im)``."""
    r = pow(a, (p + 1) // 4, p)
    if r * r % p == a % p:
        return r, 0
    return 0, pow(-a % p, (p + 1) // 4, p)  # sqrt(a) = i sqrt(-a)


def _mul(x, y, p):
    return (x[0] * y[0] - x[1] * y[1]) % p, (x[0] * y[1] + x[1] * y[0]) % p


@pytest.mark.parametrize("goal", ["perpendicular A P O1 O2", "equal_distance O1 A O2 A",
                                  "perpendicular A O1 A O2"])
def test_implicit_degree_bound_against_the_norm_by_interpolation(goal):
    pr = _prover(TWO_CIRCLES)
    red = pr.reductor
    assert not red.rational
    g = parse_goal(goal, pr.config)
    bound = red.proved_degree(pr.norm, g)
    # the bound of the expanded goal polynomials (the branch screens' one), same function
    polys = [red.as_poly(q) for q in goal_polynomials(pr.norm, g, red.symbols,
                                                      red.gens[I_UNIT])]
    expanded = red.proved_degree_of(polys)
    p, rng = grid_prime(1), random.Random(7)
    k = 2 * bound + 10
    free, s, pts = _line(red, rng, p, 2 * k + 1)
    _, _, rels = _values(red, pr.norm, g, p, free, np.zeros((len(free), 0), dtype=np.int64))
    (u, rel), = rels
    assert rel.bounds.gn[u] == 2  # a quadratic relation in its variable
    # its coefficients from its values at u = 0, 1, -1
    at = {}
    for c in (0, 1, -1):
        _, _, ((_, q),) = _values(red, pr.norm, g, p, free, pts,
                                  {u: (np.full(len(s), c), None)})
        assert q.im is None
        at[c] = q.re.tolist()
    half = pow(2, -1, p)
    roots = ([], [])
    for q0, q1p, q1m in zip(at[0], at[1], at[-1], strict=True):
        c2, c1 = ((q1p + q1m) * half - q0) % p, (q1p - q1m) * half % p
        assert c2 != 0
        sq = _sqrt((c1 * c1 - 4 * c2 * q0) % p, p)
        inv = pow(2 * c2, -1, p)
        for sign, out in ((1, roots[0]), (-1, roots[1])):
            out.append(((-c1 + sign * sq[0]) * inv % p, sign * sq[1] * inv % p))
    norms = None
    for branch in roots:
        re = np.array([r for r, _ in branch], dtype=np.int64)
        im = np.array([i for _, i in branch], dtype=np.int64)
        ring, values, _ = _values(red, pr.norm, g, p, free, pts, {u: (re, im)})
        assert not ring.bad.any()
        vals = [(int(a), 0 if v.im is None else int(b))
                for v in values for a, b in zip(v.re, v.im if v.im is not None else v.re)]
        norms = vals if norms is None else [_mul(x, y, p) for x, y in zip(norms, vals)]
    n = len(s)
    for j in range(len(values)):
        part = norms[j * n:(j + 1) * n]
        assert all(b == 0 for _, b in part)  # the norm lies in GF(p)(t)
        deg = numerator_degree(s.tolist(), [a for a, _ in part], p, k)
        assert deg <= bound and deg <= expanded
        if goal == "perpendicular A P O1 O2":
            assert deg == -1  # zero on both branches: a theorem
        else:
            assert deg >= 1


def test_deterministic_route_certifies_and_refuses(monkeypatch):
    # the symbolic routes too large (the elimination refused, the forward values capped
    # small): the grid decides
    def too_large(self, poly, max_terms=0):
        raise TooExpensiveError("too large", estimate=1, limit=0, parameter="max_terms")

    monkeypatch.setattr(ReductorSet, "reduce", too_large)
    monkeypatch.setattr(checker, "FORWARD_TERMS", 1)
    pr = _prover(CIRCUMCENTRE)
    r = pr.check("equal_distance O A O C")
    assert r.holds and r.method == "deterministic"
    assert isinstance(pr.reductor.certificate, GridTest)
    assert "points" in r.note and r.failure_probability == 0.0
    # the same shape, false: the grid refuses it (no certificate), the screen finds it false
    red = pr.reductor
    g = parse_goal("equal_distance O A A C", pr.config)
    assert red._deterministic(pr.norm, g, 400_000) is None
    assert not pr.check(g).holds


def _bounds_in_t(f, ts):
    """Bounds of ``f`` with the total degree counted in the variables ``ts`` only (as the
    program counts it: the implicit roots enter with total degree 0)."""
    b = Bounds.of(f, f.context().constant(1), None)
    b.tn = max((sum(m[j] for j in ts) for m in f.monoms()), default=0)
    return b


@pytest.mark.parametrize("seed", range(4))
def test_resultant_degree_bounds_flints_resultants(seed):
    # F(t, u1, u2) by Q2(t, u1, u2) (quadratic in u2), then by Q1(t, u1) (quadratic in u1)
    ctx = flint.fmpz_mpoly_ctx.get(("t1", "t2", "u1", "u2"), "lex")
    t1, t2, u1, u2 = ctx.gens()
    rng = random.Random(seed)

    def rand(gens, top):
        f = ctx.constant(rng.randint(1, 5))
        for _ in range(rng.randint(2, 5)):
            m = ctx.constant(rng.randint(-9, 9))
            for _ in range(rng.randint(1, top)):
                m = m * rng.choice(gens)
            f = f + m
        return f

    q1 = rand((t1, t2), 3) * u1 ** 2 + rand((t1, t2), 2) * u1 + rand((t1, t2), 3)
    q2 = rand((t1, u1), 2) * u2 ** 2 + rand((t2, u1), 3) * u2 + rand((t1, t2, u1), 3)
    f = rand((t1, t2, u1, u2), 4) + u2 * rand((t1, u1), 2)
    r2 = f.resultant(q2, "u2") if f.degrees()[3] else f
    r1 = r2.resultant(q1, "u1") if r2.degrees()[2] else r2
    assert r1 != 0 and r1.degrees()[2] == r1.degrees()[3] == 0
    true = max(sum(m[:2]) for m in r1.monoms())
    rels = [(2, SimpleNamespace(bounds=_bounds_in_t(q1, (0, 1)))),
            (3, SimpleNamespace(bounds=_bounds_in_t(q2, (0, 1))))]
    assert true <= resultant_degree(_bounds_in_t(f, (0, 1)), rels)
