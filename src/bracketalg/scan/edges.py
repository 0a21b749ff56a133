"""Inner edges: intersections of neighbouring planes, clipped and verified by the edge points.

Two regions are neighbours when their readings meet within a few grid steps (or k nearest
neighbours in a cloud).  Their planes' line of intersection is an inner edge when the
readings along the shared boundary lie on it (the report's check against the edge points,
which rejects occlusion boundaries: there the planes meet far from the readings); it is
clipped to the extent of those readings.  Convexity is the report's rule: with L1, L2 the
unit vectors in each face, perpendicular to the edge and pointing into the face, and R the
unit vector from the sensor to the edge's midpoint, the edge is convex when R · (L1 + L2) > 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bracketalg.scan.model import Edge, Plane, RangeScan
from bracketalg.scan.relations import line_point
from bracketalg.scan.segment import neighbour_pairs

__all__ = ["EdgeParams", "EdgeEvidence", "find_edges"]


@dataclass(frozen=True)
class EdgeParams:
    """Thresholds of the edge check."""

    reach: int = 4  # grid steps within which two regions are neighbours
    min_support: int = 10  # boundary readings on the line
    min_fraction: float = 0.6  # of each face's boundary readings within tolerance
    min_angle: float = 5.0  # degrees between the planes
    tol_steps: float = 1.5  # tolerance: (reach + tol_steps) steps of the reading + 4 σ


@dataclass
class EdgeEvidence:
    """Per edge: the boundary readings of each face (flat indices) and the grid spacing."""

    first: np.ndarray
    second: np.ndarray
    spacing: float
    tolerance: float


def _spacing(scan: RangeScan, labels: np.ndarray) -> np.ndarray:
    """Per reading (flat): the largest step to a grid neighbour of the same region (a
    grazing face has long steps across and short ones along the scan lines)."""
    pts = scan.points
    if not scan.organised:
        a, b = neighbour_pairs(scan)
        flat, lab = pts.reshape(-1, 3), labels.reshape(-1)
        same = lab[a] == lab[b]
        d = np.linalg.norm(flat[a[same]] - flat[b[same]], axis=1)
        out = np.zeros(len(flat))
        np.maximum.at(out, a[same], d)
        np.maximum.at(out, b[same], d)
        return out
    out = np.zeros(labels.shape)
    for axis in (0, 1):
        d = np.linalg.norm(np.diff(pts, axis=axis), axis=2)
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        ok = (labels[tuple(lo)] == labels[tuple(hi)]) & np.isfinite(d)
        d = np.where(ok, d, 0.0)
        out[tuple(lo)] = np.maximum(out[tuple(lo)], d)
        out[tuple(hi)] = np.maximum(out[tuple(hi)], d)
    return out.reshape(-1)


def find_edges(scan: RangeScan, labels: np.ndarray, planes: list[Plane], sigma: float,
               params: EdgeParams = EdgeParams()) -> tuple[list[Edge], list[EdgeEvidence]]:
    """Verified inner edges between the regions of ``labels`` (indices into ``planes``).

    Returns
    -------
    (edges, evidence)
        Edges named ``E1``, ``E2``, … and, for each, the readings that support it.
    """
    pts = scan.points.reshape(-1, 3)
    lab = labels.reshape(-1)
    gap = _spacing(scan, labels)
    pa, pb = [], []
    shifts = range(1, params.reach + 1) if scan.organised else (1,)
    for s in shifts:
        a, b = neighbour_pairs(scan, shift=s)
        keep = (lab[a] >= 0) & (lab[b] >= 0) & (lab[a] != lab[b])
        a, b = a[keep], b[keep]
        # neighbours in space too: a jump (occlusion) is not a shared boundary
        reach = 2 * s * np.maximum(gap[a], gap[b]) + 6 * sigma
        near = np.linalg.norm(pts[a] - pts[b], axis=1) <= reach
        a, b = a[near], b[near]
        pa.append(a)
        pb.append(b)
    if not pa or not sum(len(a) for a in pa):
        return [], []
    a, b = np.concatenate(pa), np.concatenate(pb)
    la, lb = lab[a], lab[b]
    swap = la > lb
    a, b = np.where(swap, b, a), np.where(swap, a, b)
    la, lb = np.minimum(la, lb), np.maximum(la, lb)
    key = la * len(planes) + lb
    order = np.argsort(key, kind="stable")
    key, a, b = key[order], a[order], b[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], len(key)]
    sin_min = np.sin(np.radians(params.min_angle))
    edges: list[Edge] = []
    evidence: list[EdgeEvidence] = []
    for s0, s1 in zip(starts, ends):
        i, j = divmod(int(key[s0]), len(planes))
        p, q = planes[i], planes[j]
        if s1 - s0 < params.min_support or np.linalg.norm(np.cross(p.normal, q.normal)) < sin_min:
            continue
        fa, fb = np.unique(a[s0:s1]), np.unique(b[s0:s1])
        bound = np.concatenate([fa, fb])
        x = pts[bound]
        x0, u = line_point(p.params, q.params, x.mean(axis=0))
        rel = x - x0
        t = rel @ u
        off = np.linalg.norm(rel - t[:, None] * u, axis=1)
        spacing = float(np.median(gap[bound]))
        tol_i = (params.reach + params.tol_steps) * gap[bound] + 4 * sigma
        on = off < tol_i
        share = min(on[: len(fa)].mean(), on[len(fa):].mean())
        if on.sum() < params.min_support or share < params.min_fraction:
            continue
        # each face lies on one side of the edge in its plane: keep the readings on the
        # majority side (a silhouette's neighbours behind the other face are not the edge)
        keep = on.copy()
        inner = []
        for sl, plane in ((slice(0, len(fa)), p), (slice(len(fa), None), q)):
            w = np.cross(plane.normal, u)
            side = rel[sl] @ w
            sgn = 1.0 if np.median(side[on[sl]]) >= 0 else -1.0
            keep[sl] &= side * sgn > 0
            inner.append(sgn * w)
        on_a, on_b = fa[keep[: len(fa)]], fb[keep[len(fa):]]
        if min(len(on_a), len(on_b)) < params.min_support // 2:
            continue
        tol = float(np.max(tol_i[keep]))
        ti = t[keep]
        lo, hi = float(ti.min()), float(ti.max())
        mid = x0 + u * (lo + hi) / 2
        r = mid / np.linalg.norm(mid)
        convex = bool(r @ (inner[0] + inner[1]) > 0)
        on = keep
        name = f"E{len(edges) + 1}"
        edges.append(Edge(name, (p.name, q.name), mid, u, (x0 + lo * u, x0 + hi * u), convex,
                          int(on.sum()), float(np.sqrt(np.mean(off[on] ** 2)))))
        evidence.append(EdgeEvidence(on_a, on_b, spacing, tol))
    return edges, evidence
