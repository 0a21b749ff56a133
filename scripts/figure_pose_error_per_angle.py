"""Thesis figure 4.8: average absolute rotation error for every angle, (a) 5% and (b) 10% of
the boundary missing.

The model is the even samples of the shape's outline, the data the odd ones rotated by each
angle of ``--step`` degrees over [0, 360); a contiguous 5% / 10% is removed at ``--starts``
equally spaced positions and the absolute errors are averaged.  Model and data are digitized
as the thesis' images were: rounded to a pixel grid on which the RMS radius is ``--pixels``
(default 60; 0 keeps exact coordinates -- then every estimator here is exactly rotation
equivariant and the curves are flat), pixels visited again dropped.  Curves: the
conic and quartic closed forms (:func:`estimate_pose`, candidates verified on the points),
the refined quartic, and the scatter matrix's principal axis (modulo 180 degrees), as in the
thesis.  Prints the
mean of every curve and writes the PNG.

    python scripts/figure_pose_error_per_angle.py [--shape horse|"G DejaVu Sans"]
        [--step 10] [--starts 10] [--pixels 60] [--output pose_error_per_angle.png]
"""

from __future__ import annotations

import argparse

import numpy as np
from _pose_protocol import angle_error, principal_axis, rotation, shape_contour

from bracketalg.evaluators import estimate_pose, fit_implicit
from bracketalg.evaluators.pose import DEFAULT_FIT_C
from bracketalg.pictures import new_figure, save_png

METHODS = ("conic", "quartic", "quartic+refine", "scatter matrix")


def digitize(points: np.ndarray, unit: float) -> np.ndarray:
    """Round to the pixel grid of size ``unit`` (0: unchanged); a pixel the contour visits
    again is dropped (in order: no repeated or doubling-back points)."""
    if unit == 0:
        return points
    q = np.round(points / unit)
    _, first = np.unique(q, axis=0, return_index=True)
    return q[np.sort(first)] * unit


def errors_per_angle(contour, angles_deg, missing, starts, pixels):
    """``{method: mean absolute error per angle}``."""
    centred = contour - contour.mean(axis=0)
    rms = float(np.sqrt(np.mean(np.sum(centred**2, axis=1))))
    unit = rms / pixels if pixels else 0.0
    model, other = digitize(centred[0::2], unit), centred[1::2]
    n = len(other)
    fits = {d: fit_implicit(model, d, c=DEFAULT_FIT_C, check_simple=False) for d in (2, 4)}
    field = fit_implicit(model, 8, check_simple=False)
    axis = principal_axis(model)
    remove = int(round(missing * n))
    out = {m: [] for m in METHODS}
    for deg in angles_deg:
        theta = np.radians(deg)
        moved = other @ rotation(theta).T
        errs = {m: [] for m in METHODS}
        for s in np.linspace(0, n, starts, endpoint=False).astype(int):
            keep = digitize(np.roll(moved, -(s + remove), axis=0)[: n - remove], unit)
            # rounding can make thin parts touch: the crossing check would refuse those
            data = {d: fit_implicit(keep, d, closed=False, c=DEFAULT_FIT_C, check_simple=False)
                    for d in (2, 4)}
            for m, d, refine in (("conic", 2, False), ("quartic", 4, False),
                                 ("quartic+refine", 4, True)):
                p = estimate_pose(fits[d], data[d], model_points=model, data_points=keep,
                                  refine=refine, refine_model=field)
                errs[m].append(angle_error(p.angle, theta))
            errs["scatter matrix"].append(
                angle_error(principal_axis(keep) - axis, theta, np.pi))
        for m in METHODS:
            out[m].append(float(np.mean(errs[m])))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shape", default="horse")
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--step", type=float, default=10.0)
    parser.add_argument("--starts", type=int, default=10)
    parser.add_argument("--pixels", type=float, default=60.0)
    parser.add_argument("--output", default="pose_error_per_angle.png")
    args = parser.parse_args(argv)
    contour = shape_contour(args.shape, 2 * args.points)
    angles = np.arange(0.0, 360.0, args.step)
    plt, fig = new_figure(figsize=(11, 4.2))
    for k, missing in enumerate((0.05, 0.10)):
        curves = errors_per_angle(contour, angles, missing, args.starts, args.pixels)
        ax = fig.add_subplot(1, 2, k + 1)
        for m, ys in curves.items():
            ax.plot(angles, ys, label=m, lw=1.2)
            print(f"{int(100 * missing)}% missing  {m:15s} mean {np.mean(ys):7.3f} deg, "
                  f"worst angle {np.max(ys):7.3f} deg")
        ax.set_xlabel("rotation angle (degrees)")
        ax.set_ylabel("average absolute error (degrees)")
        ax.set_xlim(0, 360)
        ax.set_xticks(np.arange(0, 361, 45))
        ax.set_yscale("log")
        low = min(min(ys) for ys in curves.values())
        high = max(max(ys) for ys in curves.values())
        ax.set_ylim(max(low / 2, 1e-4), high * 2)
        ax.set_title(f"({'ab'[k]}) {int(100 * missing)}% missing: {args.shape}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    print(f"wrote {save_png(plt, fig, args.output)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
