"""Thesis figure 4.10: pose estimation for 100 perturbed curves rotated by 17.67 degrees.

(a) ``--controls`` equally spaced control points of the shape's outline and the
periodic cubic B-spline through them (scipy's ``splprep``); (b) a few perturbed B-splines:
every control point moves along the outline's normal by one of ``-e, 0, +e`` at random, ``e``
= ``--epsilon`` (default 3%) of the object size (its RMS radius); (c) the absolute rotation
error of each of ``--curves`` perturbed curves, rotated by 17.67 degrees and estimated against
the unperturbed model (quartic closed form, and refined).  Prints the mean and standard
deviation (the thesis: 1.047 and 0.827 degrees for its guitar body) and writes the PNG.

    python scripts/figure_pose_perturbation.py [--shape "B DejaVu Sans"] [--curves 100] [--seed 0]
        [--output pose_perturbation.png]
"""

from __future__ import annotations

import argparse

import numpy as np
from _pose_protocol import angle_error, rotation, shape_contour
from scipy.interpolate import splev, splprep

from bracketalg.errors import InputError
from bracketalg.evaluators import estimate_pose, fit_implicit
from bracketalg.evaluators.fitting import contour_normals
from bracketalg.evaluators.pose import DEFAULT_FIT_C
from bracketalg.pictures import new_figure, save_png

ANGLE_DEG = 17.67


def spline(controls: np.ndarray, n: int) -> np.ndarray:
    """``n`` points of the periodic cubic B-spline through ``controls``."""
    tck, _u = splprep(np.vstack([controls, controls[:1]]).T, s=0, per=1)
    x, y = splev(np.linspace(0, 1, n, endpoint=False), tck)
    return np.c_[x, y]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shape", default="B DejaVu Sans")
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--controls", type=int, default=40)
    parser.add_argument("--epsilon", type=float, default=0.03)
    parser.add_argument("--curves", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--output", default="pose_perturbation.png")
    args = parser.parse_args(argv)
    outline = shape_contour(args.shape, 4 * args.points)
    idx = np.linspace(0, len(outline), args.controls, endpoint=False).astype(int)
    controls = outline[idx]
    normals = contour_normals(controls, closed=True)
    size = float(np.sqrt(np.mean(np.sum((outline - outline.mean(axis=0)) ** 2, axis=1))))
    model_pts = spline(controls, args.points)
    model = fit_implicit(model_pts, 4, c=DEFAULT_FIT_C)
    field = fit_implicit(model_pts, 8)
    rng = np.random.default_rng(args.seed)
    R = rotation(np.radians(ANGLE_DEG))
    errors = {"quartic": [], "quartic+refine": []}
    examples = []
    rejected = 0
    while len(errors["quartic"]) < args.curves:
        moves = rng.integers(-1, 2, size=len(controls)) * args.epsilon * size
        curve = spline(controls + moves[:, None] * normals, args.points)
        data = curve @ R.T
        try:
            fit = fit_implicit(data, 4, c=DEFAULT_FIT_C)
        except InputError:  # the perturbation made the curve cross itself: draw again
            rejected += 1
            continue
        if len(examples) < 5:
            examples.append(curve)
        for name, refine in (("quartic", False), ("quartic+refine", True)):
            p = estimate_pose(model, fit, model_points=model_pts, data_points=data,
                              refine=refine, refine_model=field)
            errors[name].append(angle_error(p.angle, np.radians(ANGLE_DEG)))
    print(f"{rejected} perturbed curves crossed themselves and were drawn again")
    for name, e in errors.items():
        print(f"{name:15s} mean {np.mean(e):.4f} deg, std {np.std(e):.4f} deg, "
              f"worst {np.max(e):.3f} deg over {len(e)} curves")

    plt, fig = new_figure(figsize=(13, 4.2))
    ax = fig.add_subplot(1, 3, 1)
    ax.plot(*outline.T, "k-", lw=1.0, label="object shape")
    ax.plot(*np.vstack([model_pts, model_pts[:1]]).T, "b:", lw=1.2, label="B-spline")
    ax.plot(*controls.T, "k.", ms=6, label="control points")
    ax.set_title("(a)")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax = fig.add_subplot(1, 3, 2)
    for curve in examples:
        ax.plot(*np.vstack([curve, curve[:1]]).T, lw=0.8)
    ax.set_title("(b)")
    ax.set_aspect("equal")
    ax = fig.add_subplot(1, 3, 3)
    for name, e in errors.items():
        ax.plot(np.arange(1, len(e) + 1), e, ".-", lw=0.6, ms=3, label=name)
    ax.set_xlabel("Curves")
    ax.set_ylabel("Error (degrees)")
    ax.set_xlim(0, args.curves)
    ax.set_title(f"(c) rotation {ANGLE_DEG} deg")
    ax.legend(fontsize=7)
    print(f"wrote {save_png(plt, fig, args.output)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
