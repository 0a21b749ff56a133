"""Generator tables: the minimal generators of SL_k invariants of a form, degree by degree,
without expanding every basis invariant.

The catalogs (:mod:`bracketalg.invariants.catalog`) hold an exact basis of every degree; past
the quintic and the sextic those bases are far too big (a degree-18 invariant of the ternary
quartic has ~10⁶ terms, the septic's degree-30 space has dimension 92).  A minimal generating
set needs much less, because everything is decided on *values*:

1. The dimension of V_d (the degree-d invariants) is exact, from the Weyl character formula
   (:mod:`bracketalg.invariants.dimensions`).
2. A basis of V_d is assembled as in :mod:`bracketalg.invariants.generate`, but every element
   is known by its structure only -- a product of two lower basis elements, or a bracket
   tableau -- and by its values at seeded random points mod p (a product's values are products
   of values; a tableau is evaluated by the umbral evaluator, never expanded).  Products are
   offered first, in one batch (their independent subset is one ``nmod_mat`` echelon form),
   then tableaux (:func:`~bracketalg.invariants.generate.screen_tableaux`) until the dimension
   is reached.
3. The products of lower basis elements span S_d, the degree-d part of the subalgebra generated
   in lower degrees, so the tableaux that complete the basis are exactly the new generators of
   degree d: their number is dim V_d − dim S_d.  (This is the degree-truncated linear pruner:
   no Gröbner basis, no products of generators are ever multiplied out.)

Parallel work.  Given an executor, the screening batches, the exact values of each degree's
tableaux and the final expansions go through :func:`bracketalg.parallel.map_unordered` (the
form and points sent once); everything else -- products' values, echelon forms, ranks -- is
cheap and stays in the calling process.

Exactness.  Values independent mod p are independent over QQ, so the basis and dim S_d ≥ the
mod-p rank r_p are certified.  With ``confirm=True`` (the default) the count is confirmed
exactly: the basis is evaluated at seeded integer points (exact integers; tableaux by the
umbral evaluator, products as products), where its value matrix has full rank over QQ
(``fmpz_mat.rank``), so evaluation there is injective on V_d; the exact rank of *all* the
products' values is then dim S_d, and it must equal r_p (else the table raises instead of
reporting a wrong count).  What remains randomised is only which basis is found.

Generators' polynomials are expanded exactly when their torus weight space has at most
``expand_terms`` monomials (a bound on their number of terms), all at the end (no later degree
needs them; the per-degree checkpoints hold the symbols only); the others are stored by their
bracket symbol -- an exact definition, evaluated by :meth:`GeneratorTable.evaluate` -- and by
their exact values at the table's integer points (``evaluation``).  Files: JSON, gzip-compressed
when the name ends in ``.gz`` (:func:`read_generator_table` reads both).
"""

from __future__ import annotations

import gzip
import json
import random
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import flint

from bracketalg import __version__
from bracketalg.deadline import NEVER, Deadline
from bracketalg.errors import BracketalgError, DeadlineExceeded, InputError, SchemaError
from bracketalg.fileio import atomic_write_bytes
from bracketalg.invariants.dimensions import invariant_dimension, weight_multiplicities
from bracketalg.invariants.forms import FormSystem
from bracketalg.invariants.generate import (
    BasisScreen,
    evaluate_at_waring_points,
    screen_tableaux,
)
from bracketalg.invariants.groups import Bracket
from bracketalg.invariants.lie import random_group_element
from bracketalg.invariants.numeric import evaluate_symbol
from bracketalg.invariants.tableaux import Candidate, symbol_string
from bracketalg.invariants.umbral import LetterLayout, UmbralEvaluator
from bracketalg.invariants.waring import (
    WaringPoint,
    random_waring_points,
    waring_primes,
    waring_values,
)
from bracketalg.parallel import map_unordered

__all__ = [
    "TABLE_SCHEMA",
    "INTEGER_POINT_RANGE",
    "TableGenerator",
    "GeneratorTable",
    "build_generator_table",
    "write_generator_table",
    "read_generator_table",
    "verify_generator_by_group_elements",
    "form_weight",
]

TABLE_SCHEMA = "bracketalg.generators/1"
#: The integer Waring points of the exact confirmation have weights and entries in [-R, R]
#: (small, so that exact values need few CRT primes; injectivity is checked, not assumed).
INTEGER_POINT_RANGE = 3


@dataclass(frozen=True)
class TableGenerator:
    """One minimal generator: its bracket symbol (``monomial``: the brackets' letters, letter
    i of the form; its umbral evaluation is Π n!^d times the invariant the symbol denotes) and,
    when expanded, its primitive integer polynomial (``polynomial`` text, ``terms``) with
    ``scale``: the symbol's evaluation is ``scale`` times the polynomial."""

    id: str
    degree: int
    weight: int
    symbol: str
    monomial: tuple[tuple[int, ...], ...]
    polynomial: str | None = None
    terms: int | None = None
    scale: int | None = None


@dataclass(frozen=True)
class GeneratorTable:
    """Minimal generators of the SL_k invariants of one form through ``max_degree``.

    ``dimensions[d]`` = dim V_d, ``subalgebra_dimensions[d]`` = dim S_d (certified exactly when
    ``confirmed``); ``evaluation`` = {"points": integer points, "values": {id: exact symbol
    values there}}."""

    form: dict[str, Any]
    max_degree: int
    coefficients: dict[str, tuple[int, ...]]
    dimensions: dict[int, int]
    subalgebra_dimensions: dict[int, int]
    generators: tuple[TableGenerator, ...]
    confirmed: bool
    evaluation: dict[str, Any] = field(default_factory=dict)
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def system(self) -> FormSystem:
        return FormSystem.of(self.form["kind"], self.form["degrees"])

    @property
    def generator_degrees(self) -> list[int]:
        return sorted(g.degree for g in self.generators)

    def evaluate(self, gen: TableGenerator, points: Sequence[WaringPoint]) -> list[int]:
        """Exact values of the generator's symbol at integer Waring points."""
        form = self.system.forms[0]
        return waring_values(_brackets(gen.monomial), gen.degree, form, list(points))

    def evaluate_numeric(self, gen: TableGenerator, coefficients: Sequence[complex],
                         seed: int = 0) -> complex:
        """The generator's symbol at any form (raw ``coefficients`` in the order of
        :attr:`coefficients`), in complex floating point, by
        :func:`~bracketalg.invariants.numeric.evaluate_symbol` (the normalisation of
        :meth:`evaluate`: ``scale`` times the polynomial, where expanded)."""
        return evaluate_symbol(_brackets(gen.monomial), gen.degree, self.system.forms[0],
                               coefficients, seed=seed)

    def waring_points(self) -> list[WaringPoint]:
        """The evaluation data's points."""
        return [WaringPoint(tuple(pt["weights"]), tuple(tuple(v) for v in pt["vectors"]))
                for pt in self.evaluation.get("waring_points", [])]

    def to_json_dict(self) -> dict[str, Any]:
        return {
            "schema": TABLE_SCHEMA,
            "form": self.form,
            "group": "projective",
            "max_degree": self.max_degree,
            "coefficients": {k: list(v) for k, v in self.coefficients.items()},
            "dimensions": {str(d): n for d, n in sorted(self.dimensions.items())},
            "subalgebra_dimensions": {
                str(d): n for d, n in sorted(self.subalgebra_dimensions.items())
            },
            "generators_by_degree": _by_degree(self.generators),
            "confirmed": self.confirmed,
            "generators": [
                {**asdict(g), "monomial": [list(b) for b in g.monomial]} for g in self.generators
            ],
            "evaluation": self.evaluation,
            "provenance": self.provenance,
        }


def _by_degree(gens: Sequence[TableGenerator]) -> dict[str, int]:
    out: dict[str, int] = {}
    for g in sorted(gens, key=lambda g: g.degree):
        out[str(g.degree)] = out.get(str(g.degree), 0) + 1
    return out


def _brackets(monomial: Sequence[Sequence[int]]) -> tuple[Bracket, ...]:
    return tuple(Bracket("det", tuple(int(x) for x in b)) for b in monomial)


@dataclass
class _Element:
    """A basis element known by structure: a tableau, or the product of two elements."""

    degree: int
    weight: int
    candidate: Candidate | None = None
    factors: tuple[int, int] = (-1, -1)
    mod: list[int] = field(default_factory=list)  # values at the screening points mod p
    exact: list[int] = field(default_factory=list)  # values at the integer points


class _Store:
    """The elements of all degrees and their values, extended to more points on demand.

    Points are Waring points (:mod:`bracketalg.invariants.waring`): random mod the screening
    prime ``p`` for the screening, small integers for the exact confirmation."""

    def __init__(self, system: FormSystem, seed: int, p: int, executor: Executor | None):
        self.system, self.seed, self.p, self.executor = system, seed, p, executor
        self.form = system.forms[0]
        self.elements: list[_Element] = []
        self.mod_points: list[WaringPoint] = []
        self.int_points: list[WaringPoint] = []
        self._rng_mod = random.Random(seed * 7919 + 3)
        self._rng_int = random.Random(seed * 31337 + 1)

    def points_mod(self, n: int) -> list[WaringPoint]:
        if len(self.mod_points) < n:
            self.mod_points += random_waring_points(self.form, n - len(self.mod_points),
                                                    self._rng_mod, self.p // 2)
        return self.mod_points[:n]

    def points_int(self, n: int) -> list[WaringPoint]:
        if len(self.int_points) < n:
            self.int_points += random_waring_points(self.form, n - len(self.int_points),
                                                    self._rng_int, INTEGER_POINT_RANGE)
        return self.int_points[:n]

    def evaluate_mod(self, cands: Sequence[Candidate], points: Sequence[WaringPoint]
                     ) -> list[list[int]]:
        """Screening values of candidates (split over the executor when it has workers)."""
        return evaluate_at_waring_points(cands, self.form, points, self.p, self.executor)

    def mod_values(self, i: int, n: int) -> list[int]:
        el = self.elements[i]
        if len(el.mod) < n:
            if el.candidate is not None:
                pts = self.points_mod(n)[len(el.mod):n]
                el.mod += self.evaluate_mod([el.candidate], pts)[0]
            else:
                a, b = (self.mod_values(f, n) for f in el.factors)
                el.mod = [x * y % self.p for x, y in zip(a, b, strict=True)]
        return el.mod[:n]

    def prefetch_exact(self, indices: Sequence[int], n: int, deadline: Deadline = NEVER
                       ) -> None:
        """Compute the exact values at the first ``n`` integer points of every tableau that
        the elements ``indices`` need (themselves, or their factors'), one job per tableau
        over the executor (the form and the points sent once); ``deadline`` is checked as
        each tableau's values arrive."""
        points = self.points_int(n)
        need: dict[int, None] = {}
        stack = list(indices)
        seen: set[int] = set()
        while stack:
            i = stack.pop()
            if i in seen:
                continue
            seen.add(i)
            el = self.elements[i]
            if len(el.exact) >= n:
                continue
            if el.candidate is not None:
                need[i] = None
            else:
                stack += list(el.factors)
        jobs = [(self.elements[i].candidate.monomial, self.elements[i].degree,
                 len(self.elements[i].exact)) for i in need]
        if not jobs:
            return
        order = list(need)
        for j, values in map_unordered(_exact_job, jobs, self.executor,
                                       shared=(self.form, points), batch_size=1):
            self.elements[order[j]].exact += values
            deadline.check()

    def exact_values(self, i: int, n: int) -> list[int]:
        el = self.elements[i]
        if len(el.exact) < n:
            if el.candidate is not None:
                pts = self.points_int(n)[len(el.exact):n]
                el.exact += waring_values(el.candidate.monomial, el.degree, self.form, pts)
            else:
                a, b = (self.exact_values(f, n) for f in el.factors)
                el.exact = [x * y for x, y in zip(a, b, strict=True)]
        return el.exact[:n]


def _exact_job(shared, job) -> list[int]:
    """A tableau's exact values at the integer points from index ``done`` on."""
    form, points = shared
    monomial, nletters, done = job
    return waring_values(monomial, nletters, form, points[done:])


def _independent_rows(rows: Sequence[Sequence[int]], p: int) -> list[int]:
    """Indices of the first maximal independent subset of ``rows`` mod p (one echelon form
    of the transposed matrix: its pivot columns)."""
    if not rows:
        return []
    ncols = len(rows[0])
    mat = flint.nmod_mat(ncols, len(rows), [int(r[j]) for j in range(ncols) for r in rows], p)
    reduced, rank = mat.rref()
    return [next(j for j, x in enumerate(row) if int(x)) for row in reduced.tolist()[:rank]]


def build_generator_table(
    system: FormSystem,
    max_degree: int,
    *,
    seed: int = 0,
    p: int | None = None,
    confirm: bool = True,
    expand_terms: int = 5000,
    executor: Executor | None = None,
    deadline: Deadline = NEVER,
    output: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> GeneratorTable:
    """Minimal generators of the SL_k invariants of ``system`` (one form) through
    ``max_degree``, by the symbolic method on values (see the module docstring).

    Parameters
    ----------
    system
        One form (joint forms are not supported here).
    max_degree
        The largest degree in the coefficients.
    seed, p
        Seed of the points and of the tableau order; the prime of the screening (below
        2^28, default the largest, :func:`~bracketalg.invariants.waring.waring_primes`).
    confirm
        Confirm every degree's generator count exactly (integer points, ``fmpz_mat`` ranks).
    expand_terms
        Expand a generator's polynomial when its weight space has at most this many monomials.
    executor
        Where the independent parts run (:func:`bracketalg.parallel.map_unordered`): each
        screening batch split into one part per worker, the exact values of the degree's
        tableaux (one job per tableau), the expansions (one job per generator).  The table
        does not depend on it.
    deadline
        Checked between and within degrees; when it passes, the table through the last
        completed degree is returned, with ``provenance["stopped"]`` saying where.
    output
        Written (atomically) after every completed degree.
    progress
        Receives progress lines.

    Returns
    -------
    GeneratorTable

    Raises
    ------
    InputError
        For joint forms or a degree below 1.
    BracketalgError
        When the exact confirmation disagrees with the mod-p count (an unlucky prime).

    Examples
    --------
    >>> t = build_generator_table(FormSystem.of("binary", [4]), 6)
    >>> t.generator_degrees, t.dimensions[6], t.confirmed
    ([2, 3], 2, True)
    """
    if len(system.forms) != 1:
        raise InputError("generator tables are for one form (joint forms: use a catalog)")
    if max_degree < 1:
        raise InputError(f"the largest degree must be at least 1, got {max_degree}")
    start = time.perf_counter()
    p = waring_primes(1)[0] if p is None else p
    store = _Store(system, seed, p, executor)
    form = system.forms[0]
    basis: dict[int, list[int]] = {}
    dims: dict[int, int] = {}
    sub: dict[int, int] = {}
    gens: list[TableGenerator] = []
    gen_elements: list[int] = []
    seconds: dict[int, float] = {}
    stats: dict[int, dict[str, int]] = {}
    stopped = ""
    table = None
    for d in range(1, max_degree + 1):
        t0 = time.perf_counter()
        try:
            deadline.check()
            dim = invariant_dimension(system, d)
            new = _degree(store, d, dim, basis, seed=seed, confirm=confirm, deadline=deadline,
                          progress=progress, stats=stats) if dim else ([], 0)
        except DeadlineExceeded:
            stopped = f"time limit reached during degree {d}"
            break
        kept, s_dim = new
        basis[d], dims[d], sub[d] = kept, dim, s_dim
        new_elements = [i for i in kept if store.elements[i].candidate is not None]
        for j, i in enumerate(new_elements):
            gens.append(_generator(system, store.elements[i].candidate, d,
                                   store.elements[i].weight, f"G{d}_{j + 1}"))
        gen_elements += new_elements
        seconds[d] = round(time.perf_counter() - t0, 3)
        if progress:
            progress(f"degree {d}: dimension {dim}, {dim - s_dim} generators "
                     f"({seconds[d]:.2f} s)\n")
        table = _table(system, form, d, dims, sub, gens, gen_elements, store, confirm, seed, p,
                       seconds, time.perf_counter() - start, stopped, stats)
        if output is not None:
            write_generator_table(table, output)
    t0 = time.perf_counter()
    gens = _expand_generators(system, gens, gen_elements, store, expand_terms, executor)
    table = _table(system, form, len(dims), dims, sub, gens, gen_elements, store, confirm, seed,
                   p, seconds, time.perf_counter() - start, stopped, stats)
    table.provenance["expansion_seconds"] = round(time.perf_counter() - t0, 3)
    if output is not None:
        write_generator_table(table, output)
    return table


def _degree(store: _Store, d: int, dim: int, basis: dict[int, list[int]], *, seed: int,
            confirm: bool, deadline: Deadline, progress,
            stats: dict[int, dict[str, int]]) -> tuple[list[int], int]:
    """The basis of V_d (element indices) and dim S_d; what the screening did goes to
    ``stats[d]``."""
    p, system = store.p, store.system
    npts = dim + 4
    points = store.points_mod(npts)
    pairs = [(a, b) for e in range(1, d // 2 + 1) if e in basis and d - e in basis
             for ia, a in enumerate(basis[e]) for ib, b in enumerate(basis[d - e])
             if e != d - e or ib >= ia]
    rows = [[x * y % p for x, y in zip(store.mod_values(a, npts), store.mod_values(b, npts),
                                        strict=True)] for a, b in pairs]
    picked = _independent_rows(rows, p)
    screen = BasisScreen(npts, dim, p)
    for j in picked:
        if not screen.offer(pairs[j], rows[j]):
            raise BracketalgError(f"degree {d}: an echelon pivot reduced to zero (a bug)")
    s_dim = screen.echelon.rank
    deadline.check()
    screen_tableaux(screen, system, "projective", d, [], seed=seed, progress=progress,
                    evaluate=lambda batch: store.evaluate_mod(batch, points), deadline=deadline)
    if screen.echelon.rank < dim:
        raise BracketalgError(f"degree {d}: {screen.echelon.rank} of {dim} invariants found")
    stats[d] = {"products": len(pairs), "tableaux": screen.counts["generated"],
                "zero": screen.counts["zero"],
                "dependent": screen.counts["dependent"]}
    kept = []
    weight = form_weight(system, d)
    for item, values in zip(screen.kept, screen.values, strict=True):
        if isinstance(item, tuple):
            el = _Element(d, weight, factors=item)
        else:
            el = _Element(d, weight, candidate=item, mod=list(values))
        store.elements.append(el)
        kept.append(len(store.elements) - 1)
    if confirm:
        deadline.check()
        _confirm(store, d, dim, kept, pairs, s_dim, deadline)
    return kept, s_dim


def form_weight(system: FormSystem, d: int) -> int:
    """The weight of the degree-d invariants of one form (n·d / k)."""
    return system.forms[0].degree * d // system.nvars


def _confirm(store: _Store, d: int, dim: int, kept: list[int], pairs, s_dim: int,
             deadline: Deadline = NEVER) -> None:
    """Exact check at integer points: the basis is injective there, and the products' exact
    rank is the mod-p one."""
    m = dim + 2
    for _ in range(4):
        store.prefetch_exact(kept + [i for pair in pairs for i in pair], m, deadline)
        vals = [store.exact_values(i, m) for i in kept]
        if flint.fmpz_mat(vals).rank() == dim:
            break
        m *= 2
    else:
        raise BracketalgError(f"degree {d}: no injective integer points found (a bug)")
    if pairs:
        rows = []
        for a, b in pairs:
            x, y = store.exact_values(a, m), store.exact_values(b, m)
            rows.append([u * v for u, v in zip(x, y, strict=True)])
        exact = flint.fmpz_mat(rows).rank()
        if exact != s_dim:
            raise BracketalgError(
                f"degree {d}: the products have rank {exact} over QQ but {s_dim} mod {store.p}"
            )


def _generator(system: FormSystem, cand: Candidate, degree: int, weight: int,
               gid: str) -> TableGenerator:
    """A generator's record by its symbol (expanded later, :func:`_expand_generators`)."""
    layout = LetterLayout.for_degrees(system, cand.degrees)
    return TableGenerator(gid, degree, weight, symbol_string(cand.monomial, layout.letter_form),
                          tuple(tuple(b.letters) for b in cand.monomial))


def _weight_space_size(system: FormSystem, degree: int, weight: int) -> int:
    counts = weight_multiplicities(system.forms[0], degree)
    index = (weight,) * (system.nvars - 1)
    return int(counts[index]) if all(i < s for i, s in zip(index, counts.shape)) else 0


def _expand_generators(system: FormSystem, gens: list[TableGenerator], elements: list[int],
                       store: _Store, expand_terms: int, executor) -> list[TableGenerator]:
    """The generators with their polynomials, for those whose weight space has at most
    ``expand_terms`` monomials: one job per generator over the executor, largest first (no
    later degree needs them, so they all run at the end, balanced across the workers)."""
    sizes = [_weight_space_size(system, g.degree, g.weight) for g in gens]
    todo = sorted((j for j, n in enumerate(sizes)
                   if n <= expand_terms and gens[j].polynomial is None),
                  key=lambda j: (-sizes[j], j))
    jobs = [store.elements[elements[j]].candidate for j in todo]
    out = list(gens)
    for i, (text, terms, scale) in map_unordered(_expand_job, jobs, executor, shared=system,
                                                 batch_size=1):
        out[todo[i]] = replace(out[todo[i]], polynomial=text, terms=terms, scale=scale)
    return out


def _expand_job(system: FormSystem, cand: Candidate) -> tuple[str, int, int]:
    """A tableau's primitive polynomial (text), its number of terms, and the scale s with
    symbol value = s × polynomial."""
    layout = LetterLayout.for_degrees(system, cand.degrees)
    raw = UmbralEvaluator(layout).evaluate_exact(cand.monomial)
    scale, poly = raw.primitive()
    if int(poly.leading_coefficient()) < 0:
        scale, poly = -scale, -poly
    return system.ring.to_string(poly), len(poly), int(scale)


def _table(system, form, top, dims, sub, gens, gen_elements, store, confirm, seed, p, seconds,
           total, stopped, stats) -> GeneratorTable:
    npts = 4
    points = store.points_int(npts)
    values = {g.id: [str(v) for v in store.exact_values(i, npts)]
              for g, i in zip(gens, gen_elements, strict=True)}
    provenance = {"version": __version__, "method": "symbolic (values at Waring points)",
                  "seed": seed, "prime": p, "integer_point_range": INTEGER_POINT_RANGE,
                  "seconds": round(total, 3), "seconds_by_degree": {str(d): s for d, s in
                                                                     seconds.items()},
                  "screening": {str(d): v for d, v in stats.items()}}
    if stopped:
        provenance["stopped"] = stopped
    return GeneratorTable(
        form={"kind": form.kind, "nvars": system.nvars, "degrees": list(system.degrees),
              "variables": list(system.variables)},
        max_degree=top, coefficients=dict(system.coefficients), dimensions=dict(dims),
        subalgebra_dimensions=dict(sub), generators=tuple(gens), confirmed=confirm,
        evaluation={
            "waring_points": [{"weights": list(pt.weights),
                               "vectors": [list(v) for v in pt.vectors]} for pt in points],
            "points": [[str(x) for x in pt.coefficients(form)] for pt in points],
            "values": values,
            "meaning": "exact values of each generator's symbol (n!^d times the umbral "
                       "image) at the forms sum_j weights[j] (vectors[j] . x)^n, whose raw "
                       "coefficients are 'points'"},
        provenance=provenance,
    )


def write_generator_table(table: GeneratorTable, path: str | Path) -> Path:
    """Write atomically; gzip-compressed when ``path`` ends in ``.gz``."""
    data = (json.dumps(table.to_json_dict(), indent=1) + "\n").encode()
    if Path(path).suffix == ".gz":
        data = gzip.compress(data, compresslevel=6, mtime=0)
    return atomic_write_bytes(path, data)


def read_generator_table(path: str | Path) -> GeneratorTable:
    """Read a table written by :func:`write_generator_table` (``.json`` or ``.json.gz``).

    Raises
    ------
    SchemaError
        When the file is not a generator table of this schema.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
        if path.suffix == ".gz":
            raw = gzip.decompress(raw)
        data = json.loads(raw.decode())
    except OSError as exc:
        raise SchemaError(f"{path}: cannot read: {exc.strerror}") from None
    except (ValueError, EOFError, gzip.BadGzipFile) as exc:
        raise SchemaError(f"{path}: not a generator table: {exc}") from None
    if not isinstance(data, dict) or data.get("schema") != TABLE_SCHEMA:
        raise SchemaError(f"{path}: not a {TABLE_SCHEMA} file")
    try:
        gens = tuple(
            TableGenerator(
                id=str(g["id"]), degree=int(g["degree"]), weight=int(g["weight"]),
                symbol=str(g["symbol"]), monomial=tuple(tuple(int(x) for x in b)
                                                        for b in g["monomial"]),
                polynomial=g.get("polynomial"), terms=g.get("terms"), scale=g.get("scale"))
            for g in data["generators"]
        )
        return GeneratorTable(
            form=dict(data["form"]), max_degree=int(data["max_degree"]),
            coefficients={k: tuple(v) for k, v in data["coefficients"].items()},
            dimensions={int(k): int(v) for k, v in data["dimensions"].items()},
            subalgebra_dimensions={int(k): int(v)
                                   for k, v in data["subalgebra_dimensions"].items()},
            generators=gens, confirmed=bool(data["confirmed"]),
            evaluation=dict(data.get("evaluation", {})),
            provenance=dict(data.get("provenance", {})),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise SchemaError(f"{path}: malformed generator table: {exc!r}") from None


def verify_generator_by_group_elements(table: GeneratorTable, gen: TableGenerator,
                                       samples: int = 2, seed: int = 0,
                                       bound: int = 2**6) -> bool:
    """Check ``I(f∘g) = det(g)^w I(f)`` exactly on the generator's symbol, for ``samples``
    random integer group elements g and random integer Waring forms f (entries in
    [−bound, bound]); f∘g is the Waring form of the vectors gᵀℓ_j.

    A non-invariant passes one sample with probability ≤ deg / (2·bound + 1) for a fixed g
    (Schwartz–Zippel on the difference, a non-zero polynomial in the weights and vectors).
    """
    system = table.system
    form = system.forms[0]
    rng = random.Random(seed)
    for _ in range(samples):
        g, factor = random_group_element("projective", system.nvars, rng, bound=3)
        (f,) = random_waring_points(form, 1, rng, bound)
        k = system.nvars
        moved = tuple(tuple(int(sum(g[i, j] * v[i] for i in range(k)).p) for j in range(k))
                      for v in f.vectors)
        fg = WaringPoint(f.weights, moved)
        before, after = table.evaluate(gen, [f, fg])
        if after != int(factor.p) ** gen.weight * before:
            return False
    return True
