"""Benchmark the weight-zero kernel method (``bracketalg.invariants.lie``).

Prints, for the four spaces quoted in issue 2, the dimension of the invariants of each degree
(the common kernel of the raising operators on the weight-(w, …, w) monomials, mod p), the
number of monomials searched, and CPU / wall seconds and peak memory.  The default run is
short; ``--full`` goes to the issue's ranges (binary quintic through 18, sextic through 15,
ternary cubic through 12, ternary quartic through 9).

    python scripts/bench_kernel.py [--full] [--exact]
"""

from __future__ import annotations

import argparse
import resource
import time

from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.lie import kernel_invariant_space

CASES = [  # (form kind, degree, short range, full range, the peer on the full range)
    ("binary", 5, 12, 18, "0.5 CPU-s"),
    ("binary", 6, 10, 15, "2.2 s"),
    ("ternary", 3, 8, 12, "7.5 s"),
    ("ternary", 4, 6, 9, "138 s"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="the issue's full degree ranges")
    parser.add_argument("--exact", action="store_true", help="compute over QQ instead of mod p")
    parser.add_argument("--group", default="projective",
                        choices=["projective", "affine", "euclidean"])
    args = parser.parse_args()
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
