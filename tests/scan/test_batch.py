"""``scan.batch.analyze_files``: several scans, each as analysed alone, in file order, on
any executor; a bad file is a located error naming it."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.parallel import make_executor
from bracketalg.scan.batch import analyze_files
from bracketalg.scan.io import read_scan
from bracketalg.scan.pipeline import analyze
from bracketalg.scan.simulate import parse_polyhedra, write_simulation


def _box(yaw: float) -> dict:
    return {"schema": "bracketalg.polyhedra/1",
            "grid": {"elevation": [-12, 12, 60], "azimuth": [-12, 12, 60]},
            "objects": [{"parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1],
                                            "yaw": yaw}}]}]}


@pytest.fixture(scope="module")
def scans(tmp_path_factory):
    d = tmp_path_factory.mktemp("batch")
    return [str(write_simulation(parse_polyhedra(_box(yaw)), d / f"box{yaw}.npz")[0])
            for yaw in (20, 35, 50)]


def _normals(scene):
    return np.array([p.normal for p in scene.planes])


def test_each_scan_as_analysed_alone_in_file_order(scans):
    alone = [analyze(read_scan(p)) for p in scans]
    seen = []
    with make_executor("processes", 2) as pool:
        together = analyze_files(scans, executor=pool, on_scene=lambda i, s: seen.append(i))
    assert sorted(seen) == [0, 1, 2]
    for a, b in zip(alone, together, strict=True):
        assert a.source == b.source and np.array_equal(_normals(a), _normals(b))
    # the boxes turn by 15 degrees: the faces' normals do too (an independent check of order)
    yaw = [np.degrees(np.arctan2(*_normals(s)[0][[1, 0]])) % 90 for s in together]
    assert np.allclose(np.diff(yaw), 15, atol=1)


def test_a_bad_file_is_a_located_error(scans, tmp_path):
    bad = tmp_path / "bad.xyz"
    bad.write_text("1 2 3\n4 five 6\n")
    with pytest.raises(InputError) as err:
        analyze_files([scans[0], str(bad)])
    assert "bad.xyz:2" in str(err.value)


def test_the_budget_counts_per_scan(scans):
    with pytest.raises(TooExpensiveError):
        analyze_files(scans[:1], seconds=1e-9)
    assert [len(s.planes) for s in analyze_files(scans[:2], seconds=600)] == [2, 2]
