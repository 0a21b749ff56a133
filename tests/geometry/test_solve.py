"""geometry.solve: small systems mod p / over QQ, and Jacobian ranks by jets.

Oracles: systems built from chosen roots (so the roots are known), checked by substitution;
the jets' Jacobian rank against the rank of flint's symbolic derivatives evaluated at the
same point.
"""

from __future__ import annotations

import random

import flint
import pytest

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.geometry.dof import Field, constraint_equations
from bracketalg.geometry.solve import (
    Jet,
    SolveStatus,
    jacobian_rank,
    mpoly_context,
    solve_system,
)

P = DEFAULT_PRIME


@pytest.mark.parametrize("seed", range(5))
def test_system_with_chosen_roots_mod_p(seed):
    """x, y, z with (x - a)(x - b) = 0, y linear in x, z from y and x: both roots found."""
    rng = random.Random(seed)
    fld = Field(P)
    ctx = mpoly_context(["x", "y", "z"], P)
    x, y, z = ctx.gens()
    a, b, c, d = (rng.randrange(1, P) for _ in range(4))
    polys = [(x - a) * (x - b), y - c * x - d, x * z - y * y]
    sols, status, free = solve_system(polys, ["x", "y", "z"], fld, rng)
    assert status == SolveStatus.SOLVED and free == ()
    xs = sorted(int(s["x"]) for s in sols)
    assert xs == sorted([a, b])
    for s in sols:
        assert int(s["y"]) == (c * int(s["x"]) + d) % P
        assert int(s["x"]) * int(s["z"]) % P == int(s["y"]) ** 2 % P


def test_rational_roots_and_no_point_over_qq():
    fld = Field(None)
    ctx = mpoly_context(["x", "y"], None)
    x, y = ctx.gens()
    sols, status, _ = solve_system([x * x - 4, x + y - 1], ["x", "y"], fld, random.Random(0))
    assert status == SolveStatus.SOLVED
    assert sorted((int(s["x"]), int(s["y"])) for s in sols) == [(-2, 3), (2, -1)]
    sols, status, _ = solve_system([x * x - 2, y - x], ["x", "y"], fld, random.Random(0))
    assert sols == [] and status == SolveStatus.NO_POINT  # sqrt(2) is not rational


def test_inconsistent_and_positive_dimensional():
    fld = Field(P)
    ctx = mpoly_context(["x", "y"], P)
    x, y = ctx.gens()
    sols, status, _ = solve_system([x + y - 1, x + y - 2], ["x", "y"], fld, random.Random(0))
    assert sols == [] and status == SolveStatus.INCONSISTENT
    # a line: one coordinate free (random), the other solved
    sols, status, free = solve_system([2 * x + 3 * y - 5], ["x", "y"], fld, random.Random(1))
    assert status == SolveStatus.SOLVED and len(free) == 1
    (s,) = sols
    assert (2 * int(s["x"]) + 3 * int(s["y"]) - 5) % P == 0


@pytest.mark.parametrize("seed", range(4))
def test_jet_jacobian_rank_matches_symbolic_derivatives(seed):
    """The equations of an equal-distance and two incidences in the plane, at a random point:
    the jets' rank equals the rank of the matrix of flint derivatives evaluated there."""
    rng = random.Random(seed)
    fld = Field(P)
    names = ["a1", "a2", "c1", "c2", "l1", "l2"]
    ctx = flint.nmod_mpoly_ctx.get(tuple(names), ordering="lex", modulus=P)
    g = dict(zip(names, ctx.gens(), strict=True))
    b = (fld.random(rng), fld.random(rng))
    point = {n: fld.random(rng) for n in names}
    sym = {"A": (g["a1"], g["a2"]), "C": (g["c1"], g["c2"]), "l": (g["l1"], g["l2"]),
           "B": tuple(ctx.constant(int(v)) for v in b)}
    jets = {"A": (Jet(point["a1"], {0: 1}), Jet(point["a2"], {1: 1})),
            "C": (Jet(point["c1"], {2: 1}), Jet(point["c2"], {3: 1})),
            "l": (Jet(point["l1"], {4: 1}), Jet(point["l2"], {5: 1})), "B": b}
    cons = [("equal_distance", ("A", "B", "C", "B"), ("point",) * 4),
            ("on", ("A", "l"), ("point", "line")), ("on", ("C", "l"), ("point", "line"))]
    rows_sym, rows_jet = [], []
    for kind, args, kinds in cons:
        rows_sym += constraint_equations(kind, kinds, [sym[a] for a in args], 2)
        rows_jet += constraint_equations(kind, kinds, [jets[a] for a in args], 2)
    values = [int(point[n]) for n in names]
    mat = flint.nmod_mat([[int(f.derivative(n)(*values)) for n in names] for f in rows_sym], P)
    assert jacobian_rank(rows_jet, len(names), fld) == mat.rank() == 3
    rank, chosen = jacobian_rank(rows_jet, len(names), fld, select=True)
    assert rank == 3 and chosen == [0, 1, 2]
