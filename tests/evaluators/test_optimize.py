"""The straight-line programs of :mod:`bracketalg.evaluators.optimize`: the rounding depth
(the number of rounding factors a term of the expansion carries, counted independently by
unfolding the program into its expansion tree), and the Horner order chosen on a sample of
a large family of outputs (values against exact integer evaluation)."""

from __future__ import annotations

import random

import pytest

from bracketalg.evaluators import optimize
from bracketalg.evaluators.optimize import build_program

SEED = 20261220


def roundings_by_unfolding(prog, node, memo=None):
    """Max number of rounded operations in a term of ``node``'s expansion, by unfolding the
    program: a product's terms are pairs of terms of its factors (their roundings add), a
    sum's terms are those of either side; an exact integer constant or input has none."""
    memo = {} if memo is None else memo
    if node not in memo:
        op = prog.ops[node]
        if op[0] == "var":
            memo[node] = 0
        elif op[0] == "const":
            memo[node] = 0 if abs(op[1]) <= 2**53 else 1
        else:
            a = roundings_by_unfolding(prog, op[1], memo)
            b = roundings_by_unfolding(prog, op[2], memo)
            memo[node] = 1 + (a + b if op[0] == "mul" else max(a, b))
    return memo[node]


def evaluate_exactly(prog, x):
    vals = []
    for op in prog.ops:
        if op[0] == "var":
            vals.append(x[op[1]])
        elif op[0] == "const":
            vals.append(op[1])
        else:
            a, b = vals[op[1]], vals[op[2]]
            vals.append(a + b if op[0] == "add" else a - b if op[0] == "sub" else a * b)
    return vals


@pytest.mark.parametrize("k", [2, 3, 4, 7, 8, 12])
def test_power_depth_counts_every_multiplication(k):
    """x^k from any product tree carries k - 1 roundings (x^4 = (x^2)^2: three, though the
    longest chain of operations is two)."""
    prog = build_program([{(k,): 1}], [1], 1)
    assert prog.depths == (k - 1,)


def test_depths_equal_the_unfolded_count():
    rng = random.Random(SEED)
    sets = [{tuple(rng.randrange(5) for _ in range(3)): rng.choice([-3, 1, 2, 7, 2**60 + 1])
             for _ in range(25)} for _ in range(4)]
    prog = build_program(sets, [1, 3, 1, 1], 3)
    memo: dict = {}
    for k, node in enumerate(prog.outputs):
        want = roundings_by_unfolding(prog, node, memo) + (prog.denominators[k] != 1)
        assert prog.depths[k] == want


def test_order_chosen_on_a_sample_gives_an_exact_program(monkeypatch):
    """Above PLAN_SAMPLE_TERMS terms only the order that wins on a sample is built: the
    program still evaluates every output exactly, and costs no more than the worst order."""
    rng = random.Random(SEED + 1)
    sets = [{tuple(rng.randrange(4) for _ in range(4)): rng.randrange(-9, 10) or 1
             for _ in range(40)} for _ in range(20)]
    full = build_program(sets, [1] * 20, 4)
    monkeypatch.setattr(optimize, "PLAN_SAMPLE_TERMS", 10)
    built = []
    real = optimize._build
    monkeypatch.setattr(optimize, "_build", lambda *a: built.append(a[1]) or real(*a))
    prog = build_program(sets, [1] * 20, 4)
    assert len(built) == 5 and len(built[0]) < len(sets) == len(built[-1])  # 4 on the sample
    worst = max(real(sets, [1] * 20, 4, r).cost().flops
                for r in (None, [0, 1, 2, 3], [3, 2, 1, 0]))
    assert full.cost().flops <= prog.cost().flops <= worst
    for _ in range(5):
        x = [rng.randrange(-50, 50) for _ in range(4)]
        vals = evaluate_exactly(prog, x)
        for k, terms in enumerate(sets):
            want = sum(c * x[0]**e[0] * x[1]**e[1] * x[2]**e[2] * x[3]**e[3]
                       for e, c in terms.items())
            assert vals[prog.outputs[k]] == want


def _float_value(prog, row):
    """The program run in float64 (no FMA: Python floats), one value per op."""
    vals = []
    for op in prog.ops:
        if op[0] == "var":
            vals.append(row[op[1]])
        elif op[0] == "const":
            vals.append(float(op[1]))
        else:
            a, b = vals[op[1]], vals[op[2]]
            vals.append(a + b if op[0] == "add" else a - b if op[0] == "sub" else a * b)
    return vals


@pytest.mark.parametrize("homogeneous", [True, False])
def test_a_priori_bound_covers_the_rounding_error_and_the_magnitude_bound(homogeneous):
    """``factor * m^degree`` is at least the exact rounding error of the float program
    (exact rational evaluation of the same rows) and at least ``γ_d A(|x|)`` (the magnitude
    program run exactly): it is the magnitude bound with every |x_i| raised to the max."""
    from fractions import Fraction

    rng = random.Random(SEED + homogeneous)
    if homogeneous:
        sets = [{e: rng.choice([-5, -1, 1, 3, 2**55 + 1]) for e in
                 [tuple(rng.choice([(4, 0, 0), (0, 4, 0), (1, 2, 1), (2, 1, 1), (0, 0, 4)]))
                  for _ in range(5)]}]
    else:
        sets = [{tuple(rng.randrange(4) for _ in range(3)): rng.choice([-7, 1, 2])
                 for _ in range(12)}]
    sets.append({(1, 1, 0): 1, (0, 0, 2): -1})
    prog = build_program(sets, [1, 3], 3)
    bounds = optimize.a_priori_bounds(prog)
    assert [b.homogeneous for b in bounds] == [homogeneous, True]
    absprog = optimize.absolute_program(prog)
    for _ in range(200):
        row = [rng.uniform(-2, 2) * 10 ** rng.randint(-3, 3) for _ in range(3)]
        m = max(abs(v) for v in row)
        vals = _float_value(prog, row)
        exact = evaluate_exactly(prog, [Fraction(v) for v in row])
        mags = evaluate_exactly(absprog, [Fraction(abs(v)) for v in row])
        for k, b in enumerate(bounds):
            node, den = prog.outputs[k], prog.denominators[k]
            base = m if b.homogeneous else max(1.0, m)
            apriori = Fraction(b.factor) * Fraction(base) ** b.degree
            err = abs(Fraction(vals[node] / den) - exact[node] / den) if den == 1 else \
                abs(Fraction(vals[node]) - exact[node]) / den
            assert err <= apriori
            g = Fraction(optimize.gamma(prog.depths[k]))
            assert g * mags[node] / den <= apriori
