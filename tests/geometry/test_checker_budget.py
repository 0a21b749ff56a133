"""The exact route under a time limit: the elimination does not start a step that cannot fit.

The term bound of a resultant by a linear rule against flint's resultant of random
polynomials (an independent computation); the similar triangles of ``r52`` (five goals, whose
first goal's elimination reached a resultant of 25 million terms, uninterruptible, past any
limit) certified within the benchmark's 8 s soft deadline, and the same shape with a false
ratio not proved (a generic counterexample)."""

from __future__ import annotations

import random
import time

import flint
import pytest

from bracketalg.alphageometry import parse_problems
from bracketalg.alphageometry.prove import prove_problem
from bracketalg.deadline import Deadline
from bracketalg.errors import TooExpensiveError
from bracketalg.geometry.goals import goal_polynomials
from bracketalg.geometry.reductor import I_UNIT, ReductorSet, resultant_terms
from bracketalg.geometry.strategy import choose_goals, make_prover
from bracketalg.geometry.verdicts import Method, Status
from bracketalg.alphageometry.translate import translate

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
    with pytest.raises(TooExpensiveError):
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
