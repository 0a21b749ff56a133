"""Sparse reductor sets: shape, sparsity, rules against an independent solver, reduction."""

from __future__ import annotations

import random
from pathlib import Path

import flint
import pytest
import sympy

from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.dof import Field
from bracketalg.geometry.planner import plan
from bracketalg.geometry.realize import realize_order
from bracketalg.geometry.reductor import pseudo_remainder, reductor_set

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("gauge", [False, True])
def test_arcades_triangular_set_has_the_papers_131_polynomials(gauge):
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    rs = reductor_set(cfg, seed=2, gauge=gauge)
    polys = rs.polynomials()
    # the paper: "This triangular set has 131 polynomials" (161 coordinates - 30 parameters);
    # the gauge (a translation in space) fixes the 3 coordinates of one free point more
    fixed = 3 if gauge else 0
    assert len(rs.gauge.points) == (1 if gauge else 0)
    assert len(polys) == 131 + fixed == len(rs.dependent_variables)
    assert len(rs.free_variables) == 30 - fixed
    order = rs.free_variables + rs.dependent_variables
    rank = {v: i for i, v in enumerate(order)}
    names = rs.ring.names
    for v, p in polys:
        support = [names[i] for i, d in enumerate(p.degrees()) if d > 0]
        assert v in support and max(support, key=rank.get) == v  # triangular
        assert len(support) <= 12  # sparse: a few parents, never all 161 variables
        # the polynomial vanishes at the planner's own instance (mod p)
        assert int(p(*rs.point)) % rs.p == 0


@pytest.mark.parametrize("gauge", [False, True])
def test_rules_reproduce_an_independent_rational_instance(gauge):
    # rules by Cramer's formulas vs coordinates solved by row reduction at a fresh instance
    # (moved onto the gauge's slice by the group element when gauged)
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    rs = reductor_set(cfg, seed=1, gauge=gauge)
    inst = realize_order(rs.config, rs.plan.order, Field(None), random.Random(7))
    if gauge:
        inst = rs.gauge.normalize(inst, rs.config.kinds, Field(None))
    value = {c: x for n in rs.plan.order for c, x in zip(rs.coords[n], inst[n], strict=True)}
    flat = [value.get(v, flint.fmpq(0)) for v in rs.ring.names]
    qctx = rs.ring.qq
    checked = 0
    for n in rs.plan.order:
        r = rs.rules[n]
        for v, num in zip(r.dependent, r.numerators, strict=False):
            den = qctx.from_dict(r.denominator.to_dict())(*flat)
            assert den != 0
            assert qctx.from_dict(num.to_dict())(*flat) / den == value[v]
            checked += 1
    assert checked == 131 + 3 * len(rs.gauge.points)


def test_pseudo_remainder_agrees_with_sympy():
    ctx = flint.fmpz_mpoly_ctx.get(("x", "y", "u"), "degrevlex")
    x, y, u = ctx.gens()
    f = (x * u**3 + y * u + 3) * (u - x) + y**2 * u + 1
    g = (x + y) * u**2 + x * u - 2
    r = pseudo_remainder(f, g, 2)
    X, Y, U = sympy.symbols("x y u")
    expected = sympy.prem(
        sympy.sympify(str(f).replace("^", "**")), sympy.sympify(str(g).replace("^", "**")), U
    )
    # flint's pseudo-remainder may differ from sympy's by a power of the leading coefficient
    lc = sympy.sympify(str(x + y))
    mine = sympy.sympify(str(r).replace("^", "**"))
    assert any(
        sympy.expand(mine * lc**k - expected) == 0 or sympy.expand(mine - expected * lc**k) == 0
        for k in range(3)
    )
    assert r.degrees()[2] < 2


def test_midpoint_rules_are_explicit_and_constant_denominator():
    cfg = read_configuration(EXAMPLES / "triangle_medians.geo")
    rs = reductor_set(cfg, plan=plan(cfg, seed=0))
    for n in ("A1", "B1", "C1"):
        r = rs.rules[n]
        if r.kind == "rational" and len(r.dependent) == 2:
            assert r.denominator.is_constant()  # A1 = (B + C) / 2: no non-degeneracy needed


def test_second_intersection_of_a_secant_is_rational():
    from bracketalg.geometry.config import parse_configuration
    from bracketalg.geometry.prove import prove

    cfg = parse_configuration(
        "dimension 2\npoint A B C D P\ncircle c\non A c\non B c\non C c\ncollinear A D P\non P c\n"
    )
    result = plan(cfg, order=["A", "B", "C", "c", "D", "line_A_D_P", "P"])
    rs = reductor_set(cfg, plan=result)
    assert rs.rules["P"].kind == "second_intersection"
    assert "not tangent" in rs.rules["P"].condition
    # P is on the circle through A, B, C: exact reduction with the rational rule
    assert prove(cfg, "concyclic A B C P", plan=result, exact=True).holds
    assert not prove(cfg, "collinear B D P", plan=result, exact=True).holds


def test_points_on_circles_through_known_points_are_rational():
    # Thales: P on the circle with diameter AB is A + s (1, m): a slope parameter, no implicit rule
    cfg = read_configuration(EXAMPLES / "circle_diameter.geo")
    rs = reductor_set(cfg)
    r = rs.rules["P"]
    assert r.kind == "second_intersection" and r.free == ("P_m2",)
    assert "implicit" not in {x.kind for x in rs.rules.values()}


def test_a_point_on_a_circle_without_known_point_gets_an_implicit_rule():
    from bracketalg.geometry.config import parse_configuration

    cfg = parse_configuration("dimension 2\npoint O A\ncircle c\ncenter O c\non A c\n")
    rs = reductor_set(cfg, plan=plan(cfg, order=["O", "c", "A"]))
    r = rs.rules["A"]
    assert r.kind == "implicit" and r.implicit.degrees()[rs.index[r.implicit_var]] == 2
