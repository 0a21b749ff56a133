"""Theorem discovery: the paper's Examples 4-6, checked by symbolic substitution (the paper's
rewriting rules), by independent exact realizations, and by generic points (no theorems)."""

from __future__ import annotations

import json
import math
import random
from dataclasses import replace
from pathlib import Path

import flint
import pytest

from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.algebra.tableaux import count_standard_tableaux
from bracketalg.errors import SchemaError
from bracketalg.geometry import discover as discover_module
from bracketalg.geometry.brackets import BracketExpression, reserved_aliases, show_names
from bracketalg.geometry.cayley.discovered import CayleyScope
from bracketalg.geometry.config import Configuration, read_configuration
from bracketalg.geometry.discover import (
    ComponentResult,
    Discovery,
    HypothesisTable,
    _renamed,
    components_from_json,
    discover,
    discover_instances,
    enumerate_components,
    instances_needed,
    plan_components,
)
from bracketalg.geometry.interpret import Facts
from bracketalg.geometry.prove import Prover
from bracketalg.parallel import SerialExecutor, make_executor

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MEDIAN_FACTS = Facts(frozenset({("A1", "B", "C"), ("B1", "A", "C"), ("C1", "A", "B")}))
MEDIAN_LINES = HypothesisTable(lines=tuple(frozenset(t) for t in MEDIAN_FACTS.midpoints))


def _symbolic(names: list[str], extra: tuple[str, ...] = ()):
    ctx = flint.fmpq_mpoly_ctx.get(tuple(f"{n}_{c}" for n in names for c in "xy") + extra,
                                   "degrevlex")
    g = ctx.gens()
    pts = {n: (g[2 * k], g[2 * k + 1], ctx.from_dict({(0,) * ctx.nvars(): 1}))
           for k, n in enumerate(names)}
    return ctx, g, pts


def _median_symbolic():
    """A, B, C generic; the paper's rewriting rules A1 -> (B + C)/2, ..."""
    ctx, _, pts = _symbolic(["A", "B", "C"])
    half = flint.fmpq(1, 2)
    for m, (p, q) in {"A1": "BC", "B1": "AC", "C1": "AB"}.items():
        pts[m] = tuple(half * (a + b) for a, b in zip(pts[p], pts[q], strict=True))
    return pts


def _median_instances(count: int, seed: int):
    rng = random.Random(seed)
    out = []
    for _ in range(count):
        a, b, c = [(flint.fmpq(rng.randint(-99, 99)), flint.fmpq(rng.randint(-99, 99)))
                   for _ in range(3)]
        mid = {"A1": (b, c), "B1": (a, c), "C1": (a, b)}
        pts = {"A": a, "B": b, "C": c}
        pts.update({m: ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2) for m, (p, q) in mid.items()})
        out.append({n: (x, y, flint.fmpq(1)) for n, (x, y) in pts.items()})
    return out


def _generic_value(expr: BracketExpression, dimension: int, seed: int = 5) -> int:
    """The value mod p at random points (non-zero proves expr is not a ring identity)."""
    from bracketalg.geometry.brackets import sqrt_minus_one

    p = PRIME_1_MOD_4
    rng = random.Random(seed)
    pts = {n: tuple(rng.randrange(p) for _ in range(dimension + 1)) for n in expr.points}
    return expr.evaluate(pts, dimension, sqrt_minus_one(p)) % p


@pytest.fixture(scope="module")
def median() -> Discovery:
    layers = plan_components(["A", "B", "C", "A1", "B1", "C1"], 2, 2)
    inst = _median_instances(instances_needed(layers), seed=11)
    return discover_instances(inst, 2, 2, points=["A", "B", "C", "A1", "B1", "C1"],
                              exact=_median_instances(2, seed=12), facts=MEDIAN_FACTS,
                              is_hypothesis=MEDIAN_LINES, seed=3)


def test_median_component_has_exactly_one_new_relation(median):
    comp = next(c for c in median.components
                if dict(c.support) == {x: 1 for x in ["A", "B", "C", "A1", "B1", "C1"]})
    # the straightening law: the standard tableaux of shape 2x3 (hook length formula: 5)
    assert len(comp.monomials) == 5 == math.factorial(6) // (4 * 3 * 2 * 3 * 2 * 1)
    assert comp.relation_dimension == 4  # the paper's R = |ABC|^2 (one linear form in u)
    assert comp.lower_dimension == 3  # |A B C1| |C A1 B1| and its two companions
    assert len(comp.relations) == 1
    rel = comp.relations[0]
    readings = rel.readings()
    assert "concurrent(A A1, B B1, C C1)" in readings
    assert "parallel(B1 C1, B C)" in readings
    assert rel.verified is True


def test_median_relations_vanish_on_medians_only(median):
    pts = _median_symbolic()
    rels = [r for c in median.components for r in c.relations]
    assert rels
    for r in rels:
        for form in [r.relation, *(e.relation for e in r.equivalent)]:
            assert form.evaluate(pts, 2) == 0, form  # exact: the paper's rewriting rules
        assert _generic_value(r.relation, 2) != 0  # not an identity of the bracket ring


def test_median_hypotheses_are_the_collinearities(median):
    hyps = {r.interpretation for r in median.hypotheses}
    assert hyps == {"collinear(A B C1)", "collinear(A C B1)", "collinear(B C A1)"}
    assert all(c.degree == 1 for c in median.components if any(r.hypothesis for r in c.relations))


def test_free_points_have_no_theorems():
    # generic points satisfy no relation: nothing reported means no ring identity slipped in
    names = ["A", "B", "C", "D", "E"]
    for group in ("projective", "euclidean", "affine"):
        layers = plan_components(names, 2, 2, group)
        rng = random.Random(group)
        p = PRIME_1_MOD_4
        inst = [{n: (rng.randrange(p), rng.randrange(p), 1) for n in names}
                for _ in range(instances_needed(layers))]
        result = discover_instances(inst, 2, 2, points=names, group=group)
        assert not [r for c in result.components for r in c.relations], group


def test_components_match_the_paper_counts():
    comps = enumerate_components(["A", "B", "C", "A1", "B1", "C1"], 2, 2)
    # the paper counts 31 degree-2 components with >= 5 distinct letters
    assert sum(1 for c in comps if len(c.support) >= 5) == 31
    assert sum(len(c.monomials) for c in comps) == math.comb(20 + 1, 2)
    for c in comps:
        content = [m for _, m in c.support]
        assert c.candidates == count_standard_tableaux(content, 3)


def test_median_from_the_configuration_file():
    config = read_configuration(EXAMPLES / "triangle_medians.geo")
    result = discover(config, 2, seed=1)
    theorems = {r.interpretation for r in result.theorems}
    assert "concurrent(A A1, B B1, C C1)" in theorems
    assert {r.interpretation for r in result.hypotheses} == {
        "collinear(A B C1)", "collinear(A C B1)", "collinear(B C A1)"}
    # every relation reduced to zero by the sparse reductor set (issue 5): exact
    assert all(r.verified and r.verification == "exact" for r in result.theorems)


def test_rectangle_right_angle():
    config = read_configuration(EXAMPLES / "rectangle.geo")
    result = discover(config, 2, group="euclidean", points=["A", "B", "C", "D"], seed=2)
    comp = next(c for c in result.components
                if dict(c.support) == {"A": 2, "B": 1, "D": 1, "I": 1, "J": 1})
    assert len(comp.monomials) == 2  # |A B D||A I J|, |A B I||A D J| (standard)
    assert [r.interpretation for r in comp.relations] == ["perpendicular(A B, A D)"]
    assert comp.relations[0].verified and comp.relations[0].verification == "exact"
    # exact check on the paper's frame A(0,0), B(x1,0), D(0,x5), C = B + D, in QQ[i]/(i^2+1)
    ctx = flint.fmpq_mpoly_ctx.get(("x1", "x5", "i"), "degrevlex")
    x1, x5, i = ctx.gens()
    zero, one = ctx.from_dict({}), ctx.from_dict({(0, 0, 0): 1})
    pts = {"A": (zero, zero, one), "B": (x1, zero, one), "D": (zero, x5, one),
           "C": (x1, x5, one)}
    rel = comp.relations[0].relation
    assert rel.evaluate(pts, 2, i) % (i * i + 1) == 0
    assert _generic_value(rel, 2) != 0


def _arcades_13() -> Configuration:
    """Figure 9: the points p1..p13 of the arcades scene, the lines and planes through them
    and the constraints among those objects."""
    full = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    keep = {f"p{k}" for k in range(1, 14)}
    kinds = full.kinds
    objects = keep | {c.args[1] for c in full.constraints
                      if c.kind == "on" and c.args[0] in keep}
    cons = [c for c in full.constraints if set(c.args) <= objects]
    objs = [o for o in full.objects if o.name in objects]
    assert sum(kinds[o.name] == "point" for o in objs) == 13
    return Configuration(full.dimension, tuple(objs), tuple(cons), (), "arcades-13")


def test_example6_perpendicularity():
    config = _arcades_13()
    result = discover(config, 3, group="euclidean", points=["p4", "p6", "p8", "p9"], seed=4,
                      verification="none")
    target = {"p4": 1, "p6": 1, "p8": 1, "p9": 1, "H": 2, "Q": 1}
    comp = next(c for c in result.components if dict(c.support) == target)
    assert len(comp.monomials) == 6  # the paper's u1..u6
    assert [r.interpretation for r in comp.relations] == ["perpendicular(p4 p6, p8 p9)"]
    # the prover of issue 5 agrees (exactly when its reduction stays small, else mod p)
    from bracketalg.geometry.config import Goal
    from bracketalg.geometry.prove import Prover

    proof = Prover(config, seed=4, p=PRIME_1_MOD_4).check(
        Goal("bracket", (), str(comp.relations[0].relation)), max_terms=50_000)
    assert proof.holds
    # the only relation with each of the four points once
    once = [r for c in result.components for r in c.relations
            if all(dict(c.support).get(x) == 1 for x in ["p4", "p6", "p8", "p9"])]
    assert len(once) == 1
    assert all("perpendicular(p4 p6, p6 p8)" not in r.readings() for r in result.theorems)
    # an independent exact realization (another seed, over QQ)
    from bracketalg.geometry.realize import sample_instances

    for inst in sample_instances(config, 2, seed=99):
        assert comp.relations[0].relation.evaluate(inst, 3) == 0
    assert _generic_value(comp.relations[0].relation, 3) != 0


def _strip(d: Discovery) -> dict:
    out = d.to_json()
    out.pop("seconds")
    return out


def test_processes_and_serial_agree():
    config = read_configuration(EXAMPLES / "triangle_medians.geo")
    serial = discover(config, 2, seed=5, verification="none", executor=SerialExecutor())
    with make_executor("processes", 2) as pool:
        par = discover(config, 2, seed=5, verification="none", executor=pool)
    assert _strip(serial) == _strip(par)


def test_verdicts_and_readings_made_in_the_workers_agree_with_serial_ones():
    # the relations are verified and Cayley-read in the jobs: on a pool, each process plans
    # and builds its own prover; the verdicts, methods and readings must be the serial ones
    config = read_configuration(EXAMPLES / "triangle_medians.geo")
    kwargs = dict(group="affine", seed=4, verification="exact", cayley=CayleyScope.ALL)
    serial = discover(config, 2, **kwargs)
    with make_executor("processes", 2) as pool:
        par = discover(config, 2, executor=pool, **kwargs)
    assert _strip(serial) == _strip(par)
    rels = serial.theorems + serial.hypotheses
    assert rels and all(r.verified for r in serial.theorems)
    assert {r.verification for r in serial.theorems} == {"exact"}
    assert any(r.cayley is not None and r.cayley.expression for r in rels)
    # the oracle: every theorem holds at the instances of a prover of another seed
    other = Prover(config, seed=99)
    assert all(other.check(f"bracket {r.relation}", trials=3, exact=False).holds
               for r in serial.theorems)


def test_dask_and_serial_agree():
    pytest.importorskip("distributed")
    config = read_configuration(EXAMPLES / "triangle_medians.geo")
    serial = discover(config, 2, seed=6, verification="none")
    with make_executor("dask", 2) as client:
        dask = discover(config, 2, seed=6, verification="none", executor=client)
    assert _strip(serial) == _strip(dask)


def test_relation_dimensions_agree_with_groebner_elimination(median):
    # the approach the paper cites: normal forms modulo a Gröbner basis of the hypotheses
    sympy = pytest.importorskip("sympy")
    names = ["A", "B", "C", "A1", "B1", "C1"]
    xs = {n: sympy.symbols(f"{n}x {n}y") for n in names}
    eqs = [2 * xs[m][k] - xs[p][k] - xs[q][k]
           for m, (p, q) in {"A1": "BC", "B1": "AC", "C1": "AB"}.items() for k in range(2)]
    gens = [v for n in names for v in xs[n]]
    gb = sympy.groebner(eqs, *gens, order="lex")
    coords = {n: (*xs[n], sympy.Integer(1)) for n in names}
    checked = 0
    for comp in median.components:
        if comp.degree < 2 or len(comp.monomials) < 2:
            continue
        polys = [sympy.Poly(gb.reduce(sympy.expand(m.evaluate(coords, 2)))[1], *gens)
                 for m in comp.monomials]
        monos = sorted({t for q in polys for t in q.monoms()})
        rank = sympy.Matrix([[q.coeff_monomial(t) for q in polys] for t in monos]).rank() \
            if monos else 0
        assert len(polys) - rank == comp.relation_dimension, dict(comp.support)
        checked += 1
    assert checked > 20


# -- Cayley readings of the relations the table leaves null (issue 23) ----------------------

ISSUE_23 = ("H(p4) Q(p6, p8) Q(p8, p9) - H(p4) Q(p6, p9) Q(p8, p8) - H(p6) Q(p4, p8) Q(p8, p9) "
            "+ H(p6) Q(p4, p9) Q(p8, p8) + H(p8) Q(p4, p8) Q(p6, p9) - H(p8) Q(p4, p9) Q(p6, p8)")


def test_issue23_arcades_relation_gets_a_cayley_reading():
    config = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    result = discover(config, 3, group="euclidean", points=["p4", "p6", "p8", "p9"],
                      verification="none")
    [rel] = [r for r in result.theorems if str(r.relation) == ISSUE_23]
    assert rel.interpretation is None
    assert rel.cayley.expression == "[p4 p6 p8 ∧ (H ∧ Q(p8) ∧ Q(p9))]"
    assert "orthogonal to O p8 and O p9" in rel.cayley.reading
    data = rel.to_json()
    assert data["cayley"] == rel.cayley.expression and data["reading"] == rel.cayley.reading
    assert data["translation_invariant"] is False  # Q(., p8) depends on the origin
    # round trip: the goal of the reading holds on the configuration
    assert Prover(config, seed=2).check(rel.cayley.goal, trials=2, exact=False).holds


def _survey(path: Path, degree: int, group: str, points=None) -> int:
    """Every relation has a table reading or a Cayley one, or the JSON says why; each
    Cayley reading's goal holds on the configuration (round trip).  Returns the count of
    Cayley readings."""

    config = read_configuration(path)
    result = discover(config, degree, group=group, points=points, verification="none")
    data = result.to_json()
    for rel in [r for c in data["components"] for r in c["relations"]] + data["hypotheses"]:
        assert rel["interpretation"] or rel["reading"] or rel["cayley_note"], rel
        assert "_1" not in rel["relation"]  # no internal alias reaches the user
    alias = reserved_aliases(o.name for o in config.objects)
    prover = Prover(_renamed(config, alias) if alias else config, seed=5)
    readings = [r for r in result.theorems + result.hypotheses
                if r.cayley is not None and r.cayley.goal]
    for r in readings:
        assert prover.check(r.cayley.goal, trials=2, exact=False).holds, r.cayley
    return sum(1 for r in readings if r.cayley.expression)


def test_survey_small_examples():
    assert _survey(EXAMPLES / "parallelogram.geo", 2, "euclidean") >= 4
    assert _survey(EXAMPLES / "circle_diameter.geo", 2, "euclidean") == 2
    _survey(EXAMPLES / "orthocentre.geo", 2, "euclidean")


PLANE_EXAMPLES = sorted(p.name for p in EXAMPLES.glob("*.geo")
                        if read_configuration(p).dimension == 2)


@pytest.mark.slow
@pytest.mark.parametrize("name", PLANE_EXAMPLES)
@pytest.mark.parametrize("group", ["projective", "affine", "euclidean"])
def test_survey_every_plane_example(name, group):
    _survey(EXAMPLES / name, 2, group)


def test_survey_space_examples():
    _survey(EXAMPLES / "arcades_example1.mpl", 3, "euclidean")
    _survey(EXAMPLES / "place_des_arcades.mpl", 3, "euclidean", ["p4", "p6", "p8", "p9"])
    _survey(EXAMPLES / "place_des_arcades.mpl", 3, "affine", ["p6", "p8", "p9", "p10"])


def test_a_degenerate_plane_reads_as_the_collinearity():
    # p10 p11 p12 lie on the line l15 of the arcades: every relation [p10 p11 p12 ∧ X] = 0
    config = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    result = discover(config, 3, group="euclidean", points=["p9", "p10", "p11", "p12"],
                      verification="none")
    # p10 p11 p12 on l15 is a hypothesis: the relations are listed under the hypotheses
    unread = [r for r in result.hypotheses if r.interpretation is None]
    assert len(unread) >= 6 and not [r for r in result.theorems if r.interpretation is None]
    assert {r.cayley.goal for r in unread} == {"collinear p10 p11 p12"}
    assert any("Q(p10) ∧ Q(p11) ∧ Q(p12)" in r.cayley.expression for r in unread)


# -- reserved letters as point names (issue 16, item 5) -------------------------------------

@pytest.mark.parametrize("name, degree, group", [("orthocentre.geo", 2, "euclidean"),
                                                  ("euler_line.geo", 1, "euclidean"),
                                                  ("desargues.geo", 1, "projective")])
def test_reserved_point_names_are_kept(name, degree, group):
    config = read_configuration(EXAMPLES / name)
    reserved = {o.name for o in config.objects} & {"H", "Q", "I", "J"}
    assert reserved
    result = discover(config, degree, group=group, verification="probabilistic")
    assert result.theorems or result.hypotheses
    assert all(r.verified for r in result.theorems + result.hypotheses)
    text = json.dumps(result.to_json())
    assert "_1" not in text
    assert any(f'\\"{x}\\"' in text for x in reserved)  # quoted in the notation


def test_orthocentre_theorem_in_the_users_names():
    config = read_configuration(EXAMPLES / "orthocentre.geo")
    result = discover(config, 2, group="euclidean")
    [rel] = result.theorems
    assert rel.interpretation == "perpendicular(A B, C H_1)"  # internal
    shown = result.to_json()["components"]
    [rel_json] = [r for c in shown for r in c["relations"]]
    assert rel_json["interpretation"] == "perpendicular(A B, C H)"
    assert rel_json["relation"] == '|A B I| |C "H" J| + |A B J| |C "H" I|'
    assert rel.verified and rel.verification == "exact"


def test_aliases_avoid_the_users_names():
    alias = reserved_aliases(["A", "H", "H_1", "Q", "l"])
    assert alias == {"H": "H_2", "Q": "Q_1"}
    back = {a: u for u, a in alias.items()}
    assert show_names("|A H_2 Q_1| H(H_2) + H_1", back) == '|A "H" "Q"| H("H") + H_1'
    assert show_names("perpendicular A H_2 B Q_1", back, notation=False) == \
        "perpendicular A H B Q"


# -- resuming an unfinished result component by component (issue 16, item 8) -----------------

class _Stop(Exception):
    pass


def _timeless(d: Discovery) -> tuple:
    return tuple(replace(c, seconds=0.0) for c in d.components)


@pytest.mark.parametrize("name, group, scope, k", [
    ("parallelogram.geo", "euclidean", CayleyScope.UNREAD, 150),  # Cayley readings, hypotheses
    ("orthocentre.geo", "euclidean", CayleyScope.ALL, 40),  # H: a reserved name; every reading
])
def test_resume_computes_only_the_missing_components(monkeypatch, name, group, scope, k):
    config = read_configuration(EXAMPLES / name)
    full = discover(config, 2, group=group, seed=3, cayley=scope)
    assert any(r.cayley is not None and r.cayley.expression for r in full.theorems)
    got = []

    def interrupt(cr, done, total):
        got.append(cr)
        if len(got) == k:
            raise _Stop

    with pytest.raises(_Stop):
        discover(config, 2, group=group, seed=3, cayley=scope, on_result=interrupt)
    # what an interrupted `discover --output` leaves: the finished components, user's names
    names = tuple((a, u) for u, a in reserved_aliases(o.name for o in config.objects).items())
    partial = json.loads(json.dumps(Discovery(tuple(got), 3, 0.0, group, names).to_json()))
    calls = []
    real = discover_module.analyze_component
    monkeypatch.setattr(discover_module, "analyze_component",
                        lambda job, ctx: calls.append(job.component.support) or real(job, ctx))
    resumed = discover(config, 2, group=group, seed=3, cayley=scope, resume=partial)
    kept = {cr.support for cr in got}
    assert len(calls) == len(full.components) - k and not kept & set(calls)
    assert _timeless(resumed) == _timeless(full)  # readings, hypotheses, verification
    a, b = full.to_json(), resumed.to_json()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_component_json_round_trips():
    names = ["A", "B", "C", "A1", "B1", "C1"]
    layers = plan_components(names, 2, 2)
    by_support = {c.support: c for layer in layers for c in layer}
    raw = []  # the results as they finish (before the Cayley readings)
    discover_instances(_median_instances(instances_needed(layers), seed=11), 2, 2,
                       points=names, exact=_median_instances(2, seed=12), facts=MEDIAN_FACTS,
                       is_hypothesis=MEDIAN_LINES, seed=3,
                       on_result=lambda cr, done, total: raw.append(cr))
    found = [cr for cr in raw if cr.relations]
    assert any(r.hypothesis for cr in found for r in cr.relations)
    for cr in found:
        hyps = [r.to_json() for r in cr.relations if r.hypothesis]
        back = ComponentResult.from_json(json.loads(json.dumps(cr.to_json())),
                                         by_support[cr.support], hyps)
        assert back == replace(cr, seconds=0.0)


def test_a_corrupt_partial_result_is_a_schema_error():
    config = read_configuration(EXAMPLES / "triangle_medians.geo")
    layers = plan_components([o.name for o in config.objects if o.kind == "point"], 2, 1)
    block = {"support": {"A": 1, "B": 1, "C": 1}, "degree": 1, "monomials": ["|A B C|"],
             "relation_dimension": 0, "lower_dimension": 0, "relations": []}
    assert components_from_json({"components": [block], "hypotheses": []}, layers)
    bad = [dict(block, support={"A": 1, "B": 1, "Z": 1}),  # not a component of the plan
           dict(block, monomials=["|A C B|"]),  # not one of its monomials
           dict(block, relation_dimension="1"),
           dict(block, relations=[{"relation": "|A B", "interpretation": None,
                                   "equivalent": [], "verified": None, "verification": None}])]
    for b in bad:
        with pytest.raises(SchemaError):
            components_from_json({"components": [b], "hypotheses": []}, layers)
    with pytest.raises(SchemaError):
        components_from_json({"components": [block, block], "hypotheses": []}, layers)
    with pytest.raises(SchemaError):
        components_from_json([], layers)
