"""Checking one goal on a configuration: :class:`Prover` and its :class:`ProofResult`.

Two checks, on the sparse reductor set of :mod:`bracketalg.geometry.reductor`:

* **probabilistic**: the goal's polynomials evaluated exactly mod a 62-bit prime at ``trials``
  random instances (fresh free parameters along the constructive order).  A non-zero value is
  a counterexample (the goal is false on the generic component).  If all vanish, the goal
  holds except with probability at most ``(d / p) ** trials`` (Schwartz-Zippel), ``d`` a bound
  on the degree of the goal as a rational function of the free parameters, proved
  (:meth:`TowerReductorSet.proved_degree`): along rational rules the straight-line program's
  degree of the uncancelled numerator, with implicit (quadratic) rules the degree of its
  resultant by their relations (the bound is then for the goal vanishing on some component).
* **exact**: symbolic reduction by the reductor set on flint polynomials; zero means the goal
  holds on the generic component, under the non-degeneracy conditions of the rules used.
  :class:`TowerReductorSet` tries the elimination by resultants of
  :class:`~bracketalg.geometry.reductor.ReductorSet` for :data:`ELIMINATION_SECONDS`, then
  evaluates *forward*: every coordinate as a gcd-cancelled fraction in the free parameters
  and the algebraic variables of the implicit rules (the tower of
  :mod:`bracketalg.algebra.towers`, Wu's triangular set), computed once and shared by every
  goal, and the goal's brackets on those values.  No factorisation is needed.  With rational
  rules only, when those values outgrow their size limit, the multi-modular zero test of
  :mod:`bracketalg.algebra.multimodular` (images modulo primes with a proved coefficient
  bound) decides instead, or, when its proved degree bounds make it small, the
  deterministic grid test of :mod:`bracketalg.algebra.grid` (method ``deterministic``).

The default runs the probabilistic check and confirms a "holds" exactly when the reduction
stays under a size limit; ``method`` says which was used.  The decision strategy over a
whole configuration (components, signs, other orders) is :mod:`bracketalg.geometry.strategy`.
"""

from __future__ import annotations

import contextlib
import math
import random
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace

import flint
import networkx as nx
import numpy as np

from bracketalg.algebra.grid import (
    GridRing,
    GridTest,
    GridValue,
    degree_bounds,
    grid_prime,
    grid_test,
)
from bracketalg.algebra.linalg import PRIME_1_MOD_4
from bracketalg.algebra.multimodular import ModValue, UnluckyPrime, ZeroTest, prime, zero_test
from bracketalg.algebra.towers import Element, Fraction, Tower, divide, substitute
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import (
    DeadlineExceeded,
    InfeasibleError,
    InputError,
    NoPointError,
    TooExpensiveError,
)
from bracketalg.geometry.brackets import parse_bracket_expression
from bracketalg.geometry.config import Configuration, Goal
from bracketalg.geometry.dof import SPLIT_PRIME, Field
from bracketalg.geometry.goals import goal_polynomials, parse_goal
from bracketalg.geometry.planner import Plan
from bracketalg.geometry.planner import plan as make_plan
from bracketalg.geometry.realize import realize_order
from bracketalg.geometry.reductor import (
    I_UNIT,
    Reduction,
    ReductorSet,
    coefficients_in,
    pseudo_remainder,
)
from bracketalg.geometry.verdicts import GoalStatus

__all__ = [
    "BRANCH_TERMS",
    "ELIMINATION_SECONDS",
    "FORWARD_TERMS",
    "ProofResult",
    "Prover",
    "TowerReductorSet",
    "check_trials",
    "resultant_degree",
]

@dataclass(frozen=True)
class ProofResult:
    """The verdict on one goal and how it was reached."""

    goal: str
    holds: bool
    method: str  # "exact", "probabilistic", "probabilistic+exact"
    nondegeneracy: tuple[str, ...]
    seconds: float
    failure_probability: float  # 0 for an exact verdict or a counterexample
    seed: int
    counterexample: dict | None = None
    note: str = ""

    @property
    def status(self) -> GoalStatus:
        """``proved`` or ``refuted`` (the same vocabulary as the sign goals' results)."""
        return GoalStatus.PROVED if self.holds else GoalStatus.REFUTED

    def to_json(self) -> dict:
        return {
            "goal": self.goal,
            "holds": self.holds,
            "method": self.method,
            "nondegeneracy": list(self.nondegeneracy),
            "seconds": round(self.seconds, 6),
            "failure_probability": self.failure_probability,
            "seed": self.seed,
            "counterexample": self.counterexample,
            "note": self.note,
        }


def check_trials(trials: int) -> None:
    """Refuse a number of random instances below one: a goal is reported to hold only with
    an instance checked and a failure bound below 1."""
    if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
        raise InputError(
            f"the number of random instances (trials) must be an integer >= 1, got {trials!r}"
        )


class _Degenerate(Exception):
    """A denominator or leading coefficient vanishes at the instance: the forward evaluation
    does not apply (the elimination of :class:`~bracketalg.geometry.reductor.ReductorSet`
    decides)."""


class TowerReductorSet(ReductorSet):
    """A reductor set whose :meth:`reduce` evaluates *forward*: each coordinate as a reduced
    fraction of polynomials in the free parameters and the algebraic variables of the
    implicit (quadratic) rules, in the tower of :mod:`bracketalg.algebra.towers` that their
    triangular set defines; a goal is the numerator of its value there.

    The values are computed once per reductor (on demand) and shared by every goal: the
    sub-expressions common to several goals are reduced once.  No factorisation is needed:
    gcds cancel what the elimination's resultants would multiply in.  Each rule's substituted
    denominator and each leading coefficient is checked non-zero at the instance mod p (so
    non-zero on the component through it); where one vanishes, the elimination of the parent
    class decides.  A zero remainder proves the goal on every component of the rules, under
    the rules' non-degeneracy conditions (the same as the elimination's)."""

    #: how the last :meth:`reduce` / :meth:`reduce_goal` was computed, in words
    route: str = "by elimination (resultants and pseudo-division)"
    #: the multi-modular or grid certificate of the last :meth:`reduce_goal` (None: another
    #: route)
    certificate: ZeroTest | GridTest | None = None
    #: the forward values of the last limits (:meth:`_state`); None: not computed yet
    _forward: _Forward | None = None
    #: the values resting on rational rules only, shared with the branch copies
    #: (:attr:`_Forward.shared`); made by the first :meth:`on_branch`
    _shared: dict | None = None

    def on_branch(self, rules, point):
        # the copies share the forward values that rest on rational rules only (each reused
        # where the copy has the same rule objects: :attr:`_Forward.shared`)
        if self._shared is None:
            self._shared = {}
        other = super().on_branch(rules, point)
        other._forward = None
        return other

    def reduce(self, poly, max_terms: int = 400_000) -> Reduction:
        """The remainder of ``poly``, forward (see the class); the elimination where a
        denominator vanishes at the instance.  :attr:`deadline` is checked between steps.
        The branch decisions of :mod:`~bracketalg.geometry.components` call this many times:
        no time for the elimination first here (:meth:`reduce_goal` gives it some)."""
        try:
            return self._state(max_terms, BRANCH_TERMS).reduce(poly)
        except _Degenerate:
            self.route = ELIMINATION
            return super().reduce(poly, max_terms)

    def _state(self, max_terms: int, cap: int | None = None) -> _Forward:
        """The forward values for ``max_terms``, built at most ``cap`` terms large (default
        :data:`FORWARD_TERMS`); shared by the calls with the same limits."""
        cap = min(max_terms, FORWARD_TERMS if cap is None else cap)
        state = self._forward
        if state is None or state.max_terms != max_terms or state.tower.max_terms != cap:
            state = self._forward = _Forward(self, cap)
            state.max_terms = max_terms
        self.route = FORWARD
        return state

    def relation(self, name: str, max_terms: int | None = None):
        """The implicit rule of ``name`` on the forward values of the earlier coordinates: a
        primitive polynomial in the free parameters, the rule's variable and the earlier
        implicit variables that it involves (the relation the tower adjoins), or None where a
        denominator or leading coefficient vanishes at :attr:`point` (the forward route does
        not apply there).  ``max_terms`` (default :data:`FORWARD_TERMS`) bounds the values'
        size (:class:`~bracketalg.errors.TooExpensiveError`)."""
        max_terms = FORWARD_TERMS if max_terms is None else max_terms
        state = self._state(max_terms, max_terms)
        i = self.index[self.rules[name].implicit_var]
        try:
            state.element(i)
        except _Degenerate:
            return None
        return dict(state.tower.relations).get(i)

    def zero_test_of(self, polys, max_terms: int | None = None,
                     max_primes: int | None = None) -> ZeroTest | None:
        """The multi-modular zero test (:func:`~bracketalg.algebra.multimodular.zero_test`) of
        polynomials of the reductor's ring, each at the coordinates' values (substituted at
        once, as :meth:`proved_degree_of` does), under :attr:`deadline`: the certificate when
        every one is zero (their uncancelled numerators, with a proved coefficient bound);
        None when one is not, or a rule is implicit (:attr:`rational`).  The coordinates'
        exact forward values that fit in ``max_terms`` (default :data:`FORWARD_TERMS`) are
        computed first and enter as inputs with their own bounds.

        Raises
        ------
        TooExpensiveError
            The bound asks for more than ``max_primes`` primes (known from a run on bounds
            only, before any prime), or they do not fit in the deadline.
        UnluckyPrime
            A denominator vanishes at every prime tried."""
        if not self.rational:
            return None
        max_terms = FORWARD_TERMS if max_terms is None else max_terms
        state = self._state(max_terms, max_terms)
        imag = self.index[I_UNIT]
        for i in sorted({i for poly in polys for i, d in enumerate(poly.degrees()) if d}):
            if i != imag and i in state.defs:
                with contextlib.suppress(TooExpensiveError, _Degenerate):
                    state.element(i)

        def program(ring):
            fwd = _ModForward(state, ring)
            out = []
            for poly in polys:
                support = [i for i, d in enumerate(poly.degrees()) if d > 0 and i != imag]
                out.append(ring.substitute(poly, {i: fwd.value(i) for i in support})[0])
            return out

        free = tuple(self.index[v] for v in self.free_variables)
        with self._bounds_only():
            bits = degree_bounds(program, self.ctx, free, imag)[2]
        needed = bits // (prime(0).bit_length() - 1) + 1
        max_primes = MODULAR_PRIMES if max_primes is None else max_primes
        if needed > max_primes:
            raise TooExpensiveError(
                f"the multi-modular test needs {needed} primes (a bound of 2^{bits})",
                estimate=needed, limit=max_primes, parameter="max_primes")
        test = zero_test(program, self.ctx, imaginary=imag, deadline=self.deadline,
                         budget=True, max_primes=max_primes)
        return test if test.zero else None

    def reduce_goal(self, config: Configuration, goal: Goal, max_terms: int = 400_000
                    ) -> list[Reduction]:
        """The remainders of ``goal``'s polynomials.  Forward, the goal is evaluated
        *structurally*: its brackets and determinants on the coordinates' values in the tower
        (:class:`~bracketalg.algebra.towers.Element`), each cancelled before the products,
        instead of the expanded polynomial substituted at once."""
        polys = [self.as_poly(q) for q in
                 goal_polynomials(config, goal, self.symbols, self.gens[I_UNIT])]

        def forward(state: _Forward) -> list[Reduction]:
            values = goal_polynomials(config, goal, _Coordinates(state.red, state.element),
                                      Element(state.tower, Fraction.of(self.gens[I_UNIT])))
            return [state.reduction(v.value.num, v.rules) if isinstance(v, Element)
                    else state.reduction(self.as_poly(v), frozenset()) for v in values]

        backward = lambda: [super(TowerReductorSet, self).reduce(q, max_terms)  # noqa: E731
                            for q in polys]
        def modular(quick: bool = False) -> list[Reduction] | None:
            """The deterministic grid test when its proved bounds ask for at most
            :data:`GRID_EVALUATIONS` evaluations, else the multi-modular test, with half the
            time left (the elimination keeps the rest); None when neither proves the goal.
            The multi-modular test only under a deadline (without one the elimination,
            unbounded, decides as before: the test rarely fits anyway).  ``quick``: only
            when the coefficient bound asks for at most :data:`QUICK_PRIMES` primes (the
            coordinates the forward route has computed exactly enter with their own bounds),
            before the forward evaluation of the goal, with :data:`QUICK_SHARE` of the time
            left (the test stops after its first prime when the rest would not fit)."""
            if not self.rational:
                return None
            if quick:
                try:
                    bits = self._bits(config, goal, max_terms)
                except (_Degenerate, UnluckyPrime, ValueError):
                    return None
                if bits // (prime(0).bit_length() - 1) + 1 > QUICK_PRIMES:
                    return None
            outer = self.deadline
            left = outer.remaining()
            self.deadline = Deadline((QUICK_SHARE if quick else MODULAR_SHARE) * left)
            try:
                if not quick:
                    try:
                        return self._deterministic(config, goal, max_terms)
                    except (_Degenerate, UnluckyPrime, TooExpensiveError, ValueError):
                        pass
                if left == math.inf:  # no deadline: the elimination runs on
                    return None
                return self._multimodular(config, goal, max_terms)
            except (_Degenerate, UnluckyPrime, TooExpensiveError, DeadlineExceeded):
                return None
            finally:
                self.deadline = outer

        self.certificate = None
        return self._either(backward, forward, max_terms, modular)

    @property
    def rational(self) -> bool:
        """Whether every rule is rational (no implicit quadratic rule): the coordinates are
        fractions in the free parameters, the setting of :meth:`_multimodular`."""
        return not any(r.kind == "implicit" for r in self.rules.values())

    def _multimodular(self, config: Configuration, goal: Goal, max_terms: int
                      ) -> list[Reduction] | None:
        """The goal's values by the multi-modular zero test of
        :mod:`bracketalg.algebra.multimodular`: the coordinates rule by rule (:class:`_ModForward`)
        and the goal's brackets on them, modulo primes ``3 mod 4``, with a proved bound on the
        uncancelled integer numerator's coefficients.  Zero reductions (and
        :attr:`certificate` set) when every value is zero; None when one is not (the exact
        remainder is then computed over ``Z``).  Rational rules only (:attr:`rational`)."""
        state = self._state(max_terms)
        program, used, count = self._program(state, config, goal)
        test = zero_test(program, self.ctx, imaginary=self.index[I_UNIT], deadline=self.deadline,
                         budget=True, max_primes=MODULAR_PRIMES)
        if not test.zero:
            return None
        self.certificate = test
        self.route = f"{MULTIMODULAR}: {test.describe()}"
        zero = self.ctx.constant(0)
        return [state.reduction(zero, used) for _ in range(count[0])]

    def _program(self, state: _Forward, config: Configuration, goal: Goal):
        """The goal's values as a straight-line program over a ring of
        :mod:`~bracketalg.algebra.multimodular` or :mod:`~bracketalg.algebra.grid` (the
        coordinates rule by rule, :class:`_ModForward`), the rules it uses (filled by its
        runs) and its number of values."""
        used: set[str] = set()
        count = [0]

        def program(ring):
            fwd = _ModForward(state, ring)
            coords = _Coordinates(state.red, fwd.value)
            out = []
            for v in goal_polynomials(config, goal, coords, ring.imaginary_unit()):
                if not isinstance(v, (ModValue, GridValue)):
                    v = ring.constant(v)
                out.append(v)
            count[0] = len(out)
            used.update(fwd.used)
            return out

        return program, used, count

    def proved_degree(self, config: Configuration, goal: Goal) -> int:
        """A proved bound ``D`` for the Schwartz-Zippel failure bound of ``goal``: along
        rational rules, the total degree in the free parameters of the goal's uncancelled
        numerators (:class:`~bracketalg.algebra.multimodular.Bounds`); with implicit rules,
        the degree of their resultant by the rules' relations (:func:`resultant_degree`): a
        random instance where the goal vanishes is a zero of that polynomial in the free
        parameters, non-zero unless the goal vanishes on a component of the rules.  Raises
        :class:`_Degenerate` for a rule kind the bounds do not follow.  Bounds only (vectors
        of no point): not cut by :attr:`deadline`."""
        with self._bounds_only() as (_, ring):
            values, relations = self.goal_values(config, goal, ring, algebraic=True)
        return max((resultant_degree(v.bounds, relations) for v in values
                    if isinstance(v, GridValue)), default=0)

    def proved_degree_of(self, polys) -> int | None:
        """The proved degree bound of :meth:`proved_degree` for polynomials of the reductor's
        ring (each substituted at the coordinates' values at once, the implicit rules' roots
        kept as symbols): a bound on the degree of the resultant by the rules' relations,
        which vanishes at an instance where the polynomial does.  None when a polynomial has
        a variable that no rule defines (other than ``I``) or a rule kind is not followed."""
        imag = self.index[I_UNIT]
        with self._bounds_only() as (state, ring):
            fwd = _ModForward(state, ring, algebraic=True)
            try:
                out = 0
                for poly in polys:
                    support = [i for i, d in enumerate(poly.degrees()) if d > 0 and i != imag]
                    if any(i not in state.defs for i in support):
                        return None
                    value, _ = ring.substitute(poly, {i: fwd.value(i) for i in support})
                    out = max(out, resultant_degree(value.bounds, fwd.relations))
                return out
            except (_Degenerate, UnluckyPrime):  # a rule not followed, a constant's denominator
                return None

    @contextlib.contextmanager
    def _bounds_only(self):
        """The forward state (the one computed so far, or a new one) and a
        :class:`~bracketalg.algebra.grid.GridRing` of no point, for a run of the straight-line
        program on bounds only: no arithmetic to cut, so :attr:`deadline` is off meanwhile."""
        state = self._forward or _Forward(self, FORWARD_TERMS)
        ring = GridRing(self.ctx, grid_prime(0), (), np.zeros((0, 0), dtype=np.int64),
                        self.index[I_UNIT])
        outer, self.deadline = self.deadline, NEVER
        try:
            yield state, ring
        finally:
            self.deadline = outer

    def goal_values(self, config: Configuration, goal: Goal, ring, algebraic: bool = False
                    ) -> tuple[list, list]:
        """The goal's values on ``ring`` (a :class:`~bracketalg.algebra.multimodular.ModRing`
        or :class:`~bracketalg.algebra.grid.GridRing`; constants where a value does not
        depend on the coordinates), the coordinates rule by rule (:class:`_ModForward`), and
        the implicit rules' relations ``(variable index, value)`` when ``algebraic`` (their
        variables taken as the ring's variables: at the roots the caller gives a
        ``GridRing``)."""
        state = self._forward or _Forward(self, FORWARD_TERMS)
        fwd = _ModForward(state, ring, algebraic=algebraic)
        coords = _Coordinates(state.red, fwd.value)
        values = list(goal_polynomials(config, goal, coords, ring.imaginary_unit()))
        return values, fwd.relations

    def _bits(self, config: Configuration, goal: Goal, max_terms: int) -> int:
        """The coefficient bound (bits) of the goal's straight-line program (a run for the
        bounds only)."""
        program, _, _ = self._program(self._state(max_terms), config, goal)
        free = tuple(self.index[v] for v in self.free_variables)
        return degree_bounds(program, self.ctx, free, self.index[I_UNIT])[2]

    def _deterministic(self, config: Configuration, goal: Goal, max_terms: int
                       ) -> list[Reduction] | None:
        """The goal's values by the deterministic grid test of
        :mod:`bracketalg.algebra.grid` (the same program as :meth:`_multimodular`, evaluated at
        ``prod (d_j + 1)`` points modulo primes, from its proved degree and coefficient
        bounds).  Zero reductions (and :attr:`certificate` set) when every value is zero;
        None when one is not.  Rational rules only."""
        state = self._state(max_terms)
        program, used, count = self._program(state, config, goal)
        free = tuple(self.index[v] for v in self.free_variables)
        test = grid_test(program, self.ctx, free, imaginary=self.index[I_UNIT],
                         deadline=self.deadline, max_evaluations=GRID_EVALUATIONS)
        if not test.zero:
            return None
        self.certificate = test
        self.route = f"{DETERMINISTIC}: {test.describe()}"
        zero = self.ctx.constant(0)
        return [state.reduction(zero, used) for _ in range(count[0])]

    def _either(self, backward, forward, max_terms: int, modular=None):
        """The elimination first, for at most :data:`ELIMINATION_SECONDS` (it is the faster
        one on small configurations), then the forward evaluation under the reductor's own
        deadline; the elimination again where a denominator vanishes at the instance.  When
        the forward values grow past their size limit, or (rational rules, under a deadline)
        the forward evaluation outlasts :data:`FORWARD_SHARE` of the time left, ``modular()``
        (the grid or multi-modular zero test, None when it does not prove the goal); then the
        forward evaluation on, or the elimination again."""
        outer = self.deadline
        self.deadline = Deadline(min(ELIMINATION_SECONDS, outer.remaining()))
        too_large = False
        self.route = ELIMINATION
        try:
            return backward()
        except DeadlineExceeded:
            pass
        except TooExpensiveError:
            too_large = True
        finally:
            self.deadline = outer
        outer.check()
        state = self._state(max_terms)
        left = outer.remaining()
        # with rational rules under a deadline, the forward evaluation gets a share of the time
        # and the multi-modular test (self-limiting: it estimates its primes' time after the
        # first) the next try when that is over: with the forward route's exact coordinates
        # as inputs its bound is small where the goal, not the coordinates, is the large part
        split = modular is not None and self.rational and left != math.inf
        outcome, error = None, None
        if split:  # a few primes first, when the exact coordinates make the bound small
            found = modular(quick=True)
            if found is not None:
                return found
        self.deadline = Deadline(FORWARD_SHARE * left) if split else outer
        try:
            return forward(state)
        except DeadlineExceeded:
            if not split:
                raise
            outcome = "cut"
        except _Degenerate:
            outcome = "degenerate"
        except TooExpensiveError as exc:
            outcome, error = "large", exc
        finally:
            self.deadline = outer
        if outcome == "cut":
            outer.check()
            found = modular()
            if found is not None:
                return found
            try:
                return forward(state)  # on, under the reductor's own deadline
            except _Degenerate:
                outcome = "degenerate"
            except TooExpensiveError as exc:
                outcome, error = "large again", exc
        if outcome == "degenerate":
            self.route = ELIMINATION
            return backward()
        if outcome == "large":  # the forward route on with a wider cap, then the modular tests
            found = self._wide(forward, state)
            if found is None and modular is not None:
                found = modular()
            if found is not None:
                return found
        if too_large and error is not None:
            raise error
        self.route = ELIMINATION
        return backward()  # the elimination again, under the reductor's own deadline

    def _wide(self, forward, state: _Forward) -> list[Reduction] | None:
        """The forward evaluation on with its values capped at :data:`WIDE_FORWARD_TERMS`
        instead of :data:`FORWARD_TERMS`, the values computed so far kept (exact whatever
        the cap): with rational rules only (a remainder then decides), under a deadline
        leaving at least :data:`WIDE_SECONDS`.  None when it is not tried or outgrows that
        cap too (or meets a vanishing denominator)."""
        left = self.deadline.remaining()
        if not self.rational or left == math.inf or left < WIDE_SECONDS:
            return None
        cap = state.tower.max_terms
        state.tower.max_terms = max(cap, WIDE_FORWARD_TERMS)
        try:
            return forward(state)
        except (TooExpensiveError, _Degenerate):
            return None
        finally:
            state.tower.max_terms = cap


ELIMINATION = TowerReductorSet.route
FORWARD = ("forward, the coordinates as fractions in the free parameters and the roots of the "
           "quadratic rules (their triangular set)")
#: seconds the elimination gets before the forward evaluation takes over (for a goal)
ELIMINATION_SECONDS = 1.0
#: the share of the time left that the multi-modular test gets before the elimination
MODULAR_SHARE = 0.5
#: the share of the time left that the forward evaluation of a goal gets before the
#: multi-modular test, with rational rules under a deadline (then the forward goes on)
FORWARD_SHARE = 0.5
#: the most primes for which the multi-modular test goes before the forward evaluation
QUICK_PRIMES = 4
#: the share of the time left that it gets then
QUICK_SHARE = 0.9
#: the most primes it uses
MODULAR_PRIMES = 40
#: the most point evaluations (points times primes) of the deterministic grid test
GRID_EVALUATIONS = 2_000_000
DETERMINISTIC = ("deterministic: the coordinates as fractions in the free parameters, the goal "
                 "evaluated at enough points modulo primes from proved degree and coefficient "
                 "bounds")
MULTIMODULAR = ("multi-modular: the coordinates as fractions in the free parameters, the goal's "
                "images modulo primes with a proved coefficient bound")
#: the largest polynomial (terms) the forward evaluation builds (a gcd of larger ones may
#: outlast any deadline: flint's C code is not interrupted)
FORWARD_TERMS = 60_000
#: the same for the many reductions of the branch decisions (which give up on a large one)
BRANCH_TERMS = 20_000
#: the cap of the forward evaluation's second try, with rational rules under a deadline, when
#: neither the first nor the multi-modular test decided (``r37``: certified in 4 to 7 s)
WIDE_FORWARD_TERMS = 400_000
#: the least time left (seconds) for that second try
WIDE_SECONDS = 2.0


def resultant_degree(bounds, relations: list) -> int:
    """A bound on the total degree in the free parameters of ``R``, the polynomial obtained
    from a numerator ``F`` (its :class:`~bracketalg.algebra.multimodular.Bounds`) by the
    resultants ``R_r = Res_{u_r}(R_{r+1}, Q_r)`` by the relations ``Q_r`` (``(index of u_r, its
    value with ``bounds``)``, last first): with ``m = deg_{u_r} R_{r+1}``, ``n = deg_{u_r}
    Q_r``, Sylvester's matrix gives ``deg R_r <= n deg R_{r+1} + m deg Q_r`` in any grading of
    the other variables (``n`` rows of ``R_{r+1}``'s coefficients, ``m`` of ``Q_r``'s); ``m =
    0`` leaves ``R`` as it is.  Without relations: the numerator's own total degree."""
    total, degs = bounds.tn, bounds.gn.copy()
    for i, value in reversed(relations):
        q = value.bounds
        m, n = int(degs[i]), int(q.gn[i])
        if m == 0:
            continue
        total = n * total + m * q.tn
        degs = n * degs + m * q.gn
        degs[i] = 0
    return int(total)


class _Coordinates(Mapping):
    """Object name -> its coordinates, each computed on demand by ``value(index)`` of the
    reductor's variable (tower elements of :class:`_Forward`, or the images modulo one prime
    of :class:`_ModForward`)."""

    def __init__(self, red, value):
        self.red, self.value = red, value

    def __getitem__(self, name: str) -> tuple:
        return tuple(self.value(self.red.index[v]) for v in self.red.coords[name])

    def __iter__(self):
        return iter(self.red.coords)

    def __len__(self) -> int:
        return len(self.red.coords)


class _ModForward:
    """The images modulo one prime of a reductor's coordinates along rational rules, with the
    bounds of their uncancelled integer fractions (:mod:`bracketalg.algebra.multimodular`):
    a rule's dependent values ``x_j = P_j / Q`` share one uncancelled denominator
    ``Q_num D^(M - E_Q)`` (``D`` the denominators shared by the arguments' groups, ``M`` the
    largest power over ``P_j`` and ``Q``), so their bounds grow by the rule's degree only.
    A coordinate whose exact value the forward route has computed (gcd-cancelled, in the
    free parameters) enters as that fraction instead, with its own bounds.

    ``algebraic``: an implicit rule's variable ``u`` is kept as a symbol (degree 1 in ``u``,
    0 in the free parameters' total degree) and the bounds of its relation's substituted
    uncancelled numerator recorded in :attr:`relations` (for :func:`resultant_degree`; the
    values are then not those of the tower: bounds only, or values at given roots)."""

    def __init__(self, state: _Forward, ring, algebraic: bool = False):
        self.state, self.ring, self.algebraic = state, ring, algebraic
        self.values: dict[int, ModValue] = {}
        self.used: set[str] = set()
        #: (variable index, its relation's value), in construction order
        self.relations: list = []

    def _args(self, poly) -> dict[int, ModValue]:
        return {i: self.value(i) for i, d in enumerate(poly.degrees())
                if d > 0 and i in self.state.defs}

    def value(self, i: int) -> ModValue:
        if i in self.values:
            return self.values[i]
        st, ring = self.state, self.ring
        red = st.red
        n, role = st.defs[i]
        r = red.rules[n]
        self.used.add(n)
        exact = st.values.get(i)
        if exact is not None and role in ("second", "dependent"):
            # the forward route's exact (gcd-cancelled) value: its own bounds, far below the
            # uncancelled program's (an input of the program like any other)
            self.used.update(st.rules_of[i])
            self.values[i] = ring.lift(exact.num, exact.den)
            return self.values[i]
        if role == "free":
            self.values[i] = ring.variable(i)
            return self.values[i]
        if role == "implicit":
            if not self.algebraic:
                raise _Degenerate(f"{n} is an implicit rule")
            self.values[i] = ring.variable(i, total=0)
            q, _ = ring.substitute(r.implicit, self._args(r.implicit))
            self.relations.append((i, q))
            return self.values[i]
        nums, den = ((r.second_numerators, r.second_denominator) if role == "second"
                     else (r.numerators, r.denominator))
        names = r.second if role == "second" else r.dependent
        q, q_pow = ring.substitute(den, self._args(den))
        parts = [ring.substitute(num, self._args(num)) for num in nums[: len(names)]]
        for name, x in zip(names, ring.shared(q, q_pow, parts, (n, role)), strict=True):
            self.values[red.index[name]] = x
        red.deadline.check()
        return self.values[i]


class _Forward:
    """The forward values of one reductor set's coordinates (see :class:`TowerReductorSet`)."""

    def __init__(self, red: TowerReductorSet, max_terms: int):
        self.red, self.max_terms = red, max_terms
        self.tower = Tower(red.ctx, max_terms=max_terms)
        i = red.gens[I_UNIT]
        self.tower.add(red.index[I_UNIT], i * i + 1)
        self.values: dict[int, Fraction] = {}
        self.rules_of: dict[int, set[str]] = {}  # the rules each value rests on
        #: values resting on rational rules only, shared by a reductor's branch copies:
        #: index -> (value, the rules it rests on by name)
        self.shared: dict = {} if red._shared is None else red._shared
        self.defs: dict[int, tuple[str, str]] = {}
        for n in red.plan.order:
            r = red.rules[n]
            if r.kind not in ("free", "rational", "second_intersection", "implicit", "split"):
                raise _Degenerate(f"unknown rule kind {r.kind}")
            for v in r.free:
                self.defs[red.index[v]] = (n, "free")
            if r.implicit_var is not None:
                self.defs[red.index[r.implicit_var]] = (n, "implicit")
            for v in r.second:
                self.defs[red.index[v]] = (n, "second")
            for v in r.dependent:
                self.defs[red.index[v]] = (n, "dependent")

    def _evaluate(self, poly) -> tuple[Fraction, set[str]]:
        support = [i for i, d in enumerate(poly.degrees()) if d > 0]
        values = {}
        used: set[str] = set()
        for i in support:
            if i in self.defs:
                values[i] = self._value(i)
                used |= self.rules_of[i]
        self.red.deadline.check()
        return substitute(poly, values, self.tower), used

    def _nonzero(self, poly, what: str) -> None:
        if poly.is_constant():
            if poly == 0:
                raise _Degenerate(what)
            return
        if int(poly(*self.red.point)) % self.red.p == 0:
            raise _Degenerate(what)

    def element(self, i: int) -> Element:
        """Variable ``i``'s value as a tower element, with the rules it rests on."""
        return Element(self.tower, self._value(i), frozenset(self.rules_of[i]))

    def _value(self, i: int) -> Fraction:
        if i in self.values:
            return self.values[i]
        red = self.red
        n, role = self.defs[i]
        r = red.rules[n]
        gen = red.ctx.gens()[i]
        used = {n}
        if role == "free":
            value = Fraction.of(gen)
        elif role == "implicit":
            self.values[i], self.rules_of[i] = Fraction.of(gen), used  # the symbol itself
            q, deps = self._evaluate(r.implicit)
            rel = q.num
            if rel.degrees()[i] < 1:
                raise _Degenerate(f"the rule of {n} does not involve its variable")
            parts = coefficients_in(rel, i)
            lc = parts[max(parts)]
            self._nonzero(lc, f"the leading coefficient of {n}'s rule")
            self.tower.add(i, rel)
            value, used = Fraction.of(gen), used | deps
        else:
            hit = self.shared.get(i)
            if hit is not None and all(red.rules[m] is rule for m, rule in hit[1].items()):
                self.values[i], self.rules_of[i] = hit[0], set(hit[1])
                return hit[0]
            nums, den = ((r.second_numerators, r.second_denominator) if role == "second"
                         else (r.numerators, r.denominator))
            names = r.second if role == "second" else r.dependent
            d, deps_d = self._evaluate(den)
            self._nonzero(d.num, f"the denominator of {n}'s rule")
            num, deps_n = self._evaluate(nums[names.index(red.ring.names[i])])
            value = divide(num, d, self.tower)
            used = used | deps_d | deps_n
            if all(red.rules[m].kind != "implicit" for m in used):
                self.shared[i] = (value, {m: red.rules[m] for m in used})
        self.values[i], self.rules_of[i] = value, used
        return value

    def reduce(self, poly) -> Reduction:
        value, used = self._evaluate(poly)
        return self.reduction(value.num, used)

    def reduction(self, g, used) -> Reduction:
        """The :class:`Reduction` of a value's numerator ``g`` resting on the rules ``used``."""
        red = self.red
        if g != 0:
            g = g.primitive()[1]
        conditions: dict[str, None] = dict.fromkeys(red.gauge.conditions)
        for n in red.plan.order:
            r = red.rules[n]
            if n in used and r.kind != "free" and r.condition and not (
                    r.denominator.is_constant() and not r.second):
                conditions[r.condition] = None
        implicit = any(red.rules[n].kind == "implicit" for n in used)
        return Reduction(g, tuple(conditions), implicit)


class Prover:
    """A configuration with its constructive order and reductor set, ready to check goals.

    ``gauge``: whether the reductor set fixes a gauge (:mod:`bracketalg.geometry.gauge`;
    on by default)."""

    def __init__(
        self,
        config: Configuration,
        *,
        plan: Plan | None = None,
        seed: int = 0,
        p: int = PRIME_1_MOD_4,
        deadline: Deadline = NEVER,
        gauge: bool = True,
    ):
        self.config = config
        self.seed, self.p = seed, p
        self.plan = plan if plan is not None else make_plan(config, seed=seed)
        self.reductor = TowerReductorSet(config, self.plan, gauge=gauge)
        self.reductor.deadline = deadline
        self.norm = self.plan.config
        self._set_prime(p)
        self._rng = random.Random(seed)
        self._graph = None

    def goal(self, goal: Goal | str) -> Goal:
        return parse_goal(goal, self.config) if isinstance(goal, str) else goal

    def instances(self, count: int) -> list[dict]:
        """``count`` random instances mod p, drawn once (seeded) and shared by all goals: each
        goal's failure bound holds for it individually.  When a point has no coordinates mod
        p, the prover moves to :data:`~bracketalg.geometry.dof.SPLIT_PRIME`."""
        while len(self._instances) < count:
            try:
                inst = self._realize(self.field, self._rng)
            except NoPointError:
                if self.p == SPLIT_PRIME:
                    raise
                self._set_prime(SPLIT_PRIME)
                continue
            self._instances.append(inst)
        return self._instances[:count]

    def _realize(self, field: Field, rng: random.Random, **kwargs) -> dict:
        """An instance along the plan's order (with the objects it identified)."""
        return realize_order(
            self.norm, self.plan.order, field, rng, identified=self.plan.identified, **kwargs
        )

    def _set_prime(self, p: int) -> None:
        self.p, self.field = p, Field(p)
        self._degrees: dict = {}  # (goal, trials) -> (failure bound, note), for this prime
        self.i_unit = flint.nmod(p - 1, p).sqrt()
        self._instances = []

    def check(
        self,
        goal: Goal | str,
        *,
        trials: int = 2,
        exact: bool | str = "auto",
        max_terms: int = 400_000,
    ) -> ProofResult:
        """Check one goal; ``exact`` is True (always reduce), False (never) or "auto".

        Raises :class:`~bracketalg.errors.InputError` when ``trials`` is below 1 (a verdict
        needs a checked instance), :class:`~bracketalg.errors.DeadlineExceeded` when the
        reductor's deadline is over during an exact reduction."""
        check_trials(trials)
        t0 = time.perf_counter()
        goal = self.goal(goal)
        rng = random.Random(self.seed + 1)
        text = str(goal)
        if exact is not True:
            for inst in self.instances(trials):
                values = goal_polynomials(self.norm, goal, inst, self.i_unit)
                if any(v != 0 for v in values):
                    return ProofResult(
                        text,
                        False,
                        "probabilistic",
                        (),
                        time.perf_counter() - t0,
                        0.0,
                        self.seed,
                        self._counterexample(goal, rng, inst),
                        "a generic instance violates the goal",
                    )
        # the goal's reductor set: the gauged one when the goal keeps the gauge's symmetry
        red = self.reductor.for_goal(goal)

        def degree() -> tuple[float, str]:
            """The failure bound and its note (computed when a verdict needs them, once per
            goal and number of trials)."""
            key = (text, trials)
            if key not in self._degrees:
                d, note = self._degree(goal, trials)
                self._degrees[key] = (min(1.0, (max(d, 1) / self.p) ** trials), note)
            return self._degrees[key]

        def probabilistic(why: str) -> ProofResult:
            return ProofResult(text, True, "probabilistic", self._ancestors_conditions(goal),
                               time.perf_counter() - t0, degree()[0], self.seed, None, why)

        if exact is False:
            return probabilistic(degree()[1])
        try:
            reductions = red.reduce_goal(self.norm, goal, max_terms)
        except TooExpensiveError as exc:
            if exact is True:
                raise
            return probabilistic(f"{degree()[1]}; {exc}")
        conditions = tuple(dict.fromkeys(c for r in reductions for c in r.conditions))
        method = "exact" if exact is True else "probabilistic+exact"
        if isinstance(red.certificate, GridTest):
            method = "deterministic"
        if all(r.remainder == 0 for r in reductions):
            return ProofResult(
                text,
                True,
                method,
                conditions,
                time.perf_counter() - t0,
                0.0,
                self.seed,
                None,
                f"the reductor set reduces the goal to zero, "
                f"{getattr(red, 'route', 'by elimination')}",
            )
        if not any(r.implicit_used for r in reductions) and exact is not True:
            # the screen found the goal true at random instances, the reduction not: the
            # instances lie on another component than the rules' (no verdict is exact then)
            return probabilistic(f"{degree()[1]}; the exact remainder is non-zero (the random "
                                 "instances and the rules' component differ)")
        if not any(r.implicit_used for r in reductions):
            return ProofResult(
                text,
                False,
                method,
                conditions,
                time.perf_counter() - t0,
                0.0,
                self.seed,
                self._counterexample(goal, rng, None),
                "non-zero remainder in the free parameters",
            )
        if exact is True:  # inconclusive symbolically: decide by evaluation, and say so
            result = self.check(goal, trials=trials, exact=False)
            return replace(result, note=(
                "exact reduction was inconclusive (an implicit rule left a non-zero remainder): "
                "the verdict is probabilistic. " + (result.note or "")).strip())
        return ProofResult(
            text,
            True,
            "probabilistic",
            conditions,
            time.perf_counter() - t0,
            degree()[0],
            self.seed,
            None,
            degree()[1] + "; exact pseudo-remainder by an implicit rule is non-zero (inconclusive)",
        )

    def _degree(self, goal: Goal, trials: int) -> tuple[int, str]:
        """The proved degree bound of the Schwartz-Zippel failure bound and its note: along
        rational rules the smaller of :meth:`ReductorSet.degree_bound` (the goal polynomial at
        the coordinates' degree bounds) and the straight-line program's
        (:meth:`TowerReductorSet.proved_degree`), both proved; with implicit rules the
        latter's resultant degree, a bound for the goal's failing on every component of the
        rules; where that program does not apply (an unknown rule kind), the former, which is
        heuristic then (the algebraic coordinates' degrees are not propagated).  The screen's
        instances are the planner's, not moved onto the gauge's slice: the degree is the one
        in the parameters of the ungauged reductor set."""
        red = self.reductor.ungauged()
        polys = [red.as_poly(q) for q in
                 goal_polynomials(self.norm, goal, red.symbols, red.gens[I_UNIT])]
        implicit = any(r.kind == "implicit" for r in red.rules.values())
        plain = max((red.degree_bound(q) for q in polys), default=0)
        try:
            proved = red.proved_degree(self.norm, goal)
        except (_Degenerate, UnluckyPrime):  # a rule not followed, a constant's denominator
            proved = None
        head = f"Schwartz-Zippel: {trials} trials mod p={self.p}, "
        if proved is None and implicit:
            return plain, head + (
                f"degree <= {plain} in the free parameters (an implicit rule is involved: this "
                "bound is heuristic, not a theorem: the degree of the algebraic coordinates is "
                "not propagated)")
        if not implicit:
            degree = plain if proved is None else min(plain, proved)
            return degree, head + f"proved degree <= {degree} in the free parameters"
        return proved, head + (
            f"proved degree <= {proved} of the resultant of the goal's numerator by the "
            "implicit rules' relations (the bound holds unless the goal vanishes on a "
            "component of the rules)")

    def _ancestors_conditions(self, goal: Goal) -> tuple[str, ...]:
        if self._graph is None:
            self._graph = self.plan.graph()
        g = self._graph
        names = set(goal.args) or {n for n in self.plan.order if self.norm.kind_of(n) == "point"}
        if goal.kind == "bracket":
            names = set(parse_bracket_expression(goal.text, goal.location).points)
        objs = set(names)
        for n in names:
            objs |= nx.ancestors(g, n)
        out = list(self.reductor.for_goal(goal).gauge.conditions)
        for n in self.plan.order:
            r = self.reductor.rules[n]
            if n in objs and r.condition and r.kind != "free" and not r.denominator.is_constant():
                out.append(r.condition)
        return tuple(dict.fromkeys(out))

    def _violated_over_q(self, goal: Goal, inst: dict) -> bool:
        """Whether the goal fails at a rational instance; brackets with I, J are evaluated
        in QQ[i] / (i^2 + 1)."""
        qi = flint.fmpq_mpoly_ctx.get(("i",), "lex")
        i = qi.gens()[0]
        values = goal_polynomials(self.norm, goal, inst, i)
        return any(pseudo_remainder(qi.constant(0) + v, i * i + 1, 0) != 0 for v in values)

    def _counterexample(self, goal: Goal, rng: random.Random, modular) -> dict:
        """A rational instance violating the goal (points as floats and exact fractions), or
        the modular one when no rational instance is found."""
        for _ in range(3):
            try:
                inst = self._realize(Field(None), rng, tries=2)
            except InfeasibleError:
                break
            if self._violated_over_q(goal, inst):
                return {
                    "field": "QQ",
                    "points": {
                        n: [float(x.p) / float(x.q) for x in v]
                        for n, v in inst.items()
                        if self.norm.kind_of(n) == "point" and not n.startswith("_")
                    },
                    "exact": {
                        n: [str(x) for x in v]
                        for n, v in inst.items()
                        if self.norm.kind_of(n) == "point"
                    },
                }
        if modular is None:
            modular = self._realize(self.field, rng)
        return {
            "field": f"GF({self.p})",
            "points": {
                n: [int(x) for x in v]
                for n, v in modular.items()
                if self.norm.kind_of(n) == "point"
            },
        }
