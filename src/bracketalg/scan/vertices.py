"""Vertices: points where three planes pairwise joined by inner edges meet.

The vertex solves the three plane equations; its covariance is propagated to first order
(x = −A⁻¹ d, so ∂x/∂(n_k, d_k) = −A⁻¹ e_k (xᵀ, 1)).  A vertex is kept when it lies within
the edges' tolerance of the three clipped edges, and the nearest endpoint of each edge is
moved onto it (edges end at vertices, not at the last reading).
"""

from __future__ import annotations

import itertools

import numpy as np

from bracketalg.scan.edges import EdgeEvidence
from bracketalg.scan.model import Edge, Plane, Vertex

__all__ = ["find_vertices", "three_planes"]


def three_planes(planes: list[Plane]) -> tuple[np.ndarray, np.ndarray]:
    """Intersection point of three planes and its 3 × 3 covariance.

    Examples
    --------
    >>> from bracketalg.scan.model import Plane
    >>> mk = lambda n, d: Plane("p", np.array(n, float), d, 10, 0.0, np.eye(4) * 1e-8, np.zeros(3))
    >>> x, c = three_planes([mk([1, 0, 0], -1), mk([0, 1, 0], -2), mk([0, 0, 1], -3)])
    >>> x.tolist()
    [1.0, 2.0, 3.0]
    """
    a = np.array([p.normal for p in planes])
    d = np.array([p.offset for p in planes])
    ainv = np.linalg.inv(a)
    x = -ainv @ d
    cov = np.zeros((3, 3))
    for k, p in enumerate(planes):
        jk = -np.outer(ainv[:, k], np.r_[x, 1.0])
        cov += jk @ p.covariance @ jk.T
    return x, cov


def _segment_distance(x: np.ndarray, e: Edge) -> tuple[float, int]:
    a, b = e.endpoints
    ab = b - a
    t = np.clip((x - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0)
    near = 0 if np.linalg.norm(x - a) <= np.linalg.norm(x - b) else 1
    return float(np.linalg.norm(a + t * ab - x)), near


def find_vertices(planes: list[Plane], edges: list[Edge], evidence: list[EdgeEvidence],
                  min_sin: float = 0.2) -> list[Vertex]:
    """Vertices ``V1``, ``V2``, … of the plane triangles of the edge graph (snaps endpoints).

    ``min_sin`` rejects badly conditioned triples (the triple product of the normals).
    """
    by = {p.name: p for p in planes}
    edge_of = {frozenset(e.planes): (e, ev) for e, ev in zip(edges, evidence)}
    names = sorted(by, key=lambda n: [p.name for p in planes].index(n))
    out: list[Vertex] = []
    for trio in itertools.combinations(names, 3):
        pairs = [frozenset(pair) for pair in itertools.combinations(trio, 2)]
        if not all(p in edge_of for p in pairs):
            continue
        ps = [by[n] for n in trio]
        if abs(np.linalg.det(np.array([p.normal for p in ps]))) < min_sin:
            continue
        x, cov = three_planes(ps)
        checks = [(_segment_distance(x, edge_of[p][0]), edge_of[p]) for p in pairs]
        if all(dist <= 2 * ev.tolerance for (dist, _), (_, ev) in checks):
            for (_, near), (e, _) in checks:
                ends = list(e.endpoints)
                ends[near] = x.copy()
                e.endpoints = (ends[0], ends[1])
                e.point = (ends[0] + ends[1]) / 2
            out.append(Vertex(f"V{len(out) + 1}", tuple(trio), x, cov))
    return out
