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
"""

from __future__ import annotations

import builtins
import hashlib
import importlib.util
import keyword
import os
import re
import shutil
import tempfile
import threading
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from bracketalg import __version__
from bracketalg.algebra.polynomials import is_identifier
from bracketalg.errors import InputError, SchemaError
from bracketalg.evaluators.optimize import (
    OpCount,
    Program,
    absolute_program,
    build_program,
    gamma,
    integer_terms,
    naive_cost,
)
from bracketalg.fileio import atomic_write_bytes, atomic_write_text
from bracketalg.invariants.catalog import Catalog, invariant_ids, read_catalog
from bracketalg.invariants.forms import FORM_KINDS

BACKENDS = ("numpy", "numba", "c")
NUMPY_BLOCK = 4096  # rows per block: amortises numpy call overhead, temporaries stay in L2
NUMBA_BLOCK = 512  # rows per block of the numba kernels
C_CHUNK = 2000  # statements per C function
C_LANES = 8  # rows per C vector statement (AVX-512 width; narrower targets split it)
# Never -ffast-math: reassociation would void the error bound; contraction into FMA is fine.
C_FLAGS = ("-O2", "-march=native", "-ffp-contract=fast", "-fno-math-errno", "-shared", "-fPIC")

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


# --- rendering --------------------------------------------------------------------------------

def _literal(c: int) -> str:
    try:
        return repr(float(c))
    except OverflowError as exc:
        raise InputError(f"integer coefficient {c} exceeds the float64 range") from exc


def _operand(prog: Program, i: int) -> str:
    """An op's value in scalar/vector code: a literal for constants, else its temporary."""
    op = prog.ops[i]
    return _literal(op[1]) if op[0] == "const" else f"t{i}"


def _expression(prog: Program, i: int, load: str) -> str:
    """Right-hand side of op ``i`` (``load`` formats an input column ``{v}``)."""
    op = prog.ops[i]
    if op[0] == "var":
        return load.format(v=op[1])
    sym = {"add": "+", "sub": "-", "mul": "*"}[op[0]]
    return f"{_operand(prog, op[1])} {sym} {_operand(prog, op[2])}"


def _kernel_numba(fname: str, prog: Program, outs: Sequence[int]) -> list[str]:
    """Blocks of NUMBA_BLOCK rows: transposed in cache, then a scalar loop over contiguous
    columns that LLVM vectorises across rows (FMA contraction allowed, no reassociation)."""
    nout = len(outs)
    lines = ["@numba.njit(fastmath={'contract'}, error_model='numpy', cache=_CACHE)",
             f"def {fname}(C):",
             "    n, nc = C.shape",
             f"    O = np.empty((n, {nout}))",
             f"    X = np.empty((nc, {NUMBA_BLOCK}))",
             f"    Y = np.empty(({nout}, {NUMBA_BLOCK}))",
             f"    for lo in range(0, n, {NUMBA_BLOCK}):",
             f"        m = min({NUMBA_BLOCK}, n - lo)",
             "        for i in range(m):",
             "            for v in range(nc):",
             "                X[v, i] = C[lo + i, v]",
             "        for i in range(m):"]
    for i in prog.live_ops(outs):
        if prog.ops[i][0] != "const":
            lines.append(f"            t{i} = {_expression(prog, i, 'X[{v}, i]')}")
    for j, k in enumerate(outs):
        den = prog.denominators[k]
        val = _operand(prog, prog.outputs[k]) + (f" / {_literal(den)}" if den != 1 else "")
        lines.append(f"            Y[{j}, i] = {val}")
    tail = ["        for i in range(m):", f"            for j in range({nout}):",
            "                O[lo + i, j] = Y[j, i]", "    return O", ""]
    return lines + tail


_C_PRELUDE = f"""#include <stdlib.h>
#include <string.h>
/* GCC/Clang vector extension: every statement works on LANES consecutive rows at once. */
#define LANES {C_LANES}
typedef double vd __attribute__((vector_size(LANES * sizeof(double))));
/* ld/st move one column of a block of LANES rows (row stride NC inputs, NO outputs). */
#define ld(p) ld_((p), NC)
#define st(p, v) st_((p), NO, (v))
static inline vd ld_(const double *p, long stride)
{{
    vd v;
    for (int l = 0; l < LANES; ++l) v[l] = p[l * stride];
    return v;
}}
static inline void st_(double *p, long stride, vd v)
{{
    for (int l = 0; l < LANES; ++l) p[l * stride] = v[l];
}}
"""


def _kernel_c(fname: str, prog: Program, outs: Sequence[int], group: str, nc: int) -> list[str]:
    """One kernel, compiled only when ``BRACKETALG_<GROUP>`` is defined (built on first use).

    Row-major X (n x NC) and O (n x NO); a last partial block goes through a padded copy.  The
    statements are split into functions of C_CHUNK statements (compile time grows faster than
    linearly with function size); values crossing a split go through the scratch array S."""
    no = len(outs)
    live = [i for i in prog.live_ops(outs) if prog.ops[i][0] != "const"]
    chunk_of = {i: pos // C_CHUNK for pos, i in enumerate(live)}
    nchunks = max(chunk_of.values(), default=0) + 1
    spill: dict[int, int] = {}
    uses: list[list[int]] = [[] for _ in range(nchunks)]
    for i in live:
        op = prog.ops[i]
        if op[0] in ("add", "sub", "mul"):
            uses[chunk_of[i]] += [x for x in op[1:] if prog.ops[x][0] != "const"]
    out_nodes = [prog.outputs[k] for k in outs if prog.ops[prog.outputs[k]][0] != "const"]
    uses[nchunks - 1] += out_nodes
    for c, used in enumerate(uses):
        for x in used:
            if chunk_of[x] < c and x not in spill:
                spill[x] = len(spill)

    bodies: list[list[str]] = [[] for _ in range(nchunks)]
    for c, used in enumerate(uses):
        for x in dict.fromkeys(used):
            if chunk_of[x] < c:
                bodies[c].append(f"const vd t{x} = S[{spill[x]}];")
    for i in live:
        body = bodies[chunk_of[i]]
        body.append(f"const vd t{i} = {_expression(prog, i, 'ld(X + {v})')};")
        if i in spill:
            body.append(f"S[{spill[i]}] = t{i};")
    for j, k in enumerate(outs):
        node, den = prog.outputs[k], prog.denominators[k]
        val = _operand(prog, node)
        if prog.ops[node][0] == "const":
            val = f"((vd){{}} + {val})"
        if den != 1:
            val = f"{val} / {_literal(den)}"
        bodies[-1].append(f"st(O + {j}, {val});")
    sig = "(const double *restrict X, double *restrict O, vd *restrict S)"
    lines = [f"#ifdef BRACKETALG_{group.upper()}", f"#define NC {nc}", f"#define NO {no}"]
    for c, body in enumerate(bodies):
        lines += [f"static __attribute__((noinline)) void {fname}_{c}{sig}", "{"]
        lines += ["    " + t for t in body] + ["}", ""]
    lines += [f"static void {fname}_block{sig}", "{"]
    lines += [f"    {fname}_{c}(X, O, S);" for c in range(nchunks)] + ["}", ""]
    lines += [f"void {fname}(const double *restrict X, long n, double *restrict O)", "{",
              f"    vd *S = aligned_alloc(sizeof(vd), sizeof(vd) * {max(len(spill), 1)});",
              "    long i = 0;",
              f"    for (; i + LANES <= n; i += LANES) {fname}_block(X + i * NC, O + i * NO, S);",
              "    if (i < n) {",
              "        double xb[LANES * NC] = {0}, ob[LANES * NO];",
              "        memcpy(xb, X + i * NC, (size_t)(n - i) * NC * sizeof(double));",
              f"        {fname}_block(xb, ob, S);",
              "        memcpy(O + i * NO, ob, (size_t)(n - i) * NO * sizeof(double));",
              "    }", "    free(S);", "}", "#undef NC", "#undef NO", "#endif", ""]
    return lines


def _group(kernel: str) -> str:
    """The C library a kernel belongs to: the main one is built at import, others on demand."""
    return "main" if kernel in ("_k_all", "_k_absin") else kernel.lstrip("_").replace("k_", "k")


def _kernels(plan: EvaluatorPlan) -> list[tuple[str, Program, tuple[int, ...]]]:
    """(kernel name, program, output positions): all, bounds, absolute inputs, one per output."""
    prog, mprog = plan.program, absolute_program(plan.program)
    sel = tuple(range(len(plan.outputs)))
    out = [("_k_all", prog, sel), ("_k_bound", mprog, sel)]
    need = tuple(sorted({p for _, fs in plan.absolute for p, _ in fs}))
    if plan.absolute:
        out.append(("_k_absin", prog, need))
    if len(sel) > 1:
        out += [(f"_k_{k}", prog, (k,)) for k in sel]
    return out


def _module_doc(plan: EvaluatorPlan, backend: str) -> list[str]:
    return [
        '"""Numeric evaluator of the ' + plan.title + '.',
        "",
        f"Generated by bracketalg {__version__} (`bracketalg codegen`, backend {backend}); do not",
        "edit, regenerate.  Provenance: SCHEMA, FORM, GROUP, CATALOG_SHA256 below.",
        "",
        "``evaluate(C)`` takes float64 coefficient rows, shape (N, len(COEFFICIENTS)), and returns",
        "shape (N, len(INVARIANTS)); the invariant functions return shape (N,).",
        "",
        "Accuracy: for invariant k, |evaluate(C)[:, k] - exact| <= error_bound(C)[:, k] =",
        "GAMMA[k] * M_k(C), M_k being the same straight-line program run on |C| with absolute",
        "constants and no subtractions (GAMMA[k] = g(1+g), g = d u/(1 - d u), d the rounding",
        "depth, u = 2**-53; no overflow or underflow).  The relative error is at most GAMMA[k]",
        "times the condition number M_k/|I_k|; ``evaluate(C, check=True)`` also returns a mask of",
        "the entries whose bound exceeds rtol*|value| (results dominated by cancellation), and",
        "``evaluate(C, refine=True, rtol=1e-13)`` recomputes their rows exactly (integer",
        "arithmetic on the program _SLP, one final rounding): every entry then has relative",
        "error <= about rtol.",
        '"""',
        "",
    ]


def _constants(plan: EvaluatorPlan, backend: str) -> list[str]:
    lines = [f"{key} = {value!r}" for key, value in plan.provenance]
    outs = plan.outputs
    prog = plan.program
    gam = tuple(gamma(prog.depths[k]) for k in range(len(outs)))
    lines += [
        f"BACKEND = {backend!r}",
        f"GENERATOR = {'bracketalg ' + __version__!r}",
        f"COEFFICIENTS = {plan.coefficients!r}",
        f"INVARIANTS = {tuple(o.name for o in outs)!r}",
        f"ABSOLUTE = {tuple(a for a, _ in plan.absolute)!r}",
        f"DEGREES = {dict((o.name, o.degree) for o in outs if o.degree is not None)!r}",
        f"WEIGHTS = {dict((o.name, o.weight) for o in outs if o.weight is not None)!r}",
        f"GAMMA = {gam!r}",
        f"OPS_BEFORE = {{'mul': {plan.before.mul}, 'add': {plan.before.add}}}",
        f"OPS_AFTER = {{'mul': {plan.after.mul}, 'add': {plan.after.add}}}",
        f"BLOCK = {NUMPY_BLOCK}",
        "",
    ]
    return lines


_NUMPY_RUNTIME = '''

def _schedule(nodes):
    """The ops of _SLP that ``nodes`` need, in order, as (kind, a, b, slot) with operand
    references (0, column) / (1, integer) / (2, slot); temporaries share BLOCK-row buffers
    (a slot is reused once its value is dead).  Output j is copied out when computed."""
    key = tuple(nodes)
    if key in _SCHEDULES:
        return _SCHEDULES[key]
    need = [False] * len(_SLP)
    for node in nodes:
        need[node] = True
    for i in range(len(_SLP) - 1, -1, -1):
        if need[i] and _SLP[i][0] >= 2:
            need[_SLP[i][1]] = need[_SLP[i][2]] = True
    last = {}
    for i, (kind, a, b) in enumerate(_SLP):
        if need[i] and kind >= 2:
            last[a] = last[b] = i
    outputs = {}
    for j, node in enumerate(nodes):
        outputs.setdefault(node, []).append(j)
    slot, free, steps, nslots = {}, [], [], 0

    def ref(i):
        kind, a, _ = _SLP[i]
        return (kind, a) if kind < 2 else (2, slot[i])

    for node, js in outputs.items():
        if _SLP[node][0] < 2:
            steps += [(-1, ref(node), j, None) for j in js]
    for i, (kind, a, b) in enumerate(_SLP):
        if not need[i] or kind < 2:
            continue
        ra, rb = ref(a), ref(b)
        for x in {a, b}:
            if last.get(x) == i and x in slot:
                free.append(slot[x])
        if free:
            slot[i] = free.pop()
        else:
            slot[i], nslots = nslots, nslots + 1
        steps.append((kind, ra, rb, slot[i]))
        steps += [(-1, (2, slot[i]), j, None) for j in outputs.get(i, ())]
        if i not in last:
            free.append(slot[i])
    _SCHEDULES[key] = steps, nslots
    return steps, nslots


def _kernel(nodes, dens, bound=False):
    """Evaluate rows C (N x len(COEFFICIENTS)) block by block; ``bound``: the program of M
    (absolute constants, sub -> add) -- the caller passes |C|."""
    def kernel(C):
        steps, nslots = _schedule(nodes)
        n, nout = C.shape[0], len(nodes)
        O = np.empty((n, nout))
        XB = np.zeros((C.shape[1], BLOCK))
        YB = np.empty((nout, BLOCK))
        T = np.empty((max(nslots, 1), BLOCK))
        ufunc = (None, None, np.add, np.add if bound else np.subtract, np.multiply)

        def operand(r):
            kind, v = r
            if kind == 0:
                return XB[v]
            if kind == 1:
                return float(abs(v) if bound else v)
            return T[v]

        ops = []
        for kind, ra, rb, out in steps:
            if kind < 0:  # output rb = value ra / denominator
                ops.append((np.divide, operand(ra), float(dens[rb]), YB[rb]))
            else:
                ops.append((ufunc[kind], operand(ra), operand(rb), T[out]))
        for lo in range(0, n, BLOCK):
            hi = min(lo + BLOCK, n)
            XB[:, :hi - lo] = C[lo:hi].T  # a block transposes in cache
            for f, a, b, out in ops:
                f(a, b, out)
            O[lo:hi] = YB[:, :hi - lo].T
        return O
    return kernel


_SCHEDULES = {}
_k_all = _kernel(_OUT, _DEN)
_k_bound = _kernel(_OUT, _DEN, bound=True)
_k_absin = _kernel(_ABS_OUT, _ABS_DEN)
'''

_API = '''

def _rows(C):
    C = np.ascontiguousarray(C, dtype=np.float64)
    if C.ndim != 2 or C.shape[1] != len(COEFFICIENTS):
        raise ValueError(f"expected rows of shape (N, {len(COEFFICIENTS)}), got {C.shape}")
    return C


def evaluate(C, check=False, rtol=1e-8, refine=False):
    """All invariants, shape (N, len(INVARIANTS)).

    ``check=True`` also returns a boolean mask of the entries whose error bound exceeds
    ``rtol * |value|`` (dominated by cancellation); ``refine=True`` recomputes the rows of those
    entries exactly (pure-Python integers) and rounds them once, so that every returned entry
    has relative error at most about ``rtol`` (e.g. ``refine=True, rtol=1e-13``)."""
    X = _rows(C)
    values = _k_all(X)
    if not (check or refine):
        return values
    flags = _bound(X) > rtol * np.abs(values)
    if refine:
        for i in np.flatnonzero(flags.any(axis=1)):
            values[i] = _exact_row(X[i])
    return (values, flags) if check else values


def _exact_row(row):
    """The selected invariants at one row, exactly, correctly rounded to float64.

    Runs the straight-line program _SLP on dyadic numbers (m, k) = m * 2**k."""
    val = []
    for kind, a, b in _SLP:
        if kind == 0:
            p, q = float(row[a]).as_integer_ratio()
            val.append((p, 1 - q.bit_length()))
        elif kind == 1:
            val.append((a, 0))
        elif kind == 4:
            (m1, k1), (m2, k2) = val[a], val[b]
            val.append((m1 * m2, k1 + k2))
        else:
            (m1, k1), (m2, k2) = val[a], val[b]
            k = min(k1, k2)
            m1, m2 = m1 << (k1 - k), m2 << (k2 - k)
            val.append((m1 + m2 if kind == 2 else m1 - m2, k))
    out = []
    for node, den in zip(_OUT, _DEN):
        m, k = val[node]
        exact = Fraction(m * 2**k) if k >= 0 else Fraction(m, 2**-k)
        try:
            out.append(float(exact / den))
        except OverflowError:
            out.append(float("inf") if m > 0 else float("-inf"))
    return out


def _bound(X):
    return _k_bound(np.abs(X)) * np.asarray(GAMMA)


def error_bound(C):
    """Absolute forward error bounds of ``evaluate(C)``, shape (N, len(INVARIANTS))."""
    return _bound(_rows(C))


def absolute(C):
    """The absolute invariants ABSOLUTE (products of integer powers of invariants), shape
    (N, len(ABSOLUTE)); the relative error is at most sum_j |e_j| (rel_j + 2u) for factor
    relative errors rel_j (see ``error_bound``)."""
    X = _rows(C)
    n = X.shape[0]
    out = np.empty((n, len(ABSOLUTE)))
    if not ABSOLUTE:
        return out
    base = _k_absin(X)
    with np.errstate(divide="ignore", invalid="ignore"):
        for a, factors in enumerate(_ABS_FACTORS):
            value = np.ones(n)
            for col, e in factors:
                value *= base[:, col] ** e
            out[:, a] = value
    return out
'''


def _api(plan: EvaluatorPlan, numpy: bool = False) -> list[str]:
    need = sorted({p for _, fs in plan.absolute for p, _ in fs})
    col = {p: c for c, p in enumerate(need)}
    factors = tuple(tuple((col[p], e) for p, e in fs) for _, fs in plan.absolute)
    prog = plan.program
    code = {"var": 0, "const": 1, "add": 2, "sub": 3, "mul": 4}
    flat: list[int] = []
    for i, op in enumerate(prog.ops):
        if op[0] in ("var", "const"):
            flat += [code[op[0]], int(op[1]), 0]
        else:  # operands as backward distances: short numbers
            flat += [code[op[0]], i - op[1], i - op[2]]
    sel = range(len(plan.outputs))
    lines = [f"_ABS_NEED = {tuple(need)!r}", f"_ABS_FACTORS = {factors!r}", "", "",
             "def _decode(data):",
             '    """The program: (kind, a, b) with kind 0 input column a, 1 integer a, 2 add,',
             '    3 sub, 4 mul of the earlier entries a, b (stored as backward distances)."""',
             "    ops = []",
             "    for i in range(0, len(data), 3):",
             "        kind, a, b = data[i:i + 3]",
             "        ops.append((kind, a, b) if kind < 2 else (kind, len(ops) - a, len(ops) - b))",
             "    return tuple(ops)", "", "",
             f"_SLP = _decode(({','.join(map(str, flat))},))",
             f"_OUT = {tuple(prog.outputs[k] for k in sel)!r}",
             f"_DEN = {tuple(prog.denominators[k] for k in sel)!r}",
             f"_ABS_OUT = {tuple(prog.outputs[k] for k in need)!r}",
             f"_ABS_DEN = {tuple(prog.denominators[k] for k in need)!r}"]
    if numpy:
        lines += _NUMPY_RUNTIME.splitlines()
    lines += _API.splitlines()
    multi = len(plan.outputs) > 1
    for k, o in enumerate(plan.outputs):
        kernel = f"_k_{k}" if multi else "_k_all"
        if numpy and multi:
            lines.append(f"{kernel} = _kernel(_OUT[{k}:{k + 1}], _DEN[{k}:{k + 1}])")
        facts = []
        if o.degree is not None:
            facts.append(f"degree {o.degree}")
        if o.weight is not None:
            facts.append(f"weight {o.weight}")
        if o.symbol:
            facts.append(f"bracket symbol {o.symbol}")
        facts.append(f"{o.terms} terms")
        lines += ["", "",
                  f"def {o.name}(C):",
                  f'    """Invariant {o.name}: {", ".join(facts)}; shape (N,)."""',
                  f"    return {kernel}(_rows(C))[:, 0]"]
    return lines + [""]


_C_LOADER = '''
_C_SHA256 = {sha!r}
_CFLAGS = {flags!r}
_FUNCTIONS = {{}}


def _private_dir():
    """A per-user cache folder that nobody else can write (a shared one could hold a planted
    library)."""
    d = Path(tempfile.gettempdir()) / f"bracketalg-codegen-{{os.getuid()}}"
    d.mkdir(mode=0o700, exist_ok=True)
    st = d.stat()
    if st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise ImportError(f"{{d}} is not private to this user: remove it")
    return d


def _library(group):
    """Load (building with ``$CC``, default cc, when needed) one group of kernels of
    ``<module>.c``; the shared library goes beside the module, else to the temporary folder."""
    src = Path(__file__).with_suffix(".c")
    try:
        text = src.read_bytes()
    except OSError as exc:
        raise ImportError(f"C evaluator source {{src}} is missing") from exc
    if hashlib.sha256(text).hexdigest() != _C_SHA256:
        raise ImportError(f"{{src}} does not match this loader (regenerate both)")
    name = f"bracketalg_{{_C_SHA256[:20]}}_{{group}}.so"
    places = [src.parent / name, _private_dir() / name]
    for lib in places:
        if lib.exists():
            return ctypes.CDLL(str(lib))
    cc = os.environ.get("CC", "cc")
    errors = []
    for lib in places:
        tmp = lib.with_name(f".{{lib.name}}.{{os.getpid()}}.tmp")
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
            subprocess.run([cc, *_CFLAGS, f"-DBRACKETALG_{{group.upper()}}", str(src), "-o",
                            str(tmp)], check=True, capture_output=True, text=True)
            os.replace(tmp, lib)
            return ctypes.CDLL(str(lib))
        except (OSError, subprocess.CalledProcessError) as exc:
            errors.append(str(getattr(exc, "stderr", "") or exc)[-2000:])
    raise ImportError(f"cannot build {{src}} with {{cc!r}}: " + "; ".join(errors))


def _bind(name, group, nout):
    def kernel(X):
        fn = _FUNCTIONS.get(name)
        if fn is None:
            fn = getattr(_library(group), name)
            fn.restype = None
            fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p]
            _FUNCTIONS[name] = fn
        O = np.empty((X.shape[0], nout))
        fn(X.ctypes.data, X.shape[0], O.ctypes.data)
        return O
    return kernel


_library("main")
'''


def render(plan: EvaluatorPlan, backend: str = "numpy") -> dict[str, str]:
    """The generated files: ``{"py": module text}`` plus ``"c"`` for the C backend."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    kernels = _kernels(plan)
    lines = _module_doc(plan, backend)
    files: dict[str, str] = {}
    if backend == "numpy":
        lines += ["from fractions import Fraction", "", "import numpy as np", "", ""]
        lines += _constants(plan, backend) + _api(plan, numpy=True)
    elif backend == "numba":
        lines += ["from fractions import Fraction", "", "import numba", "import numpy as np", "",
                  ""] + _constants(plan, backend)
        lines += ["_CACHE = __file__.endswith('.py') and not __file__.startswith('<')", ""]
        for name, prog, outs in kernels:
            lines += [""] + _kernel_numba(name, prog, outs)
        lines += _api(plan)
    else:
        csrc = [f"/* Kernels of the {plan.title}; generated by bracketalg {__version__}. */",
                "/* X: input rows (n x NC); O: output rows (n x NO). */",
                _C_PRELUDE]
        for name, prog, outs in kernels:
            csrc += _kernel_c(name.lstrip("_"), prog, outs, _group(name), len(plan.coefficients))
        files["c"] = "\n".join(csrc)
        sha = hashlib.sha256(files["c"].encode()).hexdigest()
        lines += ["import ctypes", "import hashlib", "import os", "import subprocess",
                  "import tempfile", "from fractions import Fraction", "from pathlib import Path",
                  "", "import numpy as np", "", ""]
        lines += _constants(plan, backend)
        lines += _C_LOADER.format(sha=sha, flags=C_FLAGS).splitlines()
        for name, _, outs in kernels:
            lines.append(f"{name} = _bind({name.lstrip('_')!r}, {_group(name)!r}, {len(outs)})")
        lines += [""] + _api(plan)
    files["py"] = "\n".join(lines)
    return files


# --- public entry points ----------------------------------------------------------------------

def _as_catalog(catalog_or_path: Catalog | str | os.PathLike) -> Catalog:
    if isinstance(catalog_or_path, Catalog):
        return catalog_or_path
    return read_catalog(catalog_or_path)


def generate_source(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                    ids: Sequence[str] | None = None, absolute: bool = False) -> str:
    """Text of the standalone evaluator module of ``catalog`` (for ``c``, the loader; see
    :func:`generate_files`)."""
    return generate_files(catalog, backend, ids, absolute)["py"]


def generate_files(catalog: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False) -> dict[str, str]:
    """``{"py": module, "c": kernels (C backend only)}`` for ``catalog``."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return render(plan_catalog(_as_catalog(catalog), ids, absolute), backend)


def write_evaluator(catalog: Catalog | str | os.PathLike, output: str | os.PathLike,
                    backend: str = "numpy", ids: Sequence[str] | None = None,
                    absolute: bool = False) -> list[Path]:
    """Write the evaluator module of ``catalog`` to ``output`` (see :func:`write_plan`)."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    return write_plan(plan_catalog(_as_catalog(catalog), ids, absolute), output, backend)


def write_plan(plan: EvaluatorPlan, output: str | os.PathLike,
               backend: str = "numpy") -> list[Path]:
    """Write ``output`` (``.py``; the C backend also writes the ``.c`` beside it and builds it
    when a compiler is present).  Everything is generated before anything is written."""
    output = Path(output)
    if output.suffix != ".py":
        raise InputError(f"output {output} must be a .py file")
    files = render(plan, backend)
    written = []
    if "c" in files:
        written.append(atomic_write_text(output.with_suffix(".c"), files["c"]))
    written.append(atomic_write_text(output, files["py"]))
    if "c" in files and shutil.which(os.environ.get("CC", "cc")):
        _import_file(output)  # builds the main shared library next to the module
    return written


def _import_file(path: Path) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("_bracketalg_written_evaluator", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cache_dir() -> Path:
    """Per-user cache folder (mode 0700, owner checked) for C sources built in memory."""
    d = Path(tempfile.gettempdir()) / f"bracketalg-codegen-{os.getuid()}"
    d.mkdir(mode=0o700, exist_ok=True)
    st = d.stat()
    if st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise OSError(f"{d} is not private to this user: remove it")
    return d


def module_from_files(files: Mapping[str, str],
                      name: str = "bracketalg_evaluator") -> types.ModuleType:
    """Execute generated files as an in-memory module.  The C backend needs its ``.c`` on disk
    to compile: it goes to a per-content cache folder in the temporary directory."""
    module = types.ModuleType(name)
    if "c" in files:
        key = hashlib.sha256(files["c"].encode()).hexdigest()[:20]
        cpath = _cache_dir() / f"{key}.c"
        if not cpath.exists():
            atomic_write_bytes(cpath, files["c"].encode())
        module.__file__ = str(cpath.with_suffix(".py"))
    else:
        module.__file__ = f"<{name}>"
    code = compile(files["py"], module.__file__, "exec")
    exec(code, module.__dict__)  # our own generated text, built from validated values only
    return module


_CACHE: dict[tuple, types.ModuleType] = {}
_CACHE_LOCK = threading.Lock()


def load_evaluator(catalog_or_path: Catalog | str | os.PathLike, backend: str = "numpy",
                   ids: Sequence[str] | None = None, absolute: bool = False) -> types.ModuleType:
    """The evaluator module of a catalog, built in memory (cached by catalog digest, backend and
    selection); same interface as the written module."""
    catalog = _as_catalog(catalog_or_path)
    key = (catalog.digest(), backend, None if ids is None else tuple(ids), bool(absolute))
    with _CACHE_LOCK:
        if key not in _CACHE:
            files = generate_files(catalog, backend, ids, absolute)
            _CACHE[key] = module_from_files(files, f"bracketalg_eval_{key[0][:12]}_{backend}")
        return _CACHE[key]


@dataclass(frozen=True, eq=False)
class CompiledPolynomials:
    """A vectorised evaluator of several polynomials: ``f(X)`` maps (N, len(variables)) float64
    rows to (N, len(names)).  ``f(X, check=True)`` also returns the cancellation mask,
    ``f(X, refine=True, rtol=...)`` recomputes flagged rows exactly, and :meth:`error_bound`
    gives the forward error bounds (see the module docstring)."""

    module: types.ModuleType
    plan: EvaluatorPlan

    @property
    def names(self) -> tuple[str, ...]:
        return self.module.INVARIANTS

    @property
    def variables(self) -> tuple[str, ...]:
        return self.module.COEFFICIENTS

    def __call__(self, X, check: bool = False, rtol: float = 1e-8, refine: bool = False):
        return self.module.evaluate(X, check=check, rtol=rtol, refine=refine)

    def error_bound(self, X):
        return self.module.error_bound(X)


def compile_polynomials(polys: Sequence | Mapping, variables: Sequence[str],
                        names: Sequence[str] | None = None,
                        backend: str = "numpy") -> Callable:
    """Compile flint polynomials (a sequence, or a mapping name → polynomial) into a vectorised
    float64 evaluator whose columns are ``variables`` (see :class:`CompiledPolynomials`)."""
    plan = plan_polynomials(polys, variables, names)
    files = render(plan, backend)
    return CompiledPolynomials(module_from_files(files, "bracketalg_compiled"), plan)


__all__ = [
    "BACKENDS", "CompiledPolynomials", "EvaluatorPlan", "compile_polynomials", "generate_files",
    "generate_source", "load_evaluator", "module_from_files", "plan_catalog", "plan_polynomials",
    "render", "write_evaluator", "write_plan",
]
