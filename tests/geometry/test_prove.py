"""Theorem checking: classical theorems hold, false goals fail with counterexamples."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bracketalg.errors import InputError
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.prove import Prover, prove, prove_all, prove_configuration
from bracketalg.geometry.strategy import Task, make_prover

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

TRUE_GOALS = [
    ("triangle_medians.geo", "concurrent A A1 B B1 C C1"),
    ("triangle_medians.geo", "parallel B1 C1 B C"),
    ("rectangle.geo", "perpendicular A B A D"),
    ("rectangle.geo", "bracket |A B I| |A D J| + |A B J| |A D I|"),  # the paper's Example 5
    ("parallelogram.geo", "midpoint M B D"),
    ("circle_three_points.geo", "concyclic A B C D"),
    ("circle_diameter.geo", "perpendicular P A P B"),
    ("pappus.geo", "collinear X Y Z"),
    ("desargues.geo", "collinear P Q R"),
    ("orthocentre.geo", "perpendicular C H A B"),
    ("euler_line.geo", "collinear G O H"),
    ("simson.geo", "collinear D E F"),
]

FALSE_GOALS = [
    ("triangle_medians.geo", "parallel A1 B1 B C"),
    ("triangle_medians.geo", "bracket |A C A1| |B B1 C1| + |A A1 C1| |B C B1|"),
    ("rectangle.geo", "perpendicular A C B D"),  # only squares
    ("rectangle.geo", "bracket |A B I| |A D J| - |A B J| |A D I|"),
    ("parallelogram.geo", "equal_distance A C B D"),
    ("circle_diameter.geo", "equal_distance P A P B"),
    ("pappus.geo", "collinear X Y A1"),
    ("desargues.geo", "collinear P Q O"),
    ("orthocentre.geo", "perpendicular C H A C"),
    ("euler_line.geo", "collinear G O A"),
    ("simson.geo", "collinear D E P"),
]


@pytest.mark.parametrize("name, goal", TRUE_GOALS)
def test_classical_theorems_hold_exactly(name, goal):
    result = prove(read_configuration(EXAMPLES / name), goal, exact=True)
    assert result.holds and result.method == "exact" and result.failure_probability == 0


@pytest.mark.parametrize("name, goal", FALSE_GOALS)
def test_false_goals_are_false_in_both_modes(name, goal):
    cfg = read_configuration(EXAMPLES / name)
    fast = prove(cfg, goal)
    assert not fast.holds and fast.counterexample is not None
    assert not prove(cfg, goal, exact=True).holds


def _f(v):
    return [Fraction(x) for x in v]


def test_counterexample_is_a_genuine_instance():
    # independent check in plain fractions: the medians' hypotheses hold, the false goal fails
    cfg = read_configuration(EXAMPLES / "triangle_medians.geo")
    res = prove(cfg, "parallel A1 B1 B C")
    assert res.counterexample["field"] == "QQ"
    P = {n: _f(v) for n, v in res.counterexample["exact"].items()}
    for m, a, b in (("A1", "B", "C"), ("B1", "A", "C"), ("C1", "A", "B")):
        assert P[m] == [(x + y) / 2 for x, y in zip(P[a], P[b], strict=False)]
    u = [x - y for x, y in zip(P["B1"], P["A1"], strict=False)]
    v = [x - y for x, y in zip(P["C"], P["B"], strict=False)]
    assert u[0] * v[1] - u[1] * v[0] != 0


def test_arcades_consequence_holds_and_non_consequence_fails():
    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    prover = Prover(cfg, seed=0)
    # (p4 p6) perpendicular to (p8 p9): a theorem no hypothesis states (the paper's Example 6)
    fast = prover.check("perpendicular p4 p6 p8 p9", exact=False)
    assert fast.holds and fast.method == "probabilistic" and fast.failure_probability < 1e-9
    exact = prover.check("perpendicular p4 p6 p8 p9", exact=True)
    assert exact.holds and exact.method == "exact"
    bad = prover.check("perpendicular p4 p6 p6 p8")
    assert not bad.holds and bad.counterexample is not None
    assert not prover.check("perpendicular p4 p6 p6 p8", exact=True).holds
    # stated hypotheses hold too; a plane not through a point does not contain it
    assert prover.check("on p9 H4", exact=True).holds
    assert not prover.check("on p9 H3").holds


def test_nondegeneracy_conditions_in_geometric_words():
    res = prove(read_configuration(EXAMPLES / "pappus.geo"), "collinear X Y Z", exact=True)
    assert any("are not parallel" in c for c in res.nondegeneracy)
    assert any("are distinct" in c for c in res.nondegeneracy)


def test_prove_all_uses_the_files_goals_and_default_mode():
    results = prove_all(read_configuration(EXAMPLES / "triangle_medians.geo"))
    assert len(results) == 3 and all(r.holds for r in results)
    assert all(r.method == "probabilistic+exact" for r in results)


def test_bad_goal_text_is_a_located_error():
    cfg = read_configuration(EXAMPLES / "triangle_medians.geo")
    with pytest.raises(InputError, match="undeclared name 'Z'") as info:
        prove(cfg, "collinear A B Z")
    assert info.value.location.file == "<command line>"
    with pytest.raises(InputError):
        prove(cfg, "bracket |A B| |C")


def test_prove_all_on_an_executor_matches_serial():
    from concurrent.futures import ThreadPoolExecutor

    cfg = read_configuration(EXAMPLES / "rectangle.geo")
    goals = ["perpendicular A B A D", "perpendicular A C B D", "parallel A D B C"]
    serial = prove_all(cfg, goals)
    with ThreadPoolExecutor(max_workers=2) as ex:
        parallel = prove_all(cfg, goals, executor=ex)
    assert [r.holds for r in serial] == [r.holds for r in parallel] == [True, False, True]


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.geo")))
def test_every_hypothesis_holds_as_a_goal(name):
    # a hypothesis is true on the configuration by definition: an oracle for every goal kind
    from bracketalg.geometry.config import Goal

    cfg = read_configuration(EXAMPLES / name)
    prover = make_prover(Task.of(cfg))  # the planner's order, else the file's own
    for c in cfg.constraints:
        res = prover.check(Goal(c.kind, c.args), exact=True)
        assert res.holds, c


def test_arcades_hypotheses_hold_probabilistically():
    from bracketalg.geometry.config import Goal

    cfg = read_configuration(EXAMPLES / "place_des_arcades.mpl")
    prover = Prover(cfg)
    assert all(prover.check(Goal(c.kind, c.args), exact=False).holds for c in cfg.constraints)


_GOAL_KINDS = {"collinear": 3, "parallel": 4, "perpendicular": 4, "equal_distance": 4}


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_exact_and_probabilistic_verdicts_agree(data):
    # two different algorithms (symbolic reduction, evaluation at random instances) must agree
    from bracketalg.errors import InfeasibleError as Infeasible
    from bracketalg.errors import InputError as BadInput
    from bracketalg.geometry.config import Configuration, Goal

    n = data.draw(st.integers(3, 5))
    objs = [(f"P{i}", "point") for i in range(n)] + [("l", "line")]
    names = [o for o, _ in objs]
    cons = []
    for _ in range(data.draw(st.integers(1, 4))):
        kind = data.draw(st.sampled_from(["on", "midpoint", "perpendicular", "parallel"]))
        if kind == "on":
            cons.append(("on", data.draw(st.sampled_from(names[:-1])), "l"))
        elif kind == "midpoint":
            cons.append(("midpoint", *data.draw(st.permutations(names[:-1]))[:3]))
        else:
            cons.append(
                (kind, *data.draw(st.permutations(names[:-1]))[:4])
                if n >= 4
                else ("on", names[0], "l")
            )
    kind = data.draw(st.sampled_from(sorted(_GOAL_KINDS)))
    args = data.draw(st.permutations(names[:-1]))[: _GOAL_KINDS[kind]]
    if len(args) < _GOAL_KINDS[kind]:
        return
    try:
        cfg = Configuration.build(2, objs, cons)
        prover = Prover(cfg, seed=1)
    except (BadInput, Infeasible):
        return
    goal = Goal(kind, tuple(args))
    assert prover.check(goal, exact=True).holds == prover.check(goal, exact=False).holds


def test_equilateral_triangle_goals():
    from bracketalg.geometry.config import parse_configuration

    cfg = parse_configuration(
        "dimension 2\npoint A B C\nequal_distance A B A C\nequal_distance B A B C\n"
    )
    assert prove(cfg, "equal_distance C A C B", exact=True).holds
    res = prove(cfg, "perpendicular A B A C")
    assert not res.holds and res.counterexample["field"].startswith("GF(")  # no rational one


def test_prove_with_and_without_the_gauge_same_status():
    """``gauge=False`` keeps every verdict: Euler's line proved (certified) and a false
    perpendicularity refuted, with and without the gauge."""
    cfg = read_configuration(EXAMPLES / "euler_line.geo")
    on, off = (prove_configuration(cfg, gauge=g) for g in (True, False))
    assert on.status == off.status == "proved"
    assert [r.holds for r in on.goals] == [r.holds for r in off.goals] == [True, True]
    assert all(r.method in ("exact", "probabilistic+exact") for r in off.goals)
    false = [prove_configuration(cfg, ["perpendicular A B A C"], gauge=g) for g in (True, False)]
    assert [r.goals[0].holds for r in false] == [False, False]
