"""Planning an evaluator: validate the outputs (identifiers, symbols, provenance) and build
the optimised straight-line program (:mod:`bracketalg.evaluators.optimize`) of a catalog
selection or of arbitrary flint polynomials."""

from __future__ import annotations

import builtins
import keyword
import re
import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from bracketalg.algebra.polynomials import is_identifier
from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.optimize import (
    OpCount,
    Program,
    build_program,
    integer_terms,
    naive_cost,
)
from bracketalg.invariants.catalog import Catalog, invariant_ids
from bracketalg.invariants.forms import FORM_KINDS

BACKENDS = ("numpy", "numba", "c")

# Names a generated module defines or uses (and every builtin): an invariant id must not
# shadow them.
_RESERVED = frozenset(dir(builtins)) | {
    "np", "numba", "ctypes", "os", "subprocess", "tempfile", "hashlib", "Path", "Fraction",
    "evaluate", "error_bound", "absolute", "SCHEMA", "FORM", "GROUP", "CATALOG_SHA256",
    "BACKEND", "COEFFICIENTS", "INVARIANTS", "ABSOLUTE", "DEGREES", "WEIGHTS", "GAMMA",
    "OPS_BEFORE", "OPS_AFTER", "BLOCK", "GENERATOR",
}
_SYMBOL = re.compile(r"[A-Za-z0-9_\[\]()^*, |+\-\u03b1-\u03c9]{1,200}\Z")  # ASCII, Greek (ξ)


@dataclass(frozen=True)
class OutputInfo:
    """What the docstring of one output function states (validated values only)."""

    name: str
    degree: int | None = None
    weight: int | None = None
    symbol: str | None = None
    terms: int = 0


@dataclass(frozen=True)
class EvaluatorPlan:
    """Everything the renderers need: validated metadata plus the optimised program.

    ``program.outputs[:len(outputs)]`` are the selected outputs; further program outputs are
    invariants needed only by the absolute invariants.  ``absolute`` lists
    ``(id, ((program output position, exponent), ...))``.
    """

    title: str
    provenance: tuple[tuple[str, Any], ...]
    coefficients: tuple[str, ...]
    outputs: tuple[OutputInfo, ...]
    program: Program
    absolute: tuple[tuple[str, tuple[tuple[int, int], ...]], ...]
    before: OpCount

    @property
    def after(self) -> OpCount:
        return self.program.cost()

    def report(self) -> str:
        """Operations per evaluation (one row, all outputs) before and after optimisation."""
        b, a = self.before, self.after
        return (f"{len(self.outputs)} outputs in {len(self.coefficients)} inputs: "
                f"expanded {b.mul} mul + {b.add} add = {b.flops} flops; "
                f"optimised {a.mul} mul + {a.add} add = {a.flops} flops per evaluation "
                f"({b.flops / max(a.flops, 1):.1f}x fewer)")


# --- planning ---------------------------------------------------------------------------------

def _check_function_name(name: str, what: str) -> None:
    if (not is_identifier(name) or keyword.iskeyword(name) or name in _RESERVED
            or name.startswith("_")):
        raise SchemaError(f"{what} {name!r} cannot name a generated function (not an identifier, "
                          "a Python keyword, reserved, or starting with '_')")


def _safe_symbol(symbol: Any) -> str | None:
    return symbol if isinstance(symbol, str) and _SYMBOL.match(symbol) else None


def _form_provenance(catalog: Catalog) -> dict[str, Any]:
    form = catalog.form
    out: dict[str, Any] = {}
    kind = form.get("kind")
    if isinstance(kind, str) and kind in FORM_KINDS:
        out["kind"] = kind
    if isinstance(form.get("nvars"), int):
        out["nvars"] = int(form["nvars"])
    degrees = form.get("degrees")
    if isinstance(degrees, list | tuple) and all(isinstance(d, int) for d in degrees):
        out["degrees"] = tuple(int(d) for d in degrees)
    variables = form.get("variables")
    if isinstance(variables, list | tuple) and all(isinstance(v, str) and is_identifier(v)
                                                  for v in variables):
        out["variables"] = tuple(variables)
    return out


_PLANS: dict[tuple, EvaluatorPlan] = {}
_PLANS_LOCK = threading.Lock()


def plan_catalog(catalog: Catalog, ids: Sequence[str] | None = None,
                 absolute: bool = False) -> EvaluatorPlan:
    """Validate a selection of ``catalog`` and build its optimised program (cached by catalog
    digest and selection).

    ``ids`` selects invariants (default all).  Absolute invariants whose factors are all
    selected are included; ``absolute=True`` includes every absolute invariant of the catalog,
    computing the invariants they need without adding them to ``INVARIANTS``.
    """
    key = (catalog.digest(), None if ids is None else tuple(ids), bool(absolute))
    with _PLANS_LOCK:
        if key not in _PLANS:
            _PLANS[key] = _plan_catalog(catalog, ids, absolute)
        return _PLANS[key]


def _plan_catalog(catalog: Catalog, ids: Sequence[str] | None, absolute: bool) -> EvaluatorPlan:
    if ids is not None and len(ids) == 0:
        raise InputError("empty selection: no invariant ids given")
    selected = invariant_ids(catalog, ids)
    if not selected:
        raise InputError("empty selection: the catalog has no invariants")
    if absolute and not catalog.absolute:
        raise InputError("the catalog has no absolute invariants (--absolute)")
    for inv_id in selected:
        _check_function_name(inv_id, "invariant id")
    chosen = [a for a in catalog.absolute if absolute or set(a.factors) <= set(selected)]
    for a in chosen:
        if not is_identifier(a.id):
            raise SchemaError(f"absolute invariant id {a.id!r} is not an identifier")
    extra = sorted({f for a in chosen for f in a.factors} - set(selected))
    order = list(selected) + extra
    polys = catalog.polynomials()
    by_id = {inv.id: inv for inv in catalog.invariants}
    names = catalog.coefficient_names
    ctx_names = catalog.ring.names
    term_sets, dens = [], []
    for inv_id in order:
        terms, den = integer_terms(polys[inv_id], ctx_names, names)
        term_sets.append(terms)
        dens.append(den)
    program = build_program(term_sets, dens, len(names))
    position = {inv_id: k for k, inv_id in enumerate(order)}
    form = _form_provenance(catalog)
    title = (f"{catalog.group} invariants of the {form.get('kind', 'unknown')} form(s) of "
             f"degree {', '.join(map(str, form.get('degrees', ()))) or 'unknown'}")
    provenance = (("SCHEMA", "bracketalg.catalog/1"), ("FORM", form), ("GROUP", catalog.group),
                  ("CATALOG_SHA256", catalog.digest()))
    outputs = tuple(OutputInfo(i, by_id[i].degree, by_id[i].weight, _safe_symbol(by_id[i].symbol),
                               len(term_sets[k])) for k, i in enumerate(selected))
    abs_spec = tuple((a.id, tuple((position[f], int(e)) for f, e in sorted(a.factors.items())))
                     for a in chosen)
    return EvaluatorPlan(title, provenance, names, outputs, program, abs_spec,
                         naive_cost(term_sets))


def plan_polynomials(polys: Sequence | Mapping, variables: Sequence[str],
                     names: Sequence[str] | None = None) -> EvaluatorPlan:
    """Plan for arbitrary flint polynomials (``fmpz_mpoly``/``fmpq_mpoly``) in ``variables``."""
    if isinstance(polys, Mapping):
        if names is not None:
            raise InputError("give output names either as mapping keys or as names, not both")
        names, polys = list(polys.keys()), list(polys.values())
    polys = list(polys)
    if not polys:
        raise InputError("empty selection: no polynomials given")
    names = [f"p{k}" for k in range(len(polys))] if names is None else list(names)
    if len(names) != len(polys):
        raise InputError(f"{len(names)} names for {len(polys)} polynomials")
    if len(set(names)) != len(names):
        raise InputError("repeated output names")
    for name in names:
        _check_function_name(name, "output name")
    variables = tuple(variables)
    bad = [v for v in variables if not is_identifier(v)]
    if bad or len(set(variables)) != len(variables):
        raise InputError(f"variables must be distinct identifiers: {bad or variables}")
    term_sets, dens = [], []
    for name, p in zip(names, polys, strict=True):
        try:
            terms, den = integer_terms(p, p.context().names(), variables)
        except ValueError as exc:
            raise InputError(f"polynomial {name}: {exc}") from exc
        term_sets.append(terms)
        dens.append(den)
    program = build_program(term_sets, dens, len(variables))
    outputs = tuple(OutputInfo(n, terms=len(t)) for n, t in zip(names, term_sets, strict=True))
    return EvaluatorPlan("polynomials", (), variables, outputs, program, (), naive_cost(term_sets))


__all__ = ["BACKENDS", "EvaluatorPlan", "OutputInfo", "plan_catalog", "plan_polynomials"]
