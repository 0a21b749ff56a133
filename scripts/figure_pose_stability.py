"""Thesis figure 4.3: stability surfaces of the conic rotation estimate under 10% missing
data.

The model is the conic 3L fit of the shape's even samples; the data the odd samples with a
contiguous 10% removed at each of ``--starts`` positions (no rotation: the estimate should be
0).  The stability ``|d theta / d(a, b)|`` (thesis (4.5), :func:`rotation_stability`) picks
the most and the least stable patch; for each, ``k = tan(theta)`` of the thesis' closed form
(4.4) (the ``elimination`` estimator) is plotted as a surface over two of the data's leading
coefficients ``(b20, b11, b02)``, the third and the model fixed, each varied by
``+- --spread`` (default 10%) of the leading form's norm.  Row 1: the reliable patch, row 2: the
poor one.  Prints the stabilities, the estimates and the range of k on each surface.

    python scripts/figure_pose_stability.py [--shape horse] [--starts 50]
        [--output pose_stability.png]
"""

from __future__ import annotations

import argparse

import numpy as np
from _pose_protocol import shape_contour

from bracketalg.evaluators import fit_implicit
from bracketalg.evaluators.pose import (
    DEFAULT_FIT_C,
    closed_form_rotation,
    rotation_stability,
)
from bracketalg.pictures import new_figure, save_png

NAMES = ("b20", "b11", "b02")
PAIRS = ((0, 1), (0, 2), (1, 2))


def unit(form: np.ndarray) -> np.ndarray:
    return form / np.sqrt(np.sum(form**2 / [1.0, 2.0, 1.0]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shape", default="horse")
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--starts", type=int, default=50)
    parser.add_argument("--spread", type=float, default=0.1)
    parser.add_argument("--grid", type=int, default=31)
    parser.add_argument("--output", default="pose_stability.png")
    args = parser.parse_args(argv)
    contour = shape_contour(args.shape, 2 * args.points)
    model, other = contour[0::2], contour[1::2]
    a = unit(fit_implicit(model, 2, c=DEFAULT_FIT_C).leading_form())
    n = len(other)
    remove = int(round(0.1 * n))
    patches = []
    for s in np.linspace(0, n, args.starts, endpoint=False).astype(int):
        keep = np.roll(other, -(s + remove), axis=0)[: n - remove]
        b = unit(fit_implicit(keep, 2, closed=False, c=DEFAULT_FIT_C).leading_form())
        theta = closed_form_rotation(a, b, "elimination")
        patches.append((rotation_stability(a, b, theta), int(s), b, theta))
    patches.sort(key=lambda p: p[0])
    chosen = (("reliable", patches[0]), ("poor", patches[-1]))
    offsets = np.linspace(-args.spread, args.spread, args.grid)
    surfaces = []
    for label, (stability, start, b, theta) in chosen:
        err = abs((np.degrees(theta) + 90) % 180 - 90)
        print(f"{label:8s} patch at start {start}: stability {stability:.3f}, estimate "
              f"{np.degrees(theta):.3f} deg (error {err:.3f} deg)")
        for i, j in PAIRS:
            K = np.empty((args.grid, args.grid))
            for u, du in enumerate(offsets):
                for v, dv in enumerate(offsets):
                    bb = b.copy()
                    bb[i] += du
                    bb[j] += dv
                    K[u, v] = np.tan(closed_form_rotation(a, bb, "elimination"))
            print(f"    k over ({NAMES[i]}, {NAMES[j]}): {K.min():+.4f} .. {K.max():+.4f}")
            surfaces.append((label, stability, start, b, i, j, K))
    # one k span for all panels, so that the steepness of the surfaces compares
    span = max(float(np.ptp(K)) for *_rest, K in surfaces)
    plt, fig = new_figure(figsize=(13, 8))
    for n_panel, (label, stability, start, b, i, j, K) in enumerate(surfaces):
        ax = fig.add_subplot(2, 3, n_panel + 1, projection="3d")
        U, V = np.meshgrid(b[i] + offsets, b[j] + offsets, indexing="ij")
        ax.plot_surface(U, V, K, cmap="viridis", linewidth=0)
        mid = 0.5 * (K.max() + K.min())
        ax.set_zlim(mid - 0.55 * span, mid + 0.55 * span)
        ax.view_init(elev=25, azim=-50)
        ax.set_xlabel(NAMES[i])
        ax.set_ylabel(NAMES[j])
        ax.set_zlabel("k")
        ax.set_title(f"{label} (patch {start}, stability {stability:.2f})", fontsize=9)
    print(f"wrote {save_png(plt, fig, args.output)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
