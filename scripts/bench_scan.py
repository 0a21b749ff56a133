"""Benchmark of ``bracketalg scan`` against Open3D's plane segmentation, on simulated scans.

Peers (all on one thread): our pipeline (the report's hierarchical clustering; also its
region-growing and iterated-RANSAC options), Open3D's ``segment_plane`` iterated (RANSAC:
find the best plane, remove its inliers, repeat) and Open3D's ``detect_planar_patches``
(region growing on normals with robust statistics) where Open3D imports; without Open3D,
the iterated-RANSAC peer is our numpy one (``--method ransac``).

Figures per method, against the simulator's exact truth: plane precision and recall (faces
with ≥ 200 returns; a found plane matches a face when most of its readings are that face's and
its normal is within 5°), normal error (mean and max over matched faces), edge error (for
each true crease whose two faces are matched: distance from the true crease to the line where
the method's two planes meet), relation recall and false relations (parallel /
perpendicular between matched faces, decided by the same χ² test on planes refitted to each
method's readings), and seconds per 10⁶ points of the segmentation.

    python scripts/bench_scan.py [--rows 750 --cols 1333] [--seeds 1] [--sigma 0.002]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from bracketalg.scan.model import Plane, RelationKind, SegmentMethod  # noqa: E402
from bracketalg.scan.pipeline import ScanParams, analyze  # noqa: E402
from bracketalg.scan.planes import fit_planes  # noqa: E402
from bracketalg.scan.relations import plane_relations  # noqa: E402
from bracketalg.scan.simulate import parse_polyhedra, simulate  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MIN_RETURNS = 200


def ours(scan, method):
    """The whole pipeline (its planes are the output: split faces linked); the time is that
    of the segmentation stages (smoothing and normals, segmentation)."""
    scene = analyze(scan, ScanParams(method=method))
    lab = scene.labels.reshape(-1)
    core = scene.core.reshape(-1)
    groups = [np.flatnonzero(lab == k) for k in range(len(scene.planes))]
    sec = scene.seconds["normals"] + scene.seconds["segmentation"]
    return groups, [g[core[g]] for g in groups], sec


def open3d_ransac(scan, sigma):
    import open3d as o3d

    o3d.utility.random.seed(0)
    idx = np.flatnonzero(scan.valid.reshape(-1))
    pts = scan.points.reshape(-1, 3)[idx]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    rest = np.arange(len(pts))
    groups = []
    t = time.perf_counter()
    while len(rest) >= MIN_RETURNS and len(groups) < 40:
        sub = pcd.select_by_index(rest.tolist())
        _, inl = sub.segment_plane(distance_threshold=3 * sigma, ransac_n=3, num_iterations=1000)
        if len(inl) < MIN_RETURNS:
            break
        inl = np.asarray(inl)
        groups.append(idx[rest[inl]])
        rest = np.delete(rest, inl)
    return groups, groups, time.perf_counter() - t


def open3d_patches(scan):
    import open3d as o3d

    idx = np.flatnonzero(scan.valid.reshape(-1))
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scan.points.reshape(-1, 3)[idx]))
    t = time.perf_counter()
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(30))
    boxes = pcd.detect_planar_patches(normal_variance_threshold_deg=60, coplanarity_deg=75,
                                      outlier_ratio=0.75, min_plane_edge_length=0,
                                      min_num_points=0,
                                      search_param=o3d.geometry.KDTreeSearchParamKNN(30))
    groups = [idx[np.asarray(b.get_point_indices_within_bounding_box(pcd.points))] for b in boxes]
    sec = time.perf_counter() - t
    return [g for g in groups if len(g)], [g for g in groups if len(g)], sec


def creases(poly, truth0, pts0):
    """Per true crease (a, b): the mean of the noise-free readings beside it."""
    out: dict[tuple[int, int], list[np.ndarray]] = {}
    for a_lab, b_lab, pa, pb in ((truth0[:, :-1], truth0[:, 1:], pts0[:, :-1], pts0[:, 1:]),
                                 (truth0[:-1], truth0[1:], pts0[:-1], pts0[1:])):
        m = (a_lab >= 0) & (b_lab >= 0) & (a_lab != b_lab)
        for a, b, xa, xb in zip(a_lab[m], b_lab[m], pa[m], pb[m]):
            n1, d1 = poly.planes[a][:2]
            n2, d2 = poly.planes[b][:2]
            gap = np.linalg.norm(xb - xa)
            if gap > 0.1 or np.linalg.norm(np.cross(n1, n2)) < 1e-9:
                continue
            x0, u = _line(n1, d1, n2, d2)
            if all(_dist(y, x0, u) <= gap for y in (xa, xb)):
                out.setdefault((min(a, b), max(a, b)), []).append((xa + xb) / 2)
    return {k: np.mean(v, axis=0) for k, v in out.items() if len(v) >= 10}


def _line(n1, d1, n2, d2):
    u = np.cross(n1, n2)
    u /= np.linalg.norm(u)
    return np.linalg.lstsq(np.vstack([n1, n2]), -np.array([d1, d2]), rcond=None)[0], u


def _dist(y, x0, u):
    r = y - x0
    return float(np.linalg.norm(r - (r @ u) * u))


def evaluate(poly, truth, scan, groups, fit_groups, crease_pts):
    flat_truth = truth.reshape(-1)
    pts = scan.points.reshape(-1, 3)
    counts = np.bincount(flat_truth[flat_truth >= 0], minlength=len(poly.planes))
    faces = set(np.flatnonzero(counts >= MIN_RETURNS))
    best: dict[int, tuple[int, Plane]] = {}
    matched_planes = 0
    for g, fg in zip(groups, fit_groups):
        t = flat_truth[g]
        t = t[t >= 0]
        if len(t) == 0 or len(fg) < 10:
            continue
        k = int(np.bincount(t).argmax())
        f = fit_planes(pts[fg], np.zeros(len(fg), int), 1, rays=True)
        plane = Plane(f"F{len(best)}", f.normals[0], float(f.offsets[0]), len(g), float(f.rms[0]),
                      f.covariances[0], f.centroids[0], 0)
        ang = np.degrees(np.arccos(min(1.0, abs(float(poly.planes[k][0] @ plane.normal)))))
        if np.mean(t == k) >= 0.5 and ang < 5.0:
            matched_planes += 1
            if k not in best or best[k][0] < len(g):
                best[k] = (len(g), plane)
    found = set(best) & faces
    precision = len(best) / max(len(groups), 1)
    recall = len(found) / len(faces)
    errs = [np.degrees(np.arccos(min(1.0, abs(float(poly.planes[k][0] @ best[k][1].normal)))))
            for k in found]
    edge = []
    for (a, b), y in crease_pts.items():
        if a in best and b in best:
            pa, pb = best[a][1], best[b][1]
            if np.linalg.norm(np.cross(pa.normal, pb.normal)) < 1e-6:
                continue
            x0, u = _line(pa.normal, pa.offset, pb.normal, pb.offset)
            t0, ut = _line(*poly.planes[a][:2], *poly.planes[b][:2])
            foot = t0 + ((y - t0) @ ut) * ut
            edge.append(_dist(foot, x0, u) * 1000)
    keys = sorted(best)
    true_rel, got_rel = set(), set()
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            na, nb = poly.planes[a][0], poly.planes[b][0]
            if np.linalg.norm(np.cross(na, nb)) < 1e-9:
                true_rel.add((RelationKind.PARALLEL, a, b))
            if abs(na @ nb) < 1e-9:
                true_rel.add((RelationKind.PERPENDICULAR, a, b))
            for r in plane_relations([best[a][1], best[b][1]], 1e-4):
                if r.kind in (RelationKind.PARALLEL, RelationKind.PERPENDICULAR):
                    got_rel.add((r.kind, a, b))
    return {
        "planes": len(groups),
        "precision": round(precision, 3),
        "recall": round(recall, 3),
        "normal_error_deg_mean": round(float(np.mean(errs)), 4) if errs else None,
        "normal_error_deg_max": round(float(np.max(errs)), 4) if errs else None,
        "edge_error_mm_mean": round(float(np.mean(edge)), 2) if edge else None,
        "edge_error_mm_max": round(float(np.max(edge)), 2) if edge else None,
        "relation_recall": round(len(true_rel & got_rel) / max(len(true_rel), 1), 3),
        "false_relations": len(got_rel - true_rel),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=str(ROOT / "examples" / "scans" / "blocks.json"))
    ap.add_argument("--rows", type=int, default=750)
    ap.add_argument("--cols", type=int, default=1333)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--sigma", type=float, default=0.002)
    ap.add_argument("--no-patches", action="store_true", help="skip Open3D's planar patches")
    args = ap.parse_args()
    data = json.loads(Path(args.scene).read_text())
    el, az = data["grid"]["elevation"], data["grid"]["azimuth"]
    data["grid"] = {"elevation": [el[0], el[1], args.rows], "azimuth": [az[0], az[1], args.cols]}
    try:
        import open3d  # noqa: F401

        have_o3d = True
    except ImportError:
        have_o3d = False
        print("open3d does not import here: the RANSAC peer is bracketalg's numpy one")
    rows = {}
    warm = parse_polyhedra({**data, "grid": {"elevation": [el[0], el[1], 60],
                                             "azimuth": [az[0], az[1], 80]}})
    analyze(simulate(warm)[2])  # load the compiled kernels before timing
    for seed in range(args.seeds):
        data["noise"] = {"sigma": args.sigma, "seed": seed}
        poly = parse_polyhedra(data)
        _, truth, scan = simulate(poly)
        _, truth0, scan0 = simulate(replace(poly, sigma=0.0))
        crease_pts = creases(poly, truth0, scan0.points)
        mpts = scan.count / 1e6
        print(f"seed {seed}: {scan.count} returns, sigma {args.sigma * 1000:g} mm, "
              f"{len(crease_pts)} true creases", flush=True)
        runs = {f"bracketalg {m.value}": (lambda s=scan, m=m: ours(s, m)) for m in SegmentMethod}
        if have_o3d:
            runs["open3d segment_plane (iterated)"] = (
                lambda s=scan: open3d_ransac(s, args.sigma))
            if not args.no_patches:
                runs["open3d detect_planar_patches"] = lambda s=scan: open3d_patches(s)
        for name, fn in runs.items():
            groups, fit_groups, sec = fn()
            r = evaluate(poly, truth, scan, groups, fit_groups, crease_pts)
            r["s_per_Mpt"] = round(sec / mpts, 3)
            rows.setdefault(name, []).append(r)
            print(f"  {name}: {r}", flush=True)
    print("\nmean over seeds")
    keys = ["planes", "precision", "recall", "normal_error_deg_mean", "normal_error_deg_max",
            "edge_error_mm_mean", "edge_error_mm_max", "relation_recall", "false_relations",
            "s_per_Mpt"]
    print("| method | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for name, rs in rows.items():
        vals = []
        for k in keys:
            v = [r[k] for r in rs if r[k] is not None]
            vals.append(f"{np.mean(v):.4g}" if v else "-")
        print(f"| {name} | " + " | ".join(vals) + " |")


if __name__ == "__main__":
    main()
