"""Fixed text of the generated modules: the C prelude and loader, the numpy interpreter of
the program, the double-double and exact refinement, and the Python API every module exposes.
Only validated values are formatted into them (see :mod:`bracketalg.evaluators.codegen.render`).
"""

from __future__ import annotations

RTOL = 1e-12  # default relative accuracy of a checked evaluator's values
NUMPY_BLOCK = 4096  # rows per block: amortises numpy call overhead, temporaries stay in L2
NUMBA_BLOCK = 512  # rows per block of the numba kernels
NUMBA_MAX_STATEMENTS = 12000  # numba's front end takes ~2.5 ms a statement: C above this
C_PART = 8000  # statements per C translation unit (compiled in parallel)
C_LARGE = 20000  # statements of a kernel group above which it is compiled at C_OPT_LARGE
C_LANES = 4  # rows per C vector statement (AVX2 width; compile time grows with it)
C_INTERPRET = 60000  # statements of a C kernel above which it is interpreted, not compiled
PARALLEL_MIN_ROWS = 8192  # fewer rows run on one thread (a thread team costs ~10 us)
DD_COMPILE_ROWS = 1024  # rows to refine at once that start building the compiled dd kernel
# Never -ffast-math: reassociation would void the error bound; contraction into FMA is fine.
C_FLAGS = ("-march=native", "-ffp-contract=fast", "-fno-math-errno", "-fPIC")
C_OPT_SMALL = ("-O2",)
C_OPT_LARGE = ("-Og",)  # binary6 unit of 8,000 statements: 1.1 s CPU, -O1 1.5 s, -O2 2.2 s

_C_PRELUDE = f"""#include <math.h>
#include <stdlib.h>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <string.h>
#include <stdint.h>
/* GCC/Clang vector extension: every statement works on LANES consecutive rows at once. */
#define LANES {C_LANES}
typedef double vd __attribute__((vector_size(LANES * sizeof(double))));
typedef int64_t vl __attribute__((vector_size(LANES * sizeof(double))));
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
static inline vd vabs(vd v)
{{
    return (vd)((vl)v & ((vl){{}} + INT64_MAX));
}}
#define HIDDEN __attribute__((noinline, visibility("hidden")))
/* a kernel function's constant operands, as full vectors (see render._KONST) */
#define HIDDEN_DATA __attribute__((visibility("hidden"), aligned(sizeof(vd))))
/* FMS(a, b, c) = a b - c with one rounding: the exact error of a product (TwoProduct). */
#if defined(__FMA__) && LANES == 4
#include <immintrin.h>
#define FMS(a, b, c) ((vd)_mm256_fmsub_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#else
static inline vd FMS(vd a, vd b, vd c)
{{
    vd r;
    for (int l = 0; l < LANES; ++l) r[l] = fma(a[l], b[l], -c[l]);
    return r;
}}
#endif
"""

_C_INTERP = """
/* The program interpreted (kernels too large to compile in seconds): steps of 4 longs
   (kind, operand a, operand b, result) over blocks of W vectors of LANES rows.  Operands
   index one array per thread: nslots temporaries, then the nc input columns, then the
   constants; kinds 2 add, 3 sub, 4 mul, -1 output (b: the column; value / den, bound
   |value| * factor).  With B, the running bound M (|x|, |c|, + for add and sub) is carried
   along in a second array. */
#define W 8
void slp_eval(const long *code, long nsteps, const double *consts, long nconsts,
              const double *X, long n, long nc, long nslots, long nout, const double *dens,
              const double *factors, double *O, double *B, int nthreads)
{
    long rows = LANES * W, nblocks = (n + rows - 1) / rows, size = nslots + nc + nconsts;
#pragma omp parallel num_threads(nthreads > 1 ? nthreads : 1) if (nthreads > 1)
    {
        vd *V = aligned_alloc(sizeof(vd), sizeof(vd) * W * (size_t)(size + 1));
        vd *VM = aligned_alloc(sizeof(vd), sizeof(vd) * W * (size_t)(size + 1));
        for (long c = 0; c < nconsts; ++c)
            for (int w = 0; w < W; ++w) {
                V[W * (nslots + nc + c) + w] = (vd){0} + consts[c];
                VM[W * (nslots + nc + c) + w] = (vd){0} + fabs(consts[c]);
            }
#pragma omp for schedule(static)
        for (long k = 0; k < nblocks; ++k) {
            long i0 = k * rows, m = n - i0 < rows ? n - i0 : rows;
            for (long v = 0; v < nc; ++v)
                for (int w = 0; w < W; ++w)
                    for (int l = 0; l < LANES; ++l) {
                        long r = w * LANES + l;
                        double x = r < m ? X[(i0 + r) * nc + v] : 0.0;
                        V[W * (nslots + v) + w][l] = x;
                        VM[W * (nslots + v) + w][l] = fabs(x);
                    }
            for (long s = 0; s < nsteps; ++s) {
                const long *c = code + 4 * s;
                const vd *a = V + W * c[1], *b = V + W * c[2];
                vd *t = V + W * c[3];
                if (c[0] == 4) {
                    for (int w = 0; w < W; ++w) t[w] = a[w] * b[w];
                } else if (c[0] == 2) {
                    for (int w = 0; w < W; ++w) t[w] = a[w] + b[w];
                } else if (c[0] == 3) {
                    for (int w = 0; w < W; ++w) t[w] = a[w] - b[w];
                } else {
                    long j = c[2];
                    const vd *am = VM + W * c[1];
                    for (long r = 0; r < m; ++r) {
                        O[(i0 + r) * nout + j] = a[r / LANES][r % LANES] / dens[j];
                        if (B) B[(i0 + r) * nout + j] = am[r / LANES][r % LANES] * factors[j];
                    }
                    continue;
                }
                if (B) {
                    const vd *am = VM + W * c[1], *bm = VM + W * c[2];
                    vd *tm = VM + W * c[3];
                    if (c[0] == 4) for (int w = 0; w < W; ++w) tm[w] = am[w] * bm[w];
                    else for (int w = 0; w < W; ++w) tm[w] = am[w] + bm[w];
                }
            }
        }
        free(V);
        free(VM);
    }
}
"""

_C_DD = """
/* The program in double-double arithmetic on blocks of LANES rows (the refinement of flagged
   entries): steps lists the ops needed, in order; kind/a/b as in _SLP, constants as hi + lo.
   TwoProduct by fma (exact), TwoSum and FastTwoSum: each op has error <= 8u^2 (|a|+|b|) or
   8u^2 |ab|.  Compiled with the main kernels; OpenMP over blocks. */
void dd_eval(const int *kind, const long *arg_a, const long *arg_b, const double *chi,
             const double *clo, const long *steps, long nsteps, long nops, const double *X,
             long n, long nc, const long *outs, const double *dens, long nout, double *O,
             int nthreads)
{
    long nblocks = (n + LANES - 1) / LANES;
#pragma omp parallel num_threads(nthreads > 1 ? nthreads : 1) if (nthreads > 1)
    {
        vd *H = aligned_alloc(sizeof(vd), sizeof(vd) * (size_t)(nops > 0 ? nops : 1));
        vd *L = aligned_alloc(sizeof(vd), sizeof(vd) * (size_t)(nops > 0 ? nops : 1));
#pragma omp for schedule(static)
        for (long k = 0; k < nblocks; ++k) {
            long i0 = k * LANES;
            int m = n - i0 < LANES ? (int)(n - i0) : LANES;
            for (long s = 0; s < nsteps; ++s) {
                long i = steps[s], a = arg_a[i], b = arg_b[i];
                if (kind[i] == 0) {
                    vd x = {0};
                    for (int l = 0; l < m; ++l) x[l] = X[(i0 + l) * nc + a];
                    H[i] = x;
                    L[i] = (vd){0};
                } else if (kind[i] == 1) {
                    H[i] = (vd){0} + chi[i];
                    L[i] = (vd){0} + clo[i];
                } else if (kind[i] == 4) {
                    vd p = H[a] * H[b], e;
                    for (int l = 0; l < LANES; ++l) e[l] = fma(H[a][l], H[b][l], -p[l]);
                    e += H[a] * L[b] + L[a] * H[b];
                    vd h = p + e;
                    L[i] = e - (h - p);
                    H[i] = h;
                } else {
                    vd bh = H[b], bl = L[b];
                    if (kind[i] == 3) {
                        bh = -bh;
                        bl = -bl;
                    }
                    vd s1 = H[a] + bh, t1 = s1 - H[a];
                    vd e = (H[a] - (s1 - t1)) + (bh - t1);
                    vd s2 = L[a] + bl, t2 = s2 - L[a];
                    vd f = (L[a] - (s2 - t2)) + (bl - t2);
                    e += s2;
                    vd v = s1 + e;
                    e = e - (v - s1);
                    e += f;
                    vd h = v + e;
                    L[i] = e - (h - v);
                    H[i] = h;
                }
            }
            for (long j = 0; j < nout; ++j)
                for (int l = 0; l < m; ++l)
                    O[(i0 + l) * nout + j] = (H[outs[j]][l] + L[outs[j]][l]) / dens[j];
        }
        free(H);
        free(L);
    }
}
"""


_NUMPY_RUNTIME = '''

def _interp(nodes, dens, bound=False):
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
        with np.errstate(over="ignore", invalid="ignore"):  # inf, NaN: see evaluate
            for lo in range(0, n, BLOCK):
                hi = min(lo + BLOCK, n)
                XB[:, :hi - lo] = C[lo:hi].T  # a block transposes in cache
                for f, a, b, out in ops:
                    f(a, b, out)
                O[lo:hi] = YB[:, :hi - lo].T
        return O
    return kernel


def _kernel(nodes, dens, bound=False, gam=None):
    """The kernel interface of every backend: ``kernel(X, threads)`` -> values (N, len(nodes));
    with ``gam`` (a fused kernel) also the error bounds ``gam * M(|X|)``; ``bound``: the
    magnitude program alone (the caller passes |X|).  ``threads`` and ``rtol`` are ignored
    here (a compiled fused kernel also returns the number of entries whose bound exceeds
    ``rtol`` times their value)."""
    value = _interp(nodes, dens, bound)
    if gam is None:
        return lambda X, threads=1, rtol=None: value(X)
    magnitude = _interp(nodes, dens, True)
    g = np.asarray(gam)
    return lambda X, threads=1, rtol=None: (value(X), magnitude(np.abs(X)) * g)

'''


_API_COMMON = '''

_U = 2.0 ** -53
_SPLIT = 134217729.0  # 2**27 + 1: Dekker's splitting constant
_NCPU = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def _rows(C):
    C = np.ascontiguousarray(C, dtype=np.float64)
    if C.ndim != 2 or C.shape[1] != len(COEFFICIENTS):
        raise ValueError(f"expected rows of shape (N, {len(COEFFICIENTS)}), got {C.shape}")
    return C


def _threads(n, threads):
    """Threads for ``n`` rows: one below PARALLEL_MIN_ROWS, else ``threads`` (default all
    the cores this process may use)."""
    if threads is None:
        return 1 if n < PARALLEL_MIN_ROWS else max(1, _NCPU or 1)
    if int(threads) < 1:
        raise ValueError(f"threads must be at least 1, got {threads}")
    return int(threads)


def _check_rtol(rtol):
    if not rtol >= 4 * _U:
        raise ValueError(f"rtol must be at least 4 * 2**-53 (about 4.4e-16), got {rtol}")
    return float(rtol)


def _finish(X, values, bounds, spec, rtol, refine, check, mark, flagged=None, threads=None):
    """Values meeting ``rtol``: entries whose bound exceeds ``rtol * |value|`` are refined
    (``refine``, on ``threads`` as the kernel), or set to NaN with their reason (``mark``);
    ``check`` adds the flags.  ``flagged``: the number of such entries when the kernel
    counted them (0: nothing to do)."""
    if flagged == 0:
        if refine:
            return (values, np.zeros(values.shape, dtype=bool)) if check else values
        if mark:
            return values, np.zeros(values.shape, dtype=np.int8)
    with np.errstate(invalid="ignore"):
        flags = ~(bounds <= rtol * np.abs(values))  # NaN bounds or values are flagged too
    if refine:
        if flags.any():
            _refine(X, values, bounds, flags, spec, rtol, threads)
        return (values, flags) if check else values
    if mark:
        reason = np.zeros(values.shape, dtype=np.int8)
        nonfinite = (~np.isfinite(values) | ~np.isfinite(bounds)
                     | ~np.isfinite(X).all(axis=1)[:, None])
        reason[flags] = CANCELLATION
        reason[flags & nonfinite] = NONFINITE
        values[flags] = np.nan
        return values, reason
    return (values, flags) if check else values


def _refine(X, values, bounds, flags, spec, rtol, threads=None):
    """Re-evaluate the flagged entries of rows with finite inputs in double-double
    arithmetic (``threads`` as for the kernel, counted on the refined rows), then exactly
    those whose double-double bound still exceeds ``rtol``."""
    nodes, dens, ratio = spec
    rows = np.flatnonzero(flags.any(axis=1) & np.isfinite(X).all(axis=1))
    if len(rows) == 0:
        return
    dd = _dd(X[rows], nodes, dens, threads)
    with np.errstate(invalid="ignore", over="ignore"):
        ok = (bounds[rows] * np.asarray(ratio) + 4 * _U * np.abs(dd)
              <= rtol * np.abs(dd)) & np.isfinite(dd)
    sub, f = values[rows], flags[rows]
    sub[f] = dd[f]
    exact = f & ~ok
    for r in np.flatnonzero(exact.any(axis=1)):  # only the entries double-double missed
        cols = np.flatnonzero(exact[r])
        sub[r, cols] = _exact_row(X[rows[r]], [nodes[c] for c in cols],
                                  [dens[c] for c in cols])
    values[rows] = sub


def _schedule(nodes):
    """The ops of _SLP that ``nodes`` need, in order, as (kind, a, b, slot) with operand
    references (0, column) / (1, integer) / (2, slot); temporaries share BLOCK-row buffers
    (a slot is reused once its value is dead).  Output j is copied out when computed."""
    key = tuple(nodes)
    if key in _SCHEDULES:
        return _SCHEDULES[key]
    need, slp = _need(nodes), _SLP
    live = [i for i, flag in enumerate(need) if flag and slp[i][0] >= 2]
    last = [-1] * len(slp)  # the last op using each value (lists: 100,000s of ops)
    for i in live:
        _, a, b = slp[i]
        last[a] = last[b] = i
    outputs = {}
    for j, node in enumerate(nodes):
        outputs.setdefault(node, []).append(j)
    leaf = [(kind, a) if kind < 2 else None for kind, a, _ in slp]
    slot, free, steps, nslots = [0] * len(slp), [], [], 0
    for node, js in outputs.items():
        if leaf[node] is not None:
            steps += [(-1, leaf[node], j, None) for j in js]
    for i in live:
        kind, a, b = slp[i]
        ra, rb = leaf[a] or (2, slot[a]), leaf[b] or (2, slot[b])
        if last[a] == i and ra[0] == 2:
            free.append(ra[1])
        if b != a and last[b] == i and rb[0] == 2:
            free.append(rb[1])
        if free:
            s = free.pop()
        else:
            s, nslots = nslots, nslots + 1
        slot[i] = s
        steps.append((kind, ra, rb, s))
        if i in outputs:
            steps += [(-1, (2, s), j, None) for j in outputs[i]]
        if last[i] < 0:
            free.append(s)
    _SCHEDULES[key] = steps, nslots
    return steps, nslots


def _two_sum(a, b):
    s = a + b
    t = s - a
    return s, (a - (s - t)) + (b - t)


def _two_prod(a, b):
    p = a * b
    x = _SPLIT * a
    ah = x - (x - a)
    y = _SPLIT * b
    bh = y - (y - b)
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def _need(nodes):
    """Mask of the ops of _SLP that ``nodes`` need (cached)."""
    key = tuple(nodes)
    if key not in _NEED:
        need = [False] * len(_SLP)
        for node in nodes:
            need[node] = True
        for i in range(len(_SLP) - 1, -1, -1):
            if need[i] and _SLP[i][0] >= 2:
                need[_SLP[i][1]] = need[_SLP[i][2]] = True
        _NEED[key] = need
    return _NEED[key]


def _dd_steps(nodes):
    """The ops of _SLP that ``nodes`` need, with the values dead after each (cached)."""
    key = tuple(nodes)
    if key not in _DD_STEPS:
        need = _need(nodes)
        last = {}
        for i, (kind, a, b) in enumerate(_SLP):
            if need[i] and kind >= 2:
                last[a] = last[b] = i
        for node in nodes:
            last[node] = len(_SLP)
        dead = {}
        for x, i in last.items():
            dead.setdefault(i, []).append(x)
        _DD_STEPS[key] = [(i, kind, a, b, dead.get(i, ()))
                          for i, (kind, a, b) in enumerate(_SLP) if need[i]]
    return _DD_STEPS[key]


def _dd_rows(X, nodes, dens, threads=None):
    """The program in double-double arithmetic on rows X (vectorised over rows): for each
    op the result has error at most 8 u^2 times |a| + |b| (add, sub) or |a b| (mul), so
    output k is within GDD[k] * M_k(X) of its exact value before the final rounding.
    ``threads`` is ignored (numpy's ufuncs run on one)."""
    steps = _dd_steps(nodes)
    out = np.empty((len(X), len(nodes)))
    for lo in range(0, len(X), 8192):
        B = X[lo:lo + 8192]
        H, L = {}, {}
        with np.errstate(all="ignore"):
            for i, kind, a, b, dead in steps:
                if kind == 0:
                    H[i], L[i] = B[:, a], 0.0
                elif kind == 1:
                    h = float(a)
                    H[i], L[i] = h, float(a - int(h))
                elif kind == 4:
                    p, e = _two_prod(H[a], H[b])
                    e = e + (H[a] * L[b] + L[a] * H[b])
                    H[i] = p + e
                    L[i] = e - (H[i] - p)
                else:
                    bh, bl = (H[b], L[b]) if kind == 2 else (-H[b], -L[b])
                    s, e = _two_sum(H[a], bh)
                    t, f = _two_sum(L[a], bl)
                    e = e + t
                    v = s + e
                    e = e - (v - s)
                    e = e + f
                    H[i] = v + e
                    L[i] = e - (H[i] - v)
                for x in dead:
                    del H[x], L[x]
            for j, node in enumerate(nodes):
                out[lo:lo + len(B), j] = (H[node] + L[node]) / dens[j]
    return out


def _exact_row(row, nodes, dens):
    """The outputs ``nodes`` at one row, exactly, correctly rounded to float64.

    Runs the ops of the straight-line program _SLP that ``nodes`` need on dyadic numbers
    (m, k) = m * 2**k."""
    need = _need(nodes)
    val = [None] * (max(nodes) + 1)
    for i in range(len(val)):
        if not need[i]:
            continue
        kind, a, b = _SLP[i]
        if kind == 0:
            p, q = float(row[a]).as_integer_ratio()
            val[i] = (p, 1 - q.bit_length())
        elif kind == 1:
            val[i] = (a, 0)
        elif kind == 4:
            (m1, k1), (m2, k2) = val[a], val[b]
            val[i] = (m1 * m2, k1 + k2)
        else:
            (m1, k1), (m2, k2) = val[a], val[b]
            k = min(k1, k2)
            m1, m2 = m1 << (k1 - k), m2 << (k2 - k)
            val[i] = (m1 + m2 if kind == 2 else m1 - m2, k)
    out = []
    for node, den in zip(nodes, dens):
        m, k = val[node]
        exact = Fraction(m * 2**k) if k >= 0 else Fraction(m, 2**-k)
        try:
            out.append(float(exact / den))
        except OverflowError:
            out.append(float("inf") if m > 0 else float("-inf"))
    return out


def _absolute(base):
    n = base.shape[0]
    out = np.empty((n, len(ABSOLUTE)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for a, factors in enumerate(_ABS_FACTORS):
            value = np.ones(n)
            for col, e in factors:
                value *= base[:, col] ** e
            out[:, a] = value
    return out


_DD_STEPS = {}
_NEED = {}
_SCHEDULES = {}
_ALL = (_OUT, _DEN, _RATIO)
_ABS = (_ABS_OUT, _ABS_DEN, _ABS_RATIO)
'''

_API_CHECKED = '''

def evaluate(C, rtol=RTOL, refine=True, threads=None, check=False):
    """All invariants, shape (N, len(INVARIANTS)), each within ``rtol`` (relative) of its exact
    value at the float64 row.

    The kernel computes every value with its error bound (``error_bound``); an entry whose
    bound exceeds ``rtol * |value|`` (cancellation, overflow) is re-evaluated in double-double
    arithmetic, and exactly (integers, one final rounding) when the double-double bound still
    exceeds it.  With ``refine=False`` such entries are NaN instead, and ``(values, reason)`` is
    returned: ``reason`` is OK (0), CANCELLATION (1) or NONFINITE (2, an infinite or NaN
    input, value or bound).  Rows with non-finite inputs are never refined.  ``threads``: row
    parallelism (default: one thread below PARALLEL_MIN_ROWS rows, else all cores);
    ``check=True`` (with ``refine``) also returns the mask of the entries re-evaluated."""
    X = _rows(C)
    rtol = _check_rtol(rtol)
    values, bounds, *flagged = _k_all(X, _threads(len(X), threads), rtol)
    return _finish(X, values, bounds, _ALL, rtol, refine, check, True, *flagged,
                   threads=threads)


def error_bound(C, threads=None):
    """Absolute forward error bounds of the float64 kernel values (before refinement), shape
    (N, len(INVARIANTS))."""
    X = _rows(C)
    return _k_all(X, _threads(len(X), threads))[1]


def _safe(C, kernel, spec):
    X = _rows(C)
    values, bounds, *flagged = kernel(X, _threads(len(X), None), RTOL)
    return _finish(X, values, bounds, spec, RTOL, True, False, True, *flagged)


def absolute(C):
    """The absolute invariants ABSOLUTE (products of integer powers of invariants), shape
    (N, len(ABSOLUTE)), from factors within RTOL: the relative error is at most
    sum_j |e_j| (RTOL + 2u)."""
    if not ABSOLUTE:
        return np.empty((_rows(C).shape[0], 0))
    if _ABS_COLS is not None:
        return _absolute(evaluate(C)[:, _ABS_COLS])
    return _absolute(_safe(C, _k_absin, _ABS))
'''

_API_UNCHECKED = '''

def evaluate(C, check=False, rtol=RTOL, refine=False, threads=None):
    """All invariants, shape (N, len(INVARIANTS)): the raw float64 kernel (generated
    unchecked; see ``error_bound`` for the accuracy).

    ``check=True`` also returns a boolean mask of the entries whose error bound exceeds
    ``rtol * |value|`` (dominated by cancellation); ``refine=True`` re-evaluates those entries
    in double-double arithmetic, then exactly where that is not enough, so that every returned
    entry is within ``rtol``.  ``threads``: row parallelism (default: one thread below
    PARALLEL_MIN_ROWS rows, else all cores)."""
    X = _rows(C)
    n = _threads(len(X), threads)
    values = _k_all(X, n)
    if not (check or refine):
        return values
    rtol = _check_rtol(rtol)
    return _finish(X, values, _k_bound(np.abs(X), n) * np.asarray(GAMMA), _ALL, rtol, refine,
                   check, False, threads=threads)


def error_bound(C, threads=None):
    """Absolute forward error bounds of ``evaluate(C)``, shape (N, len(INVARIANTS))."""
    X = _rows(C)
    return _k_bound(np.abs(X), _threads(len(X), threads)) * np.asarray(GAMMA)


def absolute(C):
    """The absolute invariants ABSOLUTE (products of integer powers of invariants), shape
    (N, len(ABSOLUTE)); the relative error is at most sum_j |e_j| (rel_j + 2u) for factor
    relative errors rel_j (see ``error_bound``)."""
    X = _rows(C)
    if not ABSOLUTE:
        return np.empty((X.shape[0], 0))
    if _ABS_COLS is not None:
        return _absolute(_k_all(X, _threads(len(X), None))[:, _ABS_COLS])
    return _absolute(_k_absin(X, _threads(len(X), None)))
'''


_C_LOADER = '''
_C_SHA256 = {sha!r}
_RT_SHA256 = {rt_sha!r}  # the runtime group (interpreters): the same text in every module
_CFLAGS = {flags!r}
_COPT = {opt!r}
_C_GROUPS = {groups!r}
_FUNCTIONS = {{}}
_DD_ALL = None  # the compiled double-double kernel, where there is one (set below)
DD_COMPILE_ROWS = {dd_rows!r}
'''

_C_RUNTIME = '''

def _private_dir():
    """A per-user cache folder that nobody else can write (a shared one could hold a planted
    library)."""
    d = Path(tempfile.gettempdir()) / f"bracketalg-codegen-{os.getuid()}"
    d.mkdir(mode=0o700, exist_ok=True)
    st = d.stat()
    if st.st_uid != os.getuid() or st.st_mode & 0o077:
        raise ImportError(f"{d} is not private to this user: remove it")
    return d


def _compile(cc, src, group, lib, openmp):
    """Compile the translation units of ``group`` in parallel (one process per core), then
    link them into ``lib`` (atomically)."""
    nparts, large, _, spans = _C_GROUPS[group]
    omp = ["-fopenmp"] if openmp else []
    text = src.read_text(encoding="utf-8")  # the spans count characters of this text
    prelude = text[:min(start for group_spans in (g[3] for g in _C_GROUPS.values())
                        for start, _ in group_spans)]
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=lib.parent))
    try:
        objs = [str(work / f"{p}.o") for p in range(nparts)]
        pending, running, errors = list(range(nparts)), [], []
        while pending or running:
            while pending and len(running) < max(1, _NCPU or 1):
                p = pending.pop(0)
                unit = work / f"{p}.c"  # the prelude and this unit only
                unit.write_text(prelude + text[spans[p][0]:spans[p][1]], encoding="utf-8")
                cmd = [cc, *_COPT[large], *_CFLAGS, *omp,
                       f"-DBRACKETALG_{group.upper()}_{p}", "-c", str(unit), "-o", objs[p]]
                running.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                                                stderr=subprocess.PIPE, text=True))
            proc = running.pop(0)
            _, err = proc.communicate()
            if proc.returncode:
                errors.append(err[-2000:])
        if errors:
            raise subprocess.CalledProcessError(1, cc, stderr="; ".join(errors))
        tmp = work / "lib.so"
        subprocess.run([cc, "-shared", *omp, *objs, "-lm", "-o", str(tmp)], check=True,
                       capture_output=True, text=True)
        os.replace(tmp, lib)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _places(src, group):
    """Where the library of ``group`` may be: named by the content hash of what it is built
    from (the runtime ``rt``, the same in every module, by its own: built once per user)."""
    name = f"bracketalg_{(_RT_SHA256 if group == 'rt' else _C_SHA256)[:20]}_{group}.so"
    return [src.parent / name, _private_dir() / name]


def _cached_library(group):
    for lib in _places(Path(__file__).with_suffix(".c"), group):
        if lib.exists():
            return lib
    return None


def _library(group):
    """Load (building with ``$CC``, default cc, when needed; OpenMP where the compiler has
    it) one group of kernels of ``<module>.c``; the shared library goes beside the module,
    else to the private temporary folder, named by the source's content hash."""
    src = Path(__file__).with_suffix(".c")
    try:
        text = src.read_bytes()
    except OSError as exc:
        raise ImportError(f"C evaluator source {src} is missing") from exc
    if hashlib.sha256(text).hexdigest() != _C_SHA256:
        raise ImportError(f"{src} does not match this loader (regenerate both)")
    places = _places(src, group)
    found = _cached_library(group)
    if found is not None:
        return ctypes.CDLL(str(found))
    cc = os.environ.get("CC", "cc")
    errors = []
    for lib in places:
        for openmp in (True, False):
            try:
                lib.parent.mkdir(parents=True, exist_ok=True)
                _compile(cc, src, group, lib, openmp)
                return ctypes.CDLL(str(lib))
            except (OSError, subprocess.CalledProcessError) as exc:
                errors.append(str(getattr(exc, "stderr", "") or exc)[-2000:])
    raise ImportError(f"cannot build {src} with {cc!r}: " + "; ".join(errors))


_DD_ARRAYS = []


def _dd_interpreted(X, threads=1, rtol=None):
    return _dd_c(X, _OUT, _DEN, threads, False)


def _bind_dd(nout):
    """The compiled double-double kernel of all outputs (library ``dd``)."""
    def kernel(X, threads=1, rtol=None):
        fn = _FUNCTIONS.get("dd_all")
        if fn is None:
            fn = _library("dd").dd_all
            fn.restype = None
            fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_int]
            _FUNCTIONS["dd_all"] = fn
        O = np.empty((X.shape[0], nout))
        fn(X.ctypes.data, X.shape[0], O.ctypes.data, int(threads))
        return O
    return kernel


def _dd_c(X, nodes, dens, threads=None, compiled=True):
    """:func:`_dd_rows` in C: by the compiled kernel of all outputs where the module has one
    (``_DD_ALL``: straight-line code, once built in the background), else by the interpreter
    dd_eval (library ``rt``); threads over blocks of rows."""
    X = np.ascontiguousarray(X)
    n = _threads(X.shape[0], threads)
    if (compiled and _DD_ALL is not None and tuple(nodes) == _OUT
            and (len(X) >= DD_COMPILE_ROWS or _DD_ALL.started())):
        return _DD_ALL(X, n)  # a few rows do not start the compiler
    if not _DD_ARRAYS:
        kind = np.array([op[0] for op in _SLP], dtype=np.intc)
        a = np.array([op[1] if op[0] != 1 else 0 for op in _SLP], dtype=np.int64)
        b = np.array([op[2] for op in _SLP], dtype=np.int64)
        chi, clo = np.zeros(len(_SLP)), np.zeros(len(_SLP))
        for i in np.flatnonzero(kind == 1):
            c = _SLP[i][1]
            chi[i] = float(c)
            clo[i] = float(c - int(chi[i]))
        fn = _library("rt").dd_eval
        fn.restype = None
        fn.argtypes = [ctypes.c_void_p] * 6 + [ctypes.c_long] * 2 + [ctypes.c_void_p] + \
            [ctypes.c_long] * 2 + [ctypes.c_void_p] * 2 + [ctypes.c_long, ctypes.c_void_p,
                                                            ctypes.c_int]
        _DD_ARRAYS.extend([fn, kind, a, b, chi, clo])
    fn, kind, a, b, chi, clo = _DD_ARRAYS
    steps = np.flatnonzero(_need(nodes)).astype(np.int64)
    outs = np.array(nodes, dtype=np.int64)
    dd = np.array([float(d) for d in dens])
    O = np.empty((X.shape[0], len(nodes)))
    fn(kind.ctypes.data, a.ctypes.data, b.ctypes.data, chi.ctypes.data, clo.ctypes.data,
       steps.ctypes.data, len(steps), len(_SLP), X.ctypes.data, X.shape[0], X.shape[1],
       outs.ctypes.data, dd.ctypes.data, len(nodes), O.ctypes.data, n)
    return O


def _interp_c(nodes, dens, factors=None):
    """A kernel interpreting the program in C (slp_eval, library ``rt``): the steps of
    :func:`_schedule`, with constants in a table."""
    state = []

    def kernel(X, threads=1, rtol=None):
        if not state:
            steps, nslots = _schedule(nodes)
            nc = len(COEFFICIENTS)
            consts = {}  # constant -> its entry after the slots and the input columns
            base = (nslots, None, 0)  # input columns after the slots; slots as they are
            code = []
            put = code.extend
            for kind, (ka, va), rb, out in steps:
                xa = va + base[ka] if ka != 1 else \
                    consts.setdefault(float(va), nslots + nc + len(consts))
                if kind < 0:
                    put((-1, xa, rb, 0))
                    continue
                kb, vb = rb
                xb = vb + base[kb] if kb != 1 else \
                    consts.setdefault(float(vb), nslots + nc + len(consts))
                put((kind, xa, xb, out))
            consts = sorted(consts, key=consts.get)
            fn = _library("rt").slp_eval
            fn.restype = None
            fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_long,
                           ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_long,
                           ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p,
                           ctypes.c_void_p, ctypes.c_int]
            state.extend([fn, np.array(code, dtype=np.int64), len(steps),
                          np.array(consts or [0.0]), len(consts), nslots,
                          np.array([float(d) for d in dens]),
                          np.array(factors if factors is not None else [0.0] * len(nodes))])
        fn, code, nsteps, consts, nconsts, nslots, den, fac = state
        O = np.empty((X.shape[0], len(nodes)))
        B = np.empty((X.shape[0], len(nodes))) if factors is not None else None
        fn(code.ctypes.data, nsteps, consts.ctypes.data, nconsts, X.ctypes.data, X.shape[0],
           X.shape[1], nslots, len(nodes), den.ctypes.data, fac.ctypes.data, O.ctypes.data,
           None if B is None else B.ctypes.data, int(threads))
        return O if B is None else (O, B)
    return kernel


def _tiered(interpreted, compiled, group, eager, large=True):
    """A kernel too large to compile in seconds (``large``; else the double-double kernel):
    interpreted until its compiled library is built (a background thread, at import when
    ``eager``, else at the first call; at once when the library is in the cache), then
    compiled.  With the environment variable BRACKETALG_CODEGEN_BACKGROUND=0 a large kernel
    is never compiled in the background (it stays interpreted unless its library is
    cached)."""
    state = {"ready": False, "started": False, "building": False}
    lock = threading.Lock()

    def build():
        try:
            _library(group)
            state["ready"] = True
        except ImportError:  # no compiler: stay interpreted
            pass
        finally:
            state["building"] = False

    def start():
        with lock:
            if state["started"]:
                return
            state["started"] = True
        if _cached_library(group) is not None:
            build()
        elif not large or os.environ.get("BRACKETALG_CODEGEN_BACKGROUND", "1") != "0":
            state["building"] = True
            threading.Thread(target=build, name=f"bracketalg-cc-{group}", daemon=True).start()

    def kernel(X, threads=1, rtol=RTOL):
        start()
        return (compiled if state["ready"] else interpreted)(X, threads, rtol)

    kernel.ready = lambda: state["ready"]
    kernel.started = lambda: state["started"]
    kernel.building = lambda: state["building"]
    if eager:
        start()
    return kernel


def _magnitudes(kernel):
    return lambda X, threads=1, rtol=None: kernel(X, threads)[1]


def _bind(name, group, nout, fused):
    """A compiled kernel: values; fused, also the error bounds and the number of entries
    whose bound exceeds ``rtol`` times their value."""
    def kernel(X, threads=1, rtol=RTOL):
        fn = _FUNCTIONS.get(name)
        if fn is None:
            fn = getattr(_library(group), name)
            fn.restype = ctypes.c_long
            fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p,
                           ctypes.c_int, ctypes.c_double]
            _FUNCTIONS[name] = fn
        O = np.empty((X.shape[0], nout))
        B = np.empty((X.shape[0], nout)) if fused else None
        flagged = fn(X.ctypes.data, X.shape[0], O.ctypes.data,
                     None if B is None else B.ctypes.data, int(threads), float(rtol))
        return (O, B, flagged) if fused else O
    return kernel
'''

_NUMBA_BINDER = '''

def _bind_numba(fn):
    def kernel(X, threads=1, rtol=None):
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
        return fn(X)
    return kernel
'''


__all__ = [
    "C_FLAGS", "C_INTERPRET", "C_LANES", "C_LARGE", "C_OPT_LARGE", "C_OPT_SMALL", "C_PART",
    "DD_COMPILE_ROWS", "NUMBA_BLOCK", "NUMBA_MAX_STATEMENTS", "NUMPY_BLOCK",
    "PARALLEL_MIN_ROWS", "RTOL",
]
