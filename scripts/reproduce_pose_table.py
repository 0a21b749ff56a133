"""Thesis Table 4.1 protocol: rotation (and translation) under 5% / 10% missing boundary.

For each shape (scikit-image's horse and nine glyphs of DejaVu Sans, resampled to
``2 --points`` points), the model is the 3L fit of the even points.  The odd points (no sample
in common with the model) are rotated by 80 degrees about a point off the centroid and
translated; a contiguous 5% or 10% of it is removed at 50
equally spaced start positions; each remainder is fitted and its pose estimated.  Reported:
mean and worst absolute angle error over the starts, mean translation error relative to the
RMS radius (and the error of the image of the model's centroid, which does not depend on where
the model's coordinate origin lies), and CPU time per estimate (``time.process_time``: the
machines this runs on are shared, wall time mostly measures the neighbours), for

* ``conic`` / ``quartic``: the generated closed-form estimators on the IPs fitted as
  :func:`estimate_pose` fits contours (``c = DEFAULT_FIT_C``), with the
  half turn (and near-symmetric candidates) decided on the points, translation registered
  on the model IP (the time excludes the two fits);
* ``quartic+refine``: the quartic closed form polished by Levenberg-Marquardt on the data
  points against the model's degree-8 3L fit;
* peers in the same run: the scatter-matrix principal axis and the image-moment orientation
  ``0.5 atan2(2 mu11, mu20 - mu02)`` (OpenCV's ``cv2.moments`` when installed, otherwise the
  same polygon moments computed here), both modulo 180 degrees.

``--full-range`` also sweeps the rotation over [0, 360) degrees (quartic estimators only).

    python scripts/reproduce_pose_table.py [--points 400] [--starts 50] [--full-range]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # small dense solves: threads only add overhead

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from bracketalg.datasets import glyph_contours, horse_contour, resample_contour  # noqa: E402
from bracketalg.evaluators import estimate_pose, fit_implicit  # noqa: E402
from bracketalg.evaluators.pose import DEFAULT_FIT_C  # noqa: E402

GLYPHS = "ABEFGKPRY"


def shapes(n_points: int) -> dict[str, np.ndarray]:
    """Contours of ``2 n_points`` points: the model takes the even ones, the data the odd
    ones, so model and data share no sample (as two images of one shape would not)."""
    out = {"horse": resample_contour(horse_contour(), 2 * n_points)}
    for (_font, ch), pts in glyph_contours(GLYPHS, n_points=2 * n_points).items():
        out[f"glyph {ch}"] = pts
    return out


def rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def angle_error(est: float, true: float, period: float = 2 * np.pi) -> float:
    d = (est - true) % period
    return float(np.degrees(min(d, period - d)))


def scatter_angle(pts: np.ndarray) -> float:
    c = pts - pts.mean(axis=0)
    w, v = np.linalg.eigh(c.T @ c)
    return float(np.arctan2(v[1, -1], v[0, -1]))


def moment_angle(pts: np.ndarray) -> float:
    try:
        import cv2

        m = cv2.moments(pts.astype(np.float32))
        mu20, mu02, mu11 = m["mu20"], m["mu02"], m["mu11"]
    except ImportError:
        x, y = pts[:, 0], pts[:, 1]
        x1, y1 = np.roll(x, -1), np.roll(y, -1)
        cross = x * y1 - x1 * y
        m00 = cross.sum() / 2
        m10 = ((x + x1) * cross).sum() / 6
        m01 = ((y + y1) * cross).sum() / 6
        m20 = ((x * x + x * x1 + x1 * x1) * cross).sum() / 12
        m02 = ((y * y + y * y1 + y1 * y1) * cross).sum() / 12
        m11 = ((x * y1 + 2 * x * y + 2 * x1 * y1 + x1 * y) * cross).sum() / 24
        cx, cy = m10 / m00, m01 / m00
        mu20, mu02, mu11 = m20 - cx * m10, m02 - cy * m01, m11 - cx * m01
    return 0.5 * float(np.arctan2(2 * mu11, mu20 - mu02))


def run_shape(contour, theta, missing, starts, methods):
    pts, other = contour[0::2], contour[1::2]
    n = len(pts)
    centre = pts.mean(axis=0)
    rms = float(np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1))))
    R = rotation(theta)
    shift = np.array([0.3, -0.2]) * rms
    pivot = centre + np.array([0.1, 0.05]) * rms
    moved = (other - pivot) @ R.T + pivot + shift
    t_true = pivot + shift - R @ pivot
    models = {deg: fit_implicit(pts, deg, c=DEFAULT_FIT_C) for deg in (2, 4)}
    models[8] = fit_implicit(pts, 8)  # the refinement field: the default, sharper offset
    remove = int(round(missing * n))
    res = {m: {"err": [], "terr": [], "cerr": [], "time": []} for m in methods}
    for s in np.linspace(0, n, starts, endpoint=False).astype(int):
        keep = np.roll(moved, -(s + remove), axis=0)[: n - remove]
        fits = {deg: fit_implicit(keep, deg, closed=False, c=DEFAULT_FIT_C) for deg in (2, 4)}
        for m in methods:
            t0 = time.process_time()
            if m in ("conic", "quartic"):
                deg = 2 if m == "conic" else 4
                p = estimate_pose(models[deg], fits[deg], model_points=pts, data_points=keep)
                err = angle_error(p.angle, theta)
            elif m == "quartic+refine":
                p = estimate_pose(models[4], fits[4], model_points=pts, data_points=keep,
                                  refine=True, refine_model=models[8])
                err = angle_error(p.angle, theta)
            elif m == "scatter":
                err = angle_error(scatter_angle(keep) - scatter_angle(pts), theta, np.pi)
                p = None
            else:
                err = angle_error(moment_angle(keep) - moment_angle(pts), theta, np.pi)
                p = None
            res[m]["time"].append(time.process_time() - t0)
            res[m]["err"].append(err)
            if p is not None:
                res[m]["terr"].append(float(np.linalg.norm(p.translation - t_true)) / rms)
                # the translation depends on where the model's origin is (here 1.5-2 RMS
                # radii away: an angle error moves it by that lever arm); the image of the
                # model's centroid does not
                cerr = np.linalg.norm(p.apply(centre[None])[0] - (R @ centre + t_true))
                res[m]["cerr"].append(float(cerr) / rms)
    return res


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--starts", type=int, default=50)
    parser.add_argument("--angle", type=float, default=80.0)
    parser.add_argument("--full-range", action="store_true")
    parser.add_argument("--json", help="write the summary here")
    args = parser.parse_args(argv)
    methods = ["conic", "quartic", "quartic+refine", "scatter", "moments"]
    summary = {}
    shape_set = shapes(args.points)
    for missing in (0.05, 0.10):
        table = {m: {"mean": [], "worst": [], "terr": [], "cerr": [], "ms": []} for m in methods}
        print(f"\n{int(missing * 100)}% missing, rotation {args.angle} deg, {args.starts} starts")
        print(f"{'shape':10s}" + "".join(f"{m:>16s}" for m in methods))
        for name, pts in shape_set.items():
            r = run_shape(pts, np.radians(args.angle), missing, args.starts, methods)
            row = f"{name:10s}"
            for m in methods:
                e = np.asarray(r[m]["err"])
                table[m]["mean"].append(e.mean())
                table[m]["worst"].append(e.max())
                table[m]["ms"].append(1e3 * np.mean(r[m]["time"]))
                if r[m]["terr"]:
                    table[m]["terr"].append(np.mean(r[m]["terr"]))
                    table[m]["cerr"].append(np.mean(r[m]["cerr"]))
                row += f"{e.mean():10.3f}/{e.max():5.1f}"
            print(row)
        means = [f"{np.mean(table[m]['mean']):10.3f}/{np.mean(table[m]['worst']):5.1f}"
                 for m in methods]
        print(f"{'mean':10s}" + "".join(means))
        for m in methods:
            t = (f"{100 * np.mean(table[m]['terr']):.2f}% of RMS radius (centroid "
                 f"{100 * np.mean(table[m]['cerr']):.2f}%)" if table[m]["terr"] else "-")
            print(f"  {m:15s} worst start {np.max(table[m]['worst']):6.2f} deg, translation "
                  f"{t}, {np.mean(table[m]['ms']):.2f} CPU ms per estimate")
        summary[f"{int(missing * 100)}%"] = {
            m: {k: float(np.mean(v)) if v else None for k, v in table[m].items()}
            | {"worst_any": float(np.max(table[m]["worst"]))}
            for m in methods
        }
    if args.full_range:
        errs = {"quartic": [], "quartic+refine": []}
        for deg in range(0, 360, 30):
            for pts in shape_set.values():
                r = run_shape(pts, np.radians(deg + 7.0), 0.05, 10, list(errs))
                for m in errs:
                    errs[m] += r[m]["err"]
        print("\nfull range (rotations 7..337 deg step 30, 5% missing, 10 starts):")
        for m, e in errs.items():
            print(f"  {m:15s} mean {np.mean(e):.3f} deg, worst {np.max(e):.2f} deg")
        summary["full_range_5%"] = {m: {"mean": float(np.mean(e)), "worst": float(np.max(e))}
                                    for m, e in errs.items()}
    if args.json:
        from bracketalg.fileio import atomic_write_json

        atomic_write_json(args.json, summary)
    json.dump(summary, sys.stdout, indent=1) if not args.json else None
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
