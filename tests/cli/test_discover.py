"""``bracketalg discover``: JSON output, streaming file, located errors."""

from __future__ import annotations

import json
from pathlib import Path

import flint

from bracketalg.cli import discover as cli_discover
from bracketalg.cli import main
from bracketalg.geometry.brackets import parse_bracket_expression

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _medians_symbolic():
    ctx = flint.fmpq_mpoly_ctx.get(("ax", "ay", "bx", "by", "cx", "cy"), "degrevlex")
    ax, ay, bx, by, cx, cy = ctx.gens()
    one = ctx.from_dict({(0,) * 6: 1})
    a, b, c = (ax, ay), (bx, by), (cx, cy)
    mid = lambda p, q: tuple(flint.fmpq(1, 2) * (u + v) for u, v in zip(p, q, strict=True))  # noqa: E731
    pts = {"A": a, "B": b, "C": c, "A1": mid(b, c), "B1": mid(a, c), "C1": mid(a, b)}
    return {n: xy + (one,) for n, xy in pts.items()}


def test_json_output(capsys, tmp_path):
    out = tmp_path / "found.json"
    rc = main(["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "2", "--json",
               "--output", str(out), "--quiet", "--seed", "7"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    assert data["seed"] == 7 and data["complete"] is True
    assert json.loads(out.read_text())["components"] == data["components"]
    comp = next(c for c in data["components"]
                if c["support"] == {x: 1 for x in ["A", "B", "C", "A1", "B1", "C1"]})
    assert comp["degree"] == 2 and len(comp["monomials"]) == 5
    [rel] = comp["relations"]
    readings = [rel["interpretation"]] + [e["interpretation"] for e in rel["equivalent"]]
    assert "concurrent(A A1, B B1, C C1)" in readings and "parallel(B1 C1, B C)" in readings
    pts = _medians_symbolic()
    for form in [rel["relation"]] + [e["relation"] for e in rel["equivalent"]]:
        assert parse_bracket_expression(form).evaluate(pts, 2) == 0
    hyps = {h["interpretation"] for h in data["hypotheses"]}
    assert hyps == {"collinear(A B C1)", "collinear(A C B1)", "collinear(B C A1)"}


def test_text_output_and_point_subset(capsys):
    rc = main(["discover", str(EXAMPLES / "rectangle.geo"), "--degree", "2", "--group",
               "euclidean", "--points", "A,B,D", "--fast", "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "perpendicular(A B, A D): |A B I| |A D J| + |A B J| |A D I| = 0" in text


def test_unknown_point_is_an_input_error(capsys):
    rc = main(["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "1",
               "--points", "A,Z", "--quiet"])
    assert rc == 2
    assert "not points of the configuration: Z" in capsys.readouterr().err


def test_too_many_monomials_is_refused(capsys):
    rc = main(["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "3",
               "--max-monomials", "100", "--quiet"])
    assert rc == 2
    assert "--points" in capsys.readouterr().err


def test_verification_modes(capsys):
    base = ["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "2", "--json",
            "--quiet"]
    modes = {}
    for mode in ("probabilistic", "exact", "none"):
        assert main(base + ["--verify", mode]) == 0
        data = json.loads(capsys.readouterr().out)
        rels = [r for c in data["components"] for r in c["relations"]]
        modes[mode] = {(r["verified"], r["verification"]) for r in rels}
    assert modes == {"probabilistic": {(True, "probabilistic")}, "exact": {(True, "exact")},
                     "none": {(None, None)}}


def test_explain_shows_the_cayley_factorization(capsys):
    rc = main(["discover", str(EXAMPLES / "place_des_arcades.mpl"), "--degree", "3", "--group",
               "euclidean", "--points", "p4,p6,p8,p9", "--fast", "--quiet", "--explain"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "    Cayley: [p4 p6 p8 ∧ (H ∧ Q(p8) ∧ Q(p9))] = 0" in text
    assert "    reads: the plane p4 p6 p8 contains the direction orthogonal to O p8" in text
    assert "    prove: bracket H(p4) Q(p6, p8) Q(p8, p9)" in text
    assert "(no reading)" not in text


def test_cayley_goals_prove_through_the_cli(capsys):
    path = str(EXAMPLES / "rectangle.geo")
    rc = main(["discover", path, "--degree", "2", "--group", "euclidean", "--fast", "--quiet",
               "--json"])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    rels = [r for r in [r for c in data["components"] for r in c["relations"]]
            + data["hypotheses"] if r["interpretation"] is None]
    assert rels and all("cayley" in r and "reading" in r for r in rels)
    goals = sorted({r["cayley_goal"] for r in rels if r["cayley"]})
    # restatements of the constraints are listed under the hypotheses
    hyp_goals = {r["cayley_goal"] for r in data["hypotheses"] if r.get("cayley")}
    assert {"midpoint O A C", "midpoint O B D"} <= hyp_goals
    named = [g for g in goals if not g.startswith("bracket")]
    assert main(["prove", path, *named, "--probabilistic"]) == 0
    # the others say why they have no factorization
    assert all(r["cayley_note"] for r in rels if r["cayley"] is None)


def test_reserved_point_names_in_text_and_json(capsys, tmp_path):
    out = tmp_path / "o.json"
    path = str(EXAMPLES / "orthocentre.geo")
    rc = main(["discover", path, "--degree", "2", "--group", "euclidean", "--quiet",
               "--output", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert 'perpendicular(A B, C H): |A B I| |C "H" J| + |A B J| |C "H" I| = 0' in text
    assert "H_1" not in text and "H_1" not in out.read_text()
    assert main(["prove", path, "perpendicular A B C H"]) == 0


def test_explain_factors_the_table_readings_too(capsys):
    rc = main(["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "2", "--fast",
               "--quiet", "--explain"])
    assert rc == 0
    lines = capsys.readouterr().out.splitlines()
    k = lines.index("concurrent(A A1, B B1, C C1): |A B A1| |C B1 C1| - |A A1 B1| |B C C1| = 0")
    assert lines[k + 1] == "    Cayley: [A A1 (B B1 ∧ C C1)] = 0"
    assert lines[k + 3] == "    prove: concurrent B B1 C C1 A A1"


# -- --resume of an interrupted --output (issue 16, item 8) ----------------------------------

def _interrupting(monkeypatch, after: int) -> None:
    """Make the next ``discover`` stop (as on Ctrl-C) once ``after`` components finished."""
    real = cli_discover.discover

    def stopping(*args, on_result, **kw):
        def report(result, done, total):
            on_result(result, done, total)
            if done == after:
                raise KeyboardInterrupt
        return real(*args, on_result=report, **kw)

    monkeypatch.setattr(cli_discover, "discover", stopping)


def _timeless(path: Path) -> dict:
    data = json.loads(path.read_text())
    data.pop("seconds")
    return data


def test_resume_after_ctrl_c_gives_the_uninterrupted_result(capsys, tmp_path, monkeypatch):
    argv = ["discover", str(EXAMPLES / "orthocentre.geo"), "--degree", "2", "--group",
            "euclidean", "--explain", "--quiet", "--seed", "4"]
    full, part = tmp_path / "full.json", tmp_path / "part.json"
    assert main(argv + ["--output", str(full)]) == 0
    expected = capsys.readouterr().out
    with monkeypatch.context() as m:
        _interrupting(m, 60)
        assert main(argv + ["--output", str(part)]) == 130
    partial = json.loads(part.read_text())
    assert partial["complete"] is False and len(partial["components"]) == 60
    capsys.readouterr()
    assert main(argv + ["--output", str(part), "--resume"]) == 0
    out = capsys.readouterr()
    assert f"resumed {part}: 60 components kept, 101 computed" in out.err
    # the same report, line for line (the header holds the seconds), names and readings kept
    assert out.out.splitlines()[1:] == expected.splitlines()[1:]
    assert 'C "H"' in out.out and "Cayley:" in out.out
    assert _timeless(part) == _timeless(full)


def test_resume_refuses_a_partial_result_of_another_request(capsys, tmp_path, monkeypatch):
    out = tmp_path / "part.json"
    argv = ["discover", str(EXAMPLES / "triangle_medians.geo"), "--quiet", "--output", str(out)]
    with monkeypatch.context() as m:
        _interrupting(m, 5)
        assert main(argv + ["--degree", "2"]) == 130
    capsys.readouterr()
    for other in (["--degree", "3"], ["--degree", "2", "--group", "affine"],
                  ["--degree", "2", "--fast"]):
        assert main(argv + other + ["--resume"]) == 2
        assert "holds the result of another request" in capsys.readouterr().err
    assert json.loads(out.read_text())["complete"] is False  # left as it was


def test_resume_of_a_corrupt_file_is_a_located_error(capsys, tmp_path, monkeypatch):
    out = tmp_path / "part.json"
    argv = ["discover", str(EXAMPLES / "triangle_medians.geo"), "--degree", "2", "--quiet",
            "--output", str(out)]
    with monkeypatch.context() as m:
        _interrupting(m, 5)
        assert main(argv) == 130
    text = out.read_text()
    out.write_text(text[:40])  # cut short
    capsys.readouterr()
    assert main(argv + ["--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"{out}:" in err[0] and "not JSON" in err[0]
    data = json.loads(text)
    data["components"][0]["monomials"] = ["|A A1 Z|"]
    out.write_text(json.dumps(data))
    assert main(argv + ["--resume"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and f"--resume: {out}: component" in err[0]
    assert "is not a monomial of the component" in err[0]
