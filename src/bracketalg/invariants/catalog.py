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
from bracketalg.errors import SchemaError
from bracketalg.fileio import atomic_write_text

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
]


SCHEMA = "bracketalg.catalog/1"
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
    if not isinstance(value, kind):
        raise SchemaError(f"{source}: field {key!r} should be {getattr(kind, '__name__', kind)}")
    return value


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
    group = _require(data, "group", str, source)
    if group not in GROUPS:
        raise SchemaError(f"{source}: unknown group {group!r}")
    max_degree = _require(data, "max_degree", int, source)
    coeffs_raw = _require(data, "coefficients", dict, source)
    coefficients: dict[str, tuple[int, ...]] = {}
    for name, exps in coeffs_raw.items():
        if not is_identifier(name):
            raise SchemaError(f"{source}: coefficient name {name!r} is not an identifier")
        if not (isinstance(exps, list) and all(isinstance(e, int) and e >= 0 for e in exps)):
            raise SchemaError(f"{source}: exponents of {name!r} must be non-negative integers")
        coefficients[name] = tuple(exps)
    dims_raw = _require(data, "dimensions", dict, source)
    try:
        dimensions = {int(k): int(v) for k, v in dims_raw.items()}
    except (TypeError, ValueError) as exc:
        raise SchemaError(f"{source}: dimensions must map degrees to integers") from exc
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
        ring.parse(text, source=f"{where}.polynomial")  # validates syntax and names
        invariants.append(
            CatalogInvariant(
                id=inv_id,
                degree=_require(raw, "degree", int, where),
                weight=_require(raw, "weight", int, where),
                symbol=raw.get("symbol"),
                polynomial=text,
                terms=_require(raw, "terms", int, where),
                generator=raw.get("generator"),
            )
        )
    absolute = []
    for i, raw in enumerate(data.get("absolute", [])):
        where = f"{source}: absolute[{i}]"
        factors = _require(raw, "factors", dict, where)
        if not all(k in seen and isinstance(v, int) for k, v in factors.items()):
            raise SchemaError(f"{where}: factors must map invariant ids to integer exponents")
        absolute.append(
            AbsoluteInvariant(
                _require(raw, "id", str, where),
                dict(factors),
                _require(raw, "expression", str, where),
            )
        )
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
        provenance=dict(data.get("provenance", {})),
        extra=extra,
    )


def read_catalog(path: str | Path) -> Catalog:
    """Read and validate a catalog JSON file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise SchemaError(f"{path}:{exc.lineno}:{exc.colno}: not valid JSON: {exc.msg}") from exc
    except OSError as exc:
        raise SchemaError(f"{path}: cannot read: {exc.strerror}") from exc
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
        if inv.terms <= 40:
            lines += [f"**{inv.id}** = `{inv.polynomial}`", ""]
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
        if inv.terms <= 60
    ]
    out.append(" \\\\\n".join(rows))
    out.append(r"\end{align*}")
    return "\n".join(out) + "\n"


def invariant_ids(catalog: Catalog, ids: Sequence[str] | None = None) -> list[str]:
    """The catalog's invariant ids, or the validated selection ``ids``."""
    all_ids = [inv.id for inv in catalog.invariants]
    if ids is None:
        return all_ids
    missing = [i for i in ids if i not in all_ids]
    if missing:
        raise SchemaError(f"unknown invariant ids: {', '.join(missing)}")
    return list(ids)
