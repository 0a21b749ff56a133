"""The whole chain a user lives in: simulate a range scan of the shipped blocks scene, scan
it (``.geo`` + observations), adjust the scene to the observations.

Oracles independent of the adjustment: the constraints are checked by this file's own
residuals (plane equations and unit vectors, not the adjustment's charts), and the true
vertices are the meets of the simulator's true planes (``scan.truth.json``).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from bracketalg.adjust.solve import Status
from bracketalg.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    d = tmp_path_factory.mktemp("chain")
    assert main(["scan", "simulate", str(ROOT / "examples/scans/blocks.json"),
                 "-o", str(d / "scan.npz")]) == 0
    assert main(["scan", str(d / "scan.npz"), "-o", str(d / "scene.json"),
                 "--geo", str(d / "scene.geo"), "--observations", str(d / "obs.json")]) == 0
    return d


def _true_vertices(d: Path) -> dict[str, np.ndarray]:
    truth = json.loads((d / "scan.truth.json").read_text())
    scene = json.loads((d / "scene.json").read_text())
    true = [(np.array(p["normal"]), p["offset"]) for p in truth["planes"] if p["returns"] > 0]

    def match(p):  # the true plane nearest the scanned one
        n, off = np.array(p["normal"]), p["offset"]
        return min(true, key=lambda q: np.linalg.norm(q[0] - n) + abs(q[1] - off))

    planes = {p["name"]: match(p) for p in scene["planes"]}
    out = {}
    for v in scene["vertices"]:
        N = np.array([planes[h][0] for h in v["planes"]])
        out[v["name"]] = np.linalg.solve(N, -np.array([planes[h][1] for h in v["planes"]]))
    return out


def _residuals(geo: Path, adj: dict) -> list[float]:
    """Every constraint of the .geo, evaluated on the adjusted objects."""
    pts = {k: np.array(v) for k, v in adj["points"].items()}
    planes = {k: (np.array(v[:3]), v[3]) for k, v in adj["planes"].items()}
    lines = {k: (np.array(v["point"]), np.array(v["direction"])) for k, v in adj["lines"].items()}

    def direction(x):
        return planes[x][0] if x in planes else lines[x][1]

    out = []
    for raw in geo.read_text().splitlines():
        words = raw.split("#")[0].split()
        if len(words) != 3 or words[0] not in ("on", "parallel", "perpendicular"):
            continue
        kind, a, b = words
        if kind == "on" and a in pts:
            n, d = planes[b]
            out.append(abs(n @ pts[a] + d))
        elif kind == "on":  # a line on a plane: its direction and point
            p, u = lines[a]
            n, d = planes[b]
            out += [abs(n @ u), abs(n @ p + d)]
        elif kind == "parallel":
            out.append(np.linalg.norm(np.cross(direction(a), direction(b))))
        else:
            out.append(abs(direction(a) @ direction(b)))
    return out


PENALTY = pytest.param("penalty", marks=pytest.mark.slow)  # 1-8 s each on a loaded machine


@pytest.mark.parametrize("method", ["parameterization", PENALTY, "free"])
def test_scan_then_adjust(chain, method):
    d = chain
    out = d / f"adj_{method}.json"
    assert main(["adjust", str(d / "scene.geo"), str(d / "obs.json"), "-o", str(out),
                 "--method", method]) == 0
    adj = json.loads(out.read_text())
    geo = d / "scene.geo"
    declared = [w for raw in geo.read_text().splitlines() for w in raw.split("#")[0].split()
                if w[:1] in "PEV" and raw.startswith(("plane", "line", "point"))]
    assert set(adj["planes"]) | set(adj["lines"]) | set(adj["points"]) == set(declared)
    truth = _true_vertices(d)
    raw = json.loads((d / "obs.json").read_text())["points3d"]

    def err(P):
        return float(np.sqrt(np.mean([np.sum((np.array(P[k]) - truth[k]) ** 2)
                                      for k in truth])))

    res = _residuals(geo, adj)
    if method == "parameterization":
        assert max(res) < 1e-9
    elif method == "penalty":
        assert max(res) < 1e-4  # penalty sigma 1e-5 in a frame of unit scene size
    if method != "free":
        assert err(adj["points"]) <= err(raw) * 1.001, (err(adj["points"]), err(raw))


@pytest.mark.parametrize("method", ["parameterization", PENALTY])
def test_jacobian_with_measured_planes_matches_central_differences(chain, method,
                                                                   monkeypatch):
    from bracketalg.adjust import solve
    from bracketalg.adjust.observations import read_observations
    from bracketalg.geometry.config import read_configuration

    seen = {}
    real = solve._result

    def spy(problem, x, *args):
        seen["problem"], seen["x"] = problem, x
        return real(problem, x, *args)

    monkeypatch.setattr(solve, "_result", spy)
    obs = read_observations(chain / "obs.json")
    assert len(obs.planes3d) == 12
    solve.adjust(read_configuration(chain / "scene.geo"), obs, method=method)
    problem, x = seen["problem"], seen["x"]
    assert len(problem.obs_planes) == 12
    J = problem.residuals(x, True)[1].toarray()
    step = 1e-7
    rows = slice(problem.nrobust, problem.nrobust + 4 * len(problem.obs_planes))
    columns = np.random.default_rng(0).permutation(len(x))[:24]  # 24 columns, seed 0
    for j in columns:
        e = np.zeros(len(x))
        e[j] = step
        fd = (problem.residuals(x + e) - problem.residuals(x - e)) / (2 * step)
        assert np.allclose(J[rows, j], fd[rows], rtol=1e-5, atol=1e-4 * np.abs(J).max())


def test_vertices_alone_still_adjust_by_the_parameterization(chain, tmp_path):
    """Observations without ``planes3d`` (older scan files): the planes and lines that no
    vertex determines start from a generic chart; every constraint still holds."""
    data = json.loads((chain / "obs.json").read_text())
    del data["planes3d"], data["sigma_plane"]
    obs = tmp_path / "vertices.json"
    obs.write_text(json.dumps(data))
    out = tmp_path / "adj.json"
    assert main(["adjust", str(chain / "scene.geo"), str(obs), "-o", str(out)]) == 0
    adj = json.loads(out.read_text())
    assert max(_residuals(chain / "scene.geo", adj)) < 1e-9
    assert len(adj["planes"]) == 12 and len(adj["lines"]) == 17


@pytest.mark.slow  # a penalty run of 2-15 s
def test_penalty_status_agrees_with_the_constraints_it_left(chain, tmp_path):
    """Vertices alone (no ``planes3d``): the penalty method may stop in a local minimum with
    constraints unmet.  Whatever it reaches, its status must say so: "converged" (exit 0) only
    when this file's own residuals of every constraint are small, otherwise
    :attr:`Status.CONSTRAINTS_UNMET` and exit 3 (no adjusted model)."""
    data = json.loads((chain / "obs.json").read_text())
    del data["planes3d"], data["sigma_plane"]
    obs = tmp_path / "vertices.json"
    obs.write_text(json.dumps(data))
    out = tmp_path / "adj.json"
    code = main(["adjust", str(chain / "scene.geo"), str(obs), "-o", str(out),
                 "--method", "penalty"])
    adj = json.loads(out.read_text())
    worst = max(_residuals(chain / "scene.geo", adj))
    if adj["status"] == "converged":
        assert code == 0 and worst < 1e-3, worst
    else:
        assert code == 3
        if adj["status"] == Status.CONSTRAINTS_UNMET.value:
            assert worst > 1e-3, worst
