"""``bracketalg scan``: simulate → analyse → .geo accepted by order and prove."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bracketalg.cli import main
from bracketalg.geometry.config import read_configuration

SCENE = Path(__file__).resolve().parents[2] / "examples" / "scans" / "blocks.json"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("scan")
    assert main(["scan", "simulate", str(SCENE), "-o", str(d / "s.npz")]) == 0
    assert main(["scan", str(d / "s.npz"), "-o", str(d / "scene.json"), "--geo",
                 str(d / "s.geo"), "--observations", str(d / "obs.json")]) == 0
    return d


def test_outputs_and_schemas(outputs, capsys):
    truth = json.loads((outputs / "s.truth.json").read_text())
    assert truth["schema"] == "bracketalg.scan-truth/1"
    scene = json.loads((outputs / "scene.json").read_text())
    assert scene["schema"] == "bracketalg.scene/1"
    for p in scene["planes"]:
        assert abs(np.linalg.norm(p["normal"]) - 1) < 1e-9 and len(p["covariance"]) == 4
    names = {p["name"] for p in scene["planes"]}
    assert all(set(e["planes"]) <= names for e in scene["edges"])
    obs = json.loads((outputs / "obs.json").read_text())
    assert obs["schema"] == "bracketalg.observations/1"
    assert set(obs["points3d"]) == {v["name"] for v in scene["vertices"]}
    # each vertex satisfies its three plane equations to rounding
    planes = {p["name"]: p for p in scene["planes"]}
    for v in scene["vertices"]:
        for name in v["planes"]:
            p = planes[name]
            assert abs(np.dot(p["normal"], obs["points3d"][v["name"]]) + p["offset"]) < 1e-8


def test_geo_is_accepted_by_order_and_prove(outputs, capsys):
    geo = outputs / "s.geo"
    config = read_configuration(str(geo))
    assert config.dimension == 3
    text = geo.read_text()
    assert "parallel" in text and "perpendicular" in text
    capsys.readouterr()
    assert main(["order", str(geo)]) == 0
    assert "order:" in capsys.readouterr().out
    # a relation the scan measured between a vertex's plane and the floor is a theorem of
    # the configuration when it is one of its constraints
    rel = next(line.split("#")[0].split() for line in text.splitlines()
               if line.startswith("perpendicular "))
    assert main(["prove", str(geo), " ".join(rel)]) == 0


def test_json_png_and_errors(outputs, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    capsys.readouterr()
    assert main(["scan", str(outputs / "s.npz"), "--json", "--png", str(tmp_path / "s.png")]) == 0
    assert json.loads(capsys.readouterr().out)["schema"] == "bracketalg.scene/1"
    assert (tmp_path / "s.png").stat().st_size > 1000
    (tmp_path / "bad.xyz").write_text("1 2 3\n1 x 3\n")
    assert main(["scan", str(tmp_path / "bad.xyz")]) == 2
    err = capsys.readouterr().err
    assert "bad.xyz:2:3" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert main(["scan", "simulate", str(SCENE)]) == 2
    (tmp_path / "bad.json").write_text('{"schema": "bracketalg.polyhedra/1",\n "objects": [}')
    bad = ["scan", "simulate", str(tmp_path / "bad.json"), "-o", str(tmp_path / "x.npz")]
    assert main(bad) == 2
    assert "bad.json:2:" in capsys.readouterr().err
