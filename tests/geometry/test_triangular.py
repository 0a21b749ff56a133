"""geometry.triangular: the triangular sets of plans with blocks and the block prover.

Oracles: fresh instances drawn independently of the triangular set (each block solved again
at new random values) lie on its component; the exact proof of Example 5 as the paper gives
it (characteristic sets, no constructive order).
"""

from __future__ import annotations

import random
from pathlib import Path

from bracketalg.geometry.blocks import plan_with_blocks, realize_plan
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.dof import Field
from bracketalg.geometry.triangular import BlockProver, TriangularSet

COUPLED = Path(__file__).resolve().parents[2] / "examples" / "coupled"


def test_example_5_block_and_exact_proof():
    cfg = read_configuration(COUPLED / "rectangle_example5.geo")
    pl = plan_with_blocks(cfg)
    (block,) = pl.blocks
    # C and D cannot come one after the other: both are in the block, with the lines AD, BC
    assert {"C", "D"} <= set(block.objects) and block.dof == 0
    r = BlockProver(cfg, pl).check("perpendicular A B A D", exact=True)
    assert r.holds and r.method == "exact" and r.failure_probability == 0.0
    assert any("block" in c for c in r.nondegeneracy)


def test_triangular_set_vanishes_at_fresh_instances():
    """The triangular set vanishes at instances drawn independently (each block solved again
    at new random values): on the only root for Example 5; on one of the two roots of the
    square's block (the squares on either side of AB are two components, the set describes
    the plan's)."""
    for name, roots in (("rectangle_example5.geo", 1), ("square.geo", 2)):
        pl = plan_with_blocks(read_configuration(COUPLED / name))
        tri = TriangularSet(pl)
        rng = random.Random(5)
        for _ in range(3):
            branches = realize_plan(pl, Field(pl.p), rng, branches=4)
            assert len(branches) == roots
            on = []
            for inst in branches:
                values = [0] * len(tri.ring.names)
                for n, v in inst.items():
                    for var, x in zip(tri.coords[n], v, strict=True):
                        values[tri.index[var]] = int(x)
                on.append(all(int(e.poly(*values)) % pl.p == 0 for e in tri.chain))
            assert on.count(True) == 1
