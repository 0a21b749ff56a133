"""``bracketalg pose MODEL.csv DATA.csv``: closed-form pose between two contours."""

from __future__ import annotations

import json

from bracketalg.cli._options import int_range
from bracketalg.datasets import read_contour
from bracketalg.evaluators.pose import DEFAULT_DEGREE, ESTIMATORS, GROUPS, estimate_pose


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "pose",
        help="estimate the pose taking a model contour to a data contour",
        description="Fit implicit polynomials to both contours (3L) and estimate "
        "data = R(angle) diag(scale) model + translation in closed form from the leading "
        "coefficients (thesis ch. 4); angle counter-clockwise in degrees.",
    )
    p.add_argument("model", help="CSV contour of the model")
    p.add_argument("data", help="CSV contour of the data")
    p.add_argument("--degree", type=int_range(1, 1000), default=DEFAULT_DEGREE,
                   help=f"degree of the fitted polynomials (default {DEFAULT_DEGREE})")
    p.add_argument("--group", choices=GROUPS, default="euclidean")
    p.add_argument("--estimator", choices=ESTIMATORS, default="stationary")
    p.add_argument("--refine", action="store_true",
                   help="polish the closed form by least squares on the data points")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    model, data = read_contour(args.model, "model"), read_contour(args.data, "data")
    pose = estimate_pose(model, data, group=args.group, degree=args.degree,
                         estimator=args.estimator, refine=args.refine)
    if args.json:
        print(json.dumps(pose.to_json(), indent=1))
        return 0
    print(f"angle       {pose.degrees:.6f} deg (counter-clockwise, model -> data)")
    print(f"translation {pose.translation[0]:.6g} {pose.translation[1]:.6g}")
    if args.group != "euclidean":
        print(f"scale       {pose.scale[0]:.6g} {pose.scale[1]:.6g}")
    print(f"stability   {pose.stability:.4g} rad per unit coefficient change"
          f" ({'reliable' if pose.reliable else 'UNRELIABLE'})")
    if not pose.half_turn_resolved:
        print("half turn   unresolved: angle + 180 deg fits as well")
    return 0
