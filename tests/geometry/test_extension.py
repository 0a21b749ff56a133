"""Blocks solved in extension fields (geometry.extension) against independent oracles.

GF(p^2): at values where the block's quadratic has no root mod p, the two points found are
Frobenius conjugates outside GF(p) and satisfy the constraints written out here from the
classical formulas.  QQ(sqrt D): the exact realization of the rhombus satisfies every
constraint exactly, and each of its embeddings into the reals (z = +-sqrt D) is a solution
found by Newton's method (scipy's least squares) from random starts.
"""

from __future__ import annotations

import math
import random

import flint
import numpy as np
import pytest
from scipy.optimize import least_squares

from bracketalg.geometry.blocks import block_plan, solve_block
from bracketalg.geometry.dof import Field
from bracketalg.geometry.extension import Extension, hashable, to_complex
from bracketalg.geometry.formats.geo import parse_geo
from bracketalg.geometry.solve import SolveStatus
from bracketalg.geometry.triangular import BlockProver

#: an equilateral triangle ABC with M the midpoint of AC: C and M as one block, whose
#: quadratic has discriminant -3 |AB|^2 (times a square)
EQUILATERAL = ("dimension 2\npoint A B C M\nequal_distance A B A C\nequal_distance A B B C\n"
               "midpoint M A C\n")
RHOMBUS = ("dimension 2\npoint A B C D\nparallel A B C D\nparallel A D B C\n"
           "perpendicular A C B D\n")
#: a prime = 1 mod 4 (the prover's i) and = 2 mod 3: -3 is not a square mod p, so the
#: equilateral triangle has no point in GF(p) at any values (no retry helps)
P = 10037


def _sub(a, b):
    return [x - y for x, y in zip(a, b, strict=True)]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def _equilateral_residuals(v) -> list:
    """|AB| = |AC| = |BC|, midpoint M A C: the classical formulas."""
    a, b, c, m = (v[n] for n in "ABCM")
    ab = _dot(_sub(a, b), _sub(a, b))
    return ([ab - _dot(_sub(a, c), _sub(a, c)), ab - _dot(_sub(b, c), _sub(b, c))]
            + [2 * m[i] - a[i] - c[i] for i in range(2)])


def test_block_without_root_mod_p_is_solved_in_gf_p2_with_conjugate_branches():
    config = parse_geo(EQUILATERAL).normalized
    rng = random.Random(3)
    fld = Field(P)
    values = {n: (fld.random(rng), fld.random(rng)) for n in "AB"}
    _, status, _, _, same = solve_block(config, ("C", "M"), values, fld, rng)
    assert status == SolveStatus.NO_POINT and same is fld
    sols, status, free, _, ext = solve_block(config, ("C", "M"), values, fld, rng, extend=True)
    assert status == SolveStatus.SOLVED and isinstance(ext, Extension)
    assert (ext.base, ext.degree) == (P, 2) and free == ()
    assert len(sols) == 2
    for s in sols:
        v = {**{n: tuple(ext(x) for x in values[n]) for n in "AB"}, **s}
        assert all(r == 0 for r in _equilateral_residuals(v))
    # the branches are Frobenius conjugates outside GF(p), and (X - c)(X - c^p) is a
    # quadratic over GF(p) without a root there: the block's polynomial is irreducible mod p
    c, c2 = sols[0]["C"][1], sols[1]["C"][1]
    assert c.frobenius() != c and c.frobenius() == c2
    s_, p_ = c + c2, c * c2
    assert all(x.to_list()[1:] in ([], [0]) for x in (s_, p_))
    assert not flint.nmod_poly([int(p_.to_list()[0]), -int(s_.to_list()[0]), 1], P).roots()


def test_prover_instances_in_gf_p2_decide_goals_on_every_branch():
    config = parse_geo(EQUILATERAL + "point N\nmidpoint N A B\n")
    pl = block_plan(config)
    prover = BlockProver(config, pl, p=P, seed=1)
    insts = prover.instances(4)
    assert prover.p == P  # no switch to another prime: every instance is in GF(p^2)
    for branches in insts:
        assert len(branches) == 2
        for b in branches:
            assert any(hasattr(x, "frobenius") for x in b["C"])
            a, bb, c, n = b["A"], b["B"], b["C"], b["N"]  # the median CN is an altitude
            assert _dot(_sub(c, n), _sub(bb, a)) == 0
    assert prover.check("perpendicular C N A B", trials=4, exact=False).holds
    r = prover.check("equal_distance C N A B", trials=4, exact=False)
    assert not r.holds


def _rhombus_newton(line, a, b, rng, starts=40):
    """Real solutions (C, D) of the rhombus block at fixed A, B and line CD (a x + b y + 1 = 0
    in the planner's coordinates), by least squares from random starts."""
    la, lb = line

    def fun(x):
        c, d = x[:2], x[2:]
        return np.array([la * c[0] + lb * c[1] + 1, la * d[0] + lb * d[1] + 1,
                         (d[0] - a[0]) * (c[1] - b[1]) - (d[1] - a[1]) * (c[0] - b[0]),
                         (c[0] - a[0]) * (d[0] - b[0]) + (c[1] - a[1]) * (d[1] - b[1])])

    out = []
    scale = max(abs(t) for t in (*a, *b)) + 1
    for _ in range(starts):
        res = least_squares(fun, rng.uniform(-2 * scale, 2 * scale, 4), xtol=1e-15, ftol=1e-15,
                            gtol=1e-15)
        if np.max(np.abs(res.fun)) < 1e-9 * scale**2:
            out.append(res.x)
    return out


def test_exact_rhombus_in_qq_sqrt_d_satisfies_constraints_and_agrees_with_newton():
    config = parse_geo(RHOMBUS + "prove equal_distance A B B C\n")
    pl = block_plan(config, p=None)
    ext = pl.extension
    assert isinstance(ext, Extension) and ext.base is None and ext.degree == 2
    d = -ext.modulus[0]
    assert ext.modulus[1:] == (0, 1) and not flint.fmpz(abs(d)).is_square()
    v = {n: tuple(ext(x) for x in pl.realization[n]) for n in "ABCD"}
    a, b, c, dd = (v[n] for n in "ABCD")
    # every constraint and the goal, exactly (classical formulas on the exact points)
    assert _sub(b, a)[0] * _sub(dd, c)[1] - _sub(b, a)[1] * _sub(dd, c)[0] == 0
    assert _sub(dd, a)[0] * _sub(c, b)[1] - _sub(dd, a)[1] * _sub(c, b)[0] == 0
    assert _dot(_sub(c, a), _sub(dd, b)) == 0
    assert _dot(_sub(b, a), _sub(b, a)) == _dot(_sub(c, b), _sub(c, b))
    assert any(x.value.num.degrees()[0] > 0 for x in c + dd)  # C, D irrational: in QQ(sqrt D)
    # both embeddings z = +-sqrt D are real solutions found by Newton at the same A, B, line
    fa = [float(x) for x in pl.realization["A"]]
    fb = [float(x) for x in pl.realization["B"]]
    line = [float(x) for x in pl.realization["line_C_D"]]
    newton = _rhombus_newton(line, fa, fb, np.random.default_rng(0))
    assert newton
    for root in (math.sqrt(d), -math.sqrt(d)):
        exact = np.array([to_complex(x, ext, root).real for x in c + dd])
        assert min(np.linalg.norm(exact - n) / (1 + np.linalg.norm(n)) for n in newton) < 1e-8


def test_hashable_keys_identify_equal_tower_elements():
    config = parse_geo(RHOMBUS)
    pl = block_plan(config, p=None)
    x = pl.realization["C"][0]
    assert hashable(x + 1 - 1) == hashable(x) and hashable(x) != hashable(x + 1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rhombus_space.geo", "square_space.geo"])
def test_exact_space_scenes_with_a_square_root_are_planned(name):
    from pathlib import Path  # noqa: PLC0415

    from bracketalg.geometry.config import read_configuration  # noqa: PLC0415

    path = Path(__file__).resolve().parents[2] / "examples" / "coupled" / name
    pl = block_plan(read_configuration(path), p=None)
    assert isinstance(pl.extension, Extension) and len(pl.blocks) == 1
