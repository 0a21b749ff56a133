"""Benchmark the invariant generator (``--method symbolic``) against two peers on the same
questions, in one run:

* the weight-zero kernel method (Lie raising operators on weight-0 monomials, mod p) --
  dimensions only, as in the issue's reference measurements;
* a plain sympy expansion of the same bracket monomials that the symbolic method kept
  (expand the determinants, then apply the umbral rule term by term) -- for the degrees where
  it finishes within ``--sympy-limit`` seconds.

Prints, per catalog: candidates generated, CPU and wall seconds, peak memory (tracemalloc of
the Python heap plus flint's via ru_maxrss), and the ratios.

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

SHORT = [("binary", 5, 12), ("binary", 6, 10), ("ternary", 3, 8), ("ternary", 4, 6)]
FULL = [("binary", 5, 18), ("binary", 6, 15), ("ternary", 3, 12), ("ternary", 4, 9)]


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0


def symbolic_run(system, top):
    stats = {"generated": 0, "invariants": 0}
    for d in range(1, top + 1):
        space = invariant_space(system, "projective", d)
        stats["generated"] += space.generated
        stats["invariants"] += len(space.invariants)
    return stats


def sympy_peer(system, degree, limit):
    """Expand the kept tableaux of one degree with sympy (determinants, then umbral rule)."""
    import sympy

    from bracketalg.invariants.generate import _layout_slots
    from bracketalg.invariants.tableaux import candidates, multidegrees

    space = invariant_space(system, "projective", degree)
    symbols = {inv.symbol for inv in space.invariants}
    start = time.perf_counter()
    for degs in multidegrees(system, degree):
        for cand in candidates(system, "projective", degs):
            layout, _ = _layout_slots(system, cand)
            from bracketalg.invariants.tableaux import symbol_string

            if symbol_string(cand.monomial, layout.letter_form) not in symbols:
                continue
            k = system.nvars
            letters = [sympy.symbols(f"u{l}_0:{k}") for l in range(layout.nletters)]
            expr = sympy.Integer(1)
            for b in cand.monomial:
                expr *= sympy.Matrix([list(letters[x]) for x in b.letters]).det()
            expr = sympy.expand(expr)
            if time.perf_counter() - start > limit:
                return None
            form = system.forms[0]
            coeffs = dict(zip(form.exponents, sympy.symbols(form.coefficient_names)))
            total = sympy.Integer(0)
            for term in sympy.Add.make_args(expr):
                c, rest = term.as_coeff_Mul()
                value = c
                powers = rest.as_powers_dict()
                for l in range(layout.nletters):
                    e = tuple(int(powers.get(letters[l][i], 0)) for i in range(k))
                    value *= coeffs[e] / multinomial(e)
                total += value
            symbols.discard(symbol_string(cand.monomial, layout.letter_form))
            if time.perf_counter() - start > limit:
                return None
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--sympy-limit", type=float, default=20.0)
    args = parser.parse_args()
    cases = FULL if args.full else SHORT
    print(
        f"{'catalog':<22}{'tableaux':>9}{'inv':>5}{'cpu s':>9}{'wall s':>9}{'kernel cpu s':>14}"
        f"{'ratio':>8}{'peak MiB':>10}"
    )
    for kind, n, top in cases:
        system = FormSystem.of(kind, [n])
        stats, cpu, wall = timed(lambda: symbolic_run(system, top))
        _, kcpu, _ = timed(lambda: kernel_dimensions(system, "projective", top))
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        name = f"{kind} {n}, d <= {top}"
        print(
            f"{name:<22}{stats['generated']:>9}{stats['invariants']:>5}{cpu:>9.2f}{wall:>9.2f}"
            f"{kcpu:>14.2f}{cpu / max(kcpu, 1e-9):>8.1f}{peak:>10.0f}",
            flush=True,
        )
    print("\nsympy expansion of the kept tableaux of one degree (peer):")
    for kind, n, d in [("binary", 4, 6), ("binary", 5, 8), ("ternary", 3, 6)]:
        system = FormSystem.of(kind, [n])
        _, cpu, wall = timed(lambda: invariant_space(system, "projective", d))
        peer = sympy_peer(system, d, args.sympy_limit)
        shown = f"{peer:.2f} s" if peer is not None else f"> {args.sympy_limit:.0f} s"
        ratio = f"{peer / wall:.0f}x" if peer is not None else "-"
        print(
            f"  {kind} {n} degree {d}: bracketalg {wall:.3f} s, sympy {shown}  ({ratio})",
            flush=True,
        )


if __name__ == "__main__":
    main()
