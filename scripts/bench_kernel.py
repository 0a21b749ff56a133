"""Benchmark the weight-zero kernel method (``bracketalg.invariants.lie``).

Prints, for the four spaces quoted in issue 2, the dimension of the invariants of each degree
(the common kernel of the raising operators on the weight-(w, …, w) monomials, mod p), the
number of monomials searched, and CPU / wall seconds and peak memory.  The default run is
short; ``--full`` goes to the issue's ranges (binary quintic through 18, sextic through 15,
ternary cubic through 12, ternary quartic through 9).

    python scripts/bench_kernel.py [--full] [--exact]
    python scripts/bench_kernel.py --septic 16 [--workers 2]

``--septic D``: the binary septic's exact kernel of degree D alone (the catalog's serial
bottleneck before the multi-modular kernel), serial, on a pool of ``--workers`` processes and
on a Dask LocalCluster of as many worker processes, against FLINT's fraction-free
``fmpz_mat`` nullspace of the same matrix (the previous algorithm) in the same run.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from bracketalg.invariants import lie
from bracketalg.invariants.exact_kernel import KernelStats, reduced_kernel
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.lie import kernel_invariant_space
from bracketalg.parallel import make_executor

CASES = [  # (form kind, degree, short range, full range, the peer on the full range)
    ("binary", 5, 12, 18, "0.5 CPU-s"),
    ("binary", 6, 10, 15, "2.2 s"),
    ("ternary", 3, 8, 12, "7.5 s"),
    ("ternary", 4, 6, 9, "138 s"),
]


def _septic_matrix(degree: int):
    system = FormSystem.of("binary", [7])
    (op,) = lie.kernel_generators(system, "projective")
    (degs,) = lie._multidegrees(system, degree)
    (space,) = [s for s in lie.weight_spaces(system, "projective", degs, None) if len(s[2])]
    w, _h, monos = space
    col_of, sign, ncols = lie.swap_symmetry(system, "projective", monos, w)
    m = lie._fold_columns(lie.operator_matrix(op, monos), col_of, sign, ncols)
    return m.nrows, m.ncols, m.rows, m.cols, m.vals


def septic(degree: int, workers: int) -> None:
    """The septic's degree-``degree`` exact kernel: multi-modular serial / pool / Dask, and
    the fmpz_mat nullspace (the previous algorithm) on the same matrix."""
    entries = _septic_matrix(degree)
    print(f"binary septic, degree {degree}: a {entries[0]} x {entries[1]} operator matrix, "
          f"{len(entries[4])} entries")
    with make_executor("processes", workers) as pool, make_executor("dask", workers) as dask:
        reduced_kernel(*_septic_matrix(8), pool)  # warm: JIT, imports
        reduced_kernel(*_septic_matrix(8), dask)
        results = {}
        for name, ex in (("serial", None), ("processes", pool), ("dask", dask)):
            stats = KernelStats()
            t = time.perf_counter()
            results[name] = reduced_kernel(*entries, ex, stats=stats)
            secs = time.perf_counter() - t
            print(f"    multi-modular, {name:9}: {secs:7.2f} s  ({len(stats.primes)} primes, "
                  f"nullity {len(results[name][0])})", flush=True)
    t = time.perf_counter()
    mat = lie._Field(None).sparse(*entries)
    _basis, nullity = mat.nullspace()
    print(f"    fmpz_mat nullspace       : {time.perf_counter() - t:7.2f} s  (nullity {nullity})")
    same = all(r[0] == results["serial"][0] and np.array_equal(r[1], results["serial"][1])
               for r in results.values())
    print(f"    identical bases on every executor: {'yes' if same else 'NO'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the issue's full degree ranges")
    parser.add_argument("--exact", action="store_true", help="compute over QQ instead of mod p")
    parser.add_argument("--group", default="projective",
                        choices=["projective", "affine", "euclidean"])
    parser.add_argument("--septic", type=int, metavar="D",
                        help="time the binary septic's exact kernel of degree D alone")
    parser.add_argument("--workers", type=int, default=2, help="for --septic (2)")
    args = parser.parse_args()
    if args.septic:
        septic(args.septic, args.workers)
        return
    for kind, n, short, full, peer in CASES:
        system = FormSystem.of(kind, [n])
        top = full if args.full else short
        cpu, wall = time.process_time(), time.perf_counter()
        dims, monomials = {}, 0
        for d in range(1, top + 1):
            space = kernel_invariant_space(system, args.group, d, exact=args.exact, basis=False)
            dims[d], monomials = space.dimension, monomials + space.monomials
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"{kind} n={n} {args.group} through degree {top}: "
              f"{' '.join(str(dims[d]) for d in sorted(dims))}")
        print(f"    {monomials} monomials, {cpu:.2f} CPU-s, {wall:.2f} s wall, "
              f"peak RSS {peak:.0f} MiB (peer on the full range: {peer})", flush=True)


if __name__ == "__main__":
    main()
