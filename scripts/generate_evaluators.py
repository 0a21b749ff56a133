"""Regenerate the numpy evaluator of every committed catalog: ``catalogs/<name>_eval.py``.

    python scripts/generate_evaluators.py           # write the evaluators
    python scripts/generate_evaluators.py --check   # exit 1 if one is missing or stale
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bracketalg.evaluators.codegen import plan_catalog, render, write_plan
from bracketalg.invariants.catalog import read_catalog
from bracketalg.progress import Progress

REPO = Path(__file__).resolve().parent.parent


def evaluator_path(catalog_path: Path) -> Path:
    return catalog_path.with_name(catalog_path.stem + "_eval.py")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--catalogs", type=Path, default=REPO / "catalogs")
    ap.add_argument("--check", action="store_true", help="only check that they are up to date")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress on standard error")
    args = ap.parse_args(argv)
    stale = []
    paths = sorted(args.catalogs.glob("*.json"))
    with Progress("evaluators", total=len(paths), unit="catalog", quiet=args.quiet) as bar:
        for path in paths:
            bar.set_status(path.name)
            plan = plan_catalog(read_catalog(path), absolute=False)
            target = evaluator_path(path)
            if args.check:
                if not target.exists() or target.read_text() != render(plan)["py"]:
                    stale.append(target)
                bar.update(1)
                continue
            write_plan(plan, target)
            bar.update(1)
            print(f"{target.relative_to(REPO) if target.is_relative_to(REPO) else target}: "
                  f"{plan.report()}")
    for target in stale:
        print(f"stale or missing: {target}", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
