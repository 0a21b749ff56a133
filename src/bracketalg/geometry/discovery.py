"""The results of :mod:`bracketalg.geometry.discover` (components, relations, readings) and
their JSON, both ways: :meth:`Discovery.to_json` writes a result in the user's names,
:func:`components_from_json` reads the finished components of an unfinished one back (to
resume a search component by component).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from bracketalg.errors import InputError, SchemaError
from bracketalg.geometry.brackets import (
    BracketExpression,
    Monomial,
    parse_bracket_expression,
    show_names,
)
from bracketalg.geometry.cayley.discovered import Cayley

__all__ = [
    "Support",
    "Component",
    "Reading",
    "Relation",
    "ComponentResult",
    "Discovery",
    "components_from_json",
]

Support = tuple[tuple[str, int], ...]


@dataclass(frozen=True)
class Component:
    """The monomials of one support; the first ``candidates`` are the standard ones."""

    support: Support
    degree: int
    monomials: tuple[Monomial, ...]
    candidates: int

    @property
    def pure_brackets(self) -> bool:
        return not any(x in ("H", "Q") for x, _ in self.support)


@dataclass(frozen=True)
class Reading:
    """A relation in one sparse form with its geometric reading (``None`` when unmatched)."""

    relation: BracketExpression
    interpretation: str | None

    def to_json(self) -> dict:
        return {"relation": str(self.relation), "interpretation": self.interpretation}


@dataclass(frozen=True)
class Relation:
    """A relation of a component, its reading, and the other sparse forms congruent to it
    modulo ring identities and multiples of lower-degree relations."""

    relation: BracketExpression
    interpretation: str | None
    equivalent: tuple[Reading, ...] = ()
    hypothesis: bool = False
    verified: bool | None = None  # None: not checked
    verification: str | None = None  # "exact" (symbolic reduction) or "probabilistic"
    cayley: Cayley | None = None  # the Cayley factorization of a relation the table left null

    def readings(self) -> list[str]:
        return [r for r in [self.interpretation, *(e.interpretation for e in self.equivalent)] if r]

    def to_json(self) -> dict:
        out = {"relation": str(self.relation), "interpretation": self.interpretation,
               "equivalent": [e.to_json() for e in self.equivalent], "verified": self.verified,
               "verification": self.verification}
        if self.cayley is not None:
            out.update(self.cayley.to_json())
        return out


@dataclass(frozen=True)
class ComponentResult:
    """What one component gave: its standard basis, the dimensions, its relations."""

    support: Support
    degree: int
    monomials: tuple[Monomial, ...]  # the basis free of ring identities
    relation_dimension: int  # dim of the relations of the configuration in this component
    lower_dimension: int  # ... of which multiples of lower-degree relations
    relations: tuple[Relation, ...]  # new relations (hypotheses included, flagged)
    seconds: float = 0.0
    unresolved: int = 0  # new relations for which no integer form was recovered

    def to_json(self) -> dict:
        out = {"support": dict(self.support), "degree": self.degree,
               "monomials": [str(m) for m in self.monomials],
               "relation_dimension": self.relation_dimension,
               "lower_dimension": self.lower_dimension,
               "relations": [r.to_json() for r in self.relations if not r.hypothesis]}
        if self.unresolved:
            out["unresolved"] = self.unresolved
        return out

    @classmethod
    def from_json(cls, data: Mapping, component: Component,
                  hypotheses: Sequence[Mapping] = ()) -> ComponentResult:
        """The result of ``component`` read back from its :meth:`to_json` block (internal
        names) and its ``hypotheses`` (the entries of :meth:`Discovery.to_json`'s list for
        this component); the inverse of :meth:`to_json` for a result before the Cayley
        readings (:func:`~bracketalg.geometry.cayley.discovered.read_unmatched` adds them
        at the end, and is run again on resume).

        Monomials must be the component's (``seconds`` is not recorded: 0).

        Parameters
        ----------
        data : Mapping
            The component's block, as :meth:`to_json` wrote it (internal point names).
        component : Component
            The planned component of the same support (its monomials are matched by text).
        hypotheses : sequence of Mapping
            The component's hypotheses (:meth:`Relation.to_json` entries).

        Returns
        -------
        ComponentResult
            Equal to the written result but for ``seconds``; the hypotheses come last.

        Raises
        ------
        SchemaError
            When a field is missing, of the wrong type, or names a monomial that is not the
            component's.
        """
        where = f"component {dict(component.support)}"
        by_text = {str(m): m for m in component.monomials}

        def monomial(text: Any) -> Monomial:
            if not isinstance(text, str) or text not in by_text:
                raise SchemaError(f"{where}: {text!r} is not a monomial of the component")
            return by_text[text]

        def expression(text: Any) -> BracketExpression:
            if not isinstance(text, str):
                raise SchemaError(f"{where}: a relation must be a string, not {text!r}")
            try:
                expr = parse_bracket_expression(text)
            except InputError as exc:
                raise SchemaError(f"{where}: relation {text!r}: {exc.message}") from None
            return BracketExpression(tuple((c, monomial(str(m))) for c, m in expr.terms))

        def relation(r: Any, hypothesis: bool) -> Relation:
            if not isinstance(r, Mapping):
                raise SchemaError(f"{where}: a relation must be an object, not {r!r}")
            eq = _field(r, "equivalent", list, where)
            return Relation(
                expression(_field(r, "relation", str, where)),
                _field(r, "interpretation", (str, type(None)), where),
                tuple(Reading(expression(_field(e, "relation", str, where)),
                              _field(e, "interpretation", (str, type(None)), where))
                      for e in eq),
                hypothesis, _field(r, "verified", (bool, type(None)), where),
                _field(r, "verification", (str, type(None)), where))

        if not isinstance(data, Mapping):
            raise SchemaError(f"{where}: expected an object, not {data!r}")
        counts = [_field(data, key, int, where) for key in
                  ("degree", "relation_dimension", "lower_dimension")]
        unresolved = data.get("unresolved", 0)
        if counts[0] != component.degree or not isinstance(unresolved, int):
            raise SchemaError(f"{where}: degree or unresolved count does not match")
        rels = [relation(r, False) for r in _field(data, "relations", list, where)]
        rels += [relation(r, True) for r in hypotheses]
        return cls(component.support, component.degree,
                   tuple(monomial(m) for m in _field(data, "monomials", list, where)),
                   counts[1], counts[2], tuple(rels), 0.0, unresolved)


def _field(data: Mapping, key: str, kind: type | tuple[type, ...], where: str) -> Any:
    """``data[key]``, checked to be of ``kind`` (``bool`` is no ``int`` here)."""
    if not isinstance(data, Mapping) or key not in data:
        raise SchemaError(f"{where}: missing field {key!r}")
    value = data[key]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        raise SchemaError(f"{where}: field {key!r} has the wrong type ({value!r})")
    return value


@dataclass(frozen=True)
class Discovery:
    components: tuple[ComponentResult, ...]
    seed: int
    seconds: float
    group: str = "projective"
    #: internal aliases of the points with reserved names (alias -> user's name)
    names: tuple[tuple[str, str], ...] = ()

    def show(self, text: str, notation: bool = True) -> str:
        """``text`` with the user's point names: quoted (``"H"``) in bracket and Cayley
        notation, where ``H``, ``Q``, ``I``, ``J`` are letters; plain in words and goals."""
        return show_names(text, dict(self.names), notation)

    @property
    def theorems(self) -> list[Relation]:
        return [r for c in self.components for r in c.relations if not r.hypothesis]

    @property
    def hypotheses(self) -> list[Relation]:
        return [r for c in self.components for r in c.relations if r.hypothesis]

    def to_json(self) -> dict:
        out = {"components": [c.to_json() for c in self.components],
               "hypotheses": [dict(r.to_json(), support=dict(c.support), degree=c.degree)
                              for c in self.components for r in c.relations if r.hypothesis],
               "group": self.group, "seed": self.seed, "seconds": round(self.seconds, 3)}
        return _json_names(out, dict(self.names)) if self.names else out


#: JSON fields written in words or goal syntax (the other strings are bracket notation).
_PLAIN_FIELDS = ("interpretation", "reading", "cayley_note")


def _json_names(obj: Any, names: Mapping[str, str], key: str = "") -> Any:
    if isinstance(obj, dict):
        return {(show_names(k, names) if key == "support" else k): _json_names(v, names, k)
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [_json_names(v, names, key) for v in obj]
    if isinstance(obj, str):
        notation = key not in _PLAIN_FIELDS and not (
            key == "cayley_goal" and not obj.startswith("bracket"))
        return show_names(obj, names, notation)
    return obj


def _internal_names(obj: Any, names: Mapping[str, str], key: str = "") -> Any:
    """The inverse of :func:`_json_names` on the fields a component's JSON is rebuilt from:
    quoted user names in notation, bare ones in words (table readings name points only)."""
    if not names:
        return obj
    back = {user: alias for alias, user in names.items()}
    quoted = re.compile("|".join(re.escape(f'"{u}"') for u in back))
    bare = re.compile(r"\b(" + "|".join(map(re.escape, back)) + r")\b")

    def walk(x: Any, key: str) -> Any:
        if isinstance(x, dict):
            return {(quoted.sub(lambda m: back[m.group(0)[1:-1]], k) if key == "support"
                     else k): walk(v, k) for k, v in x.items()}
        if isinstance(x, list):
            return [walk(v, key) for v in x]
        if isinstance(x, str):
            if key == "interpretation":
                return bare.sub(lambda m: back[m.group(1)], x)
            return quoted.sub(lambda m: back[m.group(0)[1:-1]], x)
        return x

    return walk(obj, key)


def components_from_json(data: Any, layers: Sequence[Sequence[Component]],
                         names: Mapping[str, str] = ()) -> dict[Support, ComponentResult]:
    """The finished components of an unfinished :meth:`Discovery.to_json` (e.g. the file a
    stopped run left), by support, for ``done`` of
    :func:`bracketalg.geometry.discover.run_components`.

    ``layers`` is the plan of the same request; ``names`` the aliases of reserved point names
    (alias -> user's name) the JSON was written with.  Cayley readings are not read back:
    :func:`~bracketalg.geometry.cayley.discovered.read_unmatched` computes them again for
    every component.

    Parameters
    ----------
    data : Any
        The parsed JSON (``components`` and ``hypotheses`` are read; other keys ignored).
    layers : sequence of sequences of Component
        :func:`bracketalg.geometry.discover.plan_components` of the request.
    names : Mapping
        Alias -> user's name, for results with reserved point names (``H``, ``Q``, ...).

    Returns
    -------
    dict
        Support -> :class:`ComponentResult`, one per component in ``data``.

    Examples
    --------
    >>> from bracketalg.geometry.discover import plan_components
    >>> layers = plan_components(["A", "B", "C"], 2, 1)
    >>> block = {"support": {"A": 1, "B": 1, "C": 1}, "degree": 1, "monomials": ["|A B C|"],
    ...          "relation_dimension": 0, "lower_dimension": 0, "relations": []}
    >>> [cr.monomials[0] for cr in components_from_json(
    ...     {"components": [block], "hypotheses": []}, layers).values()]
    [Monomial(factors=(Bracket(letters=('A', 'B', 'C')),))]

    Raises
    ------
    SchemaError
        When ``data`` is not such a result, or names a component the plan does not have.
    """
    if not isinstance(data, Mapping):
        raise SchemaError("not a discover result (expected a JSON object)")
    data = _internal_names(dict(data), dict(names))
    by_support = {tuple(sorted(c.support)): c for layer in layers for c in layer}

    def component(block: Any) -> Component:
        sup = block.get("support") if isinstance(block, Mapping) else None
        if not isinstance(sup, Mapping) or not all(
                isinstance(k, str) and isinstance(v, int) for k, v in sup.items()):
            raise SchemaError(f"a component without a valid support: {block!r:.80}")
        comp = by_support.get(tuple(sorted(sup.items())))
        if comp is None:
            raise SchemaError(f"component {dict(sup)} is not one of this request's")
        return comp

    hyps: dict[Support, list[Mapping]] = {}
    for h in _field(data, "hypotheses", list, "the result"):
        hyps.setdefault(component(h).support, []).append(h)
    out: dict[Support, ComponentResult] = {}
    for block in _field(data, "components", list, "the result"):
        comp = component(block)
        if comp.support in out:
            raise SchemaError(f"component {dict(comp.support)} appears twice")
        out[comp.support] = ComponentResult.from_json(block, comp, hyps.pop(comp.support, ()))
    if hyps:
        raise SchemaError(f"hypotheses of an unfinished component {dict(next(iter(hyps)))}")
    return out
