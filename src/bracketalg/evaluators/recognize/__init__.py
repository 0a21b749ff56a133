"""Shape recognition in invariant space (Civi's thesis, sections 3.3-3.4), verified by
registration.

A shape (an ordered 2D contour; an open one is first closed by its chord, see
:func:`close_gap`) is fitted by implicit polynomials of the degrees of the chosen catalogs;
the catalogs' relative affine invariants ``I_k`` are evaluated by the generated evaluator and
turned into *absolute* features; each shape of the database becomes a cloud in
feature space under random affine maps (the thesis' SVD parametrisation), and a query is
classified by Mahalanobis distance to each cloud, by each cloud's minimum-volume enclosing
ellipsoid (Khachiyan's algorithm, section 3.4), or by nearest neighbours.  That lookup is the
fast *shortlist* stage: the best shapes are then registered onto the query (:func:`register`:
moment normalisation, a rotation search and robust two-sided point-to-line ICP over the
similarity or affine group), and the registration distance decides.

Modules: :mod:`~.augment` (random affine/similarity images, missing arcs, closing a contour),
:mod:`~.features` (fits and absolute invariant features), :mod:`~.classify` (enclosing
ellipsoids, the typed :class:`Decision`), :mod:`~.register` (normalisation, rotation search,
two-sided ICP), :mod:`~.index` (:class:`ShapeIndex`, its files and the bundled shape sets) and
:mod:`~.kernels` (the numba forms of the registration kernels, loaded only where numba is
installed).  Every name is re-exported here.
"""

from __future__ import annotations

from bracketalg.evaluators.recognize.augment import (
    close_gap,
    drop_arc,
    random_affine,
    random_similarity,
)
from bracketalg.evaluators.recognize.classify import (
    Decision,
    class_ellipsoid,
    khachiyan_ellipsoid,
)
from bracketalg.evaluators.recognize.features import (
    FEATURE_CLIP,
    FIT_POINTS,
    InvariantFeatures,
    fit_shape,
    resolve_backend,
)
from bracketalg.evaluators.recognize.index import (
    CATALOG_DIR,
    CLASSIFIERS,
    DEFAULT_CATALOGS,
    DEFAULT_DROP,
    DEFAULT_REFINE,
    DEFAULT_SHORTLIST,
    GLYPH_FONTS,
    SCHEMA,
    ShapeIndex,
    affine_queries,
    confusion_matrix,
    dataset_shapes,
    directory_files,
    glyph_shapes,
)
from bracketalg.evaluators.recognize.register import (
    GROUPS,
    ModelSet,
    Registration,
    fit_maps_to_lines,
    normalising_map,
    polygon_moments,
    register,
)

__all__ = [
    "CATALOG_DIR", "CLASSIFIERS", "DEFAULT_CATALOGS", "DEFAULT_DROP", "DEFAULT_REFINE",
    "DEFAULT_SHORTLIST", "FEATURE_CLIP", "FIT_POINTS", "GLYPH_FONTS", "GROUPS", "SCHEMA",
    "Decision", "InvariantFeatures", "ModelSet", "Registration", "ShapeIndex", "affine_queries",
    "class_ellipsoid", "close_gap", "confusion_matrix", "dataset_shapes", "directory_files",
    "drop_arc", "fit_maps_to_lines", "fit_shape", "glyph_shapes", "khachiyan_ellipsoid",
    "normalising_map", "polygon_moments", "random_affine", "random_similarity", "register",
    "resolve_backend",
]
