"""The scan pipeline: readings → smoothing and normals → planar regions → planes → inner
edges → vertices → objects → relations (:class:`~bracketalg.scan.model.ScanScene`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.scan.edges import EdgeParams, find_edges
from bracketalg.scan.model import Plane, RangeScan, ScanScene, SegmentMethod
from bracketalg.scan.normals import local_normals
from bracketalg.scan.objects import group_objects, split_faces
from bracketalg.scan.planes import fit_planes
from bracketalg.scan.relations import relations
from bracketalg.scan.segment import SegmentParams, segment
from bracketalg.scan.smooth import choose_half, local_fit
from bracketalg.scan.vertices import find_vertices

__all__ = ["ScanParams", "analyze", "make_planes"]


@dataclass(frozen=True)
class ScanParams:
    """All thresholds of the pipeline."""

    method: SegmentMethod = SegmentMethod.HIERARCHICAL
    segment: SegmentParams = field(default_factory=SegmentParams)
    edges: EdgeParams = field(default_factory=EdgeParams)
    alpha: float = 1e-4  # significance level of every relation test
    full_fraction: float = 0.8  # a window is trusted when this share of it has returns


def make_planes(points: np.ndarray, labels: np.ndarray, core: np.ndarray, k: int, rays: bool,
                prefix: str = "P") -> list[Plane]:
    """:class:`Plane` values of labels 0..k-1 (named by label), fitted to the ``core``
    readings; ``rays``: the range model."""
    f = fit_planes(points, np.where(core, labels, -1), k, rays)
    counts = np.bincount(labels[labels >= 0], minlength=k)
    return [Plane(f"{prefix}{i + 1}", f.normals[i], float(f.offsets[i]), int(counts[i]),
                  float(f.rms[i]), f.covariances[i], f.centroids[i], i) for i in range(k)]


def _check(deadline: Deadline, stage: str) -> None:
    """Raise :class:`TooExpensiveError` (naming the stage) once ``deadline`` is over."""
    if deadline.expired():
        raise TooExpensiveError(f"scan analysis ran past its {deadline.seconds:g} s budget "
                                f"(during {stage})")


def analyze(scan: RangeScan, params: ScanParams = ScanParams(),
            progress: Callable[[str], None] | None = None,
            deadline: Deadline = NEVER) -> ScanScene:
    """Planes, edges, vertices, objects and relations of a range scan.

    Parameters
    ----------
    scan : RangeScan
        From :func:`bracketalg.scan.io.read_scan` or :func:`bracketalg.scan.simulate.simulate`.
    params : ScanParams
    progress : callable, optional
        Called with a short line after each stage.
    deadline : Deadline, optional

    Returns
    -------
    ScanScene

    Raises
    ------
    InputError
        Too few returns.
    TooExpensiveError
        The deadline passed.

    Examples
    --------
    >>> from bracketalg.scan.simulate import parse_polyhedra, simulate
    >>> s = parse_polyhedra({"schema": "bracketalg.polyhedra/1",
    ...     "grid": {"elevation": [-12, 12, 60], "azimuth": [-12, 12, 60]},
    ...     "objects": [{"parts": [{"box": {"center": [4, 0, 0], "size": [1, 1, 1], "yaw": 30}}]}]})
    >>> scene = analyze(simulate(s)[2])
    >>> len(scene.planes), [e.convex for e in scene.edges]
    (2, [True])
    """
    say = progress or (lambda _msg: None)
    times: dict[str, float] = {}
    if scan.count < 3 * params.segment.min_region:
        raise InputError(f"{scan.source}: only {scan.count} returns; a scan needs at least "
                         f"{3 * params.segment.min_region}")
    t = time.perf_counter()
    half = params.segment.half or choose_half(scan)
    sp = replace(params.segment, half=half)
    fit = local_fit(scan, half)
    normals, rms = local_normals(scan.points, fit)
    times["normals"] = time.perf_counter() - t
    say(f"normals of {scan.count} returns ({2 * half + 1}² windows): {times['normals']:.2f} s")
    _check(deadline, "normals")
    t = time.perf_counter()
    full = fit.count >= params.full_fraction * fit.full
    seg = segment(scan, normals, rms, full, params.method, sp)
    labels, core = seg.labels, seg.core
    k = int(labels.max()) + 1
    left = scan.valid & (labels < 0)
    if scan.organised and half > 2 and left.sum() >= sp.min_plane:
        # faces too thin (in grid rows or columns) for the windows: a second pass with
        # 5 × 5 windows over the readings no face took
        sub = RangeScan(np.where(left[..., None], scan.points, np.nan), True, scan.elevation,
                        scan.azimuth, scan.source)
        fit2 = local_fit(sub, 2)
        n2, rms2 = local_normals(sub.points, fit2)
        seg2 = segment(sub, n2, rms2, fit2.count >= params.full_fraction * fit2.full,
                       params.method, replace(sp, half=2))
        labels = np.where(seg2.labels >= 0, seg2.labels + k, labels)
        core = core | seg2.core
        k = int(labels.max()) + 1
    times["segmentation"] = time.perf_counter() - t
    say(f"{k} planar regions: {times['segmentation']:.2f} s")
    _check(deadline, "segmentation")
    t = time.perf_counter()
    planes = make_planes(scan.points, labels, core, k, scan.organised)
    labels, groups = split_faces(scan, labels, planes, seg.sigma, params.alpha)
    k = int(labels.max()) + 1
    # name planes by size, largest first
    counts = np.bincount(labels[labels >= 0], minlength=k)
    order = np.argsort(-counts, kind="stable")
    rank = np.empty(k + 1, dtype=np.int64)
    rank[order] = np.arange(k)
    rank[k] = -1
    labels = rank[labels]
    planes = make_planes(scan.points, labels, core, k, scan.organised)
    times["planes"] = time.perf_counter() - t
    merged = [(planes[int(rank[new])].name, old) for new, old in groups]
    say(f"{k} planes ({len(groups)} split by occlusions linked): {times['planes']:.2f} s")
    t = time.perf_counter()
    edges, evidence = find_edges(scan, labels, planes, seg.sigma, params.edges)
    vertices = find_vertices(planes, edges, evidence)
    objects = group_objects(scan, labels, planes, edges, evidence)
    times["edges"] = time.perf_counter() - t
    say(f"{len(edges)} edges, {len(vertices)} vertices, {len(objects)} objects: "
        f"{times['edges']:.2f} s")
    _check(deadline, "edges")
    t = time.perf_counter()
    rels = relations(planes, edges, params.alpha)
    times["relations"] = time.perf_counter() - t
    say(f"{len(rels)} relations: {times['relations']:.2f} s")
    return ScanScene(scan.source, scan.count, planes, edges, vertices, objects, rels, labels,
                     seg.sigma, params.alpha, params.method, times, merged, core)

