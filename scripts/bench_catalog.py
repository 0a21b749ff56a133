"""Benchmark the invariant generator (``--method symbolic``) against two peers, in one run:

* the weight-zero kernel method (Lie raising operators on weight-0 monomials, mod p;
  ``bracketalg.invariants.lie``) computing the same invariant spaces' dimensions;
* a plain sympy expansion of the same bracket monomials that the symbolic method expanded
  (expand the determinants, then apply the umbral rule term by term), for one degree each.

Prints, per catalog: candidate tableaux generated, products used, CPU and wall seconds of
generation + linear pruning (``build_catalog``), peak memory (ru_maxrss), the kernel peer's
CPU seconds and the ratio.

    python scripts/bench_catalog.py            # short run
    python scripts/bench_catalog.py --full     # the issue's targets
"""

from __future__ import annotations

import argparse
import resource
import time

from bracketalg.invariants.forms import FormSystem, multinomial
from bracketalg.invariants.generate import invariant_space
from bracketalg.invariants.lie import kernel_dimensions
from bracketalg.invariants.pipeline import build_catalog
from bracketalg.invariants.tableaux import letter_names

SHORT = [("binary", 5, 12), ("binary", 6, 10), ("ternary", 3, 8), ("ternary", 4, 6)]
FULL = [("binary", 5, 18), ("binary", 6, 15), ("ternary", 3, 12), ("ternary", 4, 9)]


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0


def sympy_expand(system: FormSystem, monomial, letter_form) -> float:
    """Seconds for sympy to expand one bracket monomial and apply the umbral rule."""
    import sympy

    start = time.perf_counter()
    k = system.nvars
    form = system.forms[0]
    names = letter_names(letter_form)
    letters = [sympy.symbols(f"{n}_0:{k}") for n in names]
    expr = sympy.Integer(1)
    for b in monomial:
        rows = [list(letters[x]) if x >= 0 else [0] * (k - 1) + [1] for x in b.letters]
        expr *= sympy.Matrix(rows).det()
    expr = sympy.expand(expr)
    coeffs = dict(zip(form.exponents, sympy.symbols(form.coefficient_names)))
    total = sympy.Integer(0)
    for term in sympy.Add.make_args(expr):
        c, rest = term.as_coeff_Mul()
        powers = rest.as_powers_dict()
        value = c
        for lt in letters:
            e = tuple(int(powers.get(lt[i], 0)) for i in range(k))
            value *= coeffs[e] / multinomial(e)
        total += value
    sympy.expand(total)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--full", action="store_true")
    args = parser.parse_args()
    cases = FULL if args.full else SHORT
    print(f"{'catalog':<22}{'tableaux':>9}{'products':>9}{'cpu s':>8}{'wall s':>8}"
          f"{'kernel cpu s':>13}{'ratio':>7}{'peak MiB':>9}")
    for kind, n, top in cases:
        system = FormSystem.of(kind, [n])
        cat, cpu, wall = timed(lambda s=system, t=top: build_catalog(s, "projective", t))
        _, kcpu, _ = timed(lambda s=system, t=top: kernel_dimensions(s, "projective", t))
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        tab = cat.provenance.get("tableaux", {})
        generated = sum(v["generated"] for v in tab.values())
        products = sum(1 for i in cat.invariants if i.symbol and i.symbol.count("[") > 0) - len(
            [i for i in cat.invariants if i.generator])
        name = f"{kind} {n}, d <= {top}"
        print(f"{name:<22}{generated:>9}{max(products, 0):>9}{cpu:>8.2f}{wall:>8.2f}{kcpu:>13.2f}"
              f"{cpu / max(kcpu, 1e-9):>7.1f}{peak:>9.0f}", flush=True)
    print("\nsympy expansion of the same kept tableaux (one degree each):")
    for kind, n, d in [("binary", 4, 6), ("binary", 5, 8), ("ternary", 3, 6), ("ternary", 4, 3)]:
        system = FormSystem.of(kind, [n])
        space, _, wall = timed(lambda s=system, dd=d: invariant_space(s, "projective", dd))
        peer = sum(sympy_expand(system, inv.monomial, inv.letter_form)
                   for inv in space.invariants if inv.monomial is not None)
        print(f"  {kind} {n} degree {d}: bracketalg {wall:.3f} s (screening + expansion), "
              f"sympy {peer:.3f} s for the expansions alone ({peer / wall:.0f}x)", flush=True)


if __name__ == "__main__":
    main()
