"""3D pose benchmark: rotation error with 10% of the surface missing, and time per estimate.

Shapes: an asymmetric marching-cubes mesh, a superquadric with three different axes
(symmetric under its four half turns), a torus (symmetric about its axis), and CGAL's
``elephant`` mesh when ``libcgal-demo`` is installed.  The model is ``--points`` points of
the shape, prepared once (:func:`prepare_surface_model`, degree 2 or 4); the data are
``--points`` other points with the 10% farthest along a random direction removed, then a
random rotation and translation.  The error is the angle of ``R_est^T R_true``, the smallest
over the reported equivalent poses (symmetric shapes); for the torus, modulo the rotations
about its axis: the angle between ``R_est z`` and ``R_true z`` (and, separately, the error of
the reported ``symmetry_axis``).  Peer in the same run: the principal-axes frame (four sign
choices) polished by point-to-point ICP (scipy KD-tree, ``--icp-iterations``), best final
mean distance kept.  CPU time (``time.process_time``) per estimate includes the data's 3L fit.

    python scripts/bench_pose3d.py [--trials 20] [--points 2000] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _pose_protocol import (  # noqa: E402
    blob_mesh_vertices,
    cut_cap,
    random_rotation,
    superquadric,
    torus,
)
from scipy.spatial import cKDTree  # noqa: E402

from bracketalg.datasets import MissingDependencyError, cgal_mesh  # noqa: E402
from bracketalg.evaluators.pose3d import (  # noqa: E402
    estimate_pose_3d,
    prepare_surface_model,
    rotation_angle,
)


def icp_peer(model_pts, tree, data, iterations):
    """Principal axes (4 proper sign choices), then point-to-point ICP (Kabsch)."""
    lm, Vm = np.linalg.eigh(np.cov(model_pts.T))
    ld, Vd = np.linalg.eigh(np.cov(data.T))
    best = None
    for signs in ([1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]):
        R = Vd @ np.diag(signs) @ Vm.T
        if np.linalg.det(R) < 0:
            R = Vd @ np.diag(signs) @ np.diag([1, 1, -1]) @ Vm.T
        t = data.mean(axis=0) - R @ model_pts.mean(axis=0)
        for _ in range(iterations):
            d, idx = tree.query((data - t) @ R)
            m = model_pts[idx]
            mc, dc = m.mean(axis=0), data.mean(axis=0)
            U, _s, Vt = np.linalg.svd((data - dc).T @ (m - mc))
            D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
            R = U @ D @ Vt
            t = dc - R @ mc
        d, _ = tree.query((data - t) @ R)
        if best is None or d.mean() < best[0]:
            best = (d.mean(), R, t)
    return best[1]


def shapes(rng, n):
    """``name -> (model points, draw data points, symmetry axis or None)``; the meshes'
    vertices are split in two halves, so that model and data share no vertex."""
    out = {
        "mesh (asymmetric)": _halves(blob_mesh_vertices(), n, rng) + (None,),
        "superquadric": (superquadric(n, rng), lambda: superquadric(n, rng), None),
        "torus": (torus(n, rng), lambda: torus(n, rng), np.array([0.0, 0.0, 1.0])),
    }
    try:
        out["CGAL elephant"] = _halves(cgal_mesh("elephant"), n, rng) + (None,)
    except MissingDependencyError as exc:
        print(f"CGAL elephant skipped: {exc}")
    return out


def _halves(vertices, n, rng):
    pick = rng.permutation(len(vertices))
    half = len(vertices) // 2
    model, rest = vertices[pick[: min(n, half)]], vertices[pick[half:]]
    return model, lambda: rest[rng.choice(len(rest), size=min(n, len(rest)), replace=False)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--points", type=int, default=2000)
    parser.add_argument("--missing", type=float, default=0.10)
    parser.add_argument("--icp-iterations", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", help="write the summary here")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    summary = {}
    print(f"{'shape':18s} {'method':10s} {'mean deg':>9s} {'worst deg':>9s} {'reliable':>9s} "
          f"{'CPU ms':>7s}")
    for name, (model_pts, draw, true_axis) in shapes(rng, args.points).items():
        tree = cKDTree(model_pts)
        for degree in (2, 4):
            model = prepare_surface_model(model_pts, degree)
            rows = {"ours": ([], [], []), "PCA+ICP": ([], [], [])}
            axis_errs = []
            for _ in range(args.trials):
                R, t = random_rotation(rng), rng.normal(size=3) * 3
                data = cut_cap(draw(), args.missing, rng) @ R.T + t
                t0 = time.process_time()
                pose = estimate_pose_3d(model, data, degree=degree)
                rows["ours"][2].append(time.process_time() - t0)
                if true_axis is not None:  # modulo the rotations about the (known) axis
                    c = abs(float((pose.rotation @ true_axis) @ (R @ true_axis)))
                    err = float(np.degrees(np.arccos(min(1.0, c))))
                    reported = abs(float(pose.symmetry_axis @ (R @ true_axis)))
                    axis_errs.append(float(np.degrees(np.arccos(min(1.0, reported)))))
                else:
                    err = min(np.degrees(rotation_angle(Q.T @ R))
                              for Q in (pose.rotation, *pose.equivalent))
                rows["ours"][0].append(err)
                rows["ours"][1].append(pose.reliable)
                if degree == 2:  # the peer does not depend on the degree
                    t0 = time.process_time()
                    Rp = icp_peer(model_pts, tree, data, args.icp_iterations)
                    rows["PCA+ICP"][2].append(time.process_time() - t0)
                    if true_axis is not None:
                        c = abs(float((Rp @ true_axis) @ (R @ true_axis)))
                        err = float(np.degrees(np.arccos(min(1.0, c))))
                    else:  # modulo the model's symmetries S = R_est^T Q (identity included)
                        err = min(np.degrees(rotation_angle(Rp.T @ R @ pose.rotation.T @ Q))
                                  for Q in (pose.rotation, *pose.equivalent))
                    rows["PCA+ICP"][0].append(err)
            if axis_errs:
                print(f"{name:18s} reported symmetry axis: mean error {np.mean(axis_errs):.3f}, "
                      f"worst {np.max(axis_errs):.3f} deg")
            for method, (errs, rel, times) in rows.items():
                if not errs:
                    continue
                label = f"{method} d{degree}" if method == "ours" else method
                row = {"mean": float(np.mean(errs)), "worst": float(np.max(errs)),
                       "reliable": float(np.mean(rel)) if rel else None,
                       "cpu_ms": float(1e3 * np.mean(times))}
                summary[f"{name} / {label}"] = row
                rel_txt = f"{100 * row['reliable']:8.0f}%" if rel else f"{'-':>9s}"
                print(f"{name:18s} {label:10s} {row['mean']:9.3f} {row['worst']:9.3f} "
                      f"{rel_txt} {row['cpu_ms']:7.1f}", flush=True)
    if args.json:
        from bracketalg.fileio import atomic_write_json

        atomic_write_json(args.json, summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
