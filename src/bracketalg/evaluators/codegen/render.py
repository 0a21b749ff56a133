"""Rendering a plan as source text: numba and C kernels of the program, module constants and
docstring, the embedded program data, and the files of each backend."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence

from bracketalg import __version__
from bracketalg.errors import InputError
from bracketalg.evaluators.codegen.plan import BACKENDS, EvaluatorPlan
from bracketalg.evaluators.codegen.templates import (
    _API,
    _C_LOADER,
    _C_PRELUDE,
    _NUMPY_RUNTIME,
    C_CHUNK,
    C_FLAGS,
    NUMBA_BLOCK,
    NUMPY_BLOCK,
)
from bracketalg.evaluators.optimize import (
    Program,
    absolute_program,
    gamma,
)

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



__all__ = ["render"]
