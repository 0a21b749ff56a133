"""Objects: faces linked by the report's heuristic rules, with occluded faces linked back.

Before grouping, regions whose planes pass the χ² coplanarity test and whose gap in the range
image is covered by readings *in front of* that plane (an occluder) are one face split by an
occlusion, and are merged (the report's rule 2 for split faces, decided on the readings
instead of on half edges).  Then faces are linked into objects when they

1. meet at a convex edge;
3. meet at a concave edge at one of whose ends *both* faces end (neither continues along the
   edge's line): the faces share an outside boundary there, as an object flush with the edge
   of another (the report's Part C; a box standing inside a floor is not linked, since the
   floor continues past the box).

(Rule 2 itself — collinear half edges with adjacent coplanar faces — is the merge above.)
Rule 3 needs the scan's angles; without them only rule 1 applies.
"""

from __future__ import annotations

import numpy as np

from bracketalg.scan.edges import EdgeEvidence
from bracketalg.scan.model import Edge, Plane, RangeScan, RelationKind, ScanObject
from bracketalg.scan.relations import plane_relations

__all__ = ["split_faces", "group_objects", "pixel_of"]


class _Union:
    def __init__(self, n: int):
        self.parent = list(range(n))

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def union(self, i: int, j: int) -> bool:
        a, b = self.find(i), self.find(j)
        if a == b:
            return False
        self.parent[max(a, b)] = min(a, b)
        return True


def _occluded_gap(scan: RangeScan, labels: np.ndarray, a: Plane, b: Plane, sigma: float,
                  centres: np.ndarray) -> bool:
    """Is the image segment between the two regions' centres made of them and of readings in
    front of their plane, with at least one such occluding reading?"""
    p0, p1 = centres[a.label], centres[b.label]
    n = int(np.ceil(np.abs(p1 - p0).max())) + 1
    rc = np.rint(p0 + np.linspace(0, 1, n)[:, None] * (p1 - p0)).astype(int)
    lab = labels[rc[:, 0], rc[:, 1]]
    own = (lab == a.label) | (lab == b.label)
    x = scan.points[rc[:, 0], rc[:, 1]]
    valid = scan.valid[rc[:, 0], rc[:, 1]]
    rng = np.linalg.norm(np.where(valid[:, None], x, 1.0), axis=1)
    d = np.where(valid[:, None], x, 0.0) / rng[:, None]
    den = d @ a.normal
    with np.errstate(divide="ignore", invalid="ignore"):
        t_plane = np.where(den < 0, -a.offset / den, -np.inf)
    front = valid & (rng < t_plane - 5 * sigma)
    return bool(np.all(own | front) and front.any())


def split_faces(scan: RangeScan, labels: np.ndarray, planes: list[Plane], sigma: float,
                alpha: float) -> tuple[np.ndarray, list[tuple[int, list[int]]]]:
    """Merge the labels of coplanar regions separated by an occluder.

    Returns
    -------
    (labels, groups)
        Relabelled image (labels 0.. contiguous) and, per merged group, its new label and
        its old labels.
    """
    if not scan.organised or len(planes) < 2:
        return labels, []
    uf = _Union(len(planes))
    rows, cols = np.indices(labels.shape)
    sel = labels >= 0
    cnt = np.maximum(np.bincount(labels[sel], minlength=len(planes)), 1)
    centres = np.stack([np.bincount(labels[sel], rows[sel], len(planes)) / cnt,
                        np.bincount(labels[sel], cols[sel], len(planes)) / cnt], axis=1)
    index = {p.name: k for k, p in enumerate(planes)}
    for r in plane_relations(planes, alpha):
        if r.kind is not RelationKind.COPLANAR:
            continue
        i, j = index[r.objects[0]], index[r.objects[1]]
        if _occluded_gap(scan, labels, planes[i], planes[j], sigma, centres):
            uf.union(i, j)
    roots = [uf.find(i) for i in range(len(planes))]
    new_ids = {r: k for k, r in enumerate(dict.fromkeys(roots))}
    remap = np.array([new_ids[r] for r in roots] + [-1])
    groups = [(k, [i for i in range(len(planes)) if roots[i] == r]) for r, k in new_ids.items()]
    return remap[labels], [(k, g) for k, g in groups if len(g) > 1]


def pixel_of(scan: RangeScan, x: np.ndarray) -> tuple[int, int] | None:
    """Grid cell of the ray through ``x`` (None outside the grid or without angles)."""
    if scan.elevation is None or scan.azimuth is None:
        return None
    el = np.arcsin(x[2] / np.linalg.norm(x))
    az = np.arctan2(x[1], x[0])
    out = []
    for ang, axis in ((el, scan.elevation), (az, scan.azimuth)):
        step = (axis[-1] - axis[0]) / (len(axis) - 1)
        k = int(np.rint((ang - axis[0]) / step))
        if not 0 <= k < len(axis):
            return None
        out.append(k)
    return out[0], out[1]


def _ends_at(scan: RangeScan, labels: np.ndarray, e: Edge, ev: EdgeEvidence,
             planes: dict[str, Plane], end: int) -> bool:
    """Do both faces of ``e`` end at endpoint ``end`` (neither continues along the line)?"""
    x = e.endpoints[end]
    out = e.direction * (1.0 if end == 1 else -1.0)
    pts = scan.points.reshape(-1, 3)
    for name, face in zip(e.planes, (ev.first, ev.second)):
        p = planes[name]
        v = pts[face].mean(axis=0) - x
        v = v - (v @ e.direction) * e.direction - (v @ p.normal) * p.normal
        v = v / max(np.linalg.norm(v), 1e-300)
        for k in (2, 4, 6, 9, 12):
            q = x + out * k * ev.spacing + v * 3 * ev.spacing
            cell = pixel_of(scan, q)
            if cell is None or labels[cell] == p.label or not scan.valid[cell]:
                return False  # outside the scan or no return (unknown), or the face continues
            y = scan.points[cell]
            ray = y / np.linalg.norm(y)
            den = ray @ p.normal
            if den < 0 and np.linalg.norm(y) < -p.offset / den - ev.tolerance:
                return False  # an occluder in front: unknown
    return True


def group_objects(scan: RangeScan, labels: np.ndarray, planes: list[Plane], edges: list[Edge],
                  evidence: list[EdgeEvidence]) -> list[ScanObject]:
    """Objects ``O1``, ``O2``, … by rules 1 and 3 (each link recorded with its rule)."""
    idx = {p.name: k for k, p in enumerate(planes)}
    by = {p.name: p for p in planes}
    uf = _Union(len(planes))
    links: list[tuple[str, str, str]] = []
    for e, ev in zip(edges, evidence):
        i, j = idx[e.planes[0]], idx[e.planes[1]]
        if e.convex:
            uf.union(i, j)
            links.append((e.planes[0], e.planes[1], f"convex edge {e.name}"))
        elif any(_ends_at(scan, labels, e, ev, by, end) for end in (0, 1)):
            uf.union(i, j)
            links.append((e.planes[0], e.planes[1], f"concave edge {e.name} ending on both faces"))
    groups: dict[int, list[str]] = {}
    for p in planes:
        groups.setdefault(uf.find(idx[p.name]), []).append(p.name)
    out = []
    for k, members in enumerate(groups.values()):
        ms = set(members)
        out.append(ScanObject(
            f"O{k + 1}", members,
            [e.name for e in edges if set(e.planes) <= ms],
            [lk for lk in links if lk[0] in ms],
        ))
    return out
