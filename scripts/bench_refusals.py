"""Time and peak memory of the absurd requests of issue 16, each refused by its estimate.

    python scripts/bench_refusals.py

Every request runs in its own process; the peer in the same run is ``bracketalg --version``
(the cost of starting the CLI), so each line shows what the refusal adds to a bare start.
Before the fix, ``catalog --form binary --degree 1000000000 --max-degree 4`` reached 9 GB in
15 s and ``fit``/``pose --degree 1000000000`` grew without bound.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
HORSE = str(REPO / "examples" / "shapes" / "horse.csv")
GLYPH = str(REPO / "examples" / "shapes" / "glyph_A.csv")

REQUESTS = {
    "peer: --version": ["--version"],
    "catalog binary degree 1000, max-degree 4": [
        "catalog", "--form", "binary", "--degree", "1000", "--max-degree", "4"],
    "catalog binary degree 5, max-degree 1000": [
        "catalog", "--form", "binary", "--degree", "5", "--max-degree", "1000"],
    "fit degree 1000": ["fit", HORSE, "--degree", "1000"],
    "pose degree 1000": ["pose", HORSE, GLYPH, "--degree", "1000"],
    "prove --trials 0": ["prove", str(REPO / "examples" / "triangle_medians.geo"),
                         "collinear A B A1", "--trials", "0", "--probabilistic"],
}


def measure(argv: list[str]) -> tuple[int, float, float, str]:
    """(exit status, wall seconds, peak RSS in MB of that child, first line of stderr)."""
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    code = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], "
            "capture_output=True, text=True); "
            "print(p.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); "
            "print((p.stderr.splitlines() or [''])[0])")
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", code, sys.executable, "-m", "bracketalg", *argv],
                         capture_output=True, text=True, env=env, timeout=600).stdout
    seconds = time.perf_counter() - start
    head, first = (out.splitlines() + ["", ""])[:2]
    rc, rss_kb = (int(x) for x in head.split())
    return rc, seconds, rss_kb / 1024, first


def main() -> int:
    print(f"{'request':44} {'exit':>4} {'seconds':>8} {'peak MB':>8}  first line of stderr")
    for name, argv in REQUESTS.items():
        rc, seconds, mb, first = measure(argv)
        print(f"{name:44} {rc:>4} {seconds:8.2f} {mb:8.1f}  {first[:90]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
