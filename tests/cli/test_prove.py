"""``bracketalg prove`` and ``bracketalg reductor``: exit statuses 0/1/2 and JSON."""

from __future__ import annotations

import json
from pathlib import Path

from bracketalg.cli import main
from bracketalg.geometry import checker

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_prove_file_goals_hold(capsys):
    assert main(["prove", str(EXAMPLES / "triangle_medians.geo"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["goals"]) == 3
    for g in data["goals"]:
        assert set(g) >= {"goal", "holds", "method", "nondegeneracy", "seconds"}
        assert g["holds"] is True


def test_prove_false_command_line_goal_exits_1(capsys):
    rc = main(["prove", str(EXAMPLES / "place_des_arcades.mpl"), "perpendicular p4 p6 p6 p8"])
    assert rc == 1
    out = capsys.readouterr().out
    assert "FALSE" in out and "counterexample" in out


def test_prove_arcades_theorem_exits_0(capsys):
    rc = main(
        [
            "prove",
            str(EXAMPLES / "place_des_arcades.mpl"),
            "perpendicular p4 p6 p8 p9",
            "--probabilistic",
            "--json",
        ]
    )
    assert rc == 0
    g = json.loads(capsys.readouterr().out)["goals"][0]
    assert g["method"] == "probabilistic" and g["failure_probability"] < 1e-9


def test_prove_bad_goal_exits_2(capsys):
    assert main(["prove", str(EXAMPLES / "triangle_medians.geo"), "tangent A B"]) == 2
    assert "unknown goal 'tangent'" in capsys.readouterr().err


def test_prove_without_goals_exits_2(capsys):
    assert main(["prove", str(EXAMPLES / "place_des_arcades.mpl")]) == 2


def test_reductor_json_counts(capsys):
    # the paper's 131 polynomials in 30 parameters without the gauge; with it (a translation
    # in space) one free point's 3 coordinates are constants, recorded in the JSON
    arcades = str(EXAMPLES / "place_des_arcades.mpl")
    assert main(["reductor", arcades, "--json", "--no-gauge"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["count"] == 131 and len(data["free_variables"]) == 30
    assert data["max_variables_per_polynomial"] <= 12
    assert all(e["variables"] <= 12 for e in data["polynomials"])
    assert data["gauge"]["fixed"] == {}
    assert main(["reductor", arcades, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["count"] == 134 and len(data["free_variables"]) == 27
    assert len(data["gauge"]["fixed"]) == 1


def test_prove_circumcentre_and_sign_goals(capsys, tmp_path):
    assert main(["prove", str(EXAMPLES / "circumcentre.geo")]) == 0
    out = capsys.readouterr().out
    assert "equal_distance O B O C: holds" in out and "equal_distance O A O B: holds" in out
    # M, the midpoint of AC, is on C's side of AB; D, the mirror of C in A, is not
    f = tmp_path / "sides.geo"
    f.write_text("dimension 2\npoint A B C M D\nmidpoint M A C\nmidpoint A C D\n")
    assert main(["prove", str(f), "sameside M C A B", "oppositeside D C A B"]) == 0
    capsys.readouterr()
    assert main(["prove", "--json", str(f), "sameside D C A B"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "refuted" and data["goals"][0]["status"] == "refuted"


def test_prove_without_an_order_names_the_cause(capsys, tmp_path):
    f = tmp_path / "bad.geo"
    f.write_text("dimension 2\npoint P Q\nline l m\non P l\non P m\nparallel l m\nprove on Q l\n")
    assert main(["prove", str(f)]) == 3  # no verdict: the configuration has no order
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 3 and "m cannot be built one at a time" in err
    assert main(["prove", "--verbose", str(f)]) == 3
    assert len(capsys.readouterr().err.strip().splitlines()) > 3


def test_prove_no_gauge_same_verdicts(capsys, monkeypatch):
    """``--no-gauge``: the provers the strategy builds fix no gauge (observed on each
    reductor set), and every goal gets the verdict and certified method it gets with it."""
    gauges = []
    init = checker.Prover.__init__

    def spy(self, *a, **k):
        init(self, *a, **k)
        gauges.append(bool(self.reductor.gauge.fixes))

    monkeypatch.setattr(checker.Prover, "__init__", spy)
    verdicts = {}
    for flags in ([], ["--no-gauge"]):
        gauges.clear()
        assert main(["prove", str(EXAMPLES / "euler_line.geo"), "--json", *flags]) == 0
        data = json.loads(capsys.readouterr().out)
        verdicts[bool(flags)] = [(g["goal"], g["holds"], g["method"]) for g in data["goals"]]
        assert gauges and all(gauges) != bool(flags) and any(gauges) != bool(flags)
    assert verdicts[False] == verdicts[True]
    assert all(m in ("exact", "probabilistic+exact") for _, _, m in verdicts[True])
    # a false goal is refuted without the gauge too
    rc = main(["prove", str(EXAMPLES / "euler_line.geo"), "perpendicular A B A C",
               "--no-gauge"])
    assert rc == 1 and "FALSE" in capsys.readouterr().out
