"""Build invariant catalogs: degree by degree, generate → (prune) → absolute invariants → file.

This is the library behind ``bracketalg catalog``.  Each completed degree is written to the
output file atomically (a catalog whose ``max_degree`` is the last completed degree), so an
interrupted run keeps every completed degree, and ``resume=`` continues such a catalog.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor
from pathlib import Path

from bracketalg import __version__
from bracketalg.algebra.linalg import DEFAULT_PRIME, saturated_kernel_basis
from bracketalg.errors import InputError, TooExpensiveError
from bracketalg.invariants.catalog import (
    AbsoluteInvariant,
    Catalog,
    CatalogInvariant,
    write_catalog,
)
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.generate import DegreeSpace, Invariant, invariant_space
from bracketalg.invariants.groups import check_group
from bracketalg.invariants.lie import kernel_invariant_space
from bracketalg.invariants.prune import prune
from bracketalg.invariants.tableaux import multidegrees
from bracketalg.parallel import worker_count

__all__ = [
    "METHODS",
    "PRUNERS",
    "weight_is_integral",
    "kernel_space",
    "absolute_invariants",
    "spaces_from_catalog",
    "build_catalog",
    "assemble_catalog",
    "run_pruner",
    "default_output_name",
    "check_catalog_size",
    "check_resume",
]


METHODS = ("symbolic", "kernel")
PRUNERS = ("none", "linear", "groebner")
DEFAULT_MAX_MONOMIALS = 10_000_000
"""Largest number of monomials of the top degree in the coefficients (a bound on the terms of
one invariant) that :func:`build_catalog` accepts without being told; the committed catalogs
need at most 817,190 (ternary quartic, projective, degree 9)."""


def check_catalog_size(system: FormSystem, max_degree: int, max_monomials: int | None) -> int:
    """Refuse a catalog whose top-degree invariants could have more than ``max_monomials``
    terms, before anything is allocated; returns the estimate.

    Raises
    ------
    TooExpensiveError
        With the estimate, the limit and ``parameter="max_monomials"``.

    Examples
    --------
    >>> check_catalog_size(FormSystem.of("ternary", [4]), 9, DEFAULT_MAX_MONOMIALS)
    817190
    >>> check_catalog_size(FormSystem.of("binary", [10**9]), 4, 10**7)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bracketalg.errors.TooExpensiveError: degree 4 in 1,000,000,001 coefficients: up to 4.2e+34 ...
    """
    count = system.monomial_count(max_degree)
    if max_monomials is not None and count > max_monomials:
        shown = f"{count:.2g}" if count >= 10**15 else f"{count:,}"
        raise TooExpensiveError(
            f"degree {max_degree} in {system.coefficient_count:,} coefficients: up to "
            f"{shown} monomials per invariant, beyond the limit of {max_monomials:,}",
            estimate=count, limit=max_monomials, parameter="max_monomials",
        )
    return count


def weight_is_integral(system: FormSystem, group: str, degree: int) -> bool:
    """Whether some invariant of this total degree can exist for weight reasons.

    Projective: k·w = Σ n_i d_i for some split of the degree.  Affine/Euclidean: ξ and inner
    products absorb any remainder, so every degree is possible."""
    if group != "projective":
        return True

    k = system.nvars
    return any(
        sum(f.degree * d for f, d in zip(system.forms, degs)) % k == 0
        for degs in multidegrees(system, degree)
    )


def kernel_space(system: FormSystem, group: str, degree: int, seed: int = 0,
                 executor: Executor | None = None) -> DegreeSpace:
    """The degree's invariants by the weight-zero kernel method (exact, multi-modular on
    ``executor``; no bracket symbols)."""

    start = time.perf_counter()
    space = kernel_invariant_space(system, group, degree, exact=True, executor=executor)
    invariants = tuple(
        Invariant(degree=degree, weight=w, symbol=None, polynomial=poly)
        for w, poly in zip(space.weights, space.basis)
    )
    return DegreeSpace(
        degree=degree,
        dimension=space.dimension,
        invariants=invariants,
        dimension_source="kernel (exact)",
        seconds=time.perf_counter() - start,
    )


def absolute_invariants(
    ids: Sequence[str], degrees: Sequence[int], weights: Sequence[int], group: str, limit: int = 8
) -> list[AbsoluteInvariant]:
    """Short integer exponent vectors e with Σ e_j·degree_j = 0 and Σ e_j·weight_j = 0.

    ``ids`` should be algebraically independent generators (else some ratios are constants).
    The lattice of such e is LLL-reduced; each vector gives ``Π I_j^{e_j}`` (thesis 3.3.2,
    e.g. I³/J² for the binary quartic).
    """
    if len(ids) < 2:
        return []
    rows = [list(degrees)]
    if group != "euclidean":
        rows.append(list(weights))
    basis = saturated_kernel_basis(rows, len(ids))
    out = []
    for n, vec in enumerate(sorted(basis, key=lambda v: (sum(abs(x) for x in v), v))[:limit], 1):
        if vec[next(i for i, x in enumerate(vec) if x)] < 0:
            vec = [-x for x in vec]
        factors = {ids[i]: int(e) for i, e in enumerate(vec) if e}
        num = "*".join(f"{i}**{e}" if e > 1 else i for i, e in factors.items() if e > 0)
        den = "*".join(f"{i}**{-e}" if e < -1 else i for i, e in factors.items() if e < 0)
        out.append(
            AbsoluteInvariant(
                id=f"A{n}", factors=factors, expression=f"({num or '1'})/({den or '1'})"
            )
        )
    return out


def _catalog_invariants(
    spaces: Sequence[DegreeSpace],
    system: FormSystem,
    generator_flags: dict[tuple[int, int], bool] | None,
    texts: dict[tuple[int, int], tuple[str, int]] | None = None,
) -> list[CatalogInvariant]:
    """The catalog records of the spaces' invariants; ``texts`` caches (text, terms) per
    (degree, index) across the checkpoints of one run (a polynomial is printed once)."""
    texts = {} if texts is None else texts
    out = []
    for space in spaces:
        for j, inv in enumerate(space.invariants):
            key = (space.degree, j)
            if key not in texts:
                text = inv.text if inv.text is not None else system.ring.to_string(inv.polynomial)
                texts[key] = (text, len(inv.polynomial))
            text, terms = texts[key]
            out.append(
                CatalogInvariant(
                    id=f"I{space.degree}_{j + 1}",
                    degree=space.degree,
                    weight=inv.weight,
                    symbol=inv.symbol,
                    polynomial=text,
                    terms=terms,
                    generator=None
                    if generator_flags is None
                    else generator_flags[(space.degree, j)],
                )
            )
    return out


def spaces_from_catalog(catalog: Catalog, system: FormSystem) -> list[DegreeSpace]:
    """Recover the per-degree bases stored in a catalog (for ``resume``)."""
    by_degree: dict[int, list[Invariant]] = {}
    for inv in catalog.invariants:
        poly = system.ring.to_zz_primitive(system.ring.parse(inv.polynomial))
        by_degree.setdefault(inv.degree, []).append(
            Invariant(degree=inv.degree, weight=inv.weight, symbol=inv.symbol, polynomial=poly)
        )
    return [
        DegreeSpace(
            degree=d,
            dimension=catalog.dimensions.get(d, 0),
            invariants=tuple(by_degree.get(d, ())),
            dimension_source="resumed",
        )
        for d in range(1, catalog.max_degree + 1)
    ]


def build_catalog(
    system: FormSystem,
    group: str,
    max_degree: int,
    *,
    method: str = "symbolic",
    pruner: str = "linear",
    seed: int = 0,
    output: str | os.PathLike[str] | None = None,
    format: str = "json",
    resume: Catalog | None = None,
    executor: Executor | None = None,
    max_candidates: int | None = None,
    max_monomials: int | None = DEFAULT_MAX_MONOMIALS,
    progress: Callable[[str], None] | None = None,
) -> Catalog:
    """Compute the catalog of ``system`` under ``group`` through ``max_degree``.

    With ``output``, every completed degree is written there atomically (JSON checkpoints,
    so ``resume`` works even when ``format`` is not JSON; the final file has ``format``).
    A request whose top degree has more than ``max_monomials`` monomials (``None``: no
    limit) is refused by :func:`check_catalog_size` before any work.
    """
    check_group(group, system.nvars)
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}: expected {' or '.join(METHODS)}")
    if pruner not in PRUNERS:
        raise InputError(f"unknown pruner {pruner!r}: expected one of {', '.join(PRUNERS)}")
    if max_degree < 1:
        raise InputError(f"the largest degree must be at least 1, got {max_degree}")
    check_catalog_size(system, max_degree, max_monomials)
    start = time.perf_counter()
    spaces: list[DegreeSpace] = []
    if resume is not None:
        check_resume(resume, system, group)
        spaces = spaces_from_catalog(resume, system)[:max_degree]
    extra_kwargs = {} if max_candidates is None else {"max_candidates": max_candidates}
    catalog: Catalog | None = None
    pruned = None  # the pruner's result so far (extended one degree at a time)
    if pruner != "none" and spaces:
        pruned = run_pruner(spaces, pruner, group, seed)

    texts: dict[tuple[int, int], tuple[str, int]] = {}

    def current(done: Sequence[DegreeSpace]) -> Catalog:
        return assemble_catalog(system, group, done, method=method, pruner=pruner, seed=seed,
                                seconds=time.perf_counter() - start, pruned=pruned, texts=texts)

    def finish(done: tuple[DegreeSpace, ...]) -> None:
        """A completed degree's pruning and checkpoint, in the order of the degrees."""
        nonlocal pruned, catalog
        if pruner != "none":
            pruned = run_pruner(done[-1:], pruner, group, seed, previous=pruned,
                                executor=executor)
        if output is not None:  # checkpoint: every completed degree is on disk
            catalog = current(done)
            write_catalog(catalog, output, "json")
        else:
            catalog = None

    # with several workers, a degree's pruning and checkpoint (work of this process) run in
    # one thread while the next degree's screening and expansions run on the workers: the
    # next degree needs the bases below it, not their pruning
    with _Finisher(finish, worker_count(executor) >= 2) as finisher:
        for degree in range(len(spaces) + 1, max_degree + 1):
            _next_degree(system, group, degree, spaces, method, seed, executor, progress,
                         extra_kwargs)
            finisher.submit(tuple(spaces))
    if catalog is None:  # the last degree, or nothing to compute (a resumed catalog)
        catalog = current(spaces)
    if output is not None and format != "json":
        write_catalog(catalog, output, format)
    return catalog


class _Finisher:
    """Runs ``finish(spaces)`` for each completed degree, in order: at once, or (``overlap``)
    in one background thread, its errors raised again here (at the next degree at the
    latest, or on leaving the block, which waits for it)."""

    def __init__(self, finish: Callable[[tuple[DegreeSpace, ...]], None], overlap: bool):
        self.finish = finish
        self.thread = ThreadPoolExecutor(1, thread_name_prefix="bracketalg-catalog") \
            if overlap else None
        self.futures: list = []

    def __enter__(self) -> _Finisher:
        return self

    def submit(self, done: tuple[DegreeSpace, ...]) -> None:
        if self.thread is None:
            self.finish(done)
            return
        for fut in [f for f in self.futures if f.done()]:
            self.futures.remove(fut)
            fut.result()  # raises the background error, if any
        self.futures.append(self.thread.submit(self.finish, done))

    def __exit__(self, exc_type, *exc) -> None:
        if self.thread is None:
            return
        # on an error (Ctrl-C) the checkpoint being written is finished (atomically) by the
        # thread, not waited for here
        self.thread.shutdown(wait=exc_type is None, cancel_futures=exc_type is not None)
        if exc_type is None:
            for fut in self.futures:
                fut.result()


def _next_degree(system: FormSystem, group: str, degree: int, spaces: list[DegreeSpace],
                 method: str, seed: int, executor: Executor | None,
                 progress: Callable[[str], None] | None, extra_kwargs: dict) -> None:
    """Append the basis of ``degree`` to ``spaces``."""
    if not weight_is_integral(system, group, degree):
        spaces.append(DegreeSpace(degree, 0, (), dimension_source="weight not integral"))
    elif method == "kernel":
        spaces.append(kernel_space(system, group, degree, seed, executor))
    else:
        spaces.append(invariant_space(system, group, degree, lower=spaces, seed=seed,
                                      executor=executor, progress=progress, **extra_kwargs))
    if progress:
        s = spaces[-1]
        progress(f"degree {degree}: dimension {s.dimension} ({s.seconds:.2f} s)\n")


def check_resume(resume: Catalog, system: FormSystem, group: str) -> None:
    """Refuse to extend a catalog of another form system or group (:class:`InputError`)."""
    if (
        resume.group != group
        or list(resume.form.get("degrees", [])) != list(system.degrees)
        or resume.form.get("nvars") != system.nvars
    ):
        raise InputError("the catalog being extended is for another form or group")
    if dict(resume.coefficients) != dict(system.coefficients):
        raise InputError("the catalog being extended names its coefficients differently")


def assemble_catalog(
    system: FormSystem,
    group: str,
    spaces: Sequence[DegreeSpace],
    *,
    method: str,
    pruner: str,
    seed: int,
    seconds: float,
    pruned=None,
    texts: dict[tuple[int, int], tuple[str, int]] | None = None,
) -> Catalog:
    """Turn per-degree bases (and the pruner's result for them, if any) into a :class:`Catalog`
    with generator flags and absolute invariants."""
    flags = None
    extra: dict = {}
    prune_result = pruned
    if prune_result is not None:
        flags = {
            (d, j): bool(f) for d, row in prune_result.flags.items() for j, f in enumerate(row)
        }
        extra.update(prune_result.catalog_fields())
    invariants = _catalog_invariants(spaces, system, flags, texts)
    absolute: list[AbsoluteInvariant] = []
    if prune_result is not None:
        by_position = {(inv.degree, int(inv.id.rsplit("_", 1)[1]) - 1): inv for inv in invariants}
        gens = [
            by_position[(prune_result.generators[i].degree, prune_result.generators[i].index)]
            for i in prune_result.independent
        ]
        absolute = absolute_invariants(
            [g.id for g in gens], [g.degree for g in gens], [g.weight for g in gens], group
        )
    dims = {s.degree: s.dimension for s in spaces}
    return Catalog(
        form={
            "kind": system.forms[0].kind,
            "nvars": system.nvars,
            "degrees": list(system.degrees),
            "variables": list(system.variables),
        },
        group=group,
        max_degree=len(spaces),
        coefficients=dict(system.coefficients),
        dimensions=dims,
        invariants=tuple(invariants),
        absolute=tuple(absolute),
        provenance={
            "version": __version__,
            "method": method,
            "pruner": pruner,
            "seconds": round(seconds, 3),
            "seed": seed,
            "prime": DEFAULT_PRIME,
            "tableaux": {
                str(s.degree): {
                    "generated": s.generated,
                    "zero": s.zero,
                    "dependent": s.dependent,
                    "skipped_orbits": s.skipped_orbits,
                    "dimension_source": s.dimension_source,
                }
                for s in spaces
                if s.generated
            },
        },
        extra=extra,
    )


def run_pruner(spaces: Sequence[DegreeSpace], pruner: str, group: str, seed: int, previous=None,
               executor: Executor | None = None):
    """Prune ``spaces`` (consecutive degrees, continuing ``previous`` when given; the exact
    values of the bases at the pruner's points computed on ``executor``, one job per
    polynomial)."""

    return prune(spaces, method=pruner, group=group, seed=seed, previous=previous,
                 executor=executor)


def default_output_name(system: FormSystem, group: str) -> Path:
    degs = "_".join(map(str, system.degrees))
    return Path("catalogs") / f"{system.forms[0].kind}{degs}_{group}.json"
