"""Invariant catalogs: the ``bracketalg.catalog/1`` JSON schema, reading, writing, rendering.

A catalog records, for one form system and group, a basis (or, after pruning, the minimal
generators) of the invariants degree by degree, as exact integer polynomials in the raw
coefficients.  The JSON layout is DESIGN.md's; :func:`read_catalog` validates it (schema
version, identifiers, polynomial syntax) so that code generated from a catalog only ever
embeds validated names and numbers.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from bracketalg.algebra.polynomials import PolynomialRing, is_identifier
from bracketalg.errors import InputError, SchemaError, SourceLocation
from bracketalg.fileio import atomic_write_text, read_text

__all__ = [
    "SCHEMA",
    "GROUPS",
    "CatalogInvariant",
    "AbsoluteInvariant",
    "Catalog",
    "catalog_from_json",
    "read_catalog",
    "write_catalog",
    "render_catalog",
    "invariant_ids",
    "omitted_invariants",
]


SCHEMA = "bracketalg.catalog/1"
MARKDOWN_MAX_TERMS = 40  # longer polynomials are listed by name only (the JSON has them)
LATEX_MAX_TERMS = 60
GROUPS = ("projective", "affine", "euclidean")


@dataclass(frozen=True)
class CatalogInvariant:
    """One invariant: ``polynomial`` is catalog text in the coefficient names (integers)."""

    id: str
    degree: int
    weight: int
    symbol: str | None
    polynomial: str
    terms: int
    generator: bool | None = None


@dataclass(frozen=True)
class AbsoluteInvariant:
    """A weight-free, degree-0 ratio ``Π I_j^{e_j}`` (``factors``: id → integer exponent)."""

    id: str
    factors: dict[str, int]
    expression: str


@dataclass(frozen=True)
class Catalog:
    """A parsed catalog (see DESIGN.md for the field meanings)."""

    form: dict[str, Any]
    group: str
    max_degree: int
    coefficients: dict[str, tuple[int, ...]]
    dimensions: dict[int, int]
    invariants: tuple[CatalogInvariant, ...]
    absolute: tuple[AbsoluteInvariant, ...] = ()
    provenance: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)  # pruner fields: generators_by_degree, ...

    @cached_property
    def ring(self) -> PolynomialRing:
        return PolynomialRing(tuple(self.coefficients))

    @property
    def coefficient_names(self) -> tuple[str, ...]:
        return tuple(self.coefficients)

    def polynomial(self, inv_id: str):
        """The invariant ``inv_id`` as an ``fmpq_mpoly`` in :attr:`ring`."""
        for inv in self.invariants:
            if inv.id == inv_id:
                return self.ring.parse(inv.polynomial, source=f"catalog invariant {inv_id}")
        raise KeyError(inv_id)

    def polynomials(self) -> dict[str, Any]:
        return {
            inv.id: self.ring.parse(inv.polynomial, source=f"catalog invariant {inv.id}")
            for inv in self.invariants
        }

    def to_json_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "form": self.form,
            "group": self.group,
            "max_degree": self.max_degree,
            "coefficients": {k: list(v) for k, v in self.coefficients.items()},
            "dimensions": {str(d): n for d, n in sorted(self.dimensions.items())},
            "invariants": [asdict(inv) for inv in self.invariants],
            "absolute": [asdict(a) for a in self.absolute],
        }
        out.update(self.extra)
        out["provenance"] = self.provenance
        return out

    def digest(self) -> str:
        """SHA-256 of the canonical JSON text (used as provenance of generated code)."""
        text = json.dumps(self.to_json_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def _require(obj: Mapping, key: str, kind, source: str):
    if key not in obj:
        raise SchemaError(f"{source}: missing field {key!r}")
    value = obj[key]
    # JSON true/false decode to bool, a subclass of int: never accept them as numbers
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise SchemaError(f"{source}: field {key!r} should be {getattr(kind, '__name__', kind)}")
    return value


def _require_int(obj: Mapping, key: str, source: str, lo: int) -> int:
    value = _require(obj, key, int, source)
    if value < lo:
        raise SchemaError(f"{source}: field {key!r} must be at least {lo}, got {value}")
    return value


def _optional(obj: Mapping, key: str, kind, source: str, default=None):
    """``obj[key]`` when present and not null (of type ``kind``), else ``default``."""
    if obj.get(key) is None:
        return default
    return _require(obj, key, kind, source)


def _check_form(form: Mapping, source: str) -> None:
    where = f"{source}: form"
    nvars = _require_int(form, "nvars", where, 2)
    degrees = _require(form, "degrees", list, where)
    if not degrees or not all(
        isinstance(d, int) and not isinstance(d, bool) and d >= 1 for d in degrees
    ):
        raise SchemaError(f"{where}: 'degrees' must be a non-empty list of positive integers")
    variables = _optional(form, "variables", list, where, [])
    if not all(isinstance(v, str) for v in variables) or len(variables) not in (0, nvars):
        raise SchemaError(f"{where}: 'variables' must be {nvars} names")
    _optional(form, "kind", str, where)


def catalog_from_json(data: Mapping[str, Any], source: str = "<catalog>") -> Catalog:
    """Validate and convert a decoded JSON object into a :class:`Catalog`."""
    if not isinstance(data, Mapping):
        raise SchemaError(f"{source}: a catalog is a JSON object")
    schema = data.get("schema")
    if schema != SCHEMA:
        raise SchemaError(
            f"{source}: unknown catalog schema {schema!r}; this version reads {SCHEMA!r}"
        )
    form = _require(data, "form", dict, source)
    _check_form(form, source)
    group = _require(data, "group", str, source)
    if group not in GROUPS:
        raise SchemaError(f"{source}: unknown group {group!r}")
    max_degree = _require_int(data, "max_degree", source, 0)
    coeffs_raw = _require(data, "coefficients", dict, source)
    coefficients: dict[str, tuple[int, ...]] = {}
    for name, exps in coeffs_raw.items():
        if not is_identifier(name):
            raise SchemaError(f"{source}: coefficient name {name!r} is not an identifier")
        if not (isinstance(exps, list) and all(
            isinstance(e, int) and not isinstance(e, bool) and e >= 0 for e in exps
        )):
            raise SchemaError(f"{source}: exponents of {name!r} must be non-negative integers")
        coefficients[name] = tuple(exps)
    dims_raw = _require(data, "dimensions", dict, source)
    try:
        dimensions = {int(k): v for k, v in dims_raw.items()}
    except ValueError:
        dimensions = None
    if dimensions is None or not all(
        isinstance(v, int) and not isinstance(v, bool) and v >= 0 and 0 < d <= max_degree
        for d, v in dimensions.items()
    ):
        raise SchemaError(
            f"{source}: dimensions must map degrees 1..max_degree to non-negative integers"
        )
    ring = PolynomialRing(tuple(coefficients))
    invariants = []
    seen: set[str] = set()
    for i, raw in enumerate(_require(data, "invariants", list, source)):
        where = f"{source}: invariants[{i}]"
        if not isinstance(raw, dict):
            raise SchemaError(f"{where} is not an object")
        inv_id = _require(raw, "id", str, where)
        if not is_identifier(inv_id) or inv_id in seen:
            raise SchemaError(f"{where}: id {inv_id!r} is not a fresh identifier")
        seen.add(inv_id)
        text = _require(raw, "polynomial", str, where)
        poly = ring.parse(text, source=f"{where}.polynomial")  # validates syntax and names
        degree = _require_int(raw, "degree", where, 1)
        if degree > max_degree:
            raise SchemaError(f"{where}: degree {degree} is above max_degree {max_degree}")
        terms = _require_int(raw, "terms", where, 0)
        if terms != len(poly):
            raise SchemaError(
                f"{where}: 'terms' says {terms} but the polynomial has {len(poly)} terms"
            )
        invariants.append(
            CatalogInvariant(
                id=inv_id,
                degree=degree,
                weight=_require_int(raw, "weight", where, 0),
                symbol=_optional(raw, "symbol", str, where),
                polynomial=text,
                terms=terms,
                generator=_optional(raw, "generator", bool, where),
            )
        )
    absolute = []
    for i, raw in enumerate(_optional(data, "absolute", list, source, [])):
        where = f"{source}: absolute[{i}]"
        if not isinstance(raw, dict):
            raise SchemaError(f"{where} is not an object")
        factors = _require(raw, "factors", dict, where)
        if not all(
            k in seen and isinstance(v, int) and not isinstance(v, bool)
            for k, v in factors.items()
        ):
            raise SchemaError(f"{where}: factors must map invariant ids to integer exponents")
        abs_id = _require(raw, "id", str, where)
        if not is_identifier(abs_id) or abs_id in seen:
            raise SchemaError(f"{where}: id {abs_id!r} is not a fresh identifier")
        seen.add(abs_id)
        absolute.append(AbsoluteInvariant(abs_id, dict(factors),
                                          _require(raw, "expression", str, where)))
    provenance = _optional(data, "provenance", dict, source, {})
    known = {
        "schema",
        "form",
        "group",
        "max_degree",
        "coefficients",
        "dimensions",
        "invariants",
        "absolute",
        "provenance",
    }
    extra = {k: v for k, v in data.items() if k not in known}
    return Catalog(
        form=dict(form),
        group=group,
        max_degree=max_degree,
        coefficients=coefficients,
        dimensions=dimensions,
        invariants=tuple(invariants),
        absolute=tuple(absolute),
        provenance=dict(provenance),
        extra=extra,
    )


def read_catalog(path: str | Path) -> Catalog:
    """Read and validate a catalog JSON file."""
    path = Path(path)
    try:
        text = read_text(path)
    except InputError as exc:
        raise SchemaError(exc.message, exc.location) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SchemaError(
            f"not valid JSON: {exc.msg}", SourceLocation(str(path), exc.lineno, exc.colno)
        ) from None
    except (ValueError, RecursionError) as exc:  # an integer too long, nesting too deep
        raise SchemaError(f"{path}: not a catalog: {exc}") from None
    return catalog_from_json(data, source=str(path))


def write_catalog(catalog: Catalog, path: str | Path, format: str = "json") -> Path:
    """Write ``catalog`` atomically as ``json``, ``markdown`` or ``latex``."""
    return atomic_write_text(path, render_catalog(catalog, format))


def render_catalog(catalog: Catalog, format: str = "json") -> str:
    if format == "json":
        return json.dumps(catalog.to_json_dict(), indent=1) + "\n"
    if format == "markdown":
        return _render_markdown(catalog)
    if format == "latex":
        return _render_latex(catalog)
    raise SchemaError(f"unknown catalog format {format!r}: expected json, markdown or latex")


def _form_title(catalog: Catalog) -> str:
    f = catalog.form
    kind, degrees = f.get("kind", "?"), f.get("degrees")
    return f"{catalog.group} invariants of the {kind} form(s) of degree {degrees}"


def _render_markdown(catalog: Catalog) -> str:
    lines = [
        f"# {_form_title(catalog)}",
        "",
        f"Up to degree {catalog.max_degree}. Dimensions of the invariant spaces by degree: "
        + ", ".join(f"{d}: {n}" for d, n in sorted(catalog.dimensions.items())),
        "",
        "| id | degree | weight | symbol | terms | generator |",
        "|---|---|---|---|---|---|",
    ]
    for inv in catalog.invariants:
        lines.append(
            f"| {inv.id} | {inv.degree} | {inv.weight} | {inv.symbol or ''} | {inv.terms} "
            f"| {'' if inv.generator is None else ('yes' if inv.generator else 'no')} |"
        )
    lines.append("")
    for inv in catalog.invariants:
        if inv.terms <= MARKDOWN_MAX_TERMS:
            lines += [f"**{inv.id}** = `{inv.polynomial}`", ""]
    left_out = _left_out(catalog, "markdown")
    if left_out:
        lines += [f"*{left_out}*", ""]
    for a in catalog.absolute:
        lines += [f"Absolute invariant **{a.id}** = {a.expression}", ""]
    return "\n".join(lines) + "\n"


def _latex_poly(text: str) -> str:
    import re

    text = re.sub(r"\*\*(\d+)", r"^{\1}", text)
    text = re.sub(r"\b([a-z])(\d+)\b", r"\1_{\2}", text)
    return text.replace("*", " ")


def _render_latex(catalog: Catalog) -> str:
    out = [f"% {_form_title(catalog)}", r"\begin{align*}"]
    rows = [
        f"{inv.id} &= {_latex_poly(inv.polynomial)}"
        for inv in catalog.invariants
        if inv.terms <= LATEX_MAX_TERMS
    ]
    out.append(" \\\\\n".join(rows))
    out.append(r"\end{align*}")
    left_out = _left_out(catalog, "latex")
    if left_out:
        out.append(f"% {left_out}")
    return "\n".join(out) + "\n"


def omitted_invariants(catalog: Catalog, format: str) -> list[CatalogInvariant]:
    """The invariants whose polynomial the ``format`` rendering leaves out (too long).

    >>> c = read_catalog(Path(__file__).parents[3] / "catalogs" / "ternary4_affine.json")
    >>> [inv.id for inv in omitted_invariants(c, "markdown")], omitted_invariants(c, "json")
    (['I4_2', 'I5_2', 'I5_3'], [])
    """
    limit = {"markdown": MARKDOWN_MAX_TERMS, "latex": LATEX_MAX_TERMS}.get(format)
    return [inv for inv in catalog.invariants if limit is not None and inv.terms > limit]


def _left_out(catalog: Catalog, format: str) -> str:
    """The sentence saying which polynomials a rendering leaves out ("" when none)."""
    big = omitted_invariants(catalog, format)
    if not big:
        return ""
    limit = MARKDOWN_MAX_TERMS if format == "markdown" else LATEX_MAX_TERMS
    names = ", ".join(f"{inv.id} ({inv.terms} terms)" for inv in big)
    return (f"Polynomials over {limit} terms are not printed here: {names}; the JSON "
            "rendering of this catalog holds every one.")


def invariant_ids(catalog: Catalog, ids: Sequence[str] | None = None) -> list[str]:
    """The catalog's invariant ids, or the validated selection ``ids``."""
    all_ids = [inv.id for inv in catalog.invariants]
    if ids is None:
        return all_ids
    missing = [i for i in ids if i not in all_ids]
    if missing:
        raise SchemaError(f"unknown invariant ids: {', '.join(missing)}")
    return list(ids)
