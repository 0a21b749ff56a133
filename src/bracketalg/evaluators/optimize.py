"""Straight-line programs for fast, accurate float64 evaluation of exact polynomials.

:func:`build_program` turns a family of integer/rational python-flint polynomials into one
straight-line program (SLP) of ``add``, ``sub`` and ``mul`` on float64 values:

* **multivariate Horner**: ``p = Σ_k v^k p_k``, evaluated as ``(p_K v^(K-k') + p_k') ...``
  (Horner in ``v`` over the powers present), the ``p_k`` factored recursively in the remaining
  variables; ``v`` is the first variable of ``p`` in a variable order, or the one occurring in
  the most terms -- several orders are tried and the cheapest program is kept;
* **shared CSE**: every sub-polynomial is normalised (positive primitive part times a signed
  integer content) and memoised, so equal sub-polynomials of *all* outputs are computed once;
  operations are hash-consed as well;
* **powers once**: ``v^k`` is built by repeated squaring from a per-variable cache, and
  monomials from a prefix cache.

The SLP is a flat list, so code generated from it has no deep expression nesting (a flat
3,000-term sum made Python's compiler raise ``RecursionError``).

**Error bound.** Each output records its *rounding depth* ``d``: the largest number of
factors ``(1 + δ)``, ``|δ| ≤ u = 2^-53``, that a term of the expanded computation carries
(Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1): ``d = 0`` for an input or
an exact constant, 1 for an inexact integer constant, ``1 + max(d_a, d_b)`` for a sum or a
difference (each term comes from one side), ``1 + d_a + d_b`` for a product (a term is a
product of a term of each factor: ``x^4 = (x^2)^2`` carries three roundings, not two), plus
one for the final division by the common denominator.  Hence

    |fl(p(x)) - p(x)| ≤ γ_d · M(x),   γ_d = d u / (1 - d u),

where ``M(x)`` is the same program run on ``|x|`` with absolute constants and every ``sub``
turned into ``add`` (:func:`absolute_program`); computed in float64 it is itself within a factor
``1 + γ_d`` of its exact value.  Fused multiply-adds only remove roundings, so the bound holds for
compiled backends too.  ``M(x) / |p(x)|`` is the condition number of the evaluation: a row whose
bound is large relative to its value is dominated by cancellation.  Overflow and underflow are
excluded.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import flint

UNIT_ROUNDOFF = 2.0**-53
_EXACT_INT = 2**53  # integers of smaller magnitude are exact doubles

Exps = tuple[int, ...]
_BINARY = frozenset(("add", "sub", "mul"))
_ONE = ("const", 1)


@dataclass(frozen=True)
class OpCount:
    """Floating-point operations per evaluation (one row)."""

    mul: int
    add: int

    @property
    def flops(self) -> int:
        return self.mul + self.add


@dataclass(frozen=True)
class Program:
    """A straight-line program.

    ``ops[i]`` is ``("var", j)`` (input column ``j``), ``("const", c)`` (integer ``c``), or
    ``(kind, a, b)`` with ``kind`` in ``add``/``sub``/``mul`` and ``a, b < i`` earlier ops.
    Output ``k`` is ``value(ops[outputs[k]]) / denominators[k]``; ``depths[k]`` is its rounding
    depth (the ``d`` of the module's error bound).
    """

    nvars: int
    ops: tuple[tuple, ...]
    outputs: tuple[int, ...]
    denominators: tuple[int, ...]
    depths: tuple[int, ...]
    _live: dict = field(default_factory=dict, compare=False, repr=False)

    def cost(self, outputs: Sequence[int] | None = None) -> OpCount:
        """Operations needed for the given output positions (all by default)."""
        live = self.live_ops(range(len(self.outputs)) if outputs is None else outputs)
        mul = sum(1 for i in live if self.ops[i][0] == "mul")
        add = sum(1 for i in live if self.ops[i][0] in ("add", "sub"))
        div = sum(1 for k in (outputs if outputs is not None else range(len(self.outputs)))
                  if self.denominators[k] != 1)
        return OpCount(mul + div, add)

    def live_ops(self, outputs: Sequence[int]) -> list[int]:
        """Indices of the ops that the given output positions depend on, in program order
        (cached per selection: the renderers ask often)."""
        key = tuple(outputs)
        if key not in self._live:
            need = [False] * len(self.ops)
            for k in key:
                need[self.outputs[k]] = True
            for i in range(len(self.ops) - 1, -1, -1):
                if need[i] and self.ops[i][0] in ("add", "sub", "mul"):
                    need[self.ops[i][1]] = need[self.ops[i][2]] = True
            self._live[key] = [i for i, flag in enumerate(need) if flag]
        return list(self._live[key])


def gamma(depth: int) -> float:
    """``γ_d (1 + γ_d)`` rounded up: the factor of the computed ``M(x)`` in the error bound."""
    du = depth * UNIT_ROUNDOFF
    g = du / (1.0 - du)
    return math.nextafter(g * (1.0 + g) * (1.0 + 4 * UNIT_ROUNDOFF), math.inf)


def integer_terms(poly, ctx_names: Sequence[str],
                  variables: Sequence[str]) -> tuple[dict[Exps, int], int]:
    """``poly`` (fmpz/fmpq_mpoly over ``ctx_names``) as ``(terms, D)`` with integer ``terms``
    over ``variables`` and ``poly = terms / D``."""
    index = {name: i for i, name in enumerate(variables)}
    perm = [index.get(name, -1) for name in ctx_names]
    pairs = [(int(q.p), int(q.q)) for q in map(flint.fmpq, poly.coeffs())]
    den = 1
    for _, q in pairs:
        if q != 1:
            den = den * q // math.gcd(den, q)
    monoms = poly.monoms()
    n = len(variables)
    if perm == list(range(n)):  # the ring's own variables in order: exponents as they are
        exps = [tuple(map(int, m)) for m in monoms]
    else:
        exps = []
        for mono in monoms:
            e = [0] * n
            for j, k in enumerate(mono):
                if k:
                    if perm[j] < 0:
                        raise ValueError(f"polynomial uses {ctx_names[j]!r}, not among the "
                                         "variables")
                    e[perm[j]] = int(k)
            exps.append(tuple(e))
    return {e: p * (den // q) for e, (p, q) in zip(exps, pairs, strict=True)}, den


def naive_cost(term_sets: Sequence[Mapping[Exps, int]]) -> OpCount:
    """Operations of the expanded evaluation: each monomial by repeated multiplication, times
    its coefficient, then the flat sum (no sharing)."""
    mul = add = 0
    for terms in term_sets:
        add += max(len(terms) - 1, 0)
        for e, c in terms.items():
            deg = sum(e)
            mul += max(deg - 1, 0) + (1 if deg and abs(c) != 1 else 0)
    return OpCount(mul, add)


class _Builder:
    """Hash-consed SLP construction with memoised Horner factoring."""

    def __init__(self, nvars: int, rank: Sequence[int] | None = None):
        self.nvars = nvars
        self.rank = rank  # Horner variable order; None: the most frequent variable first
        self.ops: list[tuple] = []
        self.depth: list[int] = []
        self.index: dict[tuple, int] = {}
        self.poly_memo: dict[frozenset, tuple[int, int]] = {}
        self.mono_memo: dict[Exps, int] = {}
        self.pow_memo: dict[tuple[int, int], int] = {}

    def emit(self, op: tuple) -> int:
        kind = op[0]
        if kind in _BINARY:
            ops = self.ops
            a, b = ops[op[1]], ops[op[2]]
            if a[0] == "const" and b[0] == "const":  # fold: no op between two constants
                x, y = a[1], b[1]
                return self.const(x + y if kind == "add" else x - y if kind == "sub" else x * y)
            if kind == "mul" and (a == _ONE or b == _ONE):
                return op[2] if a == _ONE else op[1]
            if kind != "sub" and op[1] > op[2]:
                op = (kind, op[2], op[1])
        found = self.index.get(op)
        if found is not None:
            return found
        depth = self.depth
        if kind == "var":
            d = 0
        elif kind == "const":
            d = 0 if abs(op[1]) <= _EXACT_INT else 1
        elif kind == "mul":  # a product's terms carry the roundings of both factors
            d = 1 + depth[op[1]] + depth[op[2]]
        else:  # a term of a sum comes from one side
            d = 1 + max(depth[op[1]], depth[op[2]])
        self.ops.append(op)
        depth.append(d)
        n = self.index[op] = len(self.ops) - 1
        return n

    def const(self, c: int) -> int:
        return self.emit(("const", c))

    def power(self, v: int, k: int) -> int:
        if k == 1:
            return self.emit(("var", v))
        key = (v, k)
        if key not in self.pow_memo:
            half = self.power(v, k // 2)
            self.pow_memo[key] = self.emit(("mul", half, self.power(v, k - k // 2)))
        return self.pow_memo[key]

    def monomial(self, e: Exps) -> int:
        """Node of ``x^e`` (``e`` non-zero), sharing prefixes."""
        if e in self.mono_memo:
            return self.mono_memo[e]
        support = [v for v, k in enumerate(e) if k]
        last = support[-1]
        p = self.power(last, e[last])
        if len(support) > 1:
            head = tuple(k if v != last else 0 for v, k in enumerate(e))
            p = self.emit(("mul", self.monomial(head), p))
        self.mono_memo[e] = p
        return p

    def scaled(self, c: int, node: int) -> tuple[int, int]:
        """``(s, n)`` with ``c * node = s * value(n)``, ``s = ±1``."""
        s = -1 if c < 0 else 1
        if abs(c) == 1:
            return s, node
        return s, self.emit(("mul", self.const(abs(c)), node))

    def signed_sum(self, s1: int, n1: int, s2: int, n2: int) -> tuple[int, int]:
        if s1 == s2:
            return s1, self.emit(("add", n1, n2))
        return s1, self.emit(("sub", n1, n2))

    def poly(self, terms: dict[Exps, int]) -> tuple[int, int]:
        """``(s, n)`` with ``terms = s * value(n)``; ``terms`` non-empty."""
        content = math.gcd(*terms.values())
        if terms[max(terms)] < 0:
            content = -content
        prim = terms if content == 1 else {e: c // content for e, c in terms.items()}
        key = frozenset(prim.items())
        found = self.poly_memo.get(key)
        if found is None:
            found = self.poly_memo[key] = self._factor(prim)
        s, n = self.scaled(content, found[1])
        return s * found[0], n

    def _factor(self, terms: dict[Exps, int]) -> tuple[int, int]:
        """``(s, n)`` with ``terms = s * value(n)``: Horner in the first variable (see rank)."""
        if len(terms) == 1:
            (e, c), = terms.items()
            if not any(e):
                return (-1 if c < 0 else 1), self.const(abs(c))
            return self.scaled(c, self.monomial(e))
        n = len(terms)
        counts = [n - col.count(0) for col in zip(*terms)]  # terms with each variable
        if self.rank is None:
            v = max(range(self.nvars), key=lambda j: (counts[j], -j))
        else:
            v = min((j for j in range(self.nvars) if counts[j]), key=self.rank.__getitem__)
        groups: dict[int, dict[Exps, int]] = {}
        for e, c in terms.items():
            groups.setdefault(e[v], {})[e[:v] + (0,) + e[v + 1:]] = c
        ks = sorted(groups, reverse=True)
        s, n = self.poly(groups[ks[0]])
        for hi, lo in zip(ks, ks[1:], strict=False):
            n = self.emit(("mul", self.power(v, hi - lo), n))
            sr, nr = self.poly(groups[lo])
            s, n = self.signed_sum(sr, nr, s, n)
        if ks[-1]:
            n = self.emit(("mul", self.power(v, ks[-1]), n))
        return s, n


PLAN_SAMPLE_TERMS = 6000  # above this many terms the variable order is chosen on a sample


def build_program(term_sets: Sequence[Mapping[Exps, int]], denominators: Sequence[int],
                  nvars: int) -> Program:
    """One SLP evaluating ``terms_k / denominators_k`` for every ``k`` (see the module doc).

    The Horner variable order decides the cost; a few orders are tried (the most frequent
    variable at each step, the column order and its reverse, the global frequency order) and
    the program with the fewest operations is kept.  Above PLAN_SAMPLE_TERMS terms the orders
    are compared on a sample of the outputs (every eighth by size) and only the winner is
    built in full: planning a large catalog then costs about 1.5 builds instead of 4."""
    sets = [{tuple(e): int(c) for e, c in terms.items() if c} for terms in term_sets]
    freq = [0] * nvars
    for terms in sets:
        for e in terms:
            for v, k in enumerate(e):
                if k:
                    freq[v] += 1
    by_freq = sorted(range(nvars), key=lambda v: (-freq[v], v))
    ranks: list[Sequence[int] | None] = [None, list(range(nvars)), list(range(nvars))[::-1],
                                         [by_freq.index(v) for v in range(nvars)]]
    total = sum(len(t) for t in sets)
    if total > PLAN_SAMPLE_TERMS and len(sets) > 1:
        by_size = sorted(range(len(sets)), key=lambda k: -len(sets[k]))
        sample = [sets[k] for k in by_size[::8]]
        costs = [_build(sample, [1] * len(sample), nvars, r).cost().flops for r in ranks]
        ranks = [ranks[costs.index(min(costs))]]
    best = None
    for rank in ranks:
        prog = _build(sets, denominators, nvars, rank)
        if best is None or prog.cost().flops < best.cost().flops:
            best = prog
    return best


def _build(sets: Sequence[dict[Exps, int]], denominators: Sequence[int], nvars: int,
           rank: Sequence[int] | None) -> Program:
    b = _Builder(nvars, rank)
    outputs, depths = [], []
    for terms, den in zip(sets, denominators, strict=True):
        if not terms:
            node = b.const(0)
        else:
            s, node = b.poly(terms)
            if s < 0:
                node = b.emit(("sub", b.const(0), node))
        outputs.append(node)
        depths.append(b.depth[node] + (1 if den != 1 else 0))
    return Program(nvars, tuple(b.ops), tuple(outputs), tuple(int(d) for d in denominators),
                   tuple(depths))


def absolute_program(program: Program) -> Program:
    """The program of ``M(x)``: inputs ``|x|``, constants ``|c|``, ``sub`` → ``add``.

    Its inputs are the absolute values of the original inputs (the caller passes ``|x|``)."""
    ops = []
    for op in program.ops:
        if op[0] == "const":
            ops.append(("const", abs(op[1])))
        elif op[0] == "sub":
            ops.append(("add", op[1], op[2]))
        else:
            ops.append(op)
    return Program(program.nvars, tuple(ops), program.outputs, program.denominators, program.depths)


@dataclass(frozen=True)
class APrioriBound:
    """``|fl(p_k)(x) - p_k(x)| <= factor * m**degree`` for every row ``x`` (no overflow or
    underflow), with ``m = max_i |x_i|`` when ``homogeneous``, else ``max(1, max_i |x_i|)``;
    ``m**degree`` and the product by ``factor`` evaluated in float64 by at most ``degree``
    multiplications (see :func:`a_priori_bounds`)."""

    factor: float
    degree: int
    homogeneous: bool


def a_priori_bounds(program: Program) -> tuple[APrioriBound, ...]:
    """Per output, a bound of its rounding error by the largest input magnitude alone.

    ``A_k``, the magnitude program of output ``k`` (:func:`absolute_program`), is a polynomial
    with non-negative coefficients and ``|fl(p_k) - p_k| <= γ_d A_k(|x|) / den_k``.  Its
    lowest and highest degree ``lo <= hi`` follow the program (an input has degree 1, a
    non-zero constant 0, the constant 0 none, a sum the range of both sides, a product their
    sums), and ``K = A_k(1,...,1)``
    (the program run exactly on ones) is the sum of its coefficients.  Each monomial of
    degree ``e`` is at most ``m^e`` at ``|x|``; so ``A_k(|x|) <= K m^hi`` when
    ``lo == hi`` (homogeneous), and ``<= K max(1, m)^hi`` always.  ``factor`` is
    ``γ_d K / den_k`` (``K`` rounded up) times ``1 + 2(hi + 4) u``, rounded up: that covers
    the three roundings of computing it and the ``hi`` of evaluating ``factor * m**hi`` by
    multiplications (``(1 + u)^n <= 1 + 2 n u``).

    Examples
    --------
    >>> import flint
    >>> x, y = flint.fmpz_mpoly_ctx.get(("x", "y"), "lex").gens()
    >>> prog = build_program([{(2, 0): 1, (0, 2): -3}], [1], 2)  # x^2 - 3 y^2
    >>> b = a_priori_bounds(prog)[0]
    >>> b.degree, b.homogeneous, b.factor > 4 * gamma(prog.depths[0]) * (1 - 1e-9)
    (2, True, True)
    """
    ones: list[int] = []
    degs: list[tuple[int, int] | None] = []  # (lo, hi); None: the zero polynomial
    for op in program.ops:
        kind = op[0]
        if kind == "var":
            ones.append(1)
            degs.append((1, 1))
        elif kind == "const":
            ones.append(abs(op[1]))
            degs.append((0, 0) if op[1] else None)
        else:
            a, b = op[1], op[2]
            da, db = degs[a], degs[b]
            if kind == "mul":
                ones.append(ones[a] * ones[b])
                degs.append(None if da is None or db is None
                            else (da[0] + db[0], da[1] + db[1]))
            else:
                ones.append(ones[a] + ones[b])
                degs.append(db if da is None else da if db is None
                            else (min(da[0], db[0]), max(da[1], db[1])))
    out = []
    for k, node in enumerate(program.outputs):
        lo, d = degs[node] or (0, 0)
        try:
            scale = float(ones[node])
            if scale < ones[node]:
                scale = math.nextafter(scale, math.inf)
        except OverflowError:
            scale = math.inf
        f = gamma(program.depths[k]) * scale / program.denominators[k]
        f = math.nextafter(f * (1 + 2 * (d + 4) * UNIT_ROUNDOFF), math.inf)
        out.append(APrioriBound(f, d, lo == d))
    return tuple(out)


__all__ = [
    "APrioriBound", "OpCount", "PLAN_SAMPLE_TERMS", "Program", "UNIT_ROUNDOFF",
    "a_priori_bounds", "absolute_program", "build_program", "gamma", "integer_terms",
    "naive_cost",
]
