"""evaluators stage: generated numeric code, implicit polynomial fitting, pose estimation."""

from bracketalg.evaluators.fitting import ImplicitPolynomial, fit_implicit
from bracketalg.evaluators.pose import Pose, estimate_pose

__all__ = ["ImplicitPolynomial", "Pose", "estimate_pose", "fit_implicit"]
