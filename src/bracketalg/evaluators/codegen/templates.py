"""Fixed text of the generated modules: the C prelude and loader, the numpy interpreter of
the program, and the Python API every module exposes.  Only validated values are formatted
into them (see :mod:`bracketalg.evaluators.codegen.render`)."""

from __future__ import annotations

NUMPY_BLOCK = 4096  # rows per block: amortises numpy call overhead, temporaries stay in L2
NUMBA_BLOCK = 512  # rows per block of the numba kernels
C_CHUNK = 2000  # statements per C function
C_LANES = 8  # rows per C vector statement (AVX-512 width; narrower targets split it)
# Never -ffast-math: reassociation would void the error bound; contraction into FMA is fine.
C_FLAGS = ("-O2", "-march=native", "-ffp-contract=fast", "-fno-math-errno", "-shared", "-fPIC")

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



__all__ = ["C_CHUNK", "C_FLAGS", "C_LANES", "NUMBA_BLOCK", "NUMPY_BLOCK"]
