"""The invariants of one degree: candidates → modular screening → exact umbral evaluation.

For degree d (total degree in the coefficients) the candidate bracket monomials of every
multidegree are screened by evaluating them at ``r`` random coefficient points mod p and
keeping those whose value vectors are independent (:class:`~bracketalg.algebra.linalg.
IncrementalEchelon`); screening stops as soon as the known dimension of the space is reached.
Only the kept candidates are expanded exactly.

Exactness: independence of the value vectors mod p implies independence of the exact
polynomials over QQ (a rational dependency would reduce to one mod p).  The kept invariants
therefore span a subspace of the known dimension, i.e. the whole space, whenever the
dimension is exact -- it is, when it comes from an exhaustive evaluation, or from the kernel
method (whose mod-p kernel dimension is an upper bound of the true one, so reaching it
certifies it).
"""

from __future__ import annotations

import random
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field

from bracketalg.algebra.linalg import DEFAULT_PRIME, IncrementalEchelon
from bracketalg.algebra.polynomials import primitive_integer_polynomial
from bracketalg.errors import TooExpensiveError
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.groups import check_group
from bracketalg.invariants.tableaux import Candidate, candidates, multidegrees, orbit_key, symbol_string
from bracketalg.invariants.umbral import LetterLayout, UmbralEvaluator, max_frontier, contraction_order

#: Screening stops with an error beyond this many candidates unless the caller raises it.
DEFAULT_MAX_CANDIDATES = 200_000


@dataclass(frozen=True)
class Invariant:
    """An invariant: primitive integer polynomial in the coefficients, with its bracket symbol."""

    degree: int
    weight: int
    symbol: str | None
    polynomial: object  # flint.fmpz_mpoly in FormSystem.ring.zz
    degrees: tuple[int, ...] = ()


@dataclass(frozen=True)
class DegreeSpace:
    """A basis of the degree-``degree`` invariants and how it was found."""

    degree: int
    dimension: int
    invariants: tuple[Invariant, ...]
    generated: int = 0          # candidates produced
    skipped_orbits: int = 0     # skipped in the first pass (same orbit key as an earlier one)
    zero: int = 0               # evaluated to zero
    dependent: int = 0          # evaluated to a combination of earlier ones
    dimension_source: str = ""  # "exhaustive" or "kernel" or "given"
    seconds: float = 0.0
    stats: dict = field(default_factory=dict)


def _layout_slots(system: FormSystem, cand: Candidate) -> tuple[LetterLayout, int]:
    layout = LetterLayout.for_degrees(system, cand.degrees)
    order = contraction_order(cand.monomial, layout.nletters)
    return layout, max(1, max_frontier(cand.monomial, order))


def screen_values(system: FormSystem, cand: Candidate, points: Sequence[Sequence[int]], p: int) -> list[int]:
    """Values (×Π n_i!^{d_i}) of the candidate's umbral image at coefficient points, mod p."""
    layout, slots = _layout_slots(system, cand)
    ev = UmbralEvaluator(layout, slots)
    return [ev.evaluate_modular(cand.monomial, pt, p) for pt in points]


def _screen_batch(args):
    system, batch, points, p = args
    return [screen_values(system, c, points, p) for c in batch]


def exact_invariant(system: FormSystem, cand: Candidate, degree: int) -> Invariant:
    """Expand a candidate exactly; returns its primitive integer polynomial."""
    layout, slots = _layout_slots(system, cand)
    poly = UmbralEvaluator(layout, slots).evaluate_exact(cand.monomial)
    return Invariant(degree=degree, weight=cand.weight,
                     symbol=symbol_string(cand.monomial, layout.letter_form),
                     polynomial=primitive_integer_polynomial(poly, system.ring.zz),
                     degrees=cand.degrees)


def _kernel_dimension(system: FormSystem, group: str, degree: int, p: int) -> int | None:
    try:
        from bracketalg.invariants import lie
    except ImportError:
        return None
    fn = getattr(lie, "kernel_invariant_space", None)
    if fn is None:
        return None
    return int(fn(system, group, degree, p=p, basis=False).dimension)


def invariant_space(
    system: FormSystem,
    group: str,
    degree: int,
    *,
    dimension: int | None = None,
    use_kernel: bool = True,
    seed: int = 0,
    p: int = DEFAULT_PRIME,
    max_candidates: int = DEFAULT_MAX_CANDIDATES,
    executor: Executor | None = None,
    batch_size: int = 64,
    progress: Callable[[str], None] | None = None,
) -> DegreeSpace:
    """A basis of the invariants of total degree ``degree`` by the symbolic method.

    ``dimension``: the known dimension (else, with ``use_kernel``, the kernel method's mod-p
    dimension; else exhaustive screening of every candidate).
    ``seed`` fixes the random screening points; results never depend on it except through
    which of equivalent bases is found.
    """
    check_group(group, system.nvars)
    start = time.perf_counter()
    source = "given" if dimension is not None else ""
    if dimension is None and use_kernel:
        dimension = _kernel_dimension(system, group, degree, p)
        source = "kernel" if dimension is not None else ""
    source = source or "exhaustive"
    if dimension == 0:
        return DegreeSpace(degree, 0, (), dimension_source=source,
                           seconds=time.perf_counter() - start)
    rng = random.Random(seed * 1_000_003 + degree)
    npts = (dimension + 4) if dimension is not None else 24
    ncoef = len(system.coefficient_names)
    points = [[rng.randrange(1, p) for _ in range(ncoef)] for _ in range(npts)]

    echelon = IncrementalEchelon(ncols=npts, p=p)
    kept: list[Candidate] = []
    seen_keys: set = set()
    skipped: list[Candidate] = []
    generated = zero = dependent = 0

    def stream():
        for degs in multidegrees(system, degree):
            yield from candidates(system, group, degs)

    def consider(batch: list[Candidate], values: list[list[int]]) -> bool:
        nonlocal zero, dependent
        for cand, vals in zip(batch, values):
            if not any(vals):
                zero += 1
            elif echelon.add(vals):
                kept.append(cand)
                if dimension is not None and len(kept) == dimension:
                    return True
                if dimension is None and echelon.rank >= npts - 2:
                    raise RuntimeError("screening points exhausted")  # handled below
            else:
                dependent += 1
        return False

    def run_batches(source_iter, first_pass: bool) -> bool:
        nonlocal generated
        batch: list[Candidate] = []
        for cand in source_iter:
            generated += first_pass
            if generated > max_candidates:
                raise TooExpensiveError(
                    f"degree {degree}: more than {max_candidates} candidate tableaux were needed "
                    f"(found {len(kept)} of {dimension if dimension is not None else '?'} "
                    "invariants); raise the limit with --max-tableaux to force it")
            if first_pass:
                letter_form = LetterLayout.for_degrees(system, cand.degrees).letter_form
                key = (cand.degrees, cand.weight, orbit_key(cand.monomial, letter_form))
                if key in seen_keys:
                    skipped.append(cand)
                    continue
                seen_keys.add(key)
            batch.append(cand)
            if len(batch) >= batch_size:
                if _flush(batch):
                    return True
                batch = []
        return bool(batch) and _flush(batch)

    def _flush(batch: list[Candidate]) -> bool:
        values = _evaluate_batches(system, batch, points, p, executor)
        if progress:
            progress(f"degree {degree}: {generated} candidates, {len(kept)} kept")
        return consider(batch, values)

    # First pass: one candidate per orbit key.  Keys can merge distinct orbits, so when the
    # known dimension is not reached (or is unknown) the skipped candidates are screened too.
    done = run_batches(stream(), first_pass=True)
    if not done:
        run_batches(iter(skipped), first_pass=False)
    if dimension is None:
        dimension = len(kept)
    elif len(kept) < dimension:
        raise RuntimeError(
            f"degree {degree}: the tableaux gave {len(kept)} independent invariants but the "
            f"kernel method says {dimension}; this is a bug, please report it")
    invariants = tuple(exact_invariant(system, c, degree) for c in kept)
    return DegreeSpace(
        degree=degree, dimension=dimension, invariants=invariants, generated=generated,
        skipped_orbits=len(skipped), zero=zero, dependent=dependent, dimension_source=source,
        seconds=time.perf_counter() - start,
    )


def _evaluate_batches(system, batch, points, p, executor) -> list[list[int]]:
    if executor is None:
        return _screen_batch((system, batch, points, p))
    # split the batch over the executor's workers
    chunks = [batch[i::4] for i in range(4)]
    futures = [executor.submit(_screen_batch, (system, ch, points, p)) for ch in chunks if ch]
    results = [f.result() for f in futures]
    # re-interleave to the original order
    out: list[list[int]] = [None] * len(batch)  # type: ignore[list-item]
    ci = 0
    for i in range(4):
        if not batch[i::4]:
            continue
        for j, vals in enumerate(results[ci]):
            out[i + 4 * j] = vals
        ci += 1
    return out


def default_progress(message: str) -> None:
    print(f"\r{message}", end="", file=sys.stderr, flush=True)
