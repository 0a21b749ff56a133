"""Inequality goals on configurations: sign goals and non-degeneracy goals.

**Sign goals** ``P > 0`` (:data:`bracketalg.geometry.goals.SIGN_GOAL_KINDS`: orientations,
sides of arcs, obtuse angles) are proved by an exact *sign certificate*.  Along the reductor
set's rational rules every coordinate is a rational function of the free parameters, which
range over the reals (free coordinates, slopes of secants through a built point).  Writing
``P`` as ``N / D`` there, ``sign P = sign (N D)``; substituting ``v = n / d`` into ``F`` of
degree ``k`` in ``v`` as ``d^(2 ceil(k/2)) F(n/d)`` keeps the sign wherever ``d != 0``, and
each square-free factor of even multiplicity (squarefree decomposition) can be dropped, with
the constant's magnitude, where ``P != 0``.  What remains, ``F``, has the sign of ``P`` at
every real parameter point where the rules are defined and ``P != 0``:

* ``F`` a positive constant (i.e. ``N D = c h^2``, ``c > 0``), or a positive constant times
  factors shown positive semidefinite (:func:`semidefinite_sign`: squared distances, say):
  the goal is **proved** there;
* likewise negative: it is **refuted** there (false wherever ``P != 0``);
* ``F = 0``: ``P`` vanishes identically (a flat triangle, say): the strict goal is false;
* otherwise: **undecided** by this method (the coordinate of an implicit rule is kept as a
  real variable, so that the sign must hold at both roots to be shown).
  :func:`rational_sign_survey` then evaluates ``P`` exactly at random rational instances:
  a labelled survey, never a proof.

**Non-degeneracy goals** (``not_parallel``, ``not_collinear``) hold *generically* iff the
corresponding equality is not identically zero on the configuration's component: exact when
the reduction by rational rules is a non-zero polynomial ("proved (generic)"), refuted when
the equality itself is proved.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass

import flint

from bracketalg.errors import InfeasibleError, TooExpensiveError
from bracketalg.geometry.config import Goal
from bracketalg.geometry.dof import Field
from bracketalg.geometry.goals import negated_goal, sign_polynomial
from bracketalg.geometry.realize import realize_order
from bracketalg.geometry.reductor import coefficients_in
from bracketalg.geometry.verdicts import GoalStatus

GENERIC_MEANING = (
    "holds generically: the equality it denies is not identically zero on the "
    "configuration's component (it fails only on a proper subvariety)"
)

#: how the reason of a sign certificate given up for its size or time begins
TOO_LARGE = "sign substitution"


class SignTooLargeError(TooExpensiveError):
    """The sign substitution outgrew its term or time limit (along split roots it would be
    larger still)."""

#: the status of a sign goal that holds at a real instance of the configuration's component
#: but has no certificate (see :data:`DIAGRAM_MEANING`)
DIAGRAM = GoalStatus.DIAGRAM
DIAGRAM_MEANING = (
    "holds at a seeded real instance of the component on which the equality goals hold (the "
    "diagram), not at every point of it: no sign certificate was found.  Newclid lists the "
    "orientation and arc predicates as numerical-only, checked on the diagram"
)


@dataclass(frozen=True)
class SignCertificate:
    """The outcome of the sign substitution: ``sign`` is +1 / -1 (the sign of ``P`` wherever
    it is non-zero and the rules are defined), 0 (``P`` vanishes identically), or None
    (undecided: ``residue`` is the remaining polynomial, or ``reason`` says why)."""

    sign: int | None
    residue: object
    conditions: tuple[str, ...]
    reason: str = ""
    too_large: bool = False  # given up for its size or time (:class:`SignTooLargeError`)


@dataclass(frozen=True)
class SignResult:
    """The verdict on one inequality goal.

    ``status``: ``proved``, ``proved (generic)`` (non-degeneracy goals: see
    :data:`GENERIC_MEANING`), :data:`DIAGRAM` (sign goals: see :data:`DIAGRAM_MEANING`),
    ``refuted`` or ``undecided``.  ``survey`` (undecided sign
    goals only) counts random rational instances by the sign of ``P``: evidence, not proof.
    """

    goal: str
    status: GoalStatus
    method: str
    seconds: float
    nondegeneracy: tuple[str, ...] = ()
    note: str = ""
    survey: dict | None = None
    seed: int = 0
    failure_probability: float = 0.0  # as ProofResult: exact verdicts and surveys alike
    too_large: bool = False  # undecided: the certificate outgrew its size or time limit

    def __post_init__(self):  # the words of older callers become the enum
        object.__setattr__(self, "status", GoalStatus(self.status))

    @property
    def holds(self) -> bool:
        return self.status.holds

    def to_json(self) -> dict:
        return {
            "goal": self.goal,
            "status": self.status,
            "holds": self.holds,
            "method": self.method,
            "nondegeneracy": list(self.nondegeneracy),
            "seconds": round(self.seconds, 6),
            "note": self.note,
            "survey": self.survey,
            "seed": self.seed,
        }


def _split(poly, index: int) -> list:
    """The coefficients of ``poly`` as a polynomial in variable ``index`` (degree 0 first,
    zeros included)."""
    cs = coefficients_in(poly, index)
    zero = poly.context().constant(0)
    return [cs.get(d, zero) for d in range(max(cs) + 1)]


def substitute_keeping_sign(poly, index: int, num, den):
    """``den^e poly(v = num / den)`` with ``e`` the degree in ``v`` rounded up to even: a
    polynomial with the sign of ``poly(num / den)`` wherever ``den != 0`` (Horner)."""
    coeffs = _split(poly, index)
    k = len(coeffs) - 1
    out = coeffs[k]
    power = den**0
    for j in range(k - 1, -1, -1):
        power = power * den
        out = out * num + coeffs[j] * power
    return out * den if k % 2 else out


def odd_part(poly, full_below: int = 0):
    """``sign(c) prod g`` over the square-free factors ``g`` of odd multiplicity in
    ``poly = c prod g^e``: the sign of ``poly`` wherever it is non-zero.  Below
    ``full_below`` terms the factorization is complete and factors shown semidefinite
    (:func:`semidefinite_sign`) are dropped too, their sign kept."""
    if poly == 0 or poly.is_constant():
        c = int(poly.leading_coefficient()) if poly != 0 else 0
        return poly.context().constant((c > 0) - (c < 0))
    full = len(poly) < full_below
    c, factors = poly.factor() if full else poly.factor_squarefree()
    sign, out = 1 if c > 0 else -1, poly.context().constant(1)
    for g, e in factors:
        if e % 2 == 0:
            continue
        s = semidefinite_sign(g) if full and len(g) < 400 else None
        if s is None:
            out = out * g
        else:
            sign *= s
    return out * sign


def sign_certificate(
    reductor, poly, max_terms: int = 40_000, seconds: float | None = None
) -> SignCertificate:
    """Substitute the reductor set's rules into ``poly`` (a polynomial in the coordinates)
    from the last object to the first, keeping its sign (module docstring).  The coordinate
    of an implicit (quadratic) rule stays a variable: it is real on a real configuration, so a
    sign shown for all its real values holds at the root."""
    ctx = reductor.ctx
    stop = None if seconds is None else time.perf_counter() + seconds
    f = odd_part(reductor.as_poly(poly))
    conditions: dict[str, None] = {}
    for n in reversed(reductor.plan.order):
        r = reductor.rules[n]
        if r.kind == "free" or f.is_constant():
            continue
        support = {i for i, d in enumerate(f.degrees()) if d > 0}
        steps = list(zip(r.dependent, r.numerators, [r.denominator] * len(r.dependent)))
        steps += list(zip(r.second, r.second_numerators, [r.second_denominator] * len(r.second)))
        touched = any(reductor.index[v] in support for v, _, _ in steps)
        for v, num, den in steps:
            i = reductor.index[v]
            if f.degrees()[i] > 0:
                f = substitute_keeping_sign(f, i, ctx.constant(0) + num, ctx.constant(0) + den)
                if len(f) > max_terms:
                    raise SignTooLargeError(f"{TOO_LARGE} exceeds {max_terms} terms at {n}")
                if stop is not None and time.perf_counter() > stop:
                    raise SignTooLargeError(f"{TOO_LARGE} over {seconds:g} s at {n}")
        if touched:
            f = odd_part(f, full_below=5000)
            if r.condition:
                conditions[r.condition] = None
    if f.is_constant():
        return SignCertificate(int(f.leading_coefficient()) if f != 0 else 0, f, tuple(conditions))
    sign = definite_sign(f)
    if sign is None:
        return SignCertificate(None, f, tuple(conditions), "a sign residue of undetermined sign")
    return SignCertificate(sign, f, tuple(conditions))


def _semidefinite(m: list[list]) -> bool:
    """Whether the symmetric rational matrix ``m`` is positive semidefinite (exact symmetric
    elimination: a zero pivot needs a zero row)."""
    m = [row[:] for row in m]
    n = len(m)
    for i in range(n):
        piv = m[i][i]
        if piv < 0:
            return False
        if piv == 0:
            if any(m[i][j] != 0 for j in range(i + 1, n)):
                return False
            continue
        for j in range(i + 1, n):
            r = m[j][i] / piv
            for k in range(i, n):
                m[j][k] -= r * m[i][k]
    return True


def _quadratic_sign(g) -> int | None:
    """+1 (-1) when the quadratic polynomial ``g`` is >= 0 (<= 0) on all of R^n, else None:
    the matrix of ``[x; 1]^T M [x; 1]`` is positive (negative) semidefinite."""
    support = [i for i, d in enumerate(g.degrees()) if d > 0]
    pos = {v: k for k, v in enumerate(support)}
    n = len(support) + 1
    m = [[flint.fmpq(0)] * n for _ in range(n)]
    for exps, c in g.to_dict().items():
        idx = [pos[i] for i, e in enumerate(exps) for _ in range(e)] + [n - 1] * 2
        a, b = idx[0], idx[1]
        c = flint.fmpq(c)
        if a == b:
            m[a][a] += c
        else:
            m[a][b] += c / 2
            m[b][a] += c / 2
    if _semidefinite(m):
        return 1
    if _semidefinite([[-x for x in row] for row in m]):
        return -1
    return None


def definite_sign(poly, depth: int = 0) -> int | None:
    """The sign of ``poly`` wherever it is non-zero, when each irreducible factor of odd
    multiplicity is shown semidefinite (:func:`semidefinite_sign`), else None."""
    if poly == 0:
        return 0
    c, factors = poly.factor()
    sign = 1 if c > 0 else -1
    for g, e in factors:
        if e % 2:
            s = semidefinite_sign(g, depth)
            if s is None:
                return None
            sign *= s
    return sign


def semidefinite_sign(g, depth: int = 0) -> int | None:
    """+1 (-1) when ``g >= 0`` (``<= 0``) on all of R^n, by a sufficient test: a quadratic
    with a semidefinite matrix, or ``g = A v^2 + B v + C`` with ``A`` of constant sign and
    ``4 A C - B^2 >= 0`` (then ``4 A g = (2 A v + B)^2 + 4 A C - B^2``), recursively; None
    when the test does not apply (``g`` may still be definite)."""
    degrees = [int(d) for d in g.degrees()]
    if depth > 4 or any(d % 2 for d in degrees):
        return None  # odd degree in a variable: g changes sign
    if g.total_degree() == 2:
        return _quadratic_sign(g)
    for v, d in enumerate(degrees):
        if d != 2:
            continue
        c = _split(g, v)
        sa = definite_sign(c[2], depth + 1)
        if sa in (1, -1) and definite_sign(4 * c[2] * c[0] - c[1] ** 2, depth + 1) in (0, 1):
            return sa
    return None


def rational_sign_survey(prover, goal: Goal, count: int = 20, seed: int = 0) -> dict:
    """``P``'s sign, exactly, at up to ``count`` random rational instances along the
    prover's constructive order (points needing a square root are retried, then skipped)."""
    rng = random.Random(seed)
    signs = {"positive": 0, "zero": 0, "negative": 0}
    for _ in range(count):
        try:
            inst = realize_order(prover.norm, prover.plan.order, Field(None), rng, tries=2,
                                 identified=prover.plan.identified)
        except InfeasibleError:
            continue
        value, _ = sign_polynomial(goal, inst)
        signs["positive" if value > 0 else "negative" if value < 0 else "zero"] += 1
    return {"instances": sum(signs.values()), "tried": count, **signs, "seed": seed}


def check_sign(
    prover, goal: Goal, *, survey: int = 20, seed: int = 0, seconds: float = 2.0
) -> SignResult:
    """Prove or refute the sign goal ``goal`` on ``prover``'s configuration (module doc);
    the certificate gives up after about ``seconds``."""
    t0 = time.perf_counter()
    text = goal.text or str(goal)
    poly, strict = sign_polynomial(goal, prover.reductor.symbols)
    where = "at every real parameter point where the rules are defined"
    # the survey's instances are real points of the same family: both signs there rule out
    # a certificate (cheap, so first)
    found = rational_sign_survey(prover, goal, survey, seed) if survey else None
    if found is not None and found["positive"] and found["negative"]:
        cert = SignCertificate(None, None, (), "the sign changes over the construction's family")
    else:
        try:
            cert = sign_certificate(prover.reductor, poly, seconds=seconds)
        except TooExpensiveError as exc:
            cert = SignCertificate(None, None, (), str(exc),
                                   too_large=isinstance(exc, SignTooLargeError))
    nondeg = cert.conditions
    against = {1: ("negative",), -1: ("positive",), 0: ("positive", "negative")}
    if found is not None and any(found[k] for k in against.get(cert.sign, ())):  # cross-check
        cert = SignCertificate(None, None, nondeg, "certificate contradicted by the survey")
    if cert.sign == 0:
        status = GoalStatus.REFUTED if strict else GoalStatus.PROVED
        note = "the sign polynomial vanishes identically on the component" + (
            ": the strict inequality never holds" if strict else ""
        )
        return SignResult(text, status, "exact-sign", time.perf_counter() - t0, nondeg, note,
                          seed=seed)
    if cert.sign is not None:
        status = GoalStatus.PROVED if cert.sign > 0 else GoalStatus.REFUTED
        note = (
            f"exact sign certificate: N*D is {'+' if cert.sign > 0 else '-'}c times squares "
            f"and factors shown semidefinite, c > 0, so the goal "
            f"{'holds' if cert.sign > 0 else 'fails'} {where} and the sign polynomial is "
            "non-zero"
        )
        return SignResult(text, status, "exact-sign", time.perf_counter() - t0,
                          nondeg + ("the sign polynomial is non-zero",), note, seed=seed)
    note = f"undecided by the sign certificate ({cert.reason})"
    if found is not None and found["instances"]:
        note += (
            f"; survey, not a proof: at {found['instances']} random rational instances the "
            f"sign polynomial was positive {found['positive']}, zero {found['zero']}, "
            f"negative {found['negative']} times"
        )
    elif found is not None:
        note += f"; survey: no rational instance in {found['tried']} tries"
    method = "survey" if found is not None else ""
    elapsed = time.perf_counter() - t0
    return SignResult(text, GoalStatus.UNDECIDED, method, elapsed, nondeg, note, found, seed,
                      too_large=cert.too_large)


def check_generic(prover, goal: Goal, *, trials: int = 2) -> SignResult:
    """A non-degeneracy goal: the equality it denies must not hold identically."""
    t0 = time.perf_counter()
    text = goal.text or str(goal)
    try:
        res = prover.check(negated_goal(goal), trials=trials, exact=True)
    except TooExpensiveError:  # then a modular instance where it fails is the witness
        res = prover.check(negated_goal(goal), trials=trials, exact=False)
    seconds = time.perf_counter() - t0
    if res.holds:
        return SignResult(
            text, GoalStatus.REFUTED, res.method, seconds, res.nondegeneracy,
            f"the denied equality holds identically ({res.method}): {res.note}",
            seed=prover.seed,
        )
    if res.method == "exact":
        return SignResult(
            text, GoalStatus.PROVED_GENERIC, "exact", seconds, res.nondegeneracy,
            f"{GENERIC_MEANING}; the reduction by rational rules is a non-zero polynomial",
            seed=prover.seed,
        )
    return SignResult(  # an implicit rule: a modular instance where the equality fails
        text, GoalStatus.PROVED_GENERIC, "witness", seconds, res.nondegeneracy,
        f"{GENERIC_MEANING}; witnessed by an instance mod p of the configuration where it "
        "is non-zero (an implicit rule left the exact reduction inconclusive)",
        seed=prover.seed,
    )


def check_inequality(prover, goal: Goal, *, survey: int = 20, trials: int = 2) -> SignResult:
    """:func:`check_sign` or :func:`check_generic`, by the goal's kind."""
    from bracketalg.geometry.goals import GENERIC_GOAL_KINDS

    if goal.kind in GENERIC_GOAL_KINDS:
        return check_generic(prover, goal, trials=trials)
    return check_sign(prover, goal, survey=survey, seed=prover.seed)


__all__ = [
    "DIAGRAM",
    "DIAGRAM_MEANING",
    "GENERIC_MEANING",
    "SignCertificate",
    "SignResult",
    "SignTooLargeError",
    "TOO_LARGE",
    "check_generic",
    "check_inequality",
    "check_sign",
    "definite_sign",
    "odd_part",
    "rational_sign_survey",
    "semidefinite_sign",
    "sign_certificate",
    "substitute_keeping_sign",
]
