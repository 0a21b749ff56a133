"""χ² relation tests: calibrated under the relation (random fits), decisive against a 1° error."""

from __future__ import annotations

import numpy as np
from scipy.stats import chi2

from bracketalg.scan.model import Plane, RelationKind
from bracketalg.scan.planes import fit_planes
from bracketalg.scan.relations import plane_relations


def _plane(rng, n, d, name):
    u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    st = rng.uniform(-0.3, 0.3, (500, 2))
    pts = -d * n + st[:, :1] * u + st[:, 1:] * v + rng.normal(0, 0.002, (500, 1)) * n
    f = fit_planes(pts, np.zeros(500, int), 1)
    return Plane(name, f.normals[0], float(f.offsets[0]), 500, float(f.rms[0]),
                 f.covariances[0], f.centroids[0], 0)


def _rot(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_statistics_follow_chi2_under_the_relation():
    rng = np.random.default_rng(5)
    n1 = np.array([-1.0, 0.0, 0.0])
    stats = {RelationKind.PARALLEL: [], RelationKind.PERPENDICULAR: []}
    for _ in range(150):
        a = _plane(rng, n1, 5.0, "A")
        b = _plane(rng, n1, 6.0, "B")  # parallel
        c = _plane(rng, _rot(90) @ n1, 3.0, "C")  # perpendicular to A
        for r in plane_relations([a, b], 0.5) + plane_relations([a, c], 0.5):
            if r.kind in stats:
                stats[r.kind].append(r.statistic)
    # at alpha = 0.5 about half are accepted, and their mean is the truncated chi2 mean
    for kind, dof in ((RelationKind.PARALLEL, 2), (RelationKind.PERPENDICULAR, 1)):
        frac = len(stats[kind]) / 150
        assert 0.38 < frac < 0.62, (kind, frac)
        assert np.median(stats[kind]) < chi2.ppf(0.5, dof)


def test_one_degree_is_rejected_and_coplanar_needs_the_offset():
    rng = np.random.default_rng(6)
    n1 = np.array([-1.0, 0.0, 0.0])
    a = _plane(rng, n1, 5.0, "A")
    kinds = {r.kind for r in plane_relations([a, _plane(rng, _rot(1) @ n1, 5.0, "B")], 1e-4)}
    assert RelationKind.PARALLEL not in kinds
    kinds = {r.kind for r in plane_relations([a, _plane(rng, _rot(91) @ n1, 5.0, "B")], 1e-4)}
    assert RelationKind.PERPENDICULAR not in kinds
    same = {r.kind for r in plane_relations([a, _plane(rng, n1, 5.0, "B")], 1e-4)}
    other = {r.kind for r in plane_relations([a, _plane(rng, n1, 5.05, "B")], 1e-4)}
    assert RelationKind.COPLANAR in same and RelationKind.PARALLEL in same
    assert RelationKind.COPLANAR not in other and RelationKind.PARALLEL in other
