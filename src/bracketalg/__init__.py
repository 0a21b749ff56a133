"""bracketalg: bracket algebra for invariants and theorem discovery in geometry for vision.

Pipeline (see ``docs/architecture.md``)::

    algebra/      exact polynomials, linear algebra, standard tableaux (shared core)
    invariants/   forms -> tableaux -> umbral evaluation -> pruning -> catalogs
    geometry/     configurations -> constructive order -> reductor sets -> prove / discover
    evaluators/   generated numeric code, implicit polynomial fitting, pose, recognition
"""

__version__ = "0.1.0"
