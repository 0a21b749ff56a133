"""``bracketalg pose MODEL.csv DATA.csv``: pose between two contours or two point clouds."""

from __future__ import annotations

import json

import numpy as np

from bracketalg.cli._options import int_range
from bracketalg.datasets import read_points
from bracketalg.errors import InputError
from bracketalg.evaluators.pose import DEFAULT_DEGREE, ESTIMATORS, GROUPS, estimate_pose
from bracketalg.evaluators.pose3d import Pose3D

__all__ = [
    "register",
    "run",
]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "pose",
        help="estimate the pose taking a model contour (or point cloud) to the data",
        description="Fit implicit polynomials to both shapes (3L) and estimate the pose in "
        "closed form from the leading coefficients (thesis ch. 4-5): 2D contours give "
        "data = A model + t with A = R(angle) diag(scale) (or a general affine map), 3D "
        "point clouds data = s R model + t.  Every candidate of the closed form is verified "
        "on the points; the margin to the runner-up and the residual decide 'reliable'.",
    )
    p.add_argument("model", help="CSV of the model: x,y (ordered contour) or x,y,z per line")
    p.add_argument("data", help="CSV of the data, same dimension as the model")
    p.add_argument("--degree", type=int_range(1, 1000), default=DEFAULT_DEGREE,
                   help=f"degree of the fitted polynomials (default {DEFAULT_DEGREE})")
    p.add_argument("--group", choices=GROUPS, default="euclidean",
                   help="transformation group (3D: euclidean or similarity)")
    p.add_argument("--estimator", choices=ESTIMATORS, default="stationary",
                   help="2D rotation equation (default stationary)")
    p.add_argument("--refine", action="store_true",
                   help="polish the verified candidate by least squares on the data points "
                   "(always on in 3D)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    model, data = read_points(args.model), read_points(args.data)
    if model.shape[1] != data.shape[1]:
        raise InputError(f"model {args.model} has {model.shape[1]} coordinates per point and "
                         f"data {args.data} {data.shape[1]}: both must be 2D or both 3D")
    if model.shape[1] == 3:
        pose = estimate_pose(model, data, group=args.group, degree=args.degree, refine=True)
    else:
        pose = estimate_pose(model, data, group=args.group, degree=args.degree,
                             estimator=args.estimator, refine=args.refine)
    if args.json:
        print(json.dumps(pose.to_json(), indent=1))
        return 0
    if isinstance(pose, Pose3D):
        _print_3d(pose)
    else:
        _print_2d(pose)
    return 0


def _verdict(pose) -> str:
    return (f"{'reliable' if pose.reliable else 'UNRELIABLE'} (margin {pose.margin:.3f} to the "
            f"runner-up, residual {pose.residual:.4f} of the data's RMS radius)")


def _print_2d(pose) -> None:
    if pose.matrix is not None:
        rows = "; ".join(" ".join(f"{v:.6g}" for v in row) for row in pose.matrix)
        print(f"matrix      {rows}")
    print(f"angle       {pose.degrees:.6f} deg (counter-clockwise, model -> data)")
    print(f"translation {pose.translation[0]:.6g} {pose.translation[1]:.6g}")
    if pose.group != "euclidean":
        print(f"scale       {pose.scale[0]:.6g} {pose.scale[1]:.6g}")
    print(f"verdict     {_verdict(pose)}")
    if np.isfinite(pose.stability):
        print(f"stability   {pose.stability:.4g} rad per unit coefficient change")
    if pose.equivalent:
        angles = ", ".join(f"{np.degrees(a):.3f}" for a in pose.equivalent)
        print(f"equivalent  {angles} deg (symmetries of the model)")
    elif not pose.half_turn_resolved:
        print("half turn   unresolved: angle + 180 deg fits as well")


def _print_3d(pose: Pose3D) -> None:
    rows = "; ".join(" ".join(f"{v:.6f}" for v in row) for row in pose.rotation)
    print(f"rotation    {rows} ({pose.angle_degrees:.4f} deg)")
    print(f"translation {' '.join(f'{v:.6g}' for v in pose.translation)}")
    if pose.group != "euclidean":
        print(f"scale       {pose.scale:.6g}")
    print(f"verdict     {_verdict(pose)}")
    if pose.equivalent:
        print(f"equivalent  {len(pose.equivalent)} more poses (symmetries of the model)")
    if pose.symmetry_axis is not None:
        axis = " ".join(f"{v:.6f}" for v in pose.symmetry_axis)
        print(f"symmetry    every rotation about the axis {axis} fits as well")
