"""The scan pipeline on the shipped scene, against the simulator's exact truth.

Oracles: the true planes of the polyhedra (exact), their exact intersection lines and points,
convexity from the solids themselves (is the chord between the two faces inside the part?,
by a Delaunay triangulation of the part's vertices, not the simulator's halfspaces), and the
exact relations of the true planes.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import Delaunay

from bracketalg.deadline import Deadline
from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.scan.io import read_scan
from bracketalg.scan.model import RangeScan, RelationKind, SegmentMethod
from bracketalg.scan.pipeline import ScanParams, analyze
from bracketalg.scan.simulate import parse_polyhedra, read_polyhedra, simulate

SCENE = Path(__file__).resolve().parents[2] / "examples" / "scans" / "blocks.json"
EXACT = 1e-9


@pytest.fixture(scope="module")
def run():
    poly = read_polyhedra(SCENE)
    _, truth, scan = simulate(poly)
    scene = analyze(scan)
    match = {}
    for p in scene.planes:
        t = truth[scene.labels == p.label]
        t = t[t >= 0]
        match[p.name] = int(np.bincount(t).argmax())
    return poly, truth, scan, scene, match


def _true_plane(poly, k):
    n, d, _ = poly.planes[k]
    return -n, -d  # facing the sensor (outward normals of visible faces face it too)


def test_every_face_with_200_returns_is_found_with_accurate_normal(run):
    poly, truth, _, scene, match = run
    counts = np.bincount(truth[truth >= 0], minlength=len(poly.planes))
    big = set(np.flatnonzero(counts >= 200))
    found = set(match.values())
    assert big <= found
    assert len(found) == len(match)  # no face found twice
    for p in scene.planes:
        n, _ = _true_plane(poly, match[p.name])
        angle = np.degrees(np.arccos(min(1.0, abs(float(n @ p.normal)))))
        assert angle < 0.5, (p.name, angle)
        # purity: the region is that face (crease bands aside)
        lab = truth[scene.labels == p.label]
        assert np.mean(lab == match[p.name]) > 0.9


def test_split_wall_is_linked_into_one_plane(run):
    poly, truth, _, scene, match = run
    wall = poly.objects.index("wall")
    wall_planes = [p for p in scene.planes if poly.planes[match[p.name]][2] == wall]
    assert len(wall_planes) == 1
    groups = dict(scene.merged)
    assert len(groups[wall_planes[0].name]) == 2  # the post splits the wall in two
    for name in groups:  # every linked plane is one true face
        lab = truth[scene.labels == scene.plane(name).label]
        assert np.mean(lab == match[name]) > 0.95


def _line(poly, a, b):
    n1, d1 = poly.planes[a][:2]
    n2, d2 = poly.planes[b][:2]
    u = np.cross(n1, n2)
    u /= np.linalg.norm(u)
    x = np.linalg.lstsq(np.vstack([n1, n2]), -np.array([d1, d2]), rcond=None)[0]
    return x, u


def _true_creases(poly, truth):
    """Pairs of true planes adjacent in the image whose shared pixels lie on their line."""
    _, t0, s0 = simulate(_noise_free(poly))
    pts = s0.points
    pairs = set()
    for a_lab, b_lab, pa, pb in ((t0[:, :-1], t0[:, 1:], pts[:, :-1], pts[:, 1:]),
                                 (t0[:-1], t0[1:], pts[:-1], pts[1:])):
        m = (a_lab >= 0) & (b_lab >= 0) & (a_lab != b_lab)
        for a, b, xa, xb in zip(a_lab[m], b_lab[m], pa[m], pb[m]):
            gap = np.linalg.norm(xb - xa)
            if gap > 0.1 or np.linalg.norm(np.cross(poly.planes[a][0], poly.planes[b][0])) < EXACT:
                continue  # a jump (occlusion), or parallel planes: no crease
            x, u = _line(poly, a, b)
            d = [np.linalg.norm((y - x) - ((y - x) @ u) * u) for y in (xa, xb)]
            if max(d) <= gap:  # the line passes between the two readings
                pairs.add(frozenset((int(a), int(b))))
    return pairs


def _noise_free(poly):
    return replace(poly, sigma=0.0, relative=0.0, dropout=0.0)


def test_edges_are_the_true_creases_within_5_mm_and_convexity_is_right(run):
    poly, truth, _, scene, match = run
    counts = np.bincount(truth[truth >= 0], minlength=len(poly.planes))
    found = {}
    for e in scene.edges:
        a, b = (match[n] for n in e.planes)
        found[frozenset((a, b))] = e
        x, u = _line(poly, a, b)
        for end in e.endpoints:
            r = end - x
            assert np.linalg.norm(r - (r @ u) * u) < 0.005, e.name
        # convexity oracle: the midpoint of a chord between the two faces near the edge
        mid = (e.endpoints[0] + e.endpoints[1]) / 2
        feet = []
        for k in (a, b):
            n = poly.planes[k][0]
            w = np.cross(n, u)
            # readings of face k beside the edge's extent (not beyond its ends)
            y = run[2].points[truth == k] - e.endpoints[0]
            length = np.linalg.norm(e.endpoints[1] - e.endpoints[0])
            t = (y @ u) * np.sign(u @ (e.endpoints[1] - e.endpoints[0])) / length
            near = (t > 0.1) & (t < 0.9) & (np.linalg.norm(y - np.outer(y @ u, u), axis=1) < 0.1)
            side = np.median((y[near] + e.endpoints[0] - mid) @ w)
            feet.append(mid + 0.02 * np.sign(side) * w)
        chord = (feet[0] + feet[1]) / 2
        inside = any(Delaunay(part.vertices).find_simplex(chord) >= 0 for part in poly.parts)
        assert e.convex == inside, e.name
    creases = {c for c in _true_creases(poly, truth) if min(counts[list(c)]) >= 200}
    assert creases <= set(found)


def test_vertices_within_5_mm(run):
    poly, _, _, scene, match = run
    assert len(scene.vertices) >= 3
    for v in scene.vertices:
        ks = [match[n] for n in v.planes]
        a = np.array([poly.planes[k][0] for k in ks])
        d = np.array([poly.planes[k][1] for k in ks])
        assert np.linalg.norm(v.point - np.linalg.solve(a, -d)) < 0.005


def _true_relations(poly, scene, match):
    truth = set()
    planes = scene.planes
    for i, p in enumerate(planes):
        for q in planes[i + 1:]:
            n1, d1 = _true_plane(poly, match[p.name])
            n2, d2 = _true_plane(poly, match[q.name])
            if np.linalg.norm(np.cross(n1, n2)) < EXACT:
                truth.add((RelationKind.PARALLEL, p.name, q.name))
                if abs(d1 - np.sign(n1 @ n2) * d2) < EXACT:
                    truth.add((RelationKind.COPLANAR, p.name, q.name))
            if abs(n1 @ n2) < EXACT:
                truth.add((RelationKind.PERPENDICULAR, p.name, q.name))
    lines = {e.name: _line(poly, *(match[n] for n in e.planes)) for e in scene.edges}
    for i, e in enumerate(scene.edges):
        for f in scene.edges[i + 1:]:
            (x1, u1), (x2, u2) = lines[e.name], lines[f.name]
            if np.linalg.norm(np.cross(u1, u2)) < EXACT:
                truth.add((RelationKind.PARALLEL, e.name, f.name))
                r = x2 - x1
                if np.linalg.norm(r - (r @ u1) * u1) < EXACT:
                    truth.add((RelationKind.COLLINEAR, e.name, f.name))
    return truth


def test_relations_are_exactly_the_true_ones(run):
    poly, _, _, scene, match = run
    got = {(r.kind, *r.objects) for r in scene.relations}
    want = _true_relations(poly, scene, match)
    assert got == want
    assert all(r.statistic <= r.threshold for r in scene.relations)
    assert any(r.kind is RelationKind.PERPENDICULAR for r in scene.relations)


def test_objects_are_the_true_objects(run):
    poly, _, _, scene, match = run
    got = sorted(sorted({match[n] for n in o.planes}) for o in scene.objects)
    want: dict[int, list[int]] = {}
    for k in sorted(set(match.values())):
        want.setdefault(poly.planes[k][2], []).append(k)
    assert got == sorted(want.values())


@pytest.mark.parametrize("method", [SegmentMethod.REGION, SegmentMethod.RANSAC])
def test_other_segmentations_find_the_large_faces(method, run):
    poly, truth, scan, scene, _ = run
    other = analyze(scan, ScanParams(method=method))
    counts = np.bincount(truth[truth >= 0], minlength=len(poly.planes))
    hits = set()
    for p in other.planes:
        t = truth[other.labels == p.label]
        t = t[t >= 0]
        k = int(np.bincount(t).argmax())
        n, _ = _true_plane(poly, k)
        if np.degrees(np.arccos(min(1.0, abs(float(n @ p.normal))))) < 1.0:
            hits.add(k)
    assert set(np.flatnonzero(counts >= 5000)) <= hits


def test_unorganised_cloud_from_an_xyz_file(tmp_path):
    poly = parse_polyhedra({
        "schema": "bracketalg.polyhedra/1",
        "grid": {"elevation": [-25, 5, 120], "azimuth": [-15, 15, 120]},
        "noise": {"sigma": 0.002},
        "objects": [
            {"name": "floor", "parts": [{"box": {"center": [4, 0, -1.05], "size": [6, 6, 0.1]}}]},
            {"name": "box",
             "parts": [{"box": {"center": [4, 0, -0.7], "size": [0.8, 0.8, 0.6], "yaw": 35}}]}]})
    _, truth, scan = simulate(poly)
    pts = scan.points[scan.valid]
    np.savetxt(tmp_path / "c.xyz", pts)
    cloud = read_scan(tmp_path / "c.xyz")
    scene = analyze(cloud)
    t = truth[scan.valid]
    floor = None
    for p in scene.planes:
        lab = t[scene.labels[:, 0] == p.label]
        k = int(np.bincount(lab[lab >= 0]).argmax())
        n, _ = _true_plane(poly, k)
        assert np.degrees(np.arccos(min(1.0, abs(float(n @ p.normal))))) < 0.5
        if poly.planes[k][2] == 0:
            floor = p.name
    assert len(scene.planes) == 3 and floor is not None
    # a box standing on a floor: its own edge is convex, the two at the floor concave
    for e in scene.edges:
        assert e.convex == (floor not in e.planes)
    assert len(scene.edges) == 3
    assert sorted(len(o.planes) for o in scene.objects) == [1, 2]


def test_budget_and_too_few_returns(run):
    with pytest.raises(TooExpensiveError, match="budget"):
        analyze(run[2], deadline=Deadline(0.0))
    with pytest.raises(InputError, match="returns"):
        analyze(RangeScan(np.ones((5, 5, 3))))


@pytest.mark.parametrize("method", [SegmentMethod.HIERARCHICAL, SegmentMethod.REGION])
def test_numba_kernels_give_the_numpy_segmentation(method, run, monkeypatch):
    """The whole segmentation with every numba kernel against its numpy form (uniform_filter
    moments, connected_components on pair lists, np.roll erosion, ...): same labels."""
    pytest.importorskip("numba")
    from bracketalg.scan import normals, planes, segment, smooth

    scan = run[2]
    fast = run[3] if method is SegmentMethod.HIERARCHICAL else analyze(scan, ScanParams(method))
    for mod in (smooth, normals, segment, planes):
        monkeypatch.setattr(mod, "_kernels", None)
    slow = analyze(scan, ScanParams(method))
    assert np.array_equal(fast.labels, slow.labels)
    assert np.array_equal(fast.core, slow.core)
    for a, b in zip(fast.planes, slow.planes):
        assert np.allclose(a.normal, b.normal, atol=1e-12)
