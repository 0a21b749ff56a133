"""Benchmark the invariant pruners (issue 3): CPU and wall seconds and peak memory per catalog.

    python scripts/bench_pruner.py                 # the default catalogs, both pruners
    python scripts/bench_pruner.py --full          # adds the binary septic and ternary quartic
    python scripts/bench_pruner.py --flint         # also python-flint's buchberger_naive

Each catalog runs in a child process (so that its peak resident memory is its own).  The
invariant spaces come from ``--generator kernel`` (the exact Lie-kernel method, default) or
``symbolic`` (the tableau generator); "gen" is their time, the pruners' times come after.
The Gröbner-basis rows time one ideal computation -- the binary quintic's degree 4, 8, 12
invariants, truncated at degree 18 -- in our engine, in python-flint's ``buchberger_naive``
(``--flint``; its ``autoreduction`` is not run: it took minutes) and in Singular / Macaulay2
when they are installed (``apt-get install singular macaulay2``; skipped otherwise).
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CATALOGS = {  # name: (form kind, form degree, max degree)
    "binary-quintic-18": ("binary", 5, 18),
    "binary-sextic-15": ("binary", 6, 15),
    "binary-octic-10": ("binary", 8, 10),
    "ternary-cubic-12": ("ternary", 3, 12),
}
FULL = {"binary-septic-16": ("binary", 7, 16), "ternary-quartic-9": ("ternary", 4, 9)}


def clocks() -> tuple[float, float]:
    return time.process_time(), time.perf_counter()


def spaces_for(kind: str, n: int, top: int, generator: str):
    from bracketalg.invariants.forms import FormSystem
    from bracketalg.invariants.generate import DegreeSpace, Invariant, invariant_space
    from bracketalg.invariants.lie import kernel_invariant_space

    system = FormSystem.of(kind, [n])
    out = []
    for d in range(1, top + 1):
        if generator == "symbolic":
            out.append(invariant_space(system, "projective", d))
            continue
        ks = kernel_invariant_space(system, "projective", d, exact=True)
        invs = tuple(Invariant(d, w, None, f) for w, f in zip(ks.weights, ks.basis, strict=True))
        out.append(DegreeSpace(d, ks.dimension, invs))
    return out


def run_catalog(name: str, generator: str, exact: bool) -> dict:
    from bracketalg.invariants.prune import prune

    kind, n, top = {**CATALOGS, **FULL}[name]
    c0, w0 = clocks()
    spaces = spaces_for(kind, n, top, generator)
    c1, w1 = clocks()
    row = {"catalog": name, "gen_cpu": c1 - c0, "gen_wall": w1 - w0}
    for method in ("linear", "groebner"):
        a, b = clocks()
        res = prune(spaces, method, group="projective", exact=exact)
        c, d = clocks()
        row[method] = {
            "cpu": c - a,
            "wall": d - b,
            "degrees": res.generator_degrees,
            "relations": {k: v for k, v in res.relations_by_degree.items() if v},
        }
    row["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return row


def quintic_ideal():
    from bracketalg.invariants.prune import prune

    spaces = spaces_for("binary", 5, 12, "kernel")
    return [g.polynomial for g in prune(spaces, "linear").generators], spaces[0]


def run_groebner(engine: str) -> dict:
    polys, _ = quintic_ideal()
    a, b = clocks()
    if engine == "ours":
        from bracketalg.algebra.groebner import groebner_basis

        gb = groebner_basis(polys, 18)
        size = len(gb.elements)
    else:
        import flint

        vec = flint.fmpz_mpoly_vec(polys, polys[0].context()).buchberger_naive()
        size = len(vec)
    c, d = clocks()
    return {
        "engine": engine,
        "cpu": c - a,
        "wall": d - b,
        "basis": size,
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def external_groebner(tool: str) -> dict | None:
    exe = shutil.which({"singular": "Singular", "macaulay2": "M2"}[tool])
    if exe is None:
        return None
    polys, _ = quintic_ideal()
    names = polys[0].context().names()
    text = ", ".join(str(f) for f in polys)
    with tempfile.TemporaryDirectory() as tmp:
        if tool == "singular":
            script = Path(tmp, "gb.sing")
            script.write_text(
                f"ring r = 0, ({','.join(names)}), dp; degBound = 18;\n"
                f"ideal i = {text};\nideal g = std(i);\n"
                "print(size(g)); quit;\n"
            )
            cmd = [exe, "-q", str(script)]
        else:
            script = Path(tmp, "gb.m2")
            script.write_text(
                f"R = QQ[{','.join(names)}]; I = ideal({text});\n"
                "G = gb(I, DegreeLimit => 18); print numgens source gens G; exit 0\n"
            )
            cmd = [exe, "--script", str(script)]
        w0 = time.perf_counter()
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(cmd, check=True, capture_output=True)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    return {
        "engine": tool,
        "cpu": cpu,
        "wall": time.perf_counter() - w0,
        "basis": None,
        "peak_mib": after.ru_maxrss / 1024,
    }


def child(args: list[str]) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, *args], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="add the binary septic and ternary quartic")
    ap.add_argument("--flint", action="store_true", help="time python-flint's buchberger_naive too")
    ap.add_argument("--generator", choices=["kernel", "symbolic"], default="kernel")
    ap.add_argument("--inexact", action="store_true", help="skip the exact verification")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    ap.add_argument("--gb", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(run_catalog(args.one, args.generator, not args.inexact)))
        return 0
    if args.gb:
        print(json.dumps(run_groebner(args.gb)))
        return 0
    names = list(CATALOGS) + (list(FULL) if args.full else [])
    print(
        f"{'catalog':22} {'gen cpu/wall s':>15} {'linear cpu/wall s':>18}"
        f" {'groebner cpu/wall s':>20}"
        f" {'peak MiB':>9}  generator degrees"
    )
    for name in names:
        extra = ["--generator", args.generator] + (["--inexact"] if args.inexact else [])
        r = child(["--one", name, *extra])
        lin, gro = r["linear"], r["groebner"]
        agree = "" if lin["degrees"] == gro["degrees"] else "  DISAGREE"
        print(
            f"{name:22} {r['gen_cpu']:7.2f}/{r['gen_wall']:<7.2f}"
            f" {lin['cpu']:9.2f}/{lin['wall']:<8.2f}"
            f" {gro['cpu']:10.2f}/{gro['wall']:<9.2f} {r['peak_mib']:9.0f}  {lin['degrees']}{agree}"
        )
    print("\nGröbner basis of the binary quintic's I4, I8, I12 (truncated at degree 18):")
    rows = [child(["--gb", "ours"])] + ([child(["--gb", "flint"])] if args.flint else [])
    for tool in ("singular", "macaulay2"):
        ext = external_groebner(tool)
        if ext is None:
            print(f"  {tool}: not installed (apt-get install {tool}); skipped")
        else:
            rows.append(ext)
    for r in rows:
        print(
            f"  {r['engine']:10} cpu {r['cpu']:7.2f} s  wall {r['wall']:7.2f} s  "
            f"peak {r['peak_mib']:6.0f} MiB  basis {r['basis']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
