"""Readers: range images against the spherical formula, clouds, located errors."""

from __future__ import annotations

import numpy as np
import pytest

from bracketalg.errors import InputError, SchemaError
from bracketalg.scan.io import read_scan, write_range_image


def test_range_image_points_follow_the_spherical_formula(tmp_path):
    rng = np.random.default_rng(1)
    el = np.radians(np.linspace(-10, 10, 5))
    az = np.radians(np.linspace(-30, 30, 7))
    r = rng.uniform(1, 9, (5, 7))
    r[2, 3] = np.nan
    write_range_image(tmp_path / "s.npz", r, el, az)
    scan = read_scan(tmp_path / "s.npz")
    assert scan.organised and scan.count == 34 and not scan.valid[2, 3]
    i, j = 4, 1
    x = r[i, j] * np.array([np.cos(el[i]) * np.cos(az[j]), np.cos(el[i]) * np.sin(az[j]),
                            np.sin(el[i])])
    assert np.allclose(scan.points[i, j], x)
    # the norm of a reading is its range, its angles the grid's
    assert np.isclose(np.linalg.norm(scan.points[1, 5]), r[1, 5])
    assert np.isclose(np.arctan2(scan.points[1, 5, 1], scan.points[1, 5, 0]), az[5])


def test_organised_grid_and_clouds(tmp_path):
    pts = np.random.default_rng(2).normal(size=(4, 5, 3))
    np.savez(tmp_path / "g.npz", points=pts)
    assert read_scan(tmp_path / "g.npz").shape == (4, 5)
    np.save(tmp_path / "c.npy", pts.reshape(-1, 3))
    c = read_scan(tmp_path / "c.npy")
    assert not c.organised and c.count == 20
    (tmp_path / "c.xyz").write_text("# x y z\n1 2 3\n4,5,6\n\n7 8 9 255\n")
    assert read_scan(tmp_path / "c.xyz").points[:, 0].tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]


def test_ply_cloud(tmp_path):
    plyfile = pytest.importorskip("plyfile")
    v = np.array([(1.0, 2.0, 3.0), (4.0, 5.0, 6.0), (0.0, 1.0, 0.0)],
                 dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    plyfile.PlyData([plyfile.PlyElement.describe(v, "vertex")]).write(str(tmp_path / "c.ply"))
    assert read_scan(tmp_path / "c.ply").points[1, 0].tolist() == [4.0, 5.0, 6.0]
    (tmp_path / "bad.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                      "end_header\noops\n")
    with pytest.raises(InputError, match="bad.ply"):
        read_scan(tmp_path / "bad.ply")


def test_located_errors(tmp_path):
    (tmp_path / "bad.xyz").write_text("1 2 3\n4 five 6\n")
    with pytest.raises(InputError) as err:
        read_scan(tmp_path / "bad.xyz")
    assert err.value.location.line == 2 and err.value.location.column == 3
    (tmp_path / "short.xyz").write_text("1 2 3\n  4 5\n")
    with pytest.raises(InputError) as err:
        read_scan(tmp_path / "short.xyz")
    assert (err.value.location.line, err.value.location.column) == (2, 3)
    np.savez(tmp_path / "r.npz", range=np.ones((3, 4)), elevation=np.zeros(3), azimuth=np.zeros(5))
    with pytest.raises(SchemaError, match="H x W"):
        read_scan(tmp_path / "r.npz")
    np.savez(tmp_path / "n.npz", range=-np.ones((3, 4)), elevation=np.zeros(3), azimuth=np.zeros(4))
    with pytest.raises(SchemaError, match="non-positive"):
        read_scan(tmp_path / "n.npz")
    np.save(tmp_path / "flat.npy", np.zeros((4, 2)))
    with pytest.raises(SchemaError, match="N x 3"):
        read_scan(tmp_path / "flat.npy")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(SchemaError):
        read_scan(tmp_path / "junk.npz")
    with pytest.raises(InputError, match="unknown scan format"):
        read_scan(_touch(tmp_path / "a.csv"))
    with pytest.raises(InputError, match="no such file"):
        read_scan(tmp_path / "missing.npz")


def _touch(p):
    p.write_text("")
    return p
