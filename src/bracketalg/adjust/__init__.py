"""Constrained model adjustment (Bondyfalat, Mourrain, Papadopoulo, section 2.1).

Fit a scene of points, lines and planes with incidence, parallelism and orthogonality
constraints to images (bundle adjustment) and/or 3D measurements:
:mod:`~bracketalg.adjust.observations` (the ``bracketalg.observations/1`` reader) ->
:mod:`~bracketalg.adjust.param` (the constructive order as a parameterization) /
:mod:`~bracketalg.adjust.relations` (constraint and consequence residuals) ->
:mod:`~bracketalg.adjust.solve` (``adjust``) -> :mod:`~bracketalg.adjust.output`
(``bracketalg.adjusted/1``, PLY, OBJ, wireframe PNG); :mod:`~bracketalg.adjust.simulate`
makes synthetic data.
"""

from bracketalg.adjust.observations import Observations, read_observations
from bracketalg.adjust.solve import Adjustment, Loss, Method, Status, adjust

__all__ = ["Adjustment", "Loss", "Method", "Observations", "Status", "adjust", "read_observations"]
