"""Generate standalone numeric evaluators (numpy, numba or C) from exact polynomials.

The generator turns the exact invariants of a catalog (or any python-flint polynomials) into
one optimised straight-line program (:mod:`bracketalg.evaluators.optimize`: shared CSE,
multivariate Horner, powers once, flat code) and renders it as a Python module that imports only
numpy (plus numba for the ``numba`` backend; the ``c`` backend writes a ``.c`` file and a ctypes
loader that builds it with ``cc``).  The module exposes ``COEFFICIENTS``, ``INVARIANTS``,
``ABSOLUTE``, ``evaluate(C)``, ``error_bound(C)``, ``absolute(C)`` and one function per invariant,
and embeds the program as data (``_SLP``), which the numpy backend interprets block by block and
every backend uses for exact refinement (``evaluate(C, refine=True)``).

Only validated identifiers, integers and fixed text enter the generated code: catalog text
(polynomials, symbols, expressions) is never copied in except a bracket symbol that matches a
strict pattern.

Accuracy (stated in every module): ``|computed_k - exact_k| ≤ GAMMA[k] · M_k(C)`` where ``M_k``
is the absolute-value program (see :mod:`bracketalg.evaluators.optimize`), returned by
``error_bound``; ``evaluate(C, check=True)`` flags rows where that bound exceeds ``rtol·|value|``.

Modules: :mod:`~.plan` (validation and the optimised program), :mod:`~.render` (source text
of each backend), :mod:`~.templates` (the fixed runtime text of generated modules) and
:mod:`~.load` (generate, write, load and compile).  Every public name is re-exported here.
"""

from __future__ import annotations

from bracketalg.evaluators.codegen.load import (
    CompiledPolynomials,
    compile_polynomials,
    generate_files,
    generate_source,
    load_evaluator,
    module_from_files,
    write_evaluator,
    write_plan,
)
from bracketalg.evaluators.codegen.plan import (
    BACKENDS,
    EvaluatorPlan,
    OutputInfo,
    plan_catalog,
    plan_polynomials,
)
from bracketalg.evaluators.codegen.render import render

__all__ = [
    "BACKENDS", "CompiledPolynomials", "EvaluatorPlan", "OutputInfo", "compile_polynomials",
    "generate_files", "generate_source", "load_evaluator", "module_from_files", "plan_catalog",
    "plan_polynomials", "render", "write_evaluator", "write_plan",
]
