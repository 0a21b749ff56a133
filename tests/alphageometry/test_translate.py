"""AlphaGeometry problems: reader, construction translations, goals, prover verdicts.

Oracles: the predicates that ag_defs.txt asserts for each construction (its 4th line),
evaluated exactly mod p on random instances of our translation; numeric angles and lengths
(numpy) for the bracket forms of eqangle / eqratio / simtri; random instances for refutations.
"""

from __future__ import annotations

import cmath
import math
import random

import flint
import pytest

from bracketalg.alphageometry import (
    CONSTRUCTIONS,
    UNSUPPORTED,
    Problem,
    bench_problems,
    eqangle_bracket,
    eqratio_bracket,
    make_prover,
    output_positions,
    parse_problem,
    parse_problems,
    prove_problem,
    read_problems,
    simtri_bracket,
    summarize,
    translate,
)
from bracketalg.errors import InputError
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.goals import goal_polynomials

DSL = "benchmarks/alphageometry-dsl"


def _definitions(shared_dir) -> dict[str, list[str]]:
    """ag_defs.txt: name -> its 5 lines (signature, dependencies, preconditions, predicates,
    numeric sketch)."""
    lines = (shared_dir / DSL / "ag_defs.txt").read_text().split("\n")
    out, i = {}, 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        block = [ln.rstrip() for ln in lines[i : i + 5]]  # the 2nd line may be blank
        out[block[0].split()[0]] = block
        i += 5
    return out


def _predicates(line: str) -> list[str]:
    """The predicates of a definition's 4th line (``x : cong x a x b, ...; y : ...``)."""
    out = []
    for part in line.split(";"):
        body = part.split(":", 1)[1] if ":" in part else part
        out.extend(p.strip() for p in body.split(",") if p.strip())
    return out


def _problem_for(lines: list[str]) -> str:
    """A problem building the construction on free inputs, its predicates as goals."""
    sig = lines[0].split()
    name, pts = sig[0], sig[1:]
    ins = lines[2].split("=")[0].split()  # the preconditions name the inputs
    outs = [p for p in pts if p not in ins]
    assert outs == [pts[i] for i in output_positions(name)]
    clauses = [f"{p} = free {p}" for p in ins]
    clauses.append(f"{' '.join(outs)} = {name} {' '.join(pts)}")
    return "; ".join(clauses) + " ? " + "; ".join(_predicates(lines[3]))


def test_every_definition_is_translated_or_reported(shared_dir):
    defs = _definitions(shared_dir)
    assert len(defs) == 68
    missing = [n for n in defs if n not in CONSTRUCTIONS and n not in UNSUPPORTED]
    assert missing == []


NEWCLID_ONLY = (
    "iso_triangle_vertex",
    "iso_triangle_vertex_angle",
    "on_pline0",
    "on_aline0",
    "between",
    "simtri",
    "simtrir",
    "contri",
    "contrir",
    "eqratio",
    "rconst",
    "rconst2",
    "lconst",
    "l2const",
    "between_bound",
    "test_r20",
    "test_r25",
    "s_angle",  # its angle is a number, tested below
    "eqratio6",  # tested in test_alphageometry_constructions2.py
    "cc_itangent",
)


@pytest.mark.parametrize("name", sorted(n for n in CONSTRUCTIONS if n not in NEWCLID_ONLY))
def test_construction_asserts_its_predicates(shared_dir, name):
    defs = _definitions(shared_dir)
    assert name in defs  # every other translated name is one of ag_defs.txt
    lines = defs[name]
    preds = _predicates(lines[3])
    if not preds:  # free shapes: only the shape itself
        tr = translate(parse_problem(f"{' '.join(lines[0].split()[1:])} = {lines[0]}"))
        assert tr.unsupported == ()
        return
    text = _problem_for(lines)
    tr = translate(parse_problem(text, name))
    assert tr.unsupported == (), tr.unsupported
    prover = make_prover(tr, seed=7)
    for inst in prover.instances(3):  # exact values mod p at 3 random instances
        for g in tr.goals:
            values = goal_polynomials(prover.norm, g, inst, prover.i_unit)
            assert all(v == 0 for v in values), (name, str(g))


def test_unsupported_constructions_are_reported_by_name():
    tr = translate(parse_problem("a b c = triangle a b c; x y = trisect x y a b c ? coll x a c"))
    assert tr.config is None and tr.unsupported == ("trisect",)


@pytest.mark.parametrize(
    "text, status",
    [  # right angles (tan 0 or infinity): rational; 90o and 1pi/2 are the same angle
        ("a b = segment a b; x = s_angle a b x 90o ? perp a b b x", "proved"),
        ("a b = segment a b; x = s_angle a b x 180o ? coll a b x", "proved"),
        ("a b = segment a b; x = s_angle a b 90o ? perp a b b x", "proved"),  # output omitted
        (
            "a b = segment a b; x = s_angle a b x 1pi/2; y = s_angle b a y 90 ? para a y b x",
            "proved",
        ),
        ("a b c = triangle a b c; h = orthocenter h a b c ? aconst a h b c 1pi/2", "proved"),
        (
            "a b c = triangle a b c; m = midpoint m a b; n = midpoint n a c ? aconst m n b c 0o",
            "proved",
        ),
        ("a b c = triangle a b c; m = midpoint m a b ? aconst c m a b 90o", "refuted"),
    ],
)
def test_right_angle_constants(text, status):
    res = prove_problem(parse_problem(text))
    assert res.status == status, res


# ----------------------------------------------------------------------------- bracket goals


def _angle(u: complex, v: complex) -> float:
    """Directed angle from line u to line v, mod pi, in [0, pi)."""
    return (cmath.phase(v) - cmath.phase(u)) % math.pi


def _value(expr: str, pts: dict[str, complex]) -> complex:
    """The bracket expression at Gaussian-integer points, exactly (reduced by i^2 = -1)."""
    homog = {
        n: (flint.fmpq(int(z.real)), flint.fmpq(int(z.imag)), flint.fmpq(1)) for n, z in pts.items()
    }
    ring = flint.fmpq_mpoly_ctx.get(("i",), "lex")
    v = parse_bracket_expression(expr).evaluate(homog, 2, ring.gens()[0])
    return sum(int(c) * (1j ** int(k[0])) for k, c in v.to_dict().items())


def _gauss(rng: random.Random) -> complex:
    return complex(rng.randint(-6, 6), rng.randint(-6, 6))


def test_eqangle_bracket_is_laguerre():
    rng = random.Random(3)
    checked = 0
    while checked < 20:
        a, b, c, d, p, q, u = (_gauss(rng) for _ in range(7))
        if 0 in (b - a, d - c, q - p):
            continue
        # arg((d - c) conj(b - a)) is the angle from ab to cd: rotate pq's direction by it
        v = u + (q - p) * (d - c) * (b - a).conjugate()
        pts = dict(a=a, b=b, c=c, d=d, p=p, q=q, u=u, v=v)
        assert abs(_angle(b - a, d - c) - _angle(q - p, v - u)) % math.pi < 1e-9
        assert _value(eqangle_bracket(*"abcdpquv"), pts) == 0
        pts["v"] = u + (q - p) * (d - c) * (b - a).conjugate() * complex(1, 2)
        assert (
            min(
                abs(_angle(b - a, d - c) - _angle(q - p, pts["v"] - u)),
                math.pi - abs(_angle(b - a, d - c) - _angle(q - p, pts["v"] - u)),
            )
            > 1e-3
        )
        assert _value(eqangle_bracket(*"abcdpquv"), pts) != 0
        checked += 1


def test_eqratio_and_simtri_brackets():
    rng = random.Random(5)
    for _ in range(10):
        a, b, c, p = (complex(rng.randint(-9, 9), rng.randint(-9, 9)) for _ in range(4))
        if len({a, b, c, p}) < 4 or b == a:
            continue
        w = complex(rng.randint(-3, 3), rng.randint(-3, 3)) or 1
        q, r = p + w * (b - a), p + w * (c - a)  # direct similarity
        pts = dict(a=a, b=b, c=c, p=p, q=q, r=r)
        assert _value(simtri_bracket(*"abcpqr"), pts) == 0
        assert _value(eqratio_bracket(*"abacpqpr"), pts) == 0
        mirrored = dict(pts, q=p + w * (b - a).conjugate(), r=p + w * (c - a).conjugate())
        assert _value(simtri_bracket(*"abcpqr", reflect=True), mirrored) == 0
        if ((c - a) / (b - a)).imag != 0:
            assert _value(simtri_bracket(*"abcpqr"), mirrored) != 0


# ----------------------------------------------------------------------------- reader


def test_outputs_may_be_omitted():
    long = parse_problem(
        "a b c = triangle a b c; h = on_tline h b a c, on_tline h c a b ? perp a h b c"
    )
    short = parse_problem("a b c = triangle; h = on_tline b a c, on_tline c a b ? perp a h b c")
    assert translate(long).config.constraints == translate(short).config.constraints


@pytest.mark.parametrize(
    "line, column, expect",
    [
        ("a b c = triangle a b c; h = on_tline h b a c ? perp a h b", 48, "perp expects 4"),
        ("a b c = triangle a b c; = on_tline h b a c ? perp a h b c", 25, "expected point"),
        ("a b c = triangle a b c; h = on_tline h b a c, ? perp a h b c", 47, "construction"),
        ("a b c = triangle a b c; h = on_tline h b ? perp a h b c", 29, "takes 4 points"),
        ("a b c = triangle a b c; h = on_tline h b a z ? perp a h b c", 29, "before it is"),
        ("a b c = triangle a b c; h = on_tline h b a c ! perp a h b c", 46, "unexpected"),
    ],
)
def test_malformed_line_gives_located_error(line, column, expect):
    with pytest.raises(InputError) as err:
        problems = parse_problems(f"name\n{line}\n", "p.txt")
        for p in problems:
            translate(p)
    loc = err.value.location
    assert (loc.file, loc.line, loc.column) == ("p.txt", 2, column), str(err.value)
    assert expect in str(err.value).replace("goal perp", "perp")


def test_non_strict_reading_reports_the_error():
    ps = parse_problems("good\na b = segment a b ? cong a b b a\nbad\na b = ! x\n", strict=False)
    assert ps[0].error == "" and "unexpected character" in ps[1].error
    res = prove_problem(ps[1])
    assert res.status == "unsupported" and "reading error" in res.unsupported[0]


# ----------------------------------------------------------------------------- proving


def test_ag_examples_are_proved(shared_dir):
    problems = read_problems(shared_dir / DSL / "ag_examples.txt")
    assert [p.name for p in problems] == [
        "orthocenter",
        "orthocenter_aux",
        "incenter_excenter",
        "euler",
    ]
    for res in bench_problems(problems, timeout=60):
        assert res.status == "proved", (res.name, res.note)


@pytest.mark.parametrize(
    "text",
    [
        "a b c = triangle a b c; h = orthocenter h a b c ? perp a h a c",
        "a b c = triangle a b c; o = circle o a b c; m = midpoint m a b ? cong o m m a",
        "a b c = triangle a b c; d = angle_bisector d b a c, on_line d b c ? cong d b d c",
        "a b c = triangle a b c; d = incenter d a b c ? eqangle a d a b b d b c",
    ],
)
def test_false_goals_are_refuted(text):
    """Goals false on a generic triangle (an isosceles/equilateral one would be needed)."""
    res = prove_problem(parse_problem(text))
    assert res.status == "refuted", res
    ce = next(g.counterexample for g in res.goals if not g.holds)
    assert ce is not None


def test_bisector_component_is_the_internal_one():
    """At rational instances of the rewritten incentre, the point is the classical incentre
    (|BC| A + |CA| B + |AB| C) / perimeter whenever C lies on both rays of the auxiliary
    points (the real region the rewriting relies on), and a tritangent centre otherwise."""
    import numpy as np

    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.realize import sample_instances

    tr = translate(parse_problem("a b c = triangle a b c; i = incenter i a b c ? coll a b c"))
    ray = {
        c.args[0]: c.args[2]
        for c in tr.config.constraints
        if c.kind == "collinear" and c.args[1] == "c" and c.args[2].startswith("_")
    }
    pl = plan(tr.config, prefer=tr.prefer, p=None, seed=1)
    seen_inside = 0
    for inst in sample_instances(tr.config, 12, p=None, seed=1, plan=pl):
        pt = {n: np.array([float(x) for x in v[:2]]) for n, v in inst.items()}
        a, b, c, i = pt["a"], pt["b"], pt["c"], pt["i"]
        la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(c - a), np.linalg.norm(a - b)
        on_rays = all(np.dot(pt[d] - pt[v], c - pt[v]) > 0 for v, d in ray.items())
        centres = [
            (sa * la * a + sb * lb * b + lc * c) / (sa * la + sb * lb + lc)
            for sa, sb in ((1, 1), (-1, 1), (1, -1), (-1, -1))
        ]
        if on_rays:
            seen_inside += 1
            assert np.allclose(i, centres[0], atol=1e-9 * (1 + np.abs(i).max()))
        else:
            assert min(np.linalg.norm(i - q) for q in centres) < 1e-6 * (1 + np.abs(i).max())
    assert seen_inside > 0
    res = prove_problem(
        parse_problem(
            "a b c = triangle a b c; x y z i = incenter2 x y z i a b c; "
            "e1 e2 e3 e = excenter2 e1 e2 e3 e a b c ? perp i a a e"
        )
    )
    assert res.status == "refuted"  # i, a, e are collinear: the goal is false


def test_summary_counts():
    ps = [
        parse_problem("a b = segment a b; m = midpoint m a b ? cong m a m b", "ok"),
        parse_problem("a b c = triangle a b c; x y = trisect x y a b c ? coll x a c", "no"),
        Problem("bad", (), (), "", "unexpected character"),
    ]
    s = summarize(bench_problems(ps, timeout=30))
    assert (s["problems"], s["proved"], s["unsupported"]) == (3, 1, 2)
    assert s["unsupported_constructions"]["trisect"] == 1


# ----------------------------------------------------------------------------- command line


def test_cli_prove_and_bench(tmp_path, capsys):
    import json

    from bracketalg.cli import main

    f = tmp_path / "p.txt"
    f.write_text(
        "median\na b c = triangle a b c; m = midpoint m b c; n = midpoint n a c "
        "? para m n a b\nwrong\na b c = triangle a b c; m = midpoint m b c "
        "? perp a m b c\n"
    )
    assert main(["prove", "--format", "alphageometry", str(f), "--name", "median"]) == 0
    assert "median: proved" in capsys.readouterr().out
    assert main(["prove", "--format", "alphageometry", str(f), "--name", "wrong"]) == 1
    assert main(["prove", "--format", "alphageometry", str(f)]) == 2  # which problem?
    capsys.readouterr()
    assert main(["bench-prove", str(f), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)["files"][str(f)]
    assert report["summary"]["proved"] == 1 and report["summary"]["refuted"] == 1
    assert [p["status"] for p in report["problems"]] == ["proved", "refuted"]


@pytest.mark.parametrize(
    "text",
    [  # Newclid's constructions with the predicates its definitions list
        "a b c = triangle a b c; d e f g = quadrangle d e f g; x = on_aline0 x a b c d e f g "
        "? eqangle a b c d e f g x",
        "a b c = triangle a b c; x = on_aline0 x b a b c b c b ? eqangle b a b c b c b x",
        "a b c = triangle a b c; d e = segment d e; x = on_aline0 x a b d e d e c "
        "? eqangle a b d e d e c x",
        "a b = segment a b; x = free x; y = on_aline0 y a b a x a b b ? eqangle a b a x a b b y",
        "a b = segment a b; q = free q; p = eqangle3 p a b q a b ? eqangle p a p b q a q b",
        "c a b = between c a b ? coll a b c",
        "a b = segment a b; x = iso_triangle_vertex x a b ? cong x a x b",
        "a b c = triangle a b c; x = on_pline0 x a b c ? para x a b c",
        "o a b c = test_r20 o a b c ? circle o a b c; coll o a c",
        "a b c d m = test_r25 a b c d m ? midp m a b; midp m c d",
        "a b = segment a b; x = between_bound x a b ? coll x a b",
    ],
)
def test_newclid_constructions_assert_their_predicates(text):
    tr = translate(parse_problem(text))
    prover = make_prover(tr, seed=3)
    for inst in prover.instances(3):
        for g in tr.goals:
            assert all(v == 0 for v in goal_polynomials(prover.norm, g, inst, prover.i_unit))


def _numeric_instances(text: str, count: int = 4, seed: int = 2):
    """Rational instances of the translation as complex numbers (floats)."""
    from bracketalg.alphageometry import construction_order
    from bracketalg.errors import InfeasibleError
    from bracketalg.geometry.planner import plan
    from bracketalg.geometry.realize import sample_instances

    tr = translate(parse_problem(text))
    assert tr.unsupported == (), tr.unsupported
    try:
        pl = plan(tr.config, prefer=tr.prefer, p=None, seed=seed)
    except InfeasibleError:  # as make_prover: the problem's own order
        order = construction_order(tr.config, tr.sequence)
        pl = plan(tr.config, p=None, seed=seed, order=order)
    for inst in sample_instances(tr.config, count, p=None, seed=seed, plan=pl):
        yield {n: complex(float(v[0]), float(v[1])) for n, v in inst.items()}


_SEVEN = "; ".join(f"{x} = free {x}" for x in "abcdefg")


@pytest.mark.parametrize(
    "text, check",
    [  # Newclid's ratio and similarity constructions against their defining formulas
        (
            "a b c = triangle a b c; p q = segment p q; r = simtri r a b c p q "
            "? simtri a b c p q r",
            lambda z: (z["r"] - z["p"]) / (z["q"] - z["p"]) - (z["c"] - z["a"]) / (z["b"] - z["a"]),
        ),
        (
            "a b c = triangle a b c; p q = segment p q; r = simtrir r a b c p q "
            "? simtrir a b c p q r",
            lambda z: (
                (z["r"] - z["p"]) / (z["q"] - z["p"])
                - ((z["c"] - z["a"]) / (z["b"] - z["a"])).conjugate()
            ),
        ),
        (
            "a b c = triangle a b c; p = free p; q r = contri q r a b c p ? contri a b c p q r",
            lambda z: (
                abs(z["r"] - z["p"] - (z["q"] - z["p"]) * (z["c"] - z["a"]) / (z["b"] - z["a"]))
                + abs(abs(z["q"] - z["p"]) - abs(z["b"] - z["a"]))
            ),
        ),
        (
            "a b c = triangle a b c; p = free p; q r = contrir q r a b c p ? contrir a b c p q r",
            lambda z: (
                abs(
                    z["r"]
                    - z["p"]
                    - (z["q"] - z["p"]) * ((z["c"] - z["a"]) / (z["b"] - z["a"])).conjugate()
                )
                + abs(abs(z["q"] - z["p"]) - abs(z["b"] - z["a"]))
            ),
        ),
        (  # |ab| / |cd| = |ef| / |gx|
            _SEVEN + "; x = eqratio x a b c d e f g ? eqratio a b c d e f g x",
            lambda z: (
                abs(z["a"] - z["b"]) * abs(z["g"] - z["x"])
                - abs(z["c"] - z["d"]) * abs(z["e"] - z["f"])
            ),
        ),
        (  # a zero angle (c on line a b): the similar point lies on line e f
            "a b = segment a b; c = on_line c a b; e f = segment e f; g = free g; "
            "x = eqratio x a b a c e f g ? eqratio a b a c e f g x",
            lambda z: (
                abs(z["a"] - z["b"]) * abs(z["g"] - z["x"])
                - abs(z["a"] - z["c"]) * abs(z["e"] - z["f"])
            ),
        ),
        (  # |ab| / |cx| = 3/4
            "a b = segment a b; c = free c; x = rconst a b c x 3/4 ? rconst a b c x 3/4",
            lambda z: 4 * abs(z["a"] - z["b"]) - 3 * abs(z["c"] - z["x"]),
        ),
        (  # |ax| / |bx| = 2/3 and 3/1 (Apollonius circles), 1/1 (the bisector)
            "a b = segment a b; x = rconst2 x a b 2/3 ? rconst a x b x 2/3",
            lambda z: 3 * abs(z["a"] - z["x"]) - 2 * abs(z["b"] - z["x"]),
        ),
        (
            "a b = segment a b; x = rconst2 x a b 3/1 ? rconst a x b x 3/1",
            lambda z: abs(z["a"] - z["x"]) - 3 * abs(z["b"] - z["x"]),
        ),
        (
            "a b = segment a b; x = rconst2 x a b 1/1 ? cong a x b x",
            lambda z: abs(z["a"] - z["x"]) - abs(z["b"] - z["x"]),
        ),
        (  # lengths 4 and 6 in one (free) unit, and 5 = 4 + 1 through the shared chain
            "a = free a; b = lconst b a 4; c = free c; d = lconst d c 6; e = lconst e a 5 "
            "? rconst a b c d 2/3; rconst a e c d 5/6",
            lambda z: (
                abs(3 * abs(z["a"] - z["b"]) - 2 * abs(z["c"] - z["d"]))
                + abs(6 * abs(z["a"] - z["e"]) - 5 * abs(z["c"] - z["d"]))
            ),
        ),
    ],
)
def test_ratio_and_similarity_constructions(text, check):
    """Numerically (complex floats at rational instances) the construction's defining
    formula; exactly mod p the predicate its Newclid definition asserts."""
    seen = 0
    for z in _numeric_instances(text):
        scale = 1 + max(abs(w) for w in z.values()) ** 2
        assert abs(check(z)) < 1e-9 * scale, text
        seen += 1
    assert seen > 0
    tr = translate(parse_problem(text))
    prover = make_prover(tr, seed=3)
    for inst in prover.instances(3):
        for g in tr.goals:
            assert all(v == 0 for v in goal_polynomials(prover.norm, g, inst, prover.i_unit))


@pytest.mark.parametrize(
    "text, status",
    [
        ("a b c = triangle a b c; o = circle o a b c ? circle o a b c", "proved"),
        ("a b c = triangle a b c; m = midpoint m a b ? circle m a b c", "refuted"),
        ("a b c = r_triangle a b c; m = midpoint m b c ? circle m a b c", "proved"),  # Thales
        ("a = free a; b = lconst b a 4; m = midpoint m a b ? lconst m a 2", "proved"),
        ("a = free a; b = lconst b a 4; m = midpoint m a b ? lconst m a 3", "refuted"),
        ("a = free a; b = l2const b a 9/4; c = lconst c a 3 ? rconst a c a b 2/1", "proved"),
        (
            "a b = segment a b; c = on_tline c a a b, on_circle c a b ? r2const b c a b 2/1",
            "proved",
        ),
        (  # |bc|^2 = 2 |ab|^2 (Pythagoras) at both roots c: false on every branch
            "a b = segment a b; c = on_tline c a a b, on_circle c a b ? r2const b c a b 3/1",
            "refuted",
        ),
        ("a = free a; b = l2const b a 2 ? lconst a b 1", "unsupported"),
        # 3-4-5: c is either intersection of two circles (an implicit rule); both are right
        ("a = free a; b = lconst b a 4; c = lconst c a 5, lconst c b 3 ? perp a b b c", "proved"),
    ],
)
def test_circle_and_length_goals(text, status):
    res = prove_problem(parse_problem(text))
    assert res.status == status, res


def test_second_intersection_through_an_auxiliary_point_is_not_refuted():
    """d on line o b and on the circle of centre b through the point that the ratio gives
    (itself on line o b): the planner takes the other intersection, where ab // cd fails;
    the written problem allows both, and at the circle's own point the intercept theorem
    holds: proved on that branch (bracketalg.geometry.components), never refuted."""
    res = prove_problem(
        parse_problem(
            "o = free o; a = free a; b = free b; c = on_line c a o; "
            "d = eqratio d o a a c o b b, on_line d o b ? para a b c d"
        )
    )
    assert res.status == "proved" and "d = _a" in res.note, res
