"""Benchmark of the Cayley readings of discovered relations (issue 23).

For each case: the discovery (``--verify none``), then, on the relations the table leaves
without a reading (theorems and hypotheses), the time of
:func:`bracketalg.geometry.cayley.cayley_factor` (per relation: mean and max; forms tried
as ``discover`` does) and how many were factored, got a ratio reading only, or
none.  Then the classical forms of the tests, one factorization each.

    python scripts/bench_cayley.py
"""

from __future__ import annotations

import time
from pathlib import Path

from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.cayley import Factorization, cayley_factor
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.discover import discover

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

CASES = [
    ("triangle_medians.geo", 2, "euclidean", None),
    ("parallelogram.geo", 2, "euclidean", None),
    ("rectangle.geo", 2, "euclidean", None),
    ("euler_line.geo", 2, "euclidean", None),
    ("place_des_arcades.mpl", 3, "euclidean", ["p4", "p6", "p8", "p9"]),
]

CLASSICAL = [
    ("concurrency", "|A D E| |B C F| - |A D B| |E C F|", 2),
    ("harmonic", "|X Y P| |Z W R| + |X Y R| |Z W P|", 2),
    ("menelaus", "|B U V| |C W X| |C A F| - |C U V| |C W X| |B A F| + |C U V| |A W X| |B C F|", 2),
    ("desargues product", "|a b c| |a1 b1 c1| |a b b1| |a1 c c1| - |a b c| |a1 b1 c1| |a1 b b1| "
     "|a c c1|", 2),
    ("issue 23", "H(p4) Q(p6, p8) Q(p8, p9) - H(p4) Q(p6, p9) Q(p8, p8) - H(p6) Q(p4, p8) "
     "Q(p8, p9) + H(p6) Q(p4, p9) Q(p8, p8) + H(p8) Q(p4, p8) Q(p6, p9) - H(p8) Q(p4, p9) "
     "Q(p6, p8)", 3),
]


def main() -> None:
    print("case | degree | group | theorems | unread by the table | factored | ratio only | "
          "none | discover s | cayley s per relation (mean / max)")
    for name, degree, group, points in CASES:
        config = read_configuration(EXAMPLES / name)
        t0 = time.perf_counter()
        result = discover(config, degree, group=group, points=points, verification="none")
        total = time.perf_counter() - t0
        unread = [r for r in result.theorems + result.hypotheses if r.interpretation is None]
        restated = sum(1 for r in unread if r.hypothesis)
        times = []
        for r in unread:
            t1 = time.perf_counter()
            for form in [r.relation, *(e.relation for e in r.equivalent)][:3]:
                if isinstance(cayley_factor(form, config.dimension), Factorization):
                    break
            times.append(time.perf_counter() - t1)
        factored = sum(1 for r in unread if r.cayley and r.cayley.expression)
        ratio = sum(1 for r in unread if r.cayley and not r.cayley.expression
                    and r.cayley.reading)
        none = len(unread) - factored - ratio
        mean = sum(times) / len(times) if times else 0.0
        print(f"{name} | {degree} | {group} | {len(result.theorems)} | {len(unread)} | "
              f"{factored} ({restated} restate a constraint) | {ratio} | {none} | {total:.2f} | "
              f"{mean:.3f} / {max(times, default=0.0):.3f}")
    print()
    print("classical form | factorization | seconds")
    for label, text, dim in CLASSICAL:
        t0 = time.perf_counter()
        fact = cayley_factor(parse_bracket_expression(text), dim)
        print(f"{label} | {fact} | {time.perf_counter() - t0:.3f}")


if __name__ == "__main__":
    main()
