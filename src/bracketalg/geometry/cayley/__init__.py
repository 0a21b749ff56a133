"""Cayley factorization of bracket relations and its geometric readings (issue 23).

* :mod:`~bracketalg.geometry.cayley.expressions` -- Grassmann–Cayley expressions (joins,
  meets, ``H``, ``Q``) and their exact expansion into brackets;
* :mod:`~bracketalg.geometry.cayley.factor` -- the bounded factorization search
  (:func:`cayley_factor`), exact when it answers;
* :mod:`~bracketalg.geometry.cayley.readings` -- words and a ``bracketalg prove`` goal;
* :mod:`~bracketalg.geometry.cayley.discovered` -- the readings of ``discover``'s relations.
"""

from bracketalg.geometry.cayley.expressions import exact_ratio, expand
from bracketalg.geometry.cayley.factor import (
    Factorization,
    NoFactorization,
    NotFoundReason,
    SearchBound,
    cayley_factor,
)
from bracketalg.geometry.cayley.readings import CayleyReading, read_factorization

__all__ = ["CayleyReading", "Factorization", "NoFactorization", "NotFoundReason",
           "SearchBound", "cayley_factor", "exact_ratio", "expand", "read_factorization"]
