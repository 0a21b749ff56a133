"""The decision strategy for a configuration's goals: :func:`decide`.

A :class:`Task` is a configuration, its goals and hints (points to build first, the
construction order its author had in mind, rays of bisectors...).  :func:`decide` returns one
:class:`ProblemResult` (a :class:`~bracketalg.geometry.verdicts.Status`, the weakest
:class:`~bracketalg.geometry.verdicts.Method` and each goal's result) after, in turn:

1. the **generic case**: a constructive order (the planner's, else the task's own order,
   several seeds; auxiliary objects identified with others only when nothing else works)
   and each goal checked at random instances mod p, then reduced exactly
   (:class:`~bracketalg.geometry.checker.Prover`);
2. the **branches of quadratic rules** (:mod:`bracketalg.geometry.components`): a goal that
   fails at the plan's instance, or holds only probabilistically, is decided on the
   components; roots that do not split are **enumerated** at instances mod p;
3. **sign goals** (``sameside``, ``sameclock``, ``obtuse``...; :mod:`bracketalg.geometry.signs`):
   exact sign certificates, on a branch when the rules are quadratic; orientation ratio
   identities on the equalities' component; else the **diagram** reading (a real instance
   of that component where the signs hold);
4. **other orders**: a refutation stands only in the task's own construction order, which
   follows its non-degeneracy conditions.

A verdict on one component says which (``note`` and the goals' notes: "holds on the branch
...").  Time is bounded by a :class:`~bracketalg.deadline.Deadline`: when it is over during
an exact reduction, the probabilistic verdicts stand (``cut``); elsewhere the result is
``timeout``.

Examples
--------
>>> from bracketalg.geometry.formats.geo import parse_geo
>>> cfg = parse_geo("dimension 2\\npoint A B C M N O\\nmidpoint M A B\\nmidpoint N A C\\n"
...                 "perpendicular O M A B\\nperpendicular O N A C\\n"
...                 "prove equal_distance O B O C")
>>> r = decide(Task.of(cfg))
>>> r.status, r.method
(<Status.PROVED: 'proved'>, <Method.PROBABILISTIC_EXACT: 'probabilistic+exact'>)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from time import perf_counter

from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import (
    DeadlineExceeded,
    InfeasibleError,
    InputError,
    TooExpensiveError,
)
from bracketalg.geometry.blocks import the_cause
from bracketalg.geometry.checker import ProofResult, Prover, check_trials
from bracketalg.geometry.components import (
    Branch,
    branches,
    confirm,
    enumerate_roots,
    instantiate,
    reduce_on_branch,
    vanishes_at_point,
)
from bracketalg.geometry.components import decide as decide_on_branches
from bracketalg.geometry.config import Configuration, Goal
from bracketalg.geometry.goals import (
    goal_polynomials,
    is_inequality_goal,
    orientation_ratios,
    sign_goals,
    sign_polynomial,
)
from bracketalg.geometry.planner import (
    DegenerateOrderError,
    NoOrderError,
    Plan,
    construction_order,
    explain_no_order,
    plan,
)
from bracketalg.geometry.reductor import I_UNIT
from bracketalg.geometry.signs import (
    DIAGRAM,
    DIAGRAM_MEANING,
    SignResult,
    check_inequality,
    sign_certificate,
)
from bracketalg.geometry.triangular import block_prover
from bracketalg.geometry.verdicts import GoalResult, GoalStatus, Method, Status, weakest
from bracketalg.geometry.witness import block_signs

__all__ = [
    "STATUSES",
    "ProblemResult",
    "Task",
    "branch_setting",
    "choose_goals",
    "construction_order",
    "decide",
    "goal_polys",
    "make_prover",
]

STATUSES = tuple(Status)


@dataclass(frozen=True)
class Task:
    """A configuration to decide: its goals and the hints of whoever wrote it.

    ``prefer``: points the planner tries first; ``sequence``: the author's construction
    order of the points (auxiliary ones included; lines and circles are inserted by
    :func:`construction_order`); ``through``: auxiliary points that circles are drawn through
    (a second intersection there may be the intended point); ``choices``: goals with several
    candidate readings (index in ``goals``, candidates): the first that vanishes at the first
    random instance is used; ``rays``: ``(d, b, a, c)``, the bisector point ``d`` on ray
    ``b c``; ``problem_order_first``: try the author's order before the planner's;
    ``plan``: a constructive order to use as is; ``gauge``: whether the provers fix a gauge
    (:mod:`bracketalg.geometry.gauge`; the verdicts are the same, the reductions smaller).
    """

    name: str
    config: Configuration
    goals: tuple[Goal, ...]
    prefer: tuple[str, ...] = ()
    sequence: tuple[str, ...] = ()
    through: frozenset[str] = frozenset()
    choices: tuple[tuple[int, tuple[Goal, ...]], ...] = ()
    rays: tuple[tuple[str, str, str, str], ...] = ()
    problem_order_first: bool = False
    plan: Plan | None = field(default=None, compare=False)
    gauge: bool = True

    @classmethod
    def of(cls, config: Configuration, goals: Sequence[Goal] | None = None,
           plan: Plan | None = None, gauge: bool = True) -> Task:
        """The task of a configuration file: its ``prove`` goals (or ``goals``), its points
        in declaration order as the construction order, the first two preferred (so that a
        gauge can fix them: a planner starting from lines would leave only a translation)."""
        points = tuple(o.name for o in config.objects if o.kind == "point")
        todo = tuple(x for g in (config.goals if goals is None else goals) for x in sign_goals(g))
        return cls(config.source, config, todo, prefer=points[:2], sequence=points, plan=plan,
                   gauge=gauge)



@dataclass(frozen=True)
class ProblemResult:
    """The verdict on one problem.

    ``status``: ``proved`` (every goal holds), ``refuted`` (a goal is false on the generic
    component: with rational rules only, that is a reading error on our side),
    ``unsupported`` (``unsupported`` names the constructions), ``undecided`` (a goal fails at
    a random root of an implicit quadratic rule, which may be the other component, or no
    constructive order was found) or ``timeout`` (:class:`~bracketalg.geometry.verdicts.Status`).
    ``method`` is the weakest of the goals' (:class:`~bracketalg.geometry.verdicts.Method`);
    ``goals``: each goal's :class:`~bracketalg.geometry.checker.ProofResult` (equalities) or
    :class:`~bracketalg.geometry.signs.SignResult` (signs); ``cut``: the deadline stopped an
    exact step, so a probabilistic screen stands where an exact verdict was sought; ``seconds``:
    the time to the verdict (for a cut one, to the screen that stands).
    """

    name: str
    status: Status
    seconds: float
    method: Method = Method.NONE
    unsupported: tuple[str, ...] = ()
    goals: tuple[GoalResult, ...] = ()
    note: str = ""
    cut: bool = False
    trace: str = field(default="", repr=False)  # the full trace behind ``note`` (no order)
    no_order: bool = False  # undecided because no constructive order exists (``note``: why)

    def __post_init__(self):  # the words of older callers become the enums
        object.__setattr__(self, "status", Status(self.status))
        object.__setattr__(self, "method", Method(self.method))

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "status": self.status,
            "seconds": round(self.seconds, 6),
            "method": self.method,
            "unsupported": list(self.unsupported),
            "goals": [g.to_json() for g in self.goals],
            "note": self.note,
        }


_CUT = "the exact reduction was cut off by the time limit"


def _check_goals(prover, goals, trials, exact, on_fast=None) -> tuple[tuple, bool]:
    """``(results, cut)``: every goal checked probabilistically first (``on_fast`` receives
    those verdicts), then (``exact`` not False) reduced exactly; when the prover's deadline
    cuts the exact reductions short (``cut``), the probabilistic verdicts stand -- their
    ``method`` says so."""
    fast = [prover.check(g, trials=trials, exact=False) for g in goals]
    if exact is False or not all(r.holds for r in fast):
        return tuple(fast), False
    if on_fast is not None:
        on_fast(tuple(replace(r, note=f"{r.note}; {_CUT}") for r in fast))
    out = []
    try:
        for g in goals:
            out.append(prover.check(g, trials=trials, exact=exact))
    except DeadlineExceeded:
        rest = [replace(r, note=f"{r.note}; {_CUT}") for r in fast[len(out) :]]
        return tuple(out + rest), True
    return tuple(out), False


def make_prover(tr: Task, seed: int = 0, attempts: int = 3, deadline: Deadline = NEVER):
    """A :class:`~bracketalg.geometry.checker.Prover` for the task: its ``plan`` when given,
    else the planner's order (trying the preferred points first), else the task's own
    construction order, at each seed in turn.  A square root (an implicit rule) exists mod p
    for about half of the instances: each order is retried with ``attempts`` seeds before
    giving up.  Only when every attempt fails are auxiliary objects identified with others
    (``plan(identify=True)``), in the attempts that met two equal objects.

    When every attempt fails, the objects are built one at a time (:func:`~bracketalg.
    geometry.planner.explain_no_order`): that order is tried last, and otherwise names the
    cause.

    Raises
    ------
    NoOrderError
        When no order has a non-degenerate realization: its message names the smallest set
        of objects that cannot be built one at a time (three lines), ``trace`` every failure.
    """
    if tr.plan is not None:
        return Prover(tr.config, seed=seed, plan=tr.plan, deadline=deadline, gauge=tr.gauge)

    def prover(given, k: int, identify: bool):
        pl = plan(tr.config, seed=seed + k, prefer=tr.prefer, order=given, max_backtracks=200,
                  identify=identify)
        return Prover(tr.config, seed=seed + k, plan=pl, deadline=deadline, gauge=tr.gauge)

    def coincided(exc: InfeasibleError) -> bool:
        return isinstance(exc, DegenerateOrderError) and exc.coincided

    failed: list[tuple] = []
    orders = [None, construction_order(tr.config, tr.sequence)]
    # seed by seed, both orders; an order whose objects coincide is not retried: only the
    # random values change with the seed, and a coincidence is met at every candidate value
    structural: set[int] = set()
    for k in range(attempts):
        for j, given in enumerate(orders[::-1] if tr.problem_order_first else orders):
            if j in structural:
                continue
            try:
                return prover(given, k, identify=False)
            except InfeasibleError as exc:
                failed.append((given, k, exc))
                if coincided(exc) and not exc.no_point:
                    structural.add(j)
    for given, k, exc in failed:  # the attempts with identification, in the same order
        if coincided(exc):
            try:
                return prover(given, k, identify=True)
            except InfeasibleError:
                pass
    cause = explain_no_order(tr.config, seed=seed, sequence=tr.sequence)
    trace = "\n".join(f"{'planner' if given is None else 'given order'}, seed {seed + k}: {exc}"
                      for given, k, exc in failed)
    if cause.order:  # one object at a time works where the searches gave up
        try:
            return prover(list(cause.order), 0, identify=False)
        except InfeasibleError as exc:
            trace += f"\none at a time ({' '.join(cause.order)}): {exc}"
    raise NoOrderError(cause, trace)


def _has_branches(tr: Task, prover) -> bool:
    """Whether a point fixed by two loci is a second intersection through a point of which
    one of the two is auxiliary: ``x = Y`` is then a branch of its own."""
    aux = branch_setting(tr, prover)["auxiliary"]
    red = prover.reductor
    return any(not red.rules[n].free and {n, y} & aux for n, y in red.known.items() if y)


def branch_setting(tr: Task, prover) -> dict:
    """The keywords of :func:`bracketalg.geometry.components.instantiate` / ``decide`` for
    the problem: its named and auxiliary points, and the bisectors' rays."""
    points = [o for o in prover.norm.objects if o.kind == "point"]
    aux = frozenset(o.name for o in points if o.auxiliary or o.name.startswith("_"))
    return {
        "named": [o.name for o in points if o.name not in aux],
        "auxiliary": aux,
        "rays": {d: (b, a, c) for d, b, a, c in tr.rays},
    }


def goal_polys(prover, goals) -> list[list]:
    """Each goal's polynomials in the prover's reductor ring (coordinates and ``i``)."""
    red = prover.reductor
    return [[red.as_poly(q) for q in goal_polynomials(prover.norm, g, red.symbols,
                                                      red.gens[I_UNIT])] for g in goals]


def _on_components(tr, prover, results, seed, t0, *, exact=True, exact_only=False):
    """The goals decided branch by branch (:func:`bracketalg.geometry.components.decide`):
    ``proved`` on a non-degenerate branch with a real instance (the bisectors' points on
    their rays), ``refuted`` when every non-degenerate branch fails at every point (only
    coincidences of named points excluded), else ``undecided``; None when the branches
    could not be enumerated.  ``exact_only``: None unless the proof is exact."""
    red = prover.reductor
    polys = goal_polys(prover, tr.goals)
    kw = dict(branch_setting(tr, prover), seed=seed)
    name = tr.name
    try:
        dec = decide_on_branches(red, polys, exact=False, **kw)
    except TooExpensiveError:
        return None
    except DeadlineExceeded:
        if exact_only:
            return None
        return ProblemResult(name, Status.UNDECIDED, perf_counter() - t0, "", (), results,
                             f"a goal fails at the plan's instance; {_CUT} while the "
                             "components were enumerated", cut=True)
    cut = False
    if exact and dec.status != "fails":
        try:
            dec = confirm(red, dec, polys)
        except TooExpensiveError:  # the screening at instances mod p stands
            pass
        except DeadlineExceeded:
            cut = True
    if exact_only and not (dec.status == "holds" and dec.exact):
        return None
    seconds = perf_counter() - t0
    if dec.status == "holds":
        method = Method.PROBABILISTIC_EXACT if dec.exact else Method.PROBABILISTIC
        how = "reduces to zero" if dec.exact else "vanishes at an instance mod p"
        goals = tuple(
            replace(r, holds=True, method=method, failure_probability=dec.failure_probability,
                    counterexample=None,
                    note=f"{how} on the branch {dec.branch.describe()}")
            for r in results
        )
        return ProblemResult(name, Status.PROVED, seconds, method, (), goals, dec.note)
    degenerate = [v for v in dec.verdicts if v.status == "degenerate"]
    if dec.status == "fails" and all(v.branch.coincident for v in degenerate):
        return ProblemResult(name, Status.REFUTED, seconds, Method.EXACT, (), results, dec.note)
    why = f"; {_CUT} on the branches" if cut else ""
    return ProblemResult(name, Status.UNDECIDED, seconds, "", (), results,
                         f"no branch on which every goal holds{why}: {dec.note}", cut=cut)






def choose_goals(tr: Task, prover) -> Task:
    """Each angle goal with several candidates (:func:`_angle_goal`) replaced by the first one
    that vanishes at the prover's first random instance (every candidate equals the stated
    angle at the real values; a false one vanishes there with probability about d / p)."""

    if not tr.choices:
        return tr
    inst = prover.instances(1)[0]
    goals = list(tr.goals)
    for i, alternatives in tr.choices:
        for g in alternatives:
            if all(v == 0 for v in goal_polynomials(prover.norm, g, inst, prover.i_unit)):
                goals[i] = g
                break
    return replace(tr, goals=tuple(goals))


def decide(
    task: Task,
    deadline: Deadline = NEVER,
    *,
    seed: int = 0,
    trials: int = 2,
    exact: bool | str = "auto",
    progress: Callable[[ProblemResult], None] | None = None,
) -> ProblemResult:
    """Decide every goal of ``task`` (the strategy of the module docstring).

    Parameters
    ----------
    task : Task
        The configuration, its goals and hints (:meth:`Task.of` for a configuration file).
    deadline : Deadline
        When it is over during an exact reduction, the probabilistic verdicts stand
        (``cut``); during other steps the result is ``timeout``.
    seed : int
        Seed of the random instances (and of the planner).
    trials : int
        Random instances per goal (at least 1).
    exact : bool or "auto"
        True: always reduce symbolically; False: never; "auto": confirm a "holds" exactly
        when the reduction stays under a size limit.
    progress : callable, optional
        Receives the provisional (probabilistic) result before the exact reductions.

    Returns
    -------
    ProblemResult
        The status, the weakest method, each goal's result and a note naming the component
        when the goals hold on one branch only.

    Raises
    ------
    InputError
        No goal, a goal that does not fit the configuration, or ``trials`` below 1.

    Examples
    --------
    >>> from bracketalg.geometry.formats.geo import parse_geo
    >>> cfg = parse_geo("dimension 2\\npoint A B C\\nprove sameclock A B C B C A")
    >>> decide(Task.of(cfg)).status
    <Status.PROVED: 'proved'>
    >>> decide(Task.of(cfg), trials=0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bracketalg.errors.InputError: the number of random instances ... got 0
    """
    check_trials(trials)
    t0 = perf_counter()
    if not task.goals:
        raise InputError(f"{task.name!r} has no goal to prove")
    try:
        if any(is_inequality_goal(g) for g in task.goals):
            return _prove_with_inequalities(task, seed, trials, exact, t0, deadline)
        return _decide_equalities(task, seed, trials, exact, t0, deadline, progress)
    except DeadlineExceeded:
        over = f"over the time limit of {deadline.seconds:g} s"
        return ProblemResult(task.name, Status.TIMEOUT, perf_counter() - t0, note=over)


def _no_order(task: Task, exc: InfeasibleError, t0: float) -> ProblemResult:
    note = str(exc) if isinstance(exc, NoOrderError) else f"no constructive order: {exc}"
    return ProblemResult(task.name, Status.UNDECIDED, perf_counter() - t0, note=note,
                         trace=exc.trace if isinstance(exc, NoOrderError) else str(exc),
                         no_order=True)


def _decide_equalities(tr: Task, seed, trials, exact, t0, deadline, progress) -> ProblemResult:
    """The equality goals: generic case, components, the task's own order."""
    try:
        prover = make_prover(tr, seed, deadline=deadline)
    except InfeasibleError as exc:
        return _by_blocks(tr, exc, seed, trials, exact, t0, deadline)
    tr = choose_goals(tr, prover)
    implicit = [n for n, r in prover.reductor.rules.items() if r.kind == "implicit"]
    note = f"implicit (quadratic) rules for {', '.join(implicit)}" if implicit else ""

    screened: list[float] = []  # when the probabilistic verdicts were in

    def on_fast(fast: tuple) -> None:
        screened.append(perf_counter() - t0)
        if progress is not None:
            why = "; ".join(filter(None, (note, _CUT)))
            progress(ProblemResult(tr.name, Status.PROVED, screened[0], Method.PROBABILISTIC,
                                   (), fast, why, cut=True))

    results, cut = _check_goals(prover, tr.goals, trials, exact, on_fast)
    method = weakest(r.method for r in results)
    # a verdict whose exact confirmation the deadline cut is the screen's: its time too
    seconds = screened[0] if cut else perf_counter() - t0
    if all(r.holds for r in results):
        if implicit and method == Method.PROBABILISTIC and exact is not False and not cut:
            # the reduction was inconclusive: an exact proof on a branch may exist
            found = _on_components(tr, prover, results, seed, t0, exact_only=True)
            if found is not None and found.status == Status.PROVED:
                return found
        why = "; ".join(filter(None, (note, _CUT if cut else "")))
        return ProblemResult(tr.name, Status.PROVED, seconds, method, (), results, why, cut=cut)
    if implicit or _has_branches(tr, prover):
        found = _on_components(tr, prover, results, seed, t0, exact=exact is not False)
        if found is not None and (found.status == Status.PROVED or found.cut):
            return found
    return _confirm_in_problem_order(tr, results, seed, trials, exact, t0, deadline)


def _by_blocks(tr: Task, exc, seed, trials, exact, t0, deadline) -> ProblemResult:
    """No constructive order: the goals checked along a plan with coupled blocks
    (:func:`bracketalg.geometry.triangular.block_prover`); its failure names the smallest
    inconsistent block when there is one."""
    try:
        prover = block_prover(tr.config, seed=seed, prefer=tr.prefer, deadline=deadline)
    except InfeasibleError as failure:
        return _no_order(tr, the_cause(exc, failure), t0)
    eqs = [g for g in tr.goals if not is_inequality_goal(g)]
    results, cut = _check_goals(prover, eqs, trials, exact)
    held = [g for g, r in zip(eqs, results, strict=True) if r.holds]  # their component
    results += block_signs(prover.plan, [g for g in tr.goals if is_inequality_goal(g)], held,
                           seed)
    blocks = ", ".join(b.name for b in prover.plan.blocks)
    note = "; ".join(filter(None, (f"placed with the coupled blocks {blocks}", _CUT if cut
                                   else "")))
    status = (Status.PROVED if all(r.holds for r in results) else Status.REFUTED
              if any(not r.holds and r.status != GoalStatus.UNDECIDED for r in results)
              else Status.UNDECIDED)
    method = weakest({"diagram": Method.DIAGRAM, "witness": Method.PROBABILISTIC}.get(
        r.method, r.method) for r in results)
    return ProblemResult(tr.name, status, perf_counter() - t0, method, (), results, note,
                         cut=cut)


def _prove_with_inequalities(tr: Task, seed, trials, exact, t0, deadline) -> ProblemResult:
    """The sign and non-degeneracy goals by :func:`bracketalg.geometry.signs.check_inequality`,
    then the equality goals by :func:`_decide_equalities` unless an
    inequality is refuted, or is undecided with implicit rules or second intersections through
    auxiliary points (the verdict is undecided then anyway).  A sign refutation stands only
    along rational rules, and not when a point is the second intersection through an
    auxiliary point (that point may be the intended one, as for refutations of equalities)."""

    name = tr.name
    try:
        prover = make_prover(tr, seed, deadline=deadline)
    except InfeasibleError as exc:
        return _by_blocks(tr, exc, seed, trials, exact, t0, deadline)
    signs = tuple(check_inequality(prover, g, trials=trials) for g in tr.goals
                  if is_inequality_goal(g))
    verdicts = "; ".join(
        f"{r.goal}: {r.status} ({r.note if r.status == GoalStatus.UNDECIDED else r.method})"
        for r in signs
    )
    rules = prover.reductor.rules
    implicit = [n for n, r in rules.items() if r.kind == "implicit"]
    through = [n for n, y in prover.reductor.known.items() if y in tr.through and not rules[n].free]
    why = ""
    if implicit or through:
        why = f" (implicit rules: {', '.join(implicit) or 'none'}; second intersections"
        why += f" through auxiliary points: {', '.join(through) or 'none'})"
    if any(r.status == GoalStatus.REFUTED for r in signs):
        seconds = perf_counter() - t0
        if implicit or through:  # the other root may be the intended point
            return ProblemResult(name, Status.UNDECIDED, seconds, "", (), signs, verdicts + why)
        return ProblemResult(name, Status.REFUTED, seconds, Method.EXACT, (), signs, verdicts)
    base = None
    if not all(r.holds for r in signs) and (implicit or through):
        try:
            found = _signs_on_branches(tr, prover, seed, signs, t0)
        except DeadlineExceeded:
            found = None
        if found is not None:
            return found
        # the verdict stays undecided (the other root may be the intended one): no time on
        # the equalities, which could not be refuted either
        note = verdicts + why + "; the equality goals were not checked"
        return ProblemResult(name, Status.UNDECIDED, perf_counter() - t0, "", (), signs, note)
    if not all(is_inequality_goal(g) for g in tr.goals):
        # no progress callback: a partial "proved" must not skip the inequalities
        equalities = replace(tr, goals=tuple(g for g in tr.goals if not is_inequality_goal(g)))
        base = _decide_equalities(equalities, seed, trials, exact, t0, deadline, None)
        if base.status != Status.PROVED:
            note = "; ".join(filter(None, (base.note, verdicts)))
            return replace(base, seconds=perf_counter() - t0, note=note,
                           goals=base.goals + signs)
    goals = (base.goals if base else ()) + signs
    note = "; ".join(filter(None, (base.note if base else "", verdicts)))
    seconds = perf_counter() - t0
    if not all(r.holds for r in signs):
        setting = branch_setting(tr, prover)
        generic = instantiate(prover.reductor, [Branch(prover.reductor.rules, (), (), True)],
                              named=setting["named"], rays=setting["rays"], seed=seed)
        found = (_signs_by_ratios(tr, prover, seed, signs, t0, base)
                 or _signs_on_diagram(tr, prover, seed, signs, t0, generic, base))
        if found is not None:
            return found
        return ProblemResult(name, Status.UNDECIDED, seconds, "", (), goals, note + why)
    as_method = {"exact-sign": Method.EXACT, "exact": Method.EXACT,
                 "witness": Method.PROBABILISTIC, "diagram": Method.DIAGRAM}
    method = weakest([as_method[r.method] for r in signs] + ([base.method] if base else []))
    return ProblemResult(name, Status.PROVED, seconds, method, (), goals, note)


#: seconds for the sign certificates on all branches of one problem together
SIGN_SECONDS = 3.0


def _signs_on_branches(tr, prover, seed, signs, t0) -> ProblemResult | None:
    """All goals on one branch of the quadratic rules (:mod:`bracketalg.geometry.components`):
    the equalities reduce to zero there and each sign goal has a positive certificate along
    the branch's (rational) rules, so every goal holds on the real points of that component
    -- AlphaGeometry's reading, whose diagram is resampled until the goals hold.  None when no
    branch qualifies (the undecided verdict stands)."""
    red = prover.reductor
    setting = branch_setting(tr, prover)
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    undecided = [(k, g) for k, (g, r) in enumerate(
        zip([g for g in tr.goals if is_inequality_goal(g)], signs, strict=True)) if not r.holds]
    polys = [q for qs in goal_polys(prover, equalities) for q in qs]
    try:
        brs = instantiate(red, branches(red, setting["auxiliary"]), named=setting["named"],
                          rays=setting["rays"], seed=seed)
    except TooExpensiveError:
        return None
    budget = perf_counter() + SIGN_SECONDS  # for the certificates on all branches
    # a certificate too large on the generic component is larger still along split roots
    hopeless = all(signs[k].too_large for k, _ in undecided)
    for br in [] if hopeless else brs:
        if br.point is None or not br.real or br.unsplit:
            continue  # degenerate, no real instance, or roots left quadratic
        if perf_counter() > budget:
            break
        if polys and (not vanishes_at_point(red, br, polys)
                      or reduce_on_branch(red, br, polys)[0] != "holds"):
            continue  # false at the branch's instance (no reduction then), or not proved
        sub = red.on_branch(br.rules, br.point)
        proved = list(signs)
        for k, g in undecided:
            poly, strict = sign_polynomial(g, sub.symbols)
            try:
                left = budget - perf_counter()
                if left <= 0:
                    break
                cert = sign_certificate(sub, poly, seconds=left)
            except TooExpensiveError:
                break
            if cert.sign is None or cert.sign < 0 or (cert.sign == 0 and strict):
                break
            proved[k] = SignResult(
                proved[k].goal, GoalStatus.PROVED, "exact-sign", proved[k].seconds, cert.conditions,
                f"exact sign certificate on the branch {br.describe()}", seed=seed)
        else:
            seconds = perf_counter() - t0
            note = (f"every goal holds on the branch {br.describe()}: the equalities reduce to "
                    "zero there and the signs have exact certificates along its rules")
            eq = tuple(ProofResult(str(g), True, "exact", (), seconds, 0.0, seed, None,
                                   f"reduces to zero on the branch {br.describe()}")
                       for g in equalities)
            return ProblemResult(tr.name, Status.PROVED, seconds, Method.EXACT, (),
                                 eq + tuple(proved), note)
    return (_signs_by_ratios(tr, prover, seed, signs, t0, brs=brs)
            or _signs_on_diagram(tr, prover, seed, signs, t0, brs))


def _signs_by_ratios(tr, prover, seed, signs, t0, base=None, brs=None) -> ProblemResult | None:
    """The orientation goals without a certificate proved on the component of the equality
    goals by a ratio identity that holds there too
    (:func:`bracketalg.geometry.goals.orientation_ratios`: ``[xyz] s = [abc] t``, so
    ``[abc][xyz] = [abc]^2 t / s > 0``): one candidate per goal that vanishes at the
    component's instance mod p is decided together with the equalities (``decide`` and the
    exact ``confirm`` of :mod:`bracketalg.geometry.components`), so the signs are proved as
    strongly as the identity.  ``base``: the equalities' results when already proved on the
    generic component; ``brs``: the instantiated branches, when the caller has them.  None
    when some open sign goal is not an orientation, or no identity holds."""
    red = prover.reductor
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    inequalities = [g for g in tr.goals if is_inequality_goal(g)]
    open_signs = [k for k, r in enumerate(signs) if not r.holds]
    if not equalities or any(inequalities[k].kind != "same_orientation" for k in open_signs):
        return None
    polys = goal_polys(prover, equalities)
    kw = dict(branch_setting(tr, prover), seed=seed)
    try:
        if brs is None:  # computed once for both decisions
            brs = instantiate(red, branches(red, kw["auxiliary"]), named=kw["named"],
                              rays=kw["rays"], seed=seed)
        dec = decide_on_branches(red, polys, exact=False, brs=brs, **kw)
        if dec.status != "holds" or dec.branch.point is None:
            return None
        point, chosen = dec.branch.point, []
        for k in open_signs:
            found = [(red.as_poly(q), text) for q, text in
                     orientation_ratios(inequalities[k], red.symbols)]
            found = [(q, text) for q, text in found if q != 0 and int(q(*point)) % red.p == 0]
            if not found:
                return None
            chosen.append((k, *found[0]))
        both = polys + [[q] for _, q, _ in chosen]
        dec = decide_on_branches(red, both, exact=False, brs=brs, **kw)
        if dec.status != "holds":
            return None
        try:
            dec = confirm(red, dec, both)
        except (TooExpensiveError, DeadlineExceeded):  # the screening at instances mod p stands
            pass
    except TooExpensiveError:
        return None
    if dec.status != "holds":
        return None
    seconds = perf_counter() - t0
    method = Method.EXACT if dec.exact else Method.PROBABILISTIC
    where = f"the branch {dec.branch.describe()}"
    proved = list(signs)
    for k, _, text in chosen:
        a = " ".join(inequalities[k].args[:3])
        proved[k] = SignResult(
            signs[k].goal, GoalStatus.PROVED, method, signs[k].seconds,
            (f"{a} is not flat", "the sides in the identity are not zero"),
            f"on {where}, where the equality goals hold, {text} holds too "
            f"({'reduces to zero' if dec.exact else 'vanishes at instances mod p'}), so the "
            "product of the two orientations is a square times a ratio of squared lengths",
            seed=seed, failure_probability=dec.failure_probability)
    if base is not None:
        eq, method = base.goals, weakest((method, base.method))
    else:
        eq = tuple(ProofResult(str(g), True, method, (), seconds, dec.failure_probability,
                               seed, None, f"on {where}: {dec.note}") for g in equalities)
    note = (f"the equality goals and the orientation identities "
            f"({'; '.join(text for _, _, text in chosen)}) hold on {where}")
    return ProblemResult(tr.name, Status.PROVED, seconds, method, (),
                         tuple(eq) + tuple(proved), note)


def _signs_on_diagram(tr, prover, seed, signs, t0, brs, base=None) -> ProblemResult | None:
    """The sign goals without a certificate checked on the diagram
    (:data:`bracketalg.geometry.signs.DIAGRAM`): a branch of ``brs`` with a component on which
    the equality goals hold (every choice of the unsplit roots tried at instances mod p,
    :func:`bracketalg.geometry.components.enumerate_roots`) and a real instance of it where
    every sign goal holds too.  ``base``: the equality goals' results when already proved on
    the generic component (rational rules).  None when no branch has such a diagram, and
    for a problem whose goals are all inequalities: a diagram where the signs hold exists for
    any sign that is not identically violated, so without an equality goal whose component
    it selects it shows nothing."""
    red = prover.reductor
    setting = branch_setting(tr, prover)
    equalities = [g for g in tr.goals if not is_inequality_goal(g)]
    if not equalities:
        return None
    inequalities = [g for g in tr.goals if is_inequality_goal(g)]
    open_signs = [k for k, r in enumerate(signs) if not r.holds]
    positive = [sign_polynomial(inequalities[k], red.symbols) for k in open_signs]
    polys = goal_polys(prover, equalities)
    for br in brs:
        if br.point is None:
            continue
        found = enumerate_roots(red, br, polys, named=setting["named"], rays=setting["rays"],
                                positive=positive, seed=seed)
        if found.status != "holds" or not found.real:
            continue
        seconds = perf_counter() - t0
        where = f"the branch {br.describe()}" if br.choices else "the configuration"
        proved = list(signs)
        for k in open_signs:
            proved[k] = SignResult(signs[k].goal, DIAGRAM, "diagram", signs[k].seconds,
                                   signs[k].nondegeneracy,
                                   f"{DIAGRAM_MEANING}; on {where}: {found.detail}", seed=seed)
        if base is not None:
            eq = base.goals
        else:
            eq = tuple(ProofResult(str(g), True, "probabilistic", (), seconds,
                                   found.failure_probability, seed, None,
                                   f"on {where}, {found.detail}") for g in equalities)
        names = ", ".join(inequalities[k].text or str(inequalities[k]) for k in open_signs)
        note = (f"the equality goals hold on a component of {where}; the sign goals without a "
                f"certificate ({names}) hold on its diagram only")
        return ProblemResult(tr.name, Status.PROVED, seconds, Method.DIAGRAM, (),
                             tuple(eq) + tuple(proved), note)
    return None


def _confirm_in_problem_order(tr, results, seed, trials, exact, t0, deadline) -> ProblemResult:
    """The planner's order may reach a degenerate component of the problem (e.g. two
    perpendicular bisectors that coincide); a refutation stands only in the problem's own
    construction order, which follows its non-degeneracy conditions."""
    name = tr.name
    try:
        pl = plan(tr.config, seed=seed, order=construction_order(tr.config, tr.sequence))
        prover = Prover(tr.config, seed=seed, plan=pl, deadline=deadline, gauge=tr.gauge)
    except InfeasibleError as exc:
        return ProblemResult(name, Status.UNDECIDED, perf_counter() - t0, Method.NONE, (),
                             results, f"a goal fails in the planner's order, and the "
                             f"problem's order is not realizable here ({exc})")
    implicit = [n for n, r in prover.reductor.rules.items() if r.kind == "implicit"]
    again, _ = _check_goals(prover, tr.goals, trials, exact)
    method = weakest(r.method for r in again)
    seconds = perf_counter() - t0

    def verdict(status: str, note: str) -> ProblemResult:
        return ProblemResult(name, status, seconds, method, (), again, note)

    if all(r.holds for r in again):
        return verdict(Status.PROVED, "proved in the problem's construction order (the planner's "
                                 "order reached a degenerate component)")
    if implicit or _has_branches(tr, prover):
        found = _on_components(tr, prover, again, seed, t0, exact=exact is not False)
        if found is not None and found.status == Status.PROVED:
            return replace(found, note=f"in the problem's construction order: {found.note}")
        if found is None or found.status == Status.UNDECIDED or pl.identified:
            return verdict(Status.UNDECIDED,
                           "a goal fails in both orders, at random roots of implicit rules"
                           + (f"; {found.note}" if found is not None else ""))
        return found
    through = sorted(
        f"{n} (through {y})"
        for n, y in prover.reductor.known.items()
        if y in tr.through and not prover.reductor.rules[n].free
    )
    if through:  # a point fixed by two loci: the auxiliary one may be the intended one
        return verdict(Status.UNDECIDED, "a goal fails at the second intersections of "
                                    f"{', '.join(through)}: the auxiliary point is also on "
                                    "both loci")
    if pl.identified:  # an auxiliary object put on another may be a degenerate component
        same = ", ".join(f"{n} = {m}" for n, m in pl.identified)
        return verdict(Status.UNDECIDED,
                       f"a goal fails where auxiliary objects coincide with others ({same})")
    return verdict(Status.REFUTED,
                   "a goal is false on the generic component of the problem's order")
