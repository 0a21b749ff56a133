"""geometry.triangular: the triangular sets of plans with blocks and the block prover.

Oracles: fresh instances drawn independently of the triangular set (each block solved again
at new random values) lie on its component; the exact proof of Example 5 as the paper gives
it (characteristic sets, no constructive order).
"""

from __future__ import annotations

import random
from pathlib import Path

import flint

from bracketalg.algebra.linalg import PRIME_1_MOD_4 as PRIME
from bracketalg.algebra.polynomials import coefficients_in
from bracketalg.errors import InfeasibleError
from bracketalg.geometry.blocks import plan_with_blocks, realize_plan
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.dof import Field
from bracketalg.geometry.goals import goal_polynomials
from bracketalg.geometry.triangular import BlockProver, TriangularSet

COUPLED = Path(__file__).resolve().parents[2] / "examples" / "coupled"


def test_example_5_block_and_exact_proof():
    cfg = read_configuration(COUPLED / "rectangle_example5.geo")
    pl = plan_with_blocks(cfg)
    (block,) = pl.blocks
    # C and D cannot come one after the other: both are in the block, with the lines AD, BC
    assert {"C", "D"} <= set(block.objects) and block.dof == 0
    r = BlockProver(cfg, pl).check("perpendicular A B A D", exact=True)
    assert r.holds and r.method == "exact" and r.failure_probability == 0.0
    assert any("block" in c for c in r.nondegeneracy)


def test_triangular_set_vanishes_at_fresh_instances():
    """The triangular set vanishes at instances drawn independently (each block solved again
    at new random values): on the only root for Example 5; on one of the two roots of the
    square's block (the squares on either side of AB are two components, the set describes
    the plan's)."""
    for name, roots in (("rectangle_example5.geo", 1), ("square.geo", 2)):
        pl = plan_with_blocks(read_configuration(COUPLED / name))
        tri = TriangularSet(pl)
        rng = random.Random(5)
        for _ in range(3):
            branches = realize_plan(pl, Field(pl.p), rng, branches=4)
            assert len(branches) == roots
            on = []
            for inst in branches:
                values = [0] * len(tri.ring.names)
                for n, v in inst.items():
                    for var, x in zip(tri.coords[n], v, strict=True):
                        values[tri.index[var]] = int(x)
                on.append(all(int(e.poly(*values)) % pl.p == 0 for e in tri.chain))
            assert on.count(True) == 1


# -- the readings of the non-degeneracy factors -----------------------------------------------


def _degenerate_instance(tri, reading, rng):
    """Integer values of every coordinate of ``tri``'s ring that make ``reading`` true,
    built from the classical constructions (not from the reading's polynomial)."""
    vals = {v: rng.randrange(-50, 51) for v in tri.index}
    coords = tri.coords
    dim = tri.config.dimension

    def pt(n):
        return [vals[v] for v in coords[n]]

    def put(n, xs):
        vals.update(zip(coords[n], xs, strict=True))

    kind, args = reading.kind, reading.args
    t = rng.randrange(2, 9)
    if kind == "coordinate":
        vals[coords[args[0]][reading.axis]] = 0
    elif kind == "same_coordinate":
        a, b = args
        vals[coords[b][reading.axis]] = vals[coords[a][reading.axis]]
    elif kind == "collinear":
        p, q, r = args
        put(r, [x + t * (y - x) for x, y in zip(pt(p), pt(q), strict=True)])
    elif kind == "midpoint":
        m, a, b = args
        w = [rng.randrange(-9, 10) for _ in range(dim)]
        put(a, [x + 2 * y for x, y in zip(pt(b), w, strict=True)])
        put(m, [x + y for x, y in zip(pt(b), w, strict=True)])
    elif kind in ("parallel", "perpendicular", "equal_distance") and len(args) == 4:
        p, q, r, s = args
        u = [y - x for x, y in zip(pt(p), pt(q), strict=True)]
        if kind == "parallel":
            w = [t * x for x in u]
        elif kind == "equal_distance":  # a quarter turn about the z axis keeps the length
            w = [-u[1], u[0], *u[2:]]
        elif dim == 2:
            w = [-t * u[1], t * u[0]]
        else:
            z = [rng.randrange(-9, 10) for _ in range(3)]
            w = [u[1] * z[2] - u[2] * z[1], u[2] * z[0] - u[0] * z[2], u[0] * z[1] - u[1] * z[0]]
        put(s, [x + y for x, y in zip(pt(r), w, strict=True)])
    elif kind in ("parallel", "perpendicular") and dim == 2:  # two lines (a, b): ax + by + 1
        a, b = args
        la = pt(a)
        put(b, [t * la[0], t * la[1]] if kind == "parallel" else [-t * la[1], t * la[0]])
    elif kind == "isotropic":  # direction (1, i) mod the prime: a^2 + b^2 = 0 there
        if len(args) == 1:
            put(args[0], [t, t * I_MOD % PRIME])
        else:
            p, q = args
            put(q, [x + y for x, y in zip(pt(p), [t, t * I_MOD % PRIME, 0][:dim],
                                           strict=True)])
    elif kind == "on" and dim == 2:  # P = (1, k) on a x + b y + 1 = 0 with a = -1 - b k
        p, line = args
        k, bb = rng.randrange(-9, 10), rng.randrange(-9, 10)
        put(p, [1, k])
        put(line, [-1 - bb * k, bb])
    else:
        raise AssertionError(f"no construction for {kind}")
    return [vals[v] for v in tri.ring.names]


def _symbolic_relations(tri):
    """Polynomials written here from the classical formulas, with the reading expected."""
    g = tri.gens
    a, b, c, d = ([g[f"{n}_1"], g[f"{n}_2"]] for n in "ABCD")

    def sub(p, q):
        return [x - y for x, y in zip(p, q, strict=True)]

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    def dot(u, v):
        return u[0] * v[0] + u[1] * v[1]

    la, lb = [g["line_A_B_1"], g["line_A_B_2"]], [g["line_C_D_1"], g["line_C_D_2"]]
    return [
        (cross(sub(b, a), sub(c, a)), "collinear", ("A", "B", "C")),
        (3 * cross(sub(b, a), sub(d, c)), "parallel", ("A", "B", "C", "D")),
        (-dot(sub(b, a), sub(d, c)), "perpendicular", ("A", "B", "C", "D")),
        (dot(sub(b, a), sub(b, a)) - dot(sub(d, c), sub(d, c)), "equal_distance",
         ("A", "B", "C", "D")),
        (cross(la, lb), "parallel", ("line_A_B", "line_C_D")),
        (dot(la, lb), "perpendicular", ("line_A_B", "line_C_D")),
        (la[0] * c[0] + la[1] * c[1] + 1, "on", ("C", "line_A_B")),
        (2 * d[0] - a[0] - b[0], "midpoint", ("D", "A", "B")),
        (a[1] - c[1], "same_coordinate", ("A", "C")),
        (la[0] ** 2 + la[1] ** 2, "isotropic", ("line_A_B",)),
        (dot(sub(b, d), sub(b, d)), "isotropic", ("B", "D")),
    ]


def test_each_reading_of_a_factor_vanishes_on_an_instance_where_it_is_made_true():
    cfg = read_configuration(COUPLED / "rhombus.geo")
    tri = TriangularSet(plan_with_blocks(cfg))
    rng = random.Random(5)
    found = [(f, r) for e in tri.chain for f, r in e.factors]
    assert found and {r.kind for _, r in found} >= {"coordinate", "same_coordinate"}
    # each factor met in the triangular set, and classical relations written out here
    cases = found + [(f, tri.reading(tri.as_poly(f))) for f, _, _ in _symbolic_relations(tri)]
    for (_, kind, args), (_, r) in zip(_symbolic_relations(tri), cases[len(found):],
                                       strict=True):
        assert (r.kind, set(r.args)) == (kind, set(args)), (r, kind, args)
    for f, r in cases:
        if r.kind == "polynomial" or r.reduced:  # reduced readings: the next test
            continue
        for _ in range(3):
            assert int(f(*_degenerate_instance(tri, r, rng))) % PRIME == 0, (r, f)
        # and the factor does not vanish identically: a random instance keeps it non-zero
        other = [rng.randrange(-50, 51) for _ in tri.ring.names]
        assert f(*other) != 0 or f(*[x + 1 for x in other]) != 0


def test_block_conditions_are_read_per_factor_in_the_proof():
    cfg = read_configuration(COUPLED / "diagonals.geo")
    r = BlockProver(cfg, plan_with_blocks(cfg)).check("perpendicular A B A D", exact=True)
    assert r.holds
    assert any("A and B have different" in c and "block C, D, M" in c for c in r.nondegeneracy)


# -- the proved Schwartz-Zippel degree bound through blocks -----------------------------------


#: a square root of -1 mod PRIME (isotropic directions)
I_MOD = int(flint.nmod(PRIME - 1, PRIME).sqrt())


def _relation_at(reading, inst) -> int:
    """The relation of a reduced reading at an instance, from the classical formulas."""
    v = {n: [int(x) for x in c] for n, c in inst.items()}
    if reading.kind == "coordinate":
        return v[reading.args[0]][reading.axis]
    if reading.kind == "same_coordinate":
        a, b = reading.args
        return v[a][reading.axis] - v[b][reading.axis]
    if reading.kind == "isotropic" and len(reading.args) == 1:
        a, b = v[reading.args[0]]
        return a * a + b * b
    raise AssertionError(reading.kind)


def test_reduced_readings_hold_exactly_where_their_factor_vanishes_on_the_configuration():
    """A reading of a factor reduced by the steps before the block: at instances of the
    configuration drawn by the block solver (not the triangular set) at a small prime, the
    relation vanishes exactly where the factor does."""
    cfg = read_configuration(COUPLED / "rectangle_example5.geo")
    pl = plan_with_blocks(cfg)
    tri = TriangularSet(pl)
    reduced = [(f, r) for e in tri.chain for f, r in e.factors if r.reduced]
    assert {r.kind for _, r in reduced} >= {"coordinate", "isotropic"}
    p, rng = 29, random.Random(2)  # p = 1 mod 4: isotropic directions exist mod p
    block = set(pl.blocks[0].objects)
    earlier = [e for e in tri.chain if not set(e.step) & block]
    hits = {id(f): 0 for f, _ in reduced}
    for _ in range(300):
        try:
            (inst,) = realize_plan(pl, Field(p), rng, tries=1, extend=False)
        except InfeasibleError:
            continue
        point = [0] * len(tri.ring.names)
        for n, c in inst.items():
            for v, x in zip(tri.coords[n], c, strict=True):
                point[tri.index[v]] = int(x)
        if any(int(coefficients_in(e.poly, tri.index[e.var])[e.degree](*point)) % p == 0
               for e in earlier):
            continue  # an instance off the earlier steps' non-degeneracy conditions
        for f, r in reduced:
            zero = _relation_at(r, inst) % p == 0
            assert zero == (int(f(*point)) % p == 0), r
            hits[id(f)] += zero
    # not vacuous: a relation met at instances (the others are where the placement itself
    # degenerates -- a division by line_A_B_2, an isotropic line AB -- so no instance is drawn
    # there: they are checked on their polynomials by the previous test)
    assert any(hits.values()), hits


class _LineDraws:
    """A random source whose k-th draw is ``a_k + s b_k`` mod p: the instances along a line
    of the parameter space (every random choice of a realization is one draw)."""

    def __init__(self, a, b, s, p):
        self.a, self.b, self.s, self.p, self.k = a, b, s, p, 0

    def randrange(self, *_):
        v = (self.a[self.k] + self.s * self.b[self.k]) % self.p
        self.k += 1
        return v


def _rational_reconstruction(xs, ys, p):
    """``(P, Q)`` with ``P / Q`` = the values ``ys`` at ``xs`` and ``deg P + deg Q`` below
    ``len(xs)`` (extended Euclid on the interpolant, halfway)."""
    x = flint.nmod_poly([0, 1], p)
    m = flint.nmod_poly([1], p)
    for t in xs:
        m = m * (x - t)
    u = flint.nmod_poly([0], p)
    for i, (t, y) in enumerate(zip(xs, ys, strict=True)):  # Lagrange
        li = flint.nmod_poly([1], p)
        for j, t2 in enumerate(xs):
            if j != i:
                li = li * (x - t2) * pow(t - t2, -1, p)
        u = u + li * y
    r0, r1, t0, t1 = m, u, flint.nmod_poly([0], p), flint.nmod_poly([1], p)
    while r1.degree() >= len(xs) // 2:
        q = r0 // r1
        r0, r1, t0, t1 = r1, r0 - q * r1, t1, t0 - q * t1
    return r1, t1


def test_degree_bound_through_a_block_bounds_the_true_degree_along_a_line():
    cfg = read_configuration(COUPLED / "diagonals.geo")
    pl = plan_with_blocks(cfg)
    p = 1_000_003
    prover = BlockProver(cfg, pl, p=PRIME)
    goal = prover.goal("equal_distance A B A D")  # false: its obstruction has a degree
    bezout, gdeg, count = prover.degree_bound(goal)
    assert (bezout, gdeg, count) == (2, 2, 5)  # 4 linear midpoint equations, one quadric
    rng = random.Random(11)
    a = [rng.randrange(p) for _ in range(40)]
    b = [rng.randrange(p) for _ in range(40)]
    xs, ys, draws = [], [], set()
    for s in range(1, 60):
        src = _LineDraws(a, b, s, p)
        try:
            (inst,) = realize_plan(pl, Field(p), src, tries=1, extend=False)
        except InfeasibleError:
            continue
        draws.add(src.k)
        (g,) = goal_polynomials(pl.config, goal, inst)
        xs.append(s)
        ys.append(int(g))
    assert len(draws) == 1 and len(xs) >= 30  # the same draws at every point of the line
    num, den = _rational_reconstruction(xs[:-6], ys[:-6], p)
    for t, y in zip(xs[-6:], ys[-6:], strict=True):  # the reconstruction predicts the rest
        assert int(num(t)) == int(den(t)) * y % p
    # the goal's value along the line is num / den: num vanishes where the goal holds by
    # accident; its degree is the true degree, at most the proved bound
    assert 0 < num.degree() <= bezout * gdeg
