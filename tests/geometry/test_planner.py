"""Degrees of freedom, the constructive-order planner with backtracking, random instances."""

from __future__ import annotations

from pathlib import Path

import flint
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bracketalg.algebra.linalg import DEFAULT_PRIME
from bracketalg.errors import InfeasibleError
from bracketalg.geometry.config import Configuration, parse_configuration, read_configuration
from bracketalg.geometry.dof import constraint_equations, coordinate_names
from bracketalg.geometry.planner import plan
from bracketalg.geometry.realize import sample_instances

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER_ORDER = (
    "p6, l1, p4, l2, p3, H2, H1, H11, H3, p10, H5, l4, l15, p11, p2, p7, p12, p14, l6, l3, p8, H4, "
    "l5, p9, H6, l8, p13, l7, l9, p16, l10, p15, H10, l12, p20, l11, p23, l14, l16, p21, l13, p22, "
    "p17, p18, l17, p19, p1, p5"
).split(", ")
# the paper's 30 independent variables (section 5.1), counted per object
PAPER_FREE = {
    "p6": 3,
    "l1": 2,
    "p18": 2,
    "p1": 2,
    "p5": 2,
    **{
        n: 1
        for n in ("p4 l2 p3 p10 p11 p2 p7 p12 p14 l6 p8 p13 p16 H10 p20 p23 p21 p17 p19".split())
    },
}


def jacobian_nullity(config: Configuration, values: dict, p: int = DEFAULT_PRIME) -> int:
    """Nullity of the Jacobian of all constraint equations at ``values`` (an independent check
    of the total degree of freedom: the tangent space of the solution variety)."""
    norm = config.normalized
    names = {o.name: coordinate_names(o.name, o.kind, norm.dimension) for o in norm.objects}
    flat = [v for o in norm.objects for v in names[o.name]]
    ctx = flint.nmod_mpoly_ctx.get(flat, modulus=p)
    gens = dict(zip(flat, ctx.gens(), strict=False))
    point = [int(x) for o in norm.objects for x in values[o.name]]
    rows = []
    for c in norm.constraints:
        coords = [[gens[v] for v in names[a]] for a in c.args]
        kinds = [norm.kind_of(a) for a in c.args]
        for eq in constraint_equations(c.kind, kinds, coords, norm.dimension):
            assert eq(*point) == 0  # the realization satisfies the constraint
            rows.append([int(eq.derivative(i)(*point)) for i in range(len(flat))])
    rank = flint.nmod_mat(len(rows), len(flat), [x for r in rows for x in r], p).rank()
    return len(flat) - rank


def _distinct(plan_) -> bool:
    seen = {}
    for n, v in plan_.realization.items():
        key = (plan_.config.kind_of(n), tuple(int(x) for x in v))
        if key in seen:
            return False
        seen[key] = n
    return True


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_example1_twelve_parameters_never_h11_equal_h2(seed):
    cfg = read_configuration(EXAMPLES / "arcades_example1.mpl")
    result = plan(cfg, seed=seed)
    assert result.free_parameters == 12
    assert result.realization["H11"] != result.realization["H2"]
    assert _distinct(result)
    assert result.order.index("H11") < result.order.index("H3")
    assert jacobian_nullity(cfg, result.realization) == 12


def test_example1_h3_before_h11_is_the_degenerate_component():
    cfg = read_configuration(EXAMPLES / "arcades_example1.mpl")
    good = "p2 l1 p1 l2 p3 H2 H1 H11 H3 p4".split()
    assert plan(cfg, order=good).free_parameters == 12
    bad = "p2 l1 p1 l2 p3 H2 H1 H3 H11 p4".split()
    with pytest.raises(InfeasibleError, match=r"H11 \(.*\) coincides with H2"):
        plan(cfg, order=bad)


def test_example1_backtracks_out_of_a_bad_choice():
    # the paper's heuristic picks H3 first; hinting H3 makes the planner do so and back out
    cfg = read_configuration(EXAMPLES / "arcades_example1.mpl")
    result = plan(cfg, prefer=["H3"])
    assert result.backtracks >= 1
    assert result.free_parameters == 12
    assert result.order.index("H11") < result.order.index("H3")
    assert result.realization["H11"] != result.realization["H2"]


def test_arcades_paper_order_matches_the_reference_degrees_of_freedom():
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    result = plan(cfg, order=PAPER_ORDER)
    dofs = {n: o.dof for n, o in result.objects.items() if o.dof}
    assert dofs == PAPER_FREE
    assert result.free_parameters == 30
    assert _distinct(result)


def test_arcades_planner_finds_thirty_free_parameters():
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    result = plan(cfg, seed=3)
    assert len(result.order) == 48 and result.free_parameters == 30
    assert _distinct(result)
    assert jacobian_nullity(cfg, result.realization) == 30
    g = result.graph()
    assert set(g.nodes) == set(result.order)
    # every edge goes from an earlier to a later object: the order is constructive
    pos = {n: i for i, n in enumerate(result.order)}
    assert all(pos[a] < pos[b] for a, b in g.edges)
    dot = result.to_dot()
    assert (
        '"p6" [shape=ellipse' in dot and '"H1" [shape=box' in dot and '"l1" [shape=diamond' in dot
    )


def test_point_on_two_parallel_planes_is_impossible():
    cfg = parse_configuration("dimension 3\npoint P\nplane H K\nparallel H K\non P H\non P K\n")
    with pytest.raises(InfeasibleError) as info:
        plan(cfg)
    # whichever order: the second plane is forced onto the first, or the point has no place
    msg = str(info.value)
    assert "on P H" in msg or "on P K" in msg
    assert ("K (" in msg and "coincides with H" in msg) or "inconsistent" in msg


def test_circle_on_a_diameter_reports_the_redundant_incidence():
    cfg = read_configuration(EXAMPLES / "circle_diameter.geo")
    result = plan(cfg)
    assert [str(c) for c in result.redundant_constraints] == ["on B c"]
    # A, B free (4) and P on the circle (1)
    assert result.free_parameters == 5
    assert jacobian_nullity(cfg, result.realization) == 5


@pytest.mark.parametrize(
    "name, dof",
    [
        ("triangle_medians.geo", 6),
        ("parallelogram.geo", 6),
        ("rectangle.geo", 5),
        ("circle_three_points.geo", 7),
        ("pappus.geo", 10),
        ("desargues.geo", 11),
        ("orthocentre.geo", 6),
        ("euler_line.geo", 6),
        ("simson.geo", 7),
    ],
)
def test_planar_examples(name, dof):
    # classical counts: a triangle has 6 parameters, each point on a line or circle adds 1 ...
    cfg = read_configuration(EXAMPLES / name)
    result = plan(cfg, seed=5)
    assert result.free_parameters == dof
    assert jacobian_nullity(cfg, result.realization) == dof


def _det(rows):
    return flint.fmpq_mat(rows).det()


def test_rational_instances_of_the_simson_scene_are_exact():
    cfg = read_configuration(EXAMPLES / "simson.geo")
    for inst in sample_instances(cfg, 3, seed=11):
        assert all(isinstance(x, flint.fmpq) for v in inst.values() for x in v)
        A, B, C, P, D = (inst[n] for n in "ABCPD")
        # P on the circle through A, B, C: the classical 4x4 concyclicity determinant
        assert _det([[x * x + y * y, x, y, 1] for x, y, _ in (A, B, C, P)]) == 0
        assert _det([B, C, D]) == 0  # D on BC
        assert (D[0] - P[0]) * (C[0] - B[0]) + (D[1] - P[1]) * (C[1] - B[1]) == 0


def test_modular_instances_of_the_medians():
    p = 1000003
    cfg = read_configuration(EXAMPLES / "triangle_medians.geo")
    insts = sample_instances(cfg, 4, p=p, seed=2)
    assert len({inst["A"] for inst in insts}) == 4  # generic: fresh parameters each time
    inv2 = pow(2, -1, p)
    for inst in insts:
        assert all(0 <= x < p for v in inst.values() for x in v)
        assert inst["A1"] == tuple(
            (b + c) * inv2 % p for b, c in zip(inst["B"][:2], inst["C"][:2], strict=False)
        ) + (1,)


def test_sample_instances_raises_when_infeasible():
    cfg = parse_configuration(
        "dimension 2\npoint A B\nline l m\nparallel l m\non A l\non A m\non B l\non B m\n"
    )
    with pytest.raises(InfeasibleError):
        sample_instances(cfg, 1)


_KINDS2 = ["point", "point", "point", "line", "line", "circle"]
_KINDS3 = ["point", "point", "point", "line", "plane", "plane"]


@st.composite
def random_configurations(draw):
    dim = draw(st.sampled_from([2, 3]))
    kinds = _KINDS2 if dim == 2 else _KINDS3
    n = draw(st.integers(2, 6))
    objs = [(f"o{i}", draw(st.sampled_from(kinds))) for i in range(n)]
    names = [o for o, _ in objs]
    cons = []
    for _ in range(draw(st.integers(0, 8))):
        kind = draw(
            st.sampled_from(
                [
                    "on",
                    "parallel",
                    "perpendicular",
                    "midpoint",
                    "center",
                    "equal_distance",
                    "collinear",
                ]
            )
        )
        arity = {
            "on": 2,
            "parallel": 2,
            "perpendicular": 2,
            "midpoint": 3,
            "center": 2,
            "equal_distance": 4,
            "collinear": 3,
        }[kind]
        cons.append((kind, *draw(st.lists(st.sampled_from(names), min_size=arity, max_size=arity))))
    return dim, objs, cons


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_configurations())
def test_random_constraint_sets_never_crash_the_planner(data):
    from bracketalg.errors import InputError

    dim, objs, cons = data
    try:
        cfg = Configuration.build(dim, objs, cons)
    except InputError:
        return  # ill-typed: rejected by validation, with a message
    try:
        result = plan(cfg, seed=1, max_backtracks=50)
    except InfeasibleError:
        return
    assert set(result.order) == {o.name for o in cfg.normalized.objects}
    assert jacobian_nullity(cfg, result.realization) >= result.free_parameters


def test_equilateral_triangle_moves_to_a_prime_where_three_is_a_square():
    from bracketalg.geometry.dof import SPLIT_PRIME

    # sqrt(3) does not exist mod the default prime (Euler's criterion), so the apex has no
    # coordinates there; the planner redoes the search mod SPLIT_PRIME
    assert pow(3, (DEFAULT_PRIME - 1) // 2, DEFAULT_PRIME) == DEFAULT_PRIME - 1
    cfg = parse_configuration(
        "dimension 2\npoint A B C\nequal_distance A B A C\nequal_distance B A B C\n"
    )
    result = plan(cfg)
    assert result.p == SPLIT_PRIME and result.free_parameters == 4
    a, b, c = (tuple(int(x) for x in result.realization[n]) for n in "ABC")
    d2 = lambda u, v: ((u[0] - v[0]) ** 2 + (u[1] - v[1]) ** 2) % SPLIT_PRIME  # noqa: E731
    assert d2(a, b) == d2(a, c) == d2(b, c) != 0


def _det3(p, q, r, modulus):
    return ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])) % modulus


def test_two_descriptions_of_one_sugar_line_are_one_line():
    # the perpendiculars at A to AB: line AO and line AP are one line, which no order avoids
    # (AP built first makes line AO inconsistent); as sugar lines they are identified
    from bracketalg.geometry.prove import Prover

    cfg = parse_configuration(
        "dimension 2\npoint O A B P\nperpendicular B A A O\nperpendicular P A A B\n"
        "prove collinear P A O\n"
    )
    result = plan(cfg)
    assert len(result.identified) == 1
    line, other = result.identified[0]
    assert {line, other} <= {"line_P_A", "line_A_O"}
    assert result.realization[line] == result.realization[other]
    # hand count: O, A free (4), B on the perpendicular at A (1), P on it too (1)
    assert result.free_parameters == 6
    assert jacobian_nullity(cfg, result.realization) == 6
    o, a, p_ = (tuple(int(x) for x in result.realization[n]) for n in "OAP")
    assert _det3(o, a, p_, result.p) == 0
    assert Prover(cfg, plan=result).check(cfg.goals[0]).holds


def test_named_lines_are_never_identified():
    # the same figure with named lines: two equal named lines stay a degenerate realization
    cfg = parse_configuration(
        "dimension 2\npoint O A B P\nline l m n\non A l\non O l\non A m\non B m\non A n\n"
        "on P n\nperpendicular l m\nperpendicular n m\n"
    )
    with pytest.raises(InfeasibleError, match="coincides with|inconsistent"):
        plan(cfg)


def test_fixed_order_backtracks_to_the_other_root():
    # B = O + r u and E = O2 + r u' (u' = u translated), each a root of its own quadratic;
    # BE parallel to O O2 holds only when both roots have the same sign, so a wrong first
    # root is undone (backtracks) and the only consistent instance is E - B = O2 - O
    cfg = parse_configuration(
        "dimension 2\npoint O A C O2 M A2 N C2 B E\nmidpoint M A O2\nmidpoint M O A2\n"
        "midpoint N C O2\nmidpoint N O C2\nequal_distance O B O A\ncollinear O C B\n"
        "equal_distance O2 E O2 A2\ncollinear O2 C2 E\nparallel B E O O2\n"
    )
    order = "O A C O2 M A2 N C2 line_O_C_B B line_O2_C2_E E line_O_O2 line_B_E".split()
    backtracks = []
    for seed in (0, 1, 2, 3):
        result = plan(cfg, order=order, seed=seed)
        v = {n: tuple(int(x) for x in result.realization[n]) for n in ("O", "O2", "B", "E")}
        shift = [(v["E"][i] - v["B"][i] - v["O2"][i] + v["O"][i]) % result.p for i in range(2)]
        assert shift == [0, 0]
        backtracks.append(result.backtracks)
    assert max(backtracks) >= 1  # seeds 1 and 3 draw the wrong root of E first


def test_points_at_one_distance_from_a_centre_are_on_one_circle():
    # |OB| = |OA| = |OC|: C on line BD is the second intersection through B (rational, so
    # the plan exists over QQ, where a square root almost never does)
    from bracketalg.geometry.reductor import ReductorSet

    cfg = parse_configuration(
        "dimension 2\npoint O A B D C\nequal_distance O B O A\nequal_distance O C O A\n"
        "collinear C B D\n"
    )
    order = "O A D B line_C_B_D C".split()
    result = plan(cfg, p=None, order=order)
    v = result.realization
    d2 = lambda u, w: (u[0] - w[0]) ** 2 + (u[1] - w[1]) ** 2  # noqa: E731
    assert d2(v["O"], v["C"]) == d2(v["O"], v["A"]) and v["C"] != v["B"]
    det = (v["B"][0] - v["C"][0]) * (v["D"][1] - v["C"][1])
    det -= (v["B"][1] - v["C"][1]) * (v["D"][0] - v["C"][0])
    assert det == 0
    assert ReductorSet(cfg, plan(cfg, order=order)).rules["C"].kind == "second_intersection"


def _circumcentre_holds(v, frac):
    """The circumcentre's constraints and non-degeneracy, checked on the coordinates alone
    (``frac`` maps a coordinate to an exact number): M, N the midpoints of AB, AC; a plane
    line ``(a, b)`` is ``a x + b y + 1 = 0``; OM ⟂ AB, ON ⟂ AC by their normals."""
    A, B, C, M, N, O = (tuple(map(frac, v[x])) for x in "ABCMNO")
    lines = {n: tuple(map(frac, v[n])) for n in ("line_A_B", "line_A_C", "line_O_M", "line_O_N")}

    def on(P, n):
        a, b = lines[n]
        return a * P[0] + b * P[1] + 1 == 0

    def dot(u, w):
        return u[0] * w[0] + u[1] * w[1]

    def minus(P, Q):
        return (P[0] - Q[0], P[1] - Q[1])

    assert M == ((A[0] + B[0]) / 2, (A[1] + B[1]) / 2)
    assert N == ((A[0] + C[0]) / 2, (A[1] + C[1]) / 2)
    assert on(A, "line_A_B") and on(B, "line_A_B") and on(A, "line_A_C") and on(C, "line_A_C")
    assert on(O, "line_O_M") and on(M, "line_O_M") and on(O, "line_O_N") and on(N, "line_O_N")
    assert dot(lines["line_O_M"], lines["line_A_B"]) == 0
    assert dot(lines["line_O_N"], lines["line_A_C"]) == 0
    ab, ac = minus(B, A), minus(C, A)
    assert ab[0] * ac[1] - ab[1] * ac[0] != 0  # a proper triangle
    # the theorem, from the coordinates: O is equidistant from A, B and C
    assert dot(minus(O, A), minus(O, A)) == dot(minus(O, B), minus(O, B)) \
        == dot(minus(O, C), minus(O, C))


@pytest.mark.parametrize("seed", range(4))
def test_circumcentre_plans_at_every_seed(seed):
    # the paper's search (alternatives of the least dof only) builds O on the first bisector
    # before C and fails at every seed; the widened search waits for C
    cfg = read_configuration(EXAMPLES / "circumcentre.geo")
    over_q = plan(cfg, seed=seed, p=None)
    _circumcentre_holds(over_q.realization, flint.fmpq)
    assert over_q.free_parameters == 6
    mod_p = plan(cfg, seed=seed)
    _circumcentre_holds(mod_p.realization, lambda x: flint.nmod(int(x), mod_p.p))
    assert jacobian_nullity(cfg, mod_p.realization) == 6
