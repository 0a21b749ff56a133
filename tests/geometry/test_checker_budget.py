"""The exact route under a time limit: the elimination does not start a step that cannot fit.

The term bound of a resultant by a linear rule against flint's resultant of random
polynomials (an independent computation); the similar triangles of ``r52`` (five goals, whose
first goal's elimination reached a resultant of 25 million terms, uninterruptible, past any
limit) certified within the benchmark's 8 s soft deadline, and the same shape with a false
ratio not proved (a generic counterexample)."""

from __future__ import annotations

import random
import time
from pathlib import Path

import flint
import pytest

from bracketalg.alphageometry import parse_problems
from bracketalg.alphageometry.prove import prove_problem
from bracketalg.alphageometry.translate import translate
from bracketalg.deadline import Deadline
from bracketalg.errors import DeadlineExceeded
from bracketalg.geometry import checker
from bracketalg.geometry.checker import FORWARD, Prover
from bracketalg.geometry.config import read_configuration
from bracketalg.geometry.goals import goal_polynomials
from bracketalg.geometry.reductor import I_UNIT, ReductorSet, resultant_terms
from bracketalg.geometry.strategy import choose_goals, make_prover
from bracketalg.geometry.verdicts import Method, Status

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
R37 = ("r37\na = free a; b = free b; p = free p; q = eqdistance q p a b; r = free r; "
       "c = on_aline c b a p q r, eqangle3 c a b r q p ? contrir a b c p q r\n")
R52 = ("r52\na b c = triangle a b c; p q = segment p q; r = simtri r a b c p q ? "
       "eqangle b a b c q p q r; eqangle a b a c p q p r; eqangle a c b c p r q r; "
       "eqratio b a b c q p q r; eqratio b c a c q r p r\n")


def _random_poly(ctx, rng, terms, degree):
    gens = ctx.gens()
    out = ctx.constant(0)
    for _ in range(terms):
        m = ctx.constant(rng.randint(-9, 9) or 1)
        for g in gens:
            m = m * g ** rng.randint(0, degree)
        out = out + m
    return out


def test_resultant_terms_bounds_flints_resultant():
    ctx = flint.fmpz_mpoly_ctx.get(("x", "y", "z", "w"), "degrevlex")
    x = ctx.gens()[0]
    rng = random.Random(5)
    tight = 0
    for _ in range(40):
        g = _random_poly(ctx, rng, rng.randint(1, 12), 3)
        num = _random_poly(ctx, rng, rng.randint(1, 4), 2) - x * 0
        den = _random_poly(ctx, rng, rng.randint(1, 3), 1)
        # the rule's sides are free of x (x = num / den)
        num, den = num.compose(*[ctx.constant(0)] + list(ctx.gens()[1:])), \
            den.compose(*[ctx.constant(1)] + list(ctx.gens()[1:]))
        if den == 0 or g.degrees()[0] == 0:
            continue
        actual = len(g.resultant(den * x - num, "x"))
        bound = resultant_terms(g, 0, den, num)
        assert actual <= bound
        tight += actual == bound
    assert tight >= 1  # the bound is reached (no cancellation among few terms)


def _r52(goal_text: str | None = None):
    text = R52 if goal_text is None else R52.split("?")[0] + "? " + goal_text + "\n"
    return parse_problems(text, "r52.txt")[0]


def test_elimination_refuses_a_step_over_the_term_limit_under_a_deadline():
    tr = translate(_r52(), "free")
    pr = make_prover(tr)
    tr = choose_goals(tr, pr)
    red = pr.reductor.for_goal(tr.goals[0])
    poly = red.as_poly(goal_polynomials(pr.norm, tr.goals[0], red.symbols,
                                        red.gens[I_UNIT])[0])
    red.deadline = Deadline(5.0)
    t0 = time.perf_counter()
    with pytest.raises(DeadlineExceeded):
        # the elimination itself (the forward route is the subclass's): refused before the
        # 25-million-term resultant
        ReductorSet.reduce(red, poly, max_terms=400_000)
    assert time.perf_counter() - t0 < 5.0


def test_r52_certified_within_the_benchmark_deadline_and_a_false_ratio_refuted():
    res = prove_problem(_r52(), deadline=Deadline(8.0, soft=True))
    assert res.status == Status.PROVED and Method(res.method).certified, res.note
    assert len(res.goals) == 5 and not res.cut
    false = prove_problem(_r52("eqratio b a b c q p p r"), deadline=Deadline(8.0, soft=True))
    # not proved: a generic instance violates the goal (the problem's own order has implicit
    # rules, so the strategy says undecided rather than refuted)
    assert false.status in (Status.REFUTED, Status.UNDECIDED)
    assert any(not g.holds and g.counterexample for g in false.goals)


@pytest.mark.parametrize("goal, holds", [
    ("collinear D E F", True),   # Simson's theorem
    ("collinear D E A", False),  # the same shape, false
])
def test_wide_forward_route_after_the_cap(monkeypatch, goal, holds):
    """The forward values capped far below their size (30 terms), no quick modular test: the
    second, wider forward try decides -- the theorem reduced to zero (route ``forward``, no
    modular certificate), the false goal of the same shape a non-zero remainder (exact=True:
    no screen first), as the elimination (an independent computation) says."""
    monkeypatch.setattr(checker, "FORWARD_TERMS", 30)
    monkeypatch.setattr(checker, "QUICK_PRIMES", 0)
    monkeypatch.setattr(checker, "ELIMINATION_SECONDS", 0.0)
    prover = Prover(read_configuration(EXAMPLES / "simson.geo"), deadline=Deadline(60.0))
    res = prover.check(goal, exact=True)
    red = prover.reductor.for_goal(prover.goal(goal))
    assert res.holds is holds and res.method == "exact"
    assert red.route == FORWARD and red.certificate is None
    # the oracle: the elimination by resultants, without a deadline
    red.deadline = checker.NEVER
    polys = goal_polynomials(prover.norm, prover.goal(goal), red.symbols, red.gens[I_UNIT])
    rems = [ReductorSet.reduce(red, red.as_poly(q)).remainder for q in polys]
    assert all(r == 0 for r in rems) is holds


@pytest.mark.slow
def test_r37_certified_within_the_benchmark_deadline():
    """``r37``: its coordinates outgrow FORWARD_TERMS and one prime of the multi-modular test
    takes seconds; the wider forward try certifies it under the benchmark's 8 s."""
    res = prove_problem(parse_problems(R37, "r37.txt")[0], deadline=Deadline(8.0, soft=True))
    assert res.status == Status.PROVED and Method(res.method).certified, res.note
