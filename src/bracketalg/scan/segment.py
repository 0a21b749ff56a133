"""Segmentation of a scan into planar regions.

``HIERARCHICAL`` (default, the report): the normals of the planar readings are clustered by
agglomerative (average-linkage) hierarchical clustering on the unit sphere — recursively, on
the readings no cluster took, as the report's recursive scheme — then the readings of one
normal cluster are split into regions by grid connectivity (neighbours joined when their
normals agree and neither is in front of the other's plane).  ``REGION`` is the same
connectivity without the global clustering (region growing).  ``RANSAC`` is iterated RANSAC
(the usual baseline).  Regions are then fitted (:mod:`bracketalg.scan.planes`) and grown into
the band of non-planar readings along the creases by distance to their plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from bracketalg.scan.model import RangeScan, SegmentMethod
from bracketalg.scan.planes import fit_planes

try:
    from bracketalg.scan import _kernels
except ImportError:  # pragma: no cover - numba is optional
    _kernels = None

__all__ = ["SegmentParams", "Segmentation", "neighbour_pairs", "segment", "grow", "grow_numpy",
           "grow_graph"]


@dataclass(frozen=True)
class SegmentParams:
    """Thresholds of the segmentation (angles in degrees; ``*_k`` in noise standard deviations)."""

    half: int = 0  # window half-width of the local planes (0: chosen from the noise)
    angle: float = 8.0  # normal clustering / agreement threshold
    planar_k: float = 3.0  # a window is planar when its rms < planar_k × median rms
    jump_k: float = 6.0  # neighbours join when their offset along the normal < jump_k σ
    grow_k: float = 3.0  # growth accepts readings within grow_k × the plane's rms
    min_region: int = 60  # smallest seed region (readings)
    min_plane: int = 150  # smallest plane kept after growth (readings)
    max_rms_k: float = 3.0  # a plane whose rms exceeds max_rms_k σ is not a face
    min_incidence: float = 0.05  # |normal · beam| of a face (about 3° from grazing)
    sample: int = 1200  # normals per hierarchical clustering round
    rounds: int = 6  # recursive clustering rounds
    ransac_iterations: int = 300
    seed: int = 0


@dataclass
class Segmentation:
    """Labels (H × W, -1: none), the core readings (the regions before growth: windows
    entirely on one face, which the plane fits use), local normals, noise estimate σ (m,
    along the normal)."""

    labels: np.ndarray
    core: np.ndarray
    normals: np.ndarray
    planar: np.ndarray
    sigma: float


def neighbour_pairs(scan: RangeScan, shift: int = 1, k: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Flat index pairs of neighbouring valid readings: grid 4-neighbours at ``shift`` or, in a
    cloud, the ``k`` nearest neighbours."""
    h, w = scan.shape
    valid = scan.valid.reshape(-1)
    if scan.organised:
        idx = np.arange(h * w).reshape(h, w)
        a = np.concatenate([idx[:, :-shift].ravel(), idx[:-shift, :].ravel()])
        b = np.concatenate([idx[:, shift:].ravel(), idx[shift:, :].ravel()])
    else:
        flat = scan.points[:, 0, :]
        _, nb = cKDTree(flat).query(flat, k=min(k + 1, len(flat)))
        a = np.repeat(np.arange(len(flat)), nb.shape[1] - 1)
        b = nb[:, 1:].ravel()
    keep = valid[a] & valid[b]
    return a[keep], b[keep]


def _components(n: int, a: np.ndarray, b: np.ndarray, nodes: np.ndarray,
                min_size: int) -> np.ndarray:
    """Labels 0.. of the connected components (of ≥ ``min_size`` nodes) among ``nodes``."""
    g = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    comp = np.where(nodes, comp, -1)
    sizes = np.bincount(comp[comp >= 0], minlength=1)
    big = np.flatnonzero(sizes >= min_size)
    remap = np.full(len(sizes) + 1, -1)
    remap[big] = np.arange(len(big))
    return remap[comp]  # comp == -1 picks the last entry, -1


def _pair_components(scan: RangeScan, normals: np.ndarray, planar: np.ndarray, cl: np.ndarray,
                     cos_t: float, jump: float, min_size: int) -> np.ndarray:
    """Regions of the planar readings: neighbours of one normal cluster join when their
    normals agree (dot ≥ ``cos_t``) and the step along the first one's normal is below
    ``jump`` (the numpy form of ``_kernels.grid_components``; clouds)."""
    h, w = scan.shape
    pts, nrm = scan.points.reshape(-1, 3), normals.reshape(-1, 3)
    a, b = neighbour_pairs(scan)
    pl = planar.reshape(-1)
    ok = pl[a] & pl[b] & (cl[a] == cl[b]) & (cl[a] >= 0)
    ok &= np.einsum("nk,nk->n", nrm[a], nrm[b]) >= cos_t
    ok &= np.abs(np.einsum("nk,nk->n", pts[b] - pts[a], nrm[a])) < jump
    return _components(h * w, a[ok], b[ok], pl & (cl >= 0), min_size).reshape(h, w)


def _cluster_normals(normals: np.ndarray, planar: np.ndarray, p: SegmentParams) -> np.ndarray:
    """Cluster index of every reading (-1: none), recursive average-linkage clustering."""
    rng = np.random.default_rng(p.seed)
    cos_t = np.cos(np.radians(p.angle))
    n = normals.reshape(-1, 3)
    free = planar.reshape(-1).copy()
    assign = np.full(len(n), -1)
    centres: list[np.ndarray] = []
    for _ in range(p.rounds):
        pool = np.flatnonzero(free)
        if len(pool) < p.min_region:
            break
        pick = rng.choice(pool, size=min(p.sample, len(pool)), replace=False)
        if len(pick) < 2:
            break
        z = linkage(n[pick], method="average", metric="cosine")
        cl = fcluster(z, t=1.0 - cos_t, criterion="distance")
        new = []
        for c in np.unique(cl):
            members = n[pick[cl == c]]
            if len(members) >= 2:
                m = members.sum(axis=0)
                new.append(m / np.linalg.norm(m))
        if not new:
            break
        # the free readings are below cos_t from every earlier centre: only the new ones
        # can take them
        if _kernels is not None:
            best, top = _kernels.nearest_centre(n, pool, np.array(new))
        else:
            dots = n[pool] @ np.array(new).T
            best = dots.argmax(axis=1)
            top = dots[np.arange(len(pool)), best]
        ok = top >= cos_t
        assign[pool[ok]] = best[ok] + len(centres)
        centres.extend(new)
        free[pool[ok]] = False
        if ok.sum() == 0:
            break
    return assign


def grow(points: np.ndarray, valid: np.ndarray, labels: np.ndarray, normals: np.ndarray,
         offsets: np.ndarray, tol: np.ndarray, steps: int) -> np.ndarray:
    """Grow grid labels into unlabelled 4-neighbours within ``tol`` of the label's plane:
    ``steps`` rounds, each reading taking the nearest plane among its labelled neighbours'
    (the numba kernel where numba is installed, else :func:`grow_numpy`)."""
    if _kernels is None:
        return grow_numpy(points, valid, labels, normals, offsets, tol, steps)
    return _kernels.grow(np.ascontiguousarray(points), valid, labels, normals, offsets, tol,
                         steps)


def grow_numpy(points: np.ndarray, valid: np.ndarray, labels: np.ndarray, normals: np.ndarray,
               offsets: np.ndarray, tol: np.ndarray, steps: int) -> np.ndarray:
    """The numpy form of :func:`grow`."""
    lab = labels.copy()
    for _ in range(steps):
        best_d = np.full(lab.shape, np.inf)
        best_l = np.full(lab.shape, -1)
        for axis, step in ((0, 1), (0, -1), (1, 1), (1, -1)):
            nb = np.roll(lab, step, axis=axis)
            edge = [slice(None)] * 2
            edge[axis] = slice(0, 1) if step == 1 else slice(-1, None)
            nb[tuple(edge)] = -1
            cand = (lab < 0) & valid & (nb >= 0)
            if not cand.any():
                continue
            li = nb[cand]
            d = np.abs(np.einsum("nk,nk->n", points[cand], normals[li]) + offsets[li])
            ok = d < tol[li]
            rows, cols = np.nonzero(cand)
            rows, cols, li, d = rows[ok], cols[ok], li[ok], d[ok]
            better = d < best_d[rows, cols]
            best_d[rows[better], cols[better]] = d[better]
            best_l[rows[better], cols[better]] = li[better]
        if (best_l >= 0).sum() == 0:
            break
        lab = np.where(best_l >= 0, best_l, lab)
    return lab


def grow_graph(points: np.ndarray, a: np.ndarray, b: np.ndarray, labels: np.ndarray,
               normals: np.ndarray, offsets: np.ndarray, tol: np.ndarray, steps: int) -> np.ndarray:
    """:func:`grow` on a neighbour graph (pairs ``a``–``b`` of flat indices): clouds."""
    lab = labels.copy()
    src = np.concatenate([a, b])
    dst = np.concatenate([b, a])
    for _ in range(steps):
        m = (lab[src] >= 0) & (lab[dst] < 0)
        if not m.any():
            break
        s, d = src[m], dst[m]
        li = lab[s]
        dist = np.abs(np.einsum("nk,nk->n", points[d], normals[li]) + offsets[li])
        ok = dist < tol[li]
        d, li, dist = d[ok], li[ok], dist[ok]
        if not len(d):
            break
        order = np.lexsort((dist, d))  # per target, the nearest plane first
        d, li = d[order], li[order]
        first = np.r_[True, d[1:] != d[:-1]]
        lab[d[first]] = li[first]
    return lab


def _erode(labels: np.ndarray, radius: int, min_size: int) -> np.ndarray:
    """Keep the readings whose grid neighbours up to ``radius`` away (along rows and columns)
    share their label: thin strips of windows straddling a crease vanish, faces keep a
    core.  Labels left with fewer than ``min_size`` readings are dropped; 0.. contiguous."""
    out = _eroded(labels, radius)
    k = int(labels.max()) + 1
    counts = np.bincount(out[out >= 0], minlength=k)
    keep = counts >= min_size
    remap = np.r_[np.where(keep, np.cumsum(keep) - 1, -1), -1]
    return remap[out]


def _eroded(labels: np.ndarray, radius: int) -> np.ndarray:
    """``labels`` where every reading up to ``radius`` along rows and columns agrees."""
    if _kernels is not None:
        return _kernels.eroded(labels, radius)
    out = labels.copy()
    for axis in (0, 1):
        for step in range(1, radius + 1):
            for sign in (1, -1):
                nb = np.roll(labels, sign * step, axis=axis)
                edge = [slice(None)] * 2
                edge[axis] = slice(0, step) if sign == 1 else slice(-step, None)
                nb[tuple(edge)] = -1
                out[nb != labels] = -1
    return out


def _ransac(scan: RangeScan, sigma: float, p: SegmentParams) -> np.ndarray:
    """Iterated RANSAC: best plane by inlier count, remove its inliers, repeat."""
    rng = np.random.default_rng(p.seed)
    pts = scan.points.reshape(-1, 3)
    labels = np.full(len(pts), -1)
    free = np.flatnonzero(scan.valid.reshape(-1))
    tol = 3.0 * sigma
    k = 0
    while len(free) >= p.min_region:
        sub = free[rng.choice(len(free), size=min(4000, len(free)), replace=False)]
        tri = pts[free[rng.integers(0, len(free), size=(p.ransac_iterations, 3))]]
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        ln = np.linalg.norm(nrm, axis=1)
        good = ln > 0
        nrm, tri = nrm[good] / ln[good, None], tri[good]
        off = -np.einsum("hk,hk->h", nrm, tri[:, 0])
        score = (np.abs(pts[sub] @ nrm.T + off) < tol).sum(axis=0)
        b = int(score.argmax())
        n, d = nrm[b], off[b]
        inl = free[np.abs(pts[free] @ n + d) < tol]
        if len(inl) < p.min_region:
            break
        f = fit_planes(pts[inl], np.zeros(len(inl), int), 1)  # refine once by TLS
        inl = free[np.abs(pts[free] @ f.normals[0] + f.offsets[0]) < tol]
        if len(inl) < p.min_region:
            break
        labels[inl] = k
        k += 1
        free = np.setdiff1d(free, inl, assume_unique=True)
    return labels


def segment(scan: RangeScan, normals: np.ndarray, rms: np.ndarray, full: np.ndarray,
            method: SegmentMethod = SegmentMethod.HIERARCHICAL,
            params: SegmentParams = SegmentParams()) -> Segmentation:
    """Planar regions of ``scan`` from its local normals and residuals.

    Parameters
    ----------
    scan : RangeScan
    normals, rms : arrays (H × W × 3, H × W)
        From :func:`bracketalg.scan.normals.local_normals`.
    full : bool array (H × W)
        Readings whose window is complete enough to trust.
    method : SegmentMethod
    params : SegmentParams

    Returns
    -------
    Segmentation
    """
    h, w = scan.shape
    valid = scan.valid
    good = valid & full & np.isfinite(rms)
    med = float(np.median(rms[good])) if good.any() else 0.0
    win = (2 * params.half + 1) ** 2 if scan.organised else 24
    sigma = med * np.sqrt(win / max(win - 3, 1)) if med > 0 else 1e-3
    planar = good & (rms < params.planar_k * max(med, 1e-12))
    # a window seen edge-on (its normal across the beam) is a plane through the sensor
    # spanned by readings of different surfaces along a silhouette, not a face
    if _kernels is not None:
        inc = _kernels.incidence(scan.points, normals)
    else:
        with np.errstate(invalid="ignore"):
            ray = scan.points / np.linalg.norm(scan.points, axis=2, keepdims=True)
        inc = np.abs(np.einsum("hwk,hwk->hw", normals, ray))
    planar &= inc >= params.min_incidence
    if method is SegmentMethod.RANSAC:
        labels = _ransac(scan, sigma, params).reshape(h, w)
    else:
        # without the global clustering, a chain of small normal changes can cross a crease:
        # region growing compares neighbours at half the angle
        angle = params.angle if method is SegmentMethod.HIERARCHICAL else params.angle / 2
        cos_t = np.cos(np.radians(angle))
        jump = params.jump_k * sigma * np.sqrt(2.0)
        if method is SegmentMethod.HIERARCHICAL:
            cl = _cluster_normals(normals, planar, params)
        else:
            cl = np.zeros(h * w, dtype=np.int64)
        if scan.organised and _kernels is not None:
            nodes = planar & (cl >= 0).reshape(h, w)
            labels = _kernels.grid_components(scan.points, normals, nodes, cl.reshape(h, w),
                                              cos_t, jump, params.min_region)
        else:
            labels = _pair_components(scan, normals, planar, cl, cos_t, jump, params.min_region)
    if scan.organised:
        labels = _erode(labels, max(1, params.half // 2), max(params.min_region // 4, 10))
    k = int(labels.max()) + 1
    core = labels >= 0
    if k and not scan.organised:
        f = fit_planes(scan.points, labels, k)
        tol = params.grow_k * np.maximum(f.rms, sigma / 2)
        ga, gb = neighbour_pairs(scan)
        flat = grow_graph(scan.points.reshape(-1, 3), ga, gb, labels.reshape(-1), f.normals,
                          f.offsets, tol, 8)
        labels = flat.reshape(labels.shape)
    if k and scan.organised:
        f = fit_planes(scan.points, labels, k)
        tol = params.grow_k * np.maximum(f.rms, sigma / 2)
        steps = 3 * params.half + 3
        labels = grow(scan.points, valid, labels, f.normals, f.offsets, tol, steps)
        # drop fragments (small, or not planar at the noise level) and let the faces take them
        counts = np.bincount(labels[labels >= 0], minlength=k)
        # thin strips along silhouettes, 2 readings wide or less, are not faces either
        thick = np.bincount(_eroded(labels, 2).reshape(-1) + 1, minlength=k + 1)[1:]
        bad = (counts < params.min_plane) | (f.rms > params.max_rms_k * sigma) | (thick < 10)
        if bad.any():
            remap = np.where(bad, -1, np.cumsum(~bad) - 1)
            remap = np.r_[remap, -1]
            labels, core = remap[labels], core & (remap[labels] >= 0)
            keep = ~bad
            labels = grow(scan.points, valid, labels, f.normals[keep], f.offsets[keep], tol[keep],
                          steps)
    return Segmentation(labels, core, normals, planar, sigma)
