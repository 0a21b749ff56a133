"""AlphaGeometry-language problems: reader, constructions, translation, proving, benchmarks.

The package imports :mod:`bracketalg.geometry`; geometry never imports it.

* :mod:`~bracketalg.alphageometry.syntax`: problem lines and files (located errors);
* :mod:`~bracketalg.alphageometry.constructions`, :mod:`~bracketalg.alphageometry.angles`,
  :mod:`~bracketalg.alphageometry.builder`: each construction as our constraints;
* :mod:`~bracketalg.alphageometry.goals`: the goals as ours;
* :mod:`~bracketalg.alphageometry.translate`: a problem as a
  :class:`~bracketalg.geometry.strategy.Task`;
* :mod:`~bracketalg.alphageometry.prove`: decided by :func:`bracketalg.geometry.strategy.decide`;
* :mod:`~bracketalg.alphageometry.bench`: the benchmark harness (time limits by process).
"""

from __future__ import annotations

from bracketalg.alphageometry.bench import bench_problems, prove_with_timeout, summarize
from bracketalg.alphageometry.constructions import (
    CONSTRUCTIONS,
    NUMERIC_LAST,
    UNSUPPORTED,
    construction_points,
    output_positions,
)
from bracketalg.alphageometry.goals import (
    angle_bracket,
    eqangle_bracket,
    eqratio_bracket,
    rconst_bracket,
    simtri_bracket,
)
from bracketalg.alphageometry.prove import prove_problem
from bracketalg.alphageometry.syntax import (
    Clause,
    Problem,
    Term,
    find_problem,
    parse_problem,
    parse_problems,
    read_problems,
)
from bracketalg.alphageometry.translate import Translation, translate
from bracketalg.geometry.strategy import (
    STATUSES,
    ProblemResult,
    branch_setting,
    choose_goals,
    construction_order,
    goal_polys,
    make_prover,
)

__all__ = [
    "CONSTRUCTIONS",
    "NUMERIC_LAST",
    "STATUSES",
    "UNSUPPORTED",
    "Clause",
    "Problem",
    "ProblemResult",
    "Term",
    "Translation",
    "angle_bracket",
    "bench_problems",
    "branch_setting",
    "choose_goals",
    "construction_order",
    "construction_points",
    "eqangle_bracket",
    "eqratio_bracket",
    "find_problem",
    "goal_polys",
    "make_prover",
    "output_positions",
    "parse_problem",
    "parse_problems",
    "prove_problem",
    "prove_with_timeout",
    "rconst_bracket",
    "read_problems",
    "simtri_bracket",
    "summarize",
    "translate",
]
