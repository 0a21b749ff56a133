"""``bracketalg adjust``: simulate, adjust, files written, one-line errors with exit 2."""

from __future__ import annotations

import json
from pathlib import Path

from bracketalg.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_simulate_then_adjust(tmp_path, capsys):
    scene = tmp_path / "corner.geo"
    scene.write_text(
        "dimension 3\npoint a b c d e\nplane F\nline l\n"
        "on a F\non b F\non c F\non d F\non e F\non a l\non b l\n"
    )
    obs = tmp_path / "obs.json"
    assert main(["adjust", "--simulate", str(scene), "-o", str(obs), "--cameras", "4",
                 "--seed", "1"]) == 0
    truth = json.loads((tmp_path / "obs.truth.json").read_text())
    assert set(truth["points"]) == set("abcde")
    out = tmp_path / "adj.json"
    assert main(["adjust", str(scene), str(obs), "-o", str(out), "--ply",
                 str(tmp_path / "a.ply"), "--obj", str(tmp_path / "a.obj")]) == 0
    text = capsys.readouterr()
    assert "max constraint residual" in text.out and "adjust:" in text.err
    data = json.loads(out.read_text())
    assert data["method"] == "parameterization" and data["max_constraint_residual"] < 1e-9
    assert (tmp_path / "a.ply").exists() and (tmp_path / "a.obj").exists()
    assert main(["adjust", str(scene), str(obs), "--json", "--method", "free"]) == 0
    assert json.loads(capsys.readouterr().out)["method"] == "free"
    assert main(["adjust", str(scene), str(obs), "--json", "--method", "penalty",
                 "--consequences"]) == 0
    text = capsys.readouterr()
    assert json.loads(text.out)["consequences"] > 0 and "relations" in text.err
    assert main(["adjust", str(scene), str(obs), "--consequences"]) == 2
    assert "penalty method" in capsys.readouterr().err


def test_bad_observations_give_a_located_one_line_error(tmp_path, capsys):
    obs = tmp_path / "bad.json"
    obs.write_text('{"schema": "bracketalg.observations/1",\n "points3d": {"p99": [1, 2]}}')
    rc = main(["adjust", str(EXAMPLES / "place_des_arcades.mpl"), str(obs)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert "bad.json:2:" in err and "points3d.p99" in err


def test_the_shipped_arcades_observations_adjust(capsys):
    rc = main(["adjust", str(EXAMPLES / "place_des_arcades.mpl"),
               str(EXAMPLES / "place_des_arcades.obs.json"), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["max_constraint_residual"] < 1e-9
    assert data["rms_reprojection_px"] < 2.0
