"""Rendering a plan as source text: numba and C kernels of the program (values, or values and
their running error bound in one pass), module constants and docstring, the embedded program
data, and the files of each backend.

C kernels are split into functions of C_CHUNK statements, grouped into translation units of
C_PART statements (``#ifdef BRACKETALG_<GROUP>_<PART>``) that the loader compiles in parallel
and links into one shared library per group, cached by the source's content hash."""

from __future__ import annotations

import hashlib
import math
import re
from collections.abc import Callable, Sequence

from bracketalg import __version__
from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.evaluators.codegen.plan import BACKENDS, EvaluatorPlan
from bracketalg.evaluators.codegen.templates import (
    _API_CHECKED,
    _API_COMMON,
    _API_UNCHECKED,
    _C_DD,
    _C_INTERP,
    _C_LOADER,
    _C_PRELUDE,
    _C_RUNTIME,
    _NUMBA_BINDER,
    _NUMPY_RUNTIME,
    C_FLAGS,
    C_INTERPRET,
    C_LANES,
    C_LARGE,
    C_OPT_LARGE,
    C_OPT_SMALL,
    C_PART,
    DD_COMPILE_ROWS,
    NUMBA_BLOCK,
    NUMBA_MAX_STATEMENTS,
    NUMPY_BLOCK,
    PARALLEL_MIN_ROWS,
    RTOL,
)
from bracketalg.evaluators.optimize import (
    UNIT_ROUNDOFF,
    Program,
    absolute_program,
    gamma,
)

C_CHUNK = 2000  # statements per C function (compile time grows faster than linearly in it)
DD_COMPILE_MAX = 5000  # operations of a program whose refinement gets a compiled dd kernel
DD_UNIT = 8 * UNIT_ROUNDOFF**2  # error of one double-double operation (see _dd_rows)
DD_COPIES = 2  # row blocks interleaved statement by statement in the compiled dd kernel
_DD_LETTERS = "hlpeqstuvwxyz"  # the dd kernel's variables: high, low part, temporaries

# A kernel: (name, program, output positions, per-output bound factors or None).  A fused
# kernel (factors given) returns values and error bounds from one pass over the rows.
Kernel = tuple[str, Program, tuple[int, ...], "tuple[float, ...] | None"]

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



def _magnitude(prog: Program, i: int) -> str:
    """Operand ``i`` in the magnitude program: ``|c|`` for constants, else ``m{i}``."""
    op = prog.ops[i]
    return _literal(abs(op[1])) if op[0] == "const" else f"m{i}"


def _magnitudes(prog: Program, outs: Sequence[int]) -> dict[int, str]:
    """The running bound statements of a fused kernel: ``{op: right-hand side}`` for the ops
    whose magnitude ``M`` the outputs ``outs`` need, in program order.

    A *pure product* (an input, a constant, or a product of pure products) has no
    subtraction below it, so its magnitude computed in floating point is exactly ``|value|``
    (rounding is symmetric: ``fl(|a||b|) = |fl(ab)|``): it costs an ``abs`` (a bit mask, on
    any floating-point pipe) instead of a multiplication, and nothing when it is a square or
    a product of squares and positive constants (its computed value is then ``+0`` or
    positive: rounding keeps the sign, ``fl(a·a) ≥ 0``, also for ``a = -0``).  Sums and the
    other products follow the magnitude program (``M_a + M_b`` for add and sub, ``M_a M_b``
    for mul)."""
    pure = [False] * len(prog.ops)
    nonneg = [False] * len(prog.ops)  # a pure product whose computed value is never negative
    for i in prog.live_ops(outs):
        op = prog.ops[i]
        pure[i] = op[0] in ("var", "const") or (op[0] == "mul" and pure[op[1]] and pure[op[2]])
        if op[0] == "const":
            nonneg[i] = op[1] > 0  # (0 times a negative value is -0)
        elif op[0] == "mul" and pure[i]:
            nonneg[i] = op[1] == op[2] or (nonneg[op[1]] and nonneg[op[2]])
    need = [False] * len(prog.ops)
    for k in outs:
        need[prog.outputs[k]] = True
    for i in range(len(prog.ops) - 1, -1, -1):
        if need[i] and not pure[i]:
            need[prog.ops[i][1]] = need[prog.ops[i][2]] = True
    out = {}
    for i, op in enumerate(prog.ops):
        if not need[i] or op[0] == "const":
            continue
        if nonneg[i]:  # a square or a product of squares and positive constants
            out[i] = f"t{i}"
        elif pure[i]:
            out[i] = f"abs(t{i})"
        else:
            sym = "*" if op[0] == "mul" else "+"
            out[i] = f"{_magnitude(prog, op[1])} {sym} {_magnitude(prog, op[2])}"
    return out


def _bound_factors(prog: Program, outs: Sequence[int]) -> tuple[float, ...]:
    """Per output: ``GAMMA[k] / den_k`` rounded up (the fused kernels' bound is ``m * c``)."""
    return tuple(math.nextafter(gamma(prog.depths[k]) / prog.denominators[k], math.inf)
                 for k in outs)


def _dd_ratio(prog: Program, k: int) -> float:
    """Factor turning the float64 bound of output ``k`` into its double-double bound: the
    double-double depth counts one more rounding (an integer constant beyond 106 bits)."""
    d = prog.depths[k]
    if d == 0:  # an exact output: its bound is 0
        return 1.0
    g = d * UNIT_ROUNDOFF / (1 - d * UNIT_ROUNDOFF)
    gdd = (d + 1) * DD_UNIT / (1 - (d + 1) * DD_UNIT)
    return math.nextafter(gdd / g * (1 + 4 * UNIT_ROUNDOFF), math.inf)


def _kernel_numba(kernel: Kernel) -> list[str]:
    """A serial block function over NUMBA_BLOCK rows (transposed in cache, then a scalar loop
    over contiguous columns that LLVM vectorises across rows; FMA contraction allowed, no
    reassociation; a fused kernel also computes the bounds) and a small ``prange`` driver over
    the blocks (only the driver goes through numba's parallel passes)."""
    fname, prog, outs, factors = kernel
    name = fname.lstrip("_")
    nout = len(outs)
    fused = factors is not None
    extra = ", B, Z" if fused else ""
    lines = ["@numba.njit(fastmath={'contract'}, error_model='numpy', cache=_CACHE)",
             f"def _b{name}(C, lo, cnt, O, X, Y{extra}):",
             "    nc = C.shape[1]",
             "    for i in range(cnt):",
             "        for v in range(nc):",
             "            X[v, i] = C[lo + i, v]",
             "    for i in range(cnt):"]
    mags = _magnitudes(prog, outs) if fused else {}
    for i in prog.live_ops(outs):
        if prog.ops[i][0] != "const":
            lines.append(f"        t{i} = {_expression(prog, i, 'X[{v}, i]')}")
            if i in mags:
                lines.append(f"        m{i} = {mags[i]}")
    for j, k in enumerate(outs):
        node, den = prog.outputs[k], prog.denominators[k]
        val = _operand(prog, node) + (f" / {_literal(den)}" if den != 1 else "")
        lines.append(f"        Y[{j}, i] = {val}")
        if fused:
            lines.append(f"        Z[{j}, i] = {_magnitude(prog, node)} * {factors[j]!r}")
    lines += ["    for i in range(cnt):", f"        for j in range({nout}):",
              "            O[lo + i, j] = Y[j, i]"]
    if fused:
        lines.append("            B[lo + i, j] = Z[j, i]")
    lines += ["", "", "@numba.njit(cache=_CACHE, parallel=True)",
              f"def _n{name}(C):",
              "    n, nc = C.shape",
              f"    O = np.empty((n, {nout}))",
              f"    B = np.empty((n, {nout if fused else 0}))",
              f"    for blk in numba.prange((n + {NUMBA_BLOCK - 1}) // {NUMBA_BLOCK}):",
              f"        lo = blk * {NUMBA_BLOCK}",
              f"        X = np.empty((nc, {NUMBA_BLOCK}))",
              f"        Y = np.empty(({nout}, {NUMBA_BLOCK}))"]
    if fused:
        lines += [f"        Z = np.empty(({nout}, {NUMBA_BLOCK}))",
                  f"        _b{name}(C, lo, min({NUMBA_BLOCK}, n - lo), O, X, Y, B, Z)",
                  "    return O, B", ""]
    else:
        lines += [f"        _b{name}(C, lo, min({NUMBA_BLOCK}, n - lo), O, X, Y)",
                  "    return O", ""]
    return lines


# A constant operand of a kernel statement, ``K(<literal>)``: :func:`_chunks` moves it to a
# table of full vectors beside its function, a writable (hidden) array so that the compiler
# takes it as a memory operand instead of broadcasting the scalar before every use (disc7:
# 648 broadcasts, 20 % of the instructions of the raw kernel; about 9 % of its time).
_KONST = re.compile(r"K\(([^()]*)\)")

_C_SIG = ("(const double *restrict X, double *restrict O, double *restrict B, "
          "vd *restrict S, vl *restrict F, double rt)")


def _chunks(fname: str, statements: Sequence[tuple[int, str, tuple[int, ...]]],
            stores: Sequence[tuple[str, Sequence[int]]], nc: int, no: int,
            names: Callable[[int], str]) -> tuple[list[tuple[int, list[str]]], int]:
    """Statements ``(key, right-hand side, keys used)`` as C functions ``fname_<c>`` of
    C_CHUNK statements (with their counts); ``names(key)`` is a statement's variable.  Values
    crossing a split go through the scratch array S.  ``stores`` (lines writing the outputs,
    with the keys they use) end the last function.  Returns the functions and the scratch
    size."""
    chunk_of = {key: pos // C_CHUNK for pos, (key, _, _) in enumerate(statements)}
    nchunks = (len(statements) - 1) // C_CHUNK + 1 if statements else 1
    spill: dict[int, int] = {}
    loads: list[dict[int, None]] = [{} for _ in range(nchunks)]
    if nchunks > 1:  # the keys each chunk takes from an earlier one
        for pos, (_, _, used) in enumerate(statements):
            c = pos // C_CHUNK
            for x in used:
                if chunk_of[x] < c:
                    loads[c][x] = None
        for _, used in stores:
            for x in used:
                if chunk_of[x] < nchunks - 1:
                    loads[-1][x] = None
        for c in range(nchunks):
            for x in loads[c]:
                spill.setdefault(x, len(spill))
    bodies: list[list[str]] = [[f"const vd {names(x)} = S[{spill[x]}];" for x in loads[c]]
                               for c in range(nchunks)]
    tables: list[dict[str, int]] = [{} for _ in range(nchunks)]

    def table(c: int) -> Callable[[re.Match], str]:
        def ref(m: re.Match) -> str:
            return f"{fname}_{c}_K[{tables[c].setdefault(m.group(1), len(tables[c]))}]"
        return ref

    for pos, (key, rhs, _) in enumerate(statements):
        c = pos // C_CHUNK
        body = bodies[c]
        body.append(f"const vd {names(key)} = {_KONST.sub(table(c), rhs)};")
        if key in spill:
            body.append(f"S[{spill[key]}] = {names(key)};")
    bodies[-1] += [line for line, _ in stores]
    functions = []
    for c, body in enumerate(bodies):
        head = [f"#define NC {nc}", f"#define NO {no}"]
        if tables[c]:
            splat = ", ".join("{" + ", ".join([x] * C_LANES) + "}" for x in tables[c])
            head.append(f"HIDDEN_DATA vd {fname}_{c}_K[{len(tables[c])}] = {{{splat}}};")
        functions.append((len(body), head + [f"HIDDEN void {fname}_{c}{_C_SIG}", "{"]
                          + ["    " + t for t in body] + ["}", "#undef NC", "#undef NO", ""]))
    return functions, len(spill)


def _c_statements(prog: Program, outs: Sequence[int], fused: bool, load: str
                  ) -> list[tuple[int, str, tuple[int, ...]]]:
    """The value statements of ``prog`` for ``outs`` (``load`` formats an input column
    ``{v}``), each followed, in a fused kernel, by its running bound (:func:`_magnitudes`):
    one pass, so the independent bound statements fill the pipeline beside the values.
    Keys: ``i`` for the value of op ``i`` (``t<i>``), ``len(ops) + i`` for its bound
    (``m<i>``)."""
    mags = _magnitudes(prog, outs) if fused else {}
    ops = prog.ops
    n = len(ops)
    sym = {"add": " + ", "sub": " - ", "mul": " * "}
    isconst = [op[0] == "const" for op in ops]
    out = []
    for i in prog.live_ops(outs):
        op = ops[i]
        kind = op[0]
        if kind == "const":
            continue
        if kind == "var":
            out.append((i, load.format(v=op[1]), ()))
        else:
            a, b = op[1], op[2]
            ta = f"K({_literal(ops[a][1])})" if isconst[a] else f"t{a}"
            tb = f"K({_literal(ops[b][1])})" if isconst[b] else f"t{b}"
            used = (a,) if isconst[b] else (b,) if isconst[a] else (a, b)
            out.append((i, ta + sym[kind] + tb, () if isconst[a] and isconst[b] else used))
        m = mags.get(i)
        if m is None:
            continue
        if m[0] == "a":  # abs(t<i>): a pure product
            out.append((n + i, f"vabs(t{i})", (i,)))
        elif m[0] == "t":  # a non-negative pure product: its own value (a register copy)
            out.append((n + i, m, (i,)))
        else:
            a, b = op[1], op[2]
            ma = f"K({_literal(abs(ops[a][1]))})" if isconst[a] else f"m{a}"
            mb = f"K({_literal(abs(ops[b][1]))})" if isconst[b] else f"m{b}"
            used = (n + a,) if isconst[b] else (n + b,) if isconst[a] else (n + a, n + b)
            out.append((n + i, ma + (" * " if kind == "mul" else " + ") + mb, used))
    return out


def _kernel_c(kernel: Kernel, nc: int) -> tuple[list[tuple[int, list[str]]], list[str]]:
    """One kernel as ``(functions, driver)``: the functions of its program (fused: values and
    running bounds in one pass, see :func:`_c_statements`), and the driver, which runs them on
    blocks of LANES rows in parallel (OpenMP; ``nthreads``) and returns the number of entries
    whose bound exceeds ``rtol`` times their value (a fused kernel; else 0), so that a call
    with none skips the acceptance test.

    Row-major X (n x NC), O and B (n x NO); a last partial block goes through a padded copy
    (its zero rows are never counted).  A fused kernel also writes the error bounds to B."""
    fname, prog, outs, factors = kernel
    fname = fname.lstrip("_")
    fused = factors is not None
    no = len(outs)
    stores: list[tuple[str, list[str]]] = []
    for j, k in enumerate(outs):
        node, den = prog.outputs[k], prog.denominators[k]
        const = prog.ops[node][0] == "const"
        val = f"((vd){{}} + {_operand(prog, node)})" if const else _operand(prog, node)
        val += f" / {_literal(den)}" if den != 1 else ""
        used = [] if const else [node]
        if not fused:
            stores.append((f"st(O + {j}, {val});", used))
            continue
        mag = f"((vd){{}} + {_magnitude(prog, node)})" if const else _magnitude(prog, node)
        stores.append((f"{{ const vd v = {val}, b = {mag} * {factors[j]!r}; st(O + {j}, v); "
                       f"st(B + {j}, b); *F += (vl)(b <= rt * vabs(v)) + 1; }}",
                       used + ([] if const else [len(prog.ops) + node])))
    statements = _c_statements(prog, outs, fused, "ld(X + {v})")
    nops = len(prog.ops)
    functions, nspill = _chunks(fname, statements, stores, nc, no,
                                lambda key: f"t{key}" if key < nops else f"m{key - nops}")
    names = [f"{fname}_{c}" for c in range(len(functions))]
    driver = [f"HIDDEN void {n}{_C_SIG};" for n in names]
    driver += [f"#define NC {nc}", f"#define NO {no}",
               f"static void {fname}_block{_C_SIG}", "{"]
    driver += [f"    {n}(X, O, B, S, F, rt);" for n in names] + ["}", ""]
    pad_b = ", bb[LANES * NO]" if fused else ""
    b_row = "B + i * NO" if fused else "B"
    driver += [
        f"static __attribute__((noinline)) void {fname}_range(const double *restrict X, "
        "long lo, long hi, long n, double *restrict O, double *restrict B, vd *restrict S, "
        "vl *restrict F, double rt)",
        "{",
        "    for (long k = lo; k < hi; ++k) {",
        "        long i = k * LANES;",
        "        if (i + LANES <= n) {",
        f"            {fname}_block(X + i * NC, O + i * NO, {b_row}, S, F, rt);",
        "        } else {",
        f"            double xb[LANES * NC] = {{0}}, ob[LANES * NO]{pad_b};",
        "            vl pad = {0};  /* the zero rows of the padding are not counted */",
        "            memcpy(xb, X + i * NC, (size_t)(n - i) * NC * sizeof(double));",
        f"            {fname}_block(xb, ob, {'bb' if fused else 'B'}, S, &pad, rt);",
        "            memcpy(O + i * NO, ob, (size_t)(n - i) * NO * sizeof(double));",
    ]
    if fused:
        driver += ["            memcpy(B + i * NO, bb, (size_t)(n - i) * NO * sizeof(double));",
                   "            for (long r = 0; r < (n - i) * NO; ++r)",
                   "                (*F)[0] += !(bb[r] <= rt * fabs(ob[r]));"]
    driver += [
        "        }", "    }", "}", "",
        f"long {fname}(const double *restrict X, long n, double *restrict O, "
        "double *restrict B, int nthreads, double rtol)",
        "{",
        "    long nblocks = (n + LANES - 1) / LANES, flagged = 0;",
        "    int team = nthreads > 1 ? nthreads : 1;",
        "    /* each thread runs a contiguous range of blocks through the serial loop */",
        "#pragma omp parallel num_threads(team) if (team > 1) reduction(+ : flagged)",
        "    {",
        "        int t = 0, T = 1;",
        "#ifdef _OPENMP",
        "        t = omp_get_thread_num();",
        "        T = omp_get_num_threads();",
        "#endif",
        "        vl F = {0};",
        f"        vd *S = aligned_alloc(sizeof(vd), sizeof(vd) * {max(nspill, 1)});",
        f"        {fname}_range(X, nblocks * t / T, nblocks * (t + 1) / T, n, O, B, S, &F, "
        "rtol);",
        "        free(S);",
        "        for (int l = 0; l < LANES; ++l) flagged += F[l];",
        "    }",
        "    (void)rtol;",
        "    return flagged;",
        "}", "#undef NC", "#undef NO", ""]
    return functions, driver


def _dd_statements(prog: Program, outs: Sequence[int], c: int, name: Callable[[int], str]
                   ) -> tuple[list[tuple[int, str, tuple[int, ...]]], list[tuple[str, list[int]]]]:
    """Copy ``c`` of the double-double program: its statements ``(key, right-hand side, keys
    used)`` and output stores, on the rows ``c * LANES ..`` of a block; a key is
    ``c * nkeys + kind * n + i`` (kind 0 the high part of op ``i``, 1 its low part, 2.. its
    temporaries), named by ``name``."""
    ops = prog.ops
    n = len(ops)
    base = c * len(_DD_LETTERS) * n
    xoff = f"{c} * LANES * NC + " if c else ""
    ooff = f"{c} * LANES * NO + " if c else ""
    zero: dict[int, bool] = {}
    hi: dict[int, str] = {}
    lo: dict[int, str] = {}
    stmts: list[tuple[int, str, tuple[int, ...]]] = []

    def emit(kind: int, i: int, rhs: str, used: Sequence[int]) -> str:
        key = base + kind * n + i
        stmts.append((key, rhs, tuple(base + u for u in used)))
        return name(key)

    def parts(x: int) -> tuple[str, str, list[int], list[int]]:
        h = hi[x]
        lw = lo.get(x, "0.0")
        var = ops[x][0] != "const"
        return h, lw, [x] if var else [], [n + x] if var and x in lo else []

    for i in prog.live_ops(outs):
        op = ops[i]
        if op[0] == "var":
            hi[i] = emit(0, i, f"ld(X + {xoff}{op[1]})", [])
            zero[i] = True
            continue
        if op[0] == "const":
            value = op[1]
            h = float(value)
            hi[i] = f"((vd){{}} + {h!r})"
            low = float(value - int(h))
            if low:
                lo[i] = f"((vd){{}} + {low!r})"
            zero[i] = not low
            continue
        a, b = op[1], op[2]
        ha, la, uha, ula = parts(a)
        hb, lb, uhb, ulb = parts(b)
        za, zb = zero[a], zero[b]
        if op[0] == "mul":
            pp = emit(2, i, f"{ha} * {hb}", uha + uhb)
            e = emit(3, i, f"FMS({ha}, {hb}, {pp})", uha + uhb + [2 * n + i])
            if not (za and zb):
                cross = " + ".join(([] if zb else [f"{ha} * {lb}"])
                                   + ([] if za else [f"{la} * {hb}"]))
                e = emit(4, i, f"{e} + ({cross})", [3 * n + i] + uha + uhb
                         + ([] if zb else ulb) + ([] if za else ula))
            ke = (4 if not (za and zb) else 3) * n + i
            hi[i] = emit(0, i, f"{pp} + {e}", [2 * n + i, ke])
            lo[i] = emit(1, i, f"{e} - ({hi[i]} - {pp})", [ke, i, 2 * n + i])
            zero[i] = False
            continue
        sign = "+" if op[0] == "add" else "-"
        bh = hb if sign == "+" else f"(-{hb})"
        s1 = emit(2, i, f"{ha} {sign} {hb}", uha + uhb)
        t1 = emit(3, i, f"{s1} - {ha}", [2 * n + i] + uha)
        e = emit(4, i, f"({ha} - ({s1} - {t1})) + ({bh} - {t1})",
                 uha + uhb + [2 * n + i, 3 * n + i])
        ke = 4 * n + i
        if za and zb:  # both low parts zero: s2 = f = 0
            v, kv = s1, 2 * n + i
        else:
            bl = lb if sign == "+" else f"(-{lb})"
            if za:
                s2, ks2 = bl, None
            elif zb:
                s2, ks2 = la, None
            else:
                s2 = emit(5, i, f"{la} {sign} {lb}", ula + ulb)
                t2 = emit(6, i, f"{s2} - {la}", [5 * n + i] + ula)
                f = emit(7, i, f"({la} - ({s2} - {t2})) + ({bl} - {t2})",
                         ula + ulb + [5 * n + i, 6 * n + i])
                ks2 = 5 * n + i
            e = emit(8, i, f"{e} + {s2}", [ke] + ([ks2] if ks2 is not None else ula + ulb))
            ke = 8 * n + i
            v = emit(9, i, f"{s1} + {e}", [2 * n + i, ke])
            e = emit(10, i, f"{e} - ({v} - {s1})", [ke, 9 * n + i, 2 * n + i])
            ke = 10 * n + i
            if not (za or zb):
                e = emit(11, i, f"{e} + {f}", [ke, 7 * n + i])
                ke = 11 * n + i
            kv = 9 * n + i
        hi[i] = emit(0, i, f"{v} + {e}", [kv, ke])
        lo[i] = emit(1, i, f"{e} - ({hi[i]} - {v})", [ke, i, kv])
        zero[i] = False
    stores = []
    for j, k in enumerate(outs):
        node, den = prog.outputs[k], prog.denominators[k]
        h, lw, uh, ul = parts(node)
        val = f"({h} + {lw})" + (f" / {_literal(den)}" if den != 1 else "")
        stores.append((f"st(O + {ooff}{j}, {val});", [base + u for u in uh + ul]))
    return stmts, stores


def _dd_kernel_c(prog: Program, outs: Sequence[int], nc: int) -> tuple[list, list[str]]:
    """The program in double-double arithmetic as straight-line C (``dd_all``: the outputs
    ``outs`` on blocks of DD_COPIES * LANES rows, OpenMP over blocks): the operation sequences
    of the interpreter ``dd_eval`` (TwoProduct by an exact fused multiply-subtract, TwoSum,
    FastTwoSum), so the same error bound holds; a low part known to be zero (an input, a
    constant that fits a double) is left out, which only drops exact additions of zero."""
    n = len(prog.ops)
    nkeys = len(_DD_LETTERS) * n

    def name(key: int) -> str:  # copy c's variables end in _c (copy 0: none)
        c, k = divmod(key, nkeys)
        return f"{_DD_LETTERS[k // n]}{k % n}" + (f"_{c}" if c else "")

    # DD_COPIES independent copies of the program, on consecutive LANES-row blocks,
    # statement by statement: a double-double operation is a chain of 6-10 dependent
    # additions, so one copy leaves the pipelines idle (about one instruction per cycle)
    copies = [_dd_statements(prog, outs, c, name) for c in range(DD_COPIES)]
    stmts = [s for group in zip(*(st for st, _ in copies)) for s in group]
    stores = [s for group in zip(*(so for _, so in copies)) for s in group]
    functions, nspill = _chunks("dd_all", stmts, stores, nc, len(outs), name)
    names = [f"dd_all_{c}" for c in range(len(functions))]
    no = len(outs)
    rows = f"({DD_COPIES} * LANES)"
    driver = [f"HIDDEN void {x}{_C_SIG};" for x in names]
    driver += [f"#define NC {nc}", f"#define NO {no}",
               "void dd_all(const double *restrict X, long n, double *restrict O, int nthreads)",
               "{",
               f"    long nblocks = (n + {rows} - 1) / {rows};",
               "#pragma omp parallel num_threads(nthreads > 1 ? nthreads : 1) if (nthreads > 1)",
               "    {",
               f"        vd *S = aligned_alloc(sizeof(vd), sizeof(vd) * {max(nspill, 1)});",
               "        vl F = {0};",
               "#pragma omp for schedule(static)",
               "        for (long k = 0; k < nblocks; ++k) {",
               f"            long i = k * {rows}, m = n - i < {rows} ? n - i : {rows};",
               f"            double xb[{rows} * NC] = {{0}}, ob[{rows} * NO];",
               "            memcpy(xb, X + i * NC, (size_t)m * NC * sizeof(double));"]
    driver += [f"            {x}(xb, ob, 0, S, &F, 0.0);" for x in names]
    driver += ["            memcpy(O + i * NO, ob, (size_t)m * NO * sizeof(double));",
               "        }", "        free(S);", "    }", "}", "#undef NC", "#undef NO", ""]
    return functions, driver


def _group(kernel: str) -> str:
    """The C library a kernel belongs to: the main one is built at import, others on demand."""
    return "main" if kernel == "_k_all" else kernel.lstrip("_").replace("k_", "k")


def _kernels(plan: EvaluatorPlan, checked: bool = True, backend: str = "numpy") -> list[Kernel]:
    """The kernels of a module: all outputs, the absolute invariants' inputs and one per output,
    fused with their bounds when ``checked``; unchecked modules add the magnitude program.
    A C module whose main kernel is interpreted (large) has no per-output kernels: their C
    text took longer to render than the rest, and an invariant's function takes its column
    of the main kernel."""
    prog = plan.program
    sel = tuple(range(len(plan.outputs)))
    need = tuple(sorted({p for _, fs in plan.absolute for p, _ in fs}))

    def kernel(name: str, outs: tuple[int, ...]) -> Kernel:
        return name, prog, outs, _bound_factors(prog, outs) if checked else None

    out = [kernel("_k_all", sel)]
    if not checked:
        out.append(("_k_bound", absolute_program(prog), sel, None))
    if plan.absolute and not set(need) <= set(sel):
        out.append(kernel("_k_absin", need))
    if len(sel) > 1 and not (backend == "c" and _interpreted(out[0])):
        out += [kernel(f"_k_{k}", (k,)) for k in sel]
    return out


def _interpreted(kernel: Kernel) -> bool:
    """A C kernel too large to compile in seconds runs on the C interpreter of the program."""
    return _statements(kernel) > C_INTERPRET


def _c_source(plan: EvaluatorPlan, kernels: Sequence[Kernel]) -> tuple[str, dict]:
    """The C file and its groups ``{group: (translation units, large, statements, spans)}``
    (``spans``: the ``(start, end)`` characters of each unit; the prelude ends where the first
    starts); the group ``rt``
    holds the program interpreter and the double-double interpreter (built on first use)."""
    src = [f"/* Kernels of the {plan.title}; generated by bracketalg {__version__}. */",
           "/* X: input rows (n x NC); O: values, B: error bounds (n x NO). */", _C_PRELUDE]
    by_group: dict[str, list[Kernel]] = {"main": []}
    for k in kernels:
        by_group.setdefault(_big_group(k[0]) if _interpreted(k) else _group(k[0]), []).append(k)
    by_group["rt"] = []  # the interpreters: built when first needed
    dd = _dd_compiled(kernels)
    if dd is not None:
        by_group["dd"] = []  # the double-double kernel: built at the first refinement
    groups = {}
    # character offsets of each translation unit in the file, so that the loader compiles
    # the prelude and that unit alone (each unit preprocessing the whole file cost binary6
    # 0.5 s of CPU per unit, 34 units)
    offset = sum(len(line) + 1 for line in src)
    for group, members in by_group.items():
        functions, drivers = [], []
        for k in members:
            fns, driver = _kernel_c(k, len(plan.coefficients))
            functions += fns
            drivers += driver
        if group == "dd":
            fns, driver = _dd_kernel_c(dd[1], dd[2], len(plan.coefficients))
            functions += fns
            drivers += driver
        parts: list[list[str]] = [[]]
        size = 0
        for count, text in functions:  # translation units of at most C_PART statements
            if size and size + count > C_PART:
                parts.append([])
                size = 0
            parts[-1] += text
            size += count
        total = sum(count for count, _ in functions)
        parts[-1] += drivers
        if group == "rt":
            parts[-1] += _C_INTERP.splitlines() + _C_DD.splitlines()
        spans = []
        for p, text in enumerate(parts):
            start = offset
            src += [f"#ifdef BRACKETALG_{group.upper()}_{p}"] + text + ["#endif", ""]
            offset += sum(len(line) + 1 for line in src[-len(text) - 3:])
            spans.append((start, offset))
        groups[group] = (len(parts), total > C_LARGE, total, tuple(spans))
    return "\n".join(src), groups


def _dd_compiled(kernels: Sequence[Kernel]) -> Kernel | None:
    """The main kernel when its refinement gets a compiled double-double kernel: fused,
    compiled (not interpreted) and at most DD_COMPILE_MAX operations."""
    k = kernels[0]
    if k[0] != "_k_all" or k[3] is None or _interpreted(k):
        return None
    live = sum(1 for i in k[1].live_ops(k[2]) if k[1].ops[i][0] != "const")
    return k if live <= DD_COMPILE_MAX else None


def _big_group(kernel: str) -> str:
    """The library of a kernel compiled in the background (see ``_tiered``)."""
    return kernel.lstrip("_").replace("_", "")


def _c_binding(plan: EvaluatorPlan, kernel: Kernel) -> str:
    """The Python name of a C kernel: bound to its compiled function, or (a large one)
    interpreted until its library is compiled in the background."""
    name, prog, outs, factors = kernel
    if not _interpreted(kernel):
        return (f"{name} = _bind({name.lstrip('_')!r}, {_group(name)!r}, {len(outs)}, "
                f"{factors is not None})")
    group = _big_group(name)
    compiled = f"_bind({name.lstrip('_')!r}, {group!r}, {len(outs)}, {factors is not None})"
    if name == "_k_bound":  # the magnitude program: the bounds of the interpreter, times 1/den
        inv = tuple(math.nextafter(1 / plan.program.denominators[k], math.inf) for k in outs)
        interp = f"_magnitudes(_interp_c(_OUT, _DEN, {inv!r}))"
    else:
        nodes = tuple(prog.outputs[k] for k in outs)
        dens = tuple(prog.denominators[k] for k in outs)
        interp = f"_interp_c({nodes!r}, {dens!r}, {factors!r})"
    eager = name in ("_k_all", "_k_bound")
    return f"{name} = _tiered({interp}, {compiled}, {group!r}, {eager})"


def _module_doc(plan: EvaluatorPlan, backend: str, checked: bool) -> list[str]:
    if checked:
        accuracy = [
            "Accuracy: every value of ``evaluate(C)`` is within RTOL (relative) of the exact",
            "value of the invariant at the float64 row.  The kernels compute each value with its",
            "running error bound error_bound(C)[:, k] = GAMMA[k] * M_k(C), M_k being the same",
            "straight-line program run on |C| with absolute constants and no subtractions",
            "(GAMMA[k] = g(1+g), g = d u/(1 - d u), d the rounding depth, u = 2**-53); an entry",
            "whose bound exceeds rtol*|value| (cancellation) is re-evaluated in double-double",
            "arithmetic, and exactly (integer arithmetic on the program _SLP, one final rounding)",
            "when that is not enough.  ``evaluate(C, refine=False)`` returns such entries as NaN",
            "with a reason mask (OK, CANCELLATION, NONFINITE) instead.",
        ]
    else:
        accuracy = [
            "Accuracy (generated unchecked: raw kernels): for invariant k, |evaluate(C)[:, k] -",
            "exact| <= error_bound(C)[:, k] = GAMMA[k] * M_k(C), M_k being the same straight-line",
            "program run on |C| with absolute constants and no subtractions (GAMMA[k] = g(1+g),",
            "g = d u/(1 - d u), d the rounding depth, u = 2**-53; no overflow or underflow).  The",
            "relative error is at most GAMMA[k] times the condition number M_k/|I_k|;",
            "``evaluate(C, check=True)`` also returns a mask of the entries whose bound exceeds",
            "rtol*|value|, and ``evaluate(C, refine=True)`` re-evaluates them (double-double,",
            "then exact) so that every entry is within rtol.",
        ]
    return [
        '"""Numeric evaluator of the ' + plan.title + '.',
        "",
        f"Generated by bracketalg {__version__} (`bracketalg codegen`, backend {backend}); do not",
        "edit, regenerate.  Provenance: SCHEMA, FORM, GROUP, CATALOG_SHA256 below.",
        "",
        "``evaluate(C)`` takes float64 coefficient rows, shape (N, len(COEFFICIENTS)), and returns",
        "shape (N, len(INVARIANTS)); the invariant functions return shape (N,).",
        "",
        *accuracy,
        '"""',
        "",
    ]


def _constants(plan: EvaluatorPlan, backend: str, checked: bool) -> list[str]:
    lines = [f"{key} = {value!r}" for key, value in plan.provenance]
    outs = plan.outputs
    prog = plan.program
    gam = tuple(gamma(prog.depths[k]) for k in range(len(outs)))
    lines += [
        f"BACKEND = {backend!r}",
        f"GENERATOR = {'bracketalg ' + __version__!r}",
        f"CHECKED = {checked!r}",
        f"RTOL = {RTOL!r}",
        "OK, CANCELLATION, NONFINITE = 0, 1, 2  # reasons of evaluate(C, refine=False)",
        f"PARALLEL_MIN_ROWS = {PARALLEL_MIN_ROWS}",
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


def _program_data(plan: EvaluatorPlan) -> list[str]:
    """The program _SLP and the output specifications, as data."""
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
    cols = list(need) if set(need) <= set(sel) else None
    return [f"_ABS_NEED = {tuple(need)!r}", f"_ABS_FACTORS = {factors!r}", "", "",
            "def _decode(text):",
            '    """The program: (kind, a, b) with kind 0 input column a, 1 integer a, 2 add,',
            '    3 sub, 4 mul of the earlier entries a, b (stored as backward distances, in a',
            '    string: a long tuple literal is slow to compile)."""',
            "    data = [int(x) for x in text.split(',')]",
            "    ops = []",
            "    for i in range(0, len(data), 3):",
            "        kind, a, b = data[i:i + 3]",
            "        ops.append((kind, a, b) if kind < 2 else (kind, len(ops) - a, len(ops) - b))",
            "    return tuple(ops)", "", "",
            f"_SLP = _decode({','.join(map(str, flat))!r})",
            f"_OUT = {tuple(prog.outputs[k] for k in sel)!r}",
            f"_DEN = {tuple(prog.denominators[k] for k in sel)!r}",
            f"_RATIO = {tuple(_dd_ratio(prog, k) for k in sel)!r}",
            f"_ABS_OUT = {tuple(prog.outputs[k] for k in need)!r}",
            f"_ABS_DEN = {tuple(prog.denominators[k] for k in need)!r}",
            f"_ABS_GAMMA = {tuple(gamma(prog.depths[k]) for k in need)!r}",
            f"_ABS_RATIO = {tuple(_dd_ratio(prog, k) for k in need)!r}",
            f"_ABS_COLS = {cols!r}  # the inputs of ABSOLUTE among the outputs (else _k_absin)",
            ""]


def _numpy_kernels(plan: EvaluatorPlan, checked: bool) -> list[str]:
    gam = "GAMMA" if checked else "None"
    lines = _NUMPY_RUNTIME.splitlines()
    lines.append(f"_k_all = _kernel(_OUT, _DEN, gam={gam})")
    if not checked:
        lines.append("_k_bound = _kernel(_OUT, _DEN, bound=True)")
    if any(name == "_k_absin" for name, *_ in _kernels(plan, checked)):
        abs_gam = "_ABS_GAMMA" if checked else "None"
        lines.append(f"_k_absin = _kernel(_ABS_OUT, _ABS_DEN, gam={abs_gam})")
    if len(plan.outputs) > 1:
        for k in range(len(plan.outputs)):
            g = f"GAMMA[{k}:{k + 1}]" if checked else "None"
            lines.append(f"_k_{k} = _kernel(_OUT[{k}:{k + 1}], _DEN[{k}:{k + 1}], gam={g})")
    return lines


def _functions(plan: EvaluatorPlan, checked: bool, kernels: Sequence[Kernel]) -> list[str]:
    """One function per invariant (by its own kernel, else by its column of the main one)."""
    own = {name for name, *_ in kernels}
    lines = []
    for k, o in enumerate(plan.outputs):
        kernel = f"_k_{k}" if f"_k_{k}" in own else "_k_all"
        col = k if kernel == "_k_all" else 0
        facts = []
        if o.degree is not None:
            facts.append(f"degree {o.degree}")
        if o.weight is not None:
            facts.append(f"weight {o.weight}")
        if o.symbol:
            facts.append(f"bracket symbol {o.symbol}")
        facts.append(f"{o.terms} terms")
        if checked:
            part = f"[{k}:{k + 1}]"
            spec = f"(_OUT{part}, _DEN{part}, _RATIO{part})" if col == 0 and kernel != "_k_all" \
                else "_ALL"
            call = f"_safe(C, {kernel}, {spec})"
        else:
            call = f"{kernel}(_rows(C), 1)"
        lines += ["", "",
                  f"def {o.name}(C):",
                  f'    """Invariant {o.name}: {", ".join(facts)}; shape (N,)."""',
                  f"    return {call}[:, {col}]"]
    return lines + [""]


def _statements(kernel: Kernel) -> int:
    _, prog, outs, factors = kernel
    live = sum(1 for i in prog.live_ops(outs) if prog.ops[i][0] != "const")
    return live * (2 if factors is not None else 1)


def render(plan: EvaluatorPlan, backend: str = "numpy", checked: bool = True) -> dict[str, str]:
    """The generated files of ``plan``.

    Parameters
    ----------
    plan : EvaluatorPlan
        From :func:`~bracketalg.evaluators.codegen.plan_catalog` or
        :func:`~bracketalg.evaluators.codegen.plan_polynomials`.
    backend : {"numpy", "numba", "c"}
        ``numba`` modules import numba; ``c`` modules come with a C file that they compile
        (in parallel translation units) on import.
    checked : bool
        ``True`` (default): ``evaluate`` returns values within ``RTOL`` (running error bounds,
        double-double and exact re-evaluation); ``False``: the raw kernels.

    Returns
    -------
    dict
        ``{"py": module text}``, plus ``"c"`` for the C backend.

    Raises
    ------
    InputError
        For an unknown backend or a coefficient beyond the float64 range.
    TooExpensiveError
        For the numba backend above NUMBA_MAX_STATEMENTS statements (use the C backend).

    Examples
    --------
    >>> import flint
    >>> from bracketalg.evaluators.codegen import plan_polynomials
    >>> x, y = flint.fmpz_mpoly_ctx.get(("x", "y"), "lex").gens()
    >>> files = render(plan_polynomials([x**2 - y**2], ("x", "y")))
    >>> sorted(files), "def evaluate(" in files["py"]
    (['py'], True)
    """
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    kernels = _kernels(plan, checked, backend)
    lines = _module_doc(plan, backend, checked)
    files: dict[str, str] = {}
    api = _API_COMMON.splitlines() + (_API_CHECKED if checked else _API_UNCHECKED).splitlines()
    if backend == "numpy":
        lines += ["import os", "from fractions import Fraction", "", "import numpy as np", "", ""]
        lines += _constants(plan, backend, checked) + _program_data(plan)
        lines += _numpy_kernels(plan, checked) + api + ["_dd = _dd_rows"]
    elif backend == "numba":
        size = _statements(kernels[0])
        if size > NUMBA_MAX_STATEMENTS:
            raise TooExpensiveError(
                f"the numba backend would compile {size} statements (numba's front end takes "
                f"about 2.5 ms each; the limit is {NUMBA_MAX_STATEMENTS}): use the C backend, "
                "which compiles large programs in parallel translation units")
        lines += ["import os", "from fractions import Fraction", "", "import numba",
                  "import numpy as np", "", ""] + _constants(plan, backend, checked)
        lines += ["_CACHE = __file__.endswith('.py') and not __file__.startswith('<')", ""]
        lines += _program_data(plan) + _NUMBA_BINDER.splitlines()
        for k in kernels:
            lines += [""] + _kernel_numba(k)
            lines += [f"{k[0]} = _bind_numba(_n{k[0].lstrip('_')})", ""]
        lines += api + ["_dd = _dd_rows"]
    else:
        files["c"], groups = _c_source(plan, kernels)
        sha = hashlib.sha256(files["c"].encode()).hexdigest()
        lines += ["import ctypes", "import hashlib", "import os", "import shutil",
                  "import subprocess", "import tempfile", "import threading",
                  "from fractions import Fraction",
                  "from pathlib import Path", "", "import numpy as np", "", ""]
        lines += _constants(plan, backend, checked) + _program_data(plan)
        # the rt group is the prelude and the interpreters: fixed text, with the flags
        rt_sha = hashlib.sha256(repr((_C_PRELUDE, _C_INTERP, _C_DD, C_FLAGS, C_OPT_SMALL)
                                     ).encode()).hexdigest()
        lines += _C_LOADER.format(sha=sha, rt_sha=rt_sha, flags=C_FLAGS,
                                  dd_rows=DD_COMPILE_ROWS, opt=(C_OPT_SMALL, C_OPT_LARGE),
                                  groups=groups).splitlines()
        lines += _C_RUNTIME.splitlines()
        lines += api + ["_dd = _dd_c", "", ""] + [_c_binding(plan, k) for k in kernels]
        if "dd" in groups:  # interpreted until built (in the background, at the first need)
            lines += [f"_DD_ALL = _tiered(_dd_interpreted, _bind_dd({len(plan.outputs)}), "
                      "'dd', False, False)"]
        if groups["main"][2]:  # else every kernel is interpreted first (a large catalog)
            lines += ["", "", '_library("main")']
    files["py"] = "\n".join(lines + _functions(plan, checked, kernels))
    return files


__all__ = ["render"]
