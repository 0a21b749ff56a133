"""Thesis Table 4.1 protocol over the full circle: rotation and translation under 5% / 10%
missing boundary, on the horse and glyph outlines of two fonts, against peers in the same run.

For each shape (scikit-image's horse and the outlines of ``--glyphs`` in DejaVu Sans and
DejaVu Serif, resampled to ``2 --points`` points), the model is the even points; the odd
points (no sample in common with the model) are rotated about a point off the centroid and
translated, for ``--angles`` rotations spread over [0, 360) degrees (offset by 7 degrees); a
contiguous 5% or 10% of it is removed at ``--starts`` equally spaced start positions.
Reported per method: mean and worst absolute angle error over all estimates, the worst
per-shape mean, the number of estimates more than 5 / 10 degrees off, the share flagged
``reliable`` among those (ours), the translation error of the image of the model's centroid
relative to the RMS radius, and CPU time per estimate (``time.process_time``: the machine is
shared, wall time measures the neighbours; all methods timed in the same loop):

* ``quartic``: :func:`estimate_pose` closed form on the data's quartic 3L fit (the fit's time
  included), the candidates verified on the points;
* ``quartic+refine``: the same polished by Levenberg-Marquardt on the data points against the
  model's degree-8 3L fit (``refine=True``): the estimator the targets are for;
* ``3L+LS`` (peer): the model's degree-8 3L fit, then ``scipy.optimize.least_squares`` of
  ``f_model(R^T (d - t))`` over (theta, t) on the data points, started from the image-moment
  angle (both half turns, the lower cost kept) and the centroids;
* ``cv2.moments`` (peer, skipped when OpenCV is absent: ``pip install
  opencv-python-headless``, the ``bench`` extra): ``0.5 atan2(2 mu11, mu20 - mu02)`` of the
  polygon moments, modulo 180 degrees (moments cannot resolve the half turn);
* ``scatter`` (peer): the scatter matrix's principal axis, modulo 180 degrees.

    python scripts/reproduce_pose_table.py [--points 400] [--angles 12] [--starts 10]
        [--glyphs ABEFGJKPRY] [--json out.json]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # small dense solves: threads only add overhead

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from _pose_protocol import angle_error, principal_axis, rotation  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

from bracketalg.datasets import glyph_contours, horse_contour, resample_contour  # noqa: E402
from bracketalg.evaluators import estimate_pose, fit_implicit  # noqa: E402
from bracketalg.evaluators.pose import DEFAULT_FIT_C  # noqa: E402

try:
    import cv2
except ImportError:  # the bench extra
    cv2 = None

FONTS = ("DejaVu Sans", "DejaVu Serif")
GLYPHS = "ABEFGJKPRY"


def shapes(n_points: int, glyphs: str) -> dict[str, np.ndarray]:
    """Contours of ``2 n_points`` points: the model takes the even ones, the data the odd
    ones, so model and data share no sample (as two images of one shape would not)."""
    out = {"horse": resample_contour(horse_contour(), 2 * n_points)}
    for (font, ch), pts in glyph_contours(glyphs, fonts=FONTS, n_points=2 * n_points).items():
        out[f"{ch} {font.split()[-1]}"] = pts
    return out


def moment_angle(pts: np.ndarray) -> float:
    m = cv2.moments(pts.astype(np.float32).reshape(-1, 1, 2))
    return 0.5 * float(np.arctan2(2 * m["mu11"], m["mu20"] - m["mu02"]))


def ls_peer(field, model_pts, data, moment_model):
    """3L fit + generic least squares: (theta, t) minimizing sum f(R^T (d - t))^2."""
    th0 = moment_angle(data) - moment_model
    best = None
    for th in (th0, th0 + np.pi):
        t0 = data.mean(axis=0) - rotation(th) @ model_pts.mean(axis=0)

        def residual(p):
            c, s = np.cos(p[0]), np.sin(p[0])
            return field((data - p[1:]) @ np.array([[c, -s], [s, c]]))

        sol = least_squares(residual, np.r_[th, t0], method="lm", xtol=1e-8)
        if best is None or sol.cost < best.cost:
            best = sol
    return best.x[0], best.x[1:]


def run_shape(contour, thetas, missing, starts, methods):
    pts, other = contour[0::2], contour[1::2]
    n = len(pts)
    centre = pts.mean(axis=0)
    rms = float(np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1))))
    model4 = fit_implicit(pts, 4, c=DEFAULT_FIT_C)
    model8 = fit_implicit(pts, 8)  # the refinement field: the default, sharper offset
    moment_model = moment_angle(pts) if cv2 is not None else 0.0
    scatter_model = principal_axis(pts)
    remove = int(round(missing * n))
    res = {m: {"err": [], "cerr": [], "time": [], "reliable": []} for m in methods}
    for theta in thetas:
        R = rotation(theta)
        shift = np.array([0.3, -0.2]) * rms
        pivot = centre + np.array([0.1, 0.05]) * rms
        moved = (other - pivot) @ R.T + pivot + shift
        t_true = pivot + shift - R @ pivot
        for s in np.linspace(0, n, starts, endpoint=False).astype(int):
            keep = np.roll(moved, -(s + remove), axis=0)[: n - remove]
            for m in methods:
                t0 = time.process_time()
                angle, trans, reliable = None, None, None
                if m in ("quartic", "quartic+refine"):
                    data4 = fit_implicit(keep, 4, closed=False, c=DEFAULT_FIT_C)
                    p = estimate_pose(model4, data4, model_points=pts, data_points=keep,
                                      refine=m == "quartic+refine", refine_model=model8)
                    angle, trans, reliable = p.angle, p.translation, p.reliable
                    err = angle_error(angle, theta)
                elif m == "3L+LS":
                    angle, trans = ls_peer(model8, pts, keep, moment_model)
                    err = angle_error(angle, theta)
                elif m == "cv2.moments":
                    err = angle_error(moment_angle(keep) - moment_model, theta, np.pi)
                else:
                    err = angle_error(principal_axis(keep) - scatter_model, theta, np.pi)
                res[m]["time"].append(time.process_time() - t0)
                res[m]["err"].append(err)
                if reliable is not None:
                    res[m]["reliable"].append(bool(reliable))
                if trans is not None:
                    # the image of the model's centroid (independent of the model's origin)
                    image = rotation(angle) @ centre + trans
                    res[m]["cerr"].append(float(np.linalg.norm(image - (R @ centre + t_true)))
                                          / rms)
    return res


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--angles", type=int, default=12,
                        help="rotations 7 + k 360/ANGLES degrees (default 12)")
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--glyphs", default=GLYPHS)
    parser.add_argument("--json", help="write the summary here")
    args = parser.parse_args(argv)
    methods = ["quartic", "quartic+refine", "3L+LS", "scatter"]
    if cv2 is not None:
        methods.insert(3, "cv2.moments")
    else:
        print("cv2.moments peer skipped: OpenCV is not installed "
              "(pip install opencv-python-headless)", file=sys.stderr)
    thetas = np.radians(7.0 + 360.0 * np.arange(args.angles) / args.angles)
    shape_set = shapes(args.points, args.glyphs)
    # warm-up: the estimators' generated code is compiled on first use, not per estimate
    run_shape(next(iter(shape_set.values())), thetas[:1], 0.05, 1, methods)
    print(f"{len(shape_set)} outlines, rotations {np.degrees(thetas).round(1).tolist()} deg, "
          f"{args.starts} starts each")
    summary = {"outlines": list(shape_set), "angles_deg": np.degrees(thetas).tolist(),
               "starts": args.starts}
    for missing in (0.05, 0.10):
        per_shape = {}
        pooled = {m: {"err": [], "cerr": [], "time": [], "reliable": []} for m in methods}
        print(f"\n{int(missing * 100)}% missing: per-shape mean / worst angle error (deg)")
        print(f"{'shape':12s}" + "".join(f"{m:>18s}" for m in methods))
        for name, pts in shape_set.items():
            r = run_shape(pts, thetas, missing, args.starts, methods)
            per_shape[name] = {m: float(np.mean(r[m]["err"])) for m in methods}
            row = f"{name:12s}"
            for m in methods:
                e = np.asarray(r[m]["err"])
                row += f"{e.mean():12.3f}/{e.max():5.1f}"
                for k in pooled[m]:
                    pooled[m][k] += r[m][k]
            print(row, flush=True)
        bound = 5.0 if missing == 0.05 else 10.0
        table = {}
        print(f"\n{'method':15s} {'mean':>7s} {'worst':>7s} {'worst shape mean':>17s} "
              f"{'>5deg':>6s} {'>10deg':>6s} {'reliable':>9s} {'centroid':>9s} {'CPU ms':>7s}")
        for m in methods:
            e = np.asarray(pooled[m]["err"])
            rel = pooled[m]["reliable"]
            over = e > bound
            row = {
                "mean": float(e.mean()), "worst": float(e.max()),
                "worst_shape_mean": max(per_shape[s][m] for s in per_shape),
                "over_5": int(np.sum(e > 5)), "over_10": int(np.sum(e > 10)),
                "estimates": int(len(e)),
                "reliable_share": float(np.mean(rel)) if rel else None,
                "reliable_among_over_bound": (int(np.sum(np.asarray(rel)[over])) if rel
                                              else None),
                "centroid_error": (float(np.mean(pooled[m]["cerr"])) if pooled[m]["cerr"]
                                   else None),
                "cpu_ms": float(1e3 * np.mean(pooled[m]["time"])),
            }
            table[m] = row
            rel_txt = f"{100 * row['reliable_share']:8.1f}%" if rel else f"{'-':>9s}"
            cen = (f"{100 * row['centroid_error']:8.2f}%" if row["centroid_error"] is not None
                   else f"{'-':>9s}")
            print(f"{m:15s} {row['mean']:7.3f} {row['worst']:7.2f} {row['worst_shape_mean']:17.3f} "
                  f"{row['over_5']:6d} {row['over_10']:6d} {rel_txt} {cen} {row['cpu_ms']:7.2f}")
        summary[f"{int(missing * 100)}%"] = {"methods": table, "per_shape": per_shape}
    if args.json:
        from bracketalg.fileio import atomic_write_json

        atomic_write_json(args.json, summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
