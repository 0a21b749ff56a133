"""The paper's Maple syntax for configurations (Bondyfalat, Mourrain, Papadopoulo, 1998).

Statements are Maple expressions separated by ``,``, ``:`` or ``;``; ``#`` starts a comment.
Understood: object declarations ``point(p1)``, ``line(l)``, ``plane(H)``, ``circle(c)``,
``sphere(s)``; ``seq(point(p.i), i=1..23)``; ``map(x->plane(x), [H1, H2])``;
``map(OnObject, [p1, p2], H1)`` and ``op(...)`` around it; ``OnObject(a, b)``,
``ParallelConstraint(a, b)``, ``PerpendicularConstraint(a, b)``; and ``dimension(2)`` (the
default is 3, the paper's scenes).  The text is tokenized and parsed, never evaluated.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from bracketalg.errors import InputError, SourceLocation
from bracketalg.geometry.formats import Token, tokenize
from bracketalg.geometry.model import Configuration, Constraint, GeoObject, check_arguments

__all__ = [
    "parse_maple",
]

_LEX = re.compile(
    r"(?P<ws>[ \t\r\n]+|#[^\n]*)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<num>\d+)"
    r"|(?P<sym>->|\.\.|[()\[\],:;.=])"
)

_OBJECTS = ("point", "line", "plane", "circle", "sphere")
_CONSTRAINTS = {
    "OnObject": "on",
    "ParallelConstraint": "parallel",
    "PerpendicularConstraint": "perpendicular",
}


@dataclass(frozen=True)
class _Node:
    kind: str  # name, num, call, list, lambda, concat, range, eq
    loc: SourceLocation
    text: str = ""
    children: tuple = ()


class _Parser:
    def __init__(self, tokens: list[Token], source: str):
        self.toks, self.i, self.source = tokens, 0, source

    def peek(self) -> Token | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def error(self, expected: str) -> InputError:
        t = self.peek()
        if t is None:
            last = self.toks[-1].location if self.toks else SourceLocation(self.source, 1, 1)
            return InputError(f"expected {expected}, found end of file", last)
        return InputError(f"expected {expected}, found {t.text!r}", t.location)

    def take(self, text: str | None = None, kind: str | None = None) -> Token:
        t = self.peek()
        if (
            t is None
            or (text is not None and t.text != text)
            or (kind is not None and t.kind != kind)
        ):
            raise self.error(repr(text) if text else (kind or "a token"))
        self.i += 1
        return t

    def statements(self) -> list[_Node]:
        out = []
        while self.peek() is not None:
            out.append(self.expr())
            t = self.peek()
            if t is None:
                break
            if t.text not in (",", ":", ";"):
                raise self.error("',', ':' or ';' between statements")
            self.i += 1
        return out

    def expr(self) -> _Node:
        node = self.primary()
        t = self.peek()
        if t is not None and t.text == "->":
            if node.kind != "name":
                raise InputError("expected a parameter name before '->'", t.location)
            self.i += 1
            return _Node("lambda", node.loc, node.text, (self.expr(),))
        if t is not None and t.text == "=":
            self.i += 1
            lo = self.primary()
            self.take("..")
            hi = self.primary()
            return _Node("eq", node.loc, node.text, (lo, hi))
        return node

    def primary(self) -> _Node:
        t = self.peek()
        if t is None:
            raise self.error("an expression")
        if t.kind == "num":
            self.i += 1
            return _Node("num", t.location, t.text)
        if t.text == "[":
            self.i += 1
            items = self.arguments("]")
            return _Node("list", t.location, "", tuple(items))
        if t.kind != "name":
            raise self.error("a name, a number, a list or a call")
        self.i += 1
        nxt = self.peek()
        if nxt is not None and nxt.text == "(":
            self.i += 1
            return _Node("call", t.location, t.text, tuple(self.arguments(")")))
        if nxt is not None and nxt.text == ".":
            self.i += 1
            idx = (
                self.take(kind="name")
                if self.peek() and self.peek().kind == "name"
                else self.take(kind="num")
            )
            return _Node("concat", t.location, t.text, (_Node(idx.kind, idx.location, idx.text),))
        return _Node("name", t.location, t.text)

    def arguments(self, close: str) -> list[_Node]:
        items: list[_Node] = []
        if self.peek() is not None and self.peek().text == close:
            self.i += 1
            return items
        while True:
            items.append(self.expr())
            t = self.take()
            if t.text == close:
                return items
            if t.text != ",":
                self.i -= 1
                raise self.error(f"',' or {close!r}")


@dataclass
class _Result:
    dimension: int
    objects: list
    constraints: list


def _evaluate(node: _Node, env: dict[str, object], out: _Result):
    """Value of ``node``: a name (str), a list, or None for statements with effects."""
    k = node.kind
    if k == "name":
        return env.get(node.text, node.text)
    if k == "num":
        return int(node.text)
    if k == "concat":
        idx = node.children[0]
        val = env.get(idx.text, idx.text) if idx.kind == "name" else int(idx.text)
        return f"{node.text}{val}"
    if k == "list":
        return [_evaluate(c, env, out) for c in node.children]
    if k == "lambda":
        return ("lambda", node.text, node.children[0])
    if k == "eq":
        raise InputError("a range 'i=a..b' is only allowed as the second argument of seq", node.loc)
    # calls
    name, args = node.text, node.children
    if name == "seq":
        if len(args) != 2 or args[1].kind != "eq":
            raise InputError("seq expects (expression, i=a..b)", node.loc)
        var = args[1].text
        lo, hi = (_evaluate(c, env, out) for c in args[1].children)
        if not (isinstance(lo, int) and isinstance(hi, int)):
            raise InputError("seq bounds must be integers", args[1].loc)
        return [_evaluate(args[0], {**env, var: i}, out) for i in range(lo, hi + 1)]
    if name == "map":
        if len(args) < 2:
            raise InputError("map expects (function, list, extra arguments...)", node.loc)
        fn = args[0]
        items = _evaluate(args[1], env, out)
        if not isinstance(items, list):
            raise InputError("map expects a list as second argument", args[1].loc)
        extra = [_evaluate(a, env, out) for a in args[2:]]
        return [_apply(fn, [item] + extra, env, out, node.loc) for item in items]
    if name == "op":
        if len(args) != 1:
            raise InputError("op expects one argument", node.loc)
        return _evaluate(args[0], env, out)
    values = [_evaluate(a, env, out) for a in args]
    return _call(name, values, out, node.loc, [a.loc for a in args])


def _apply(fn: _Node, values: list, env, out: _Result, loc):
    if fn.kind == "lambda":
        if len(values) != 1:
            raise InputError("a one-parameter function takes one argument", fn.loc)
        return _evaluate(fn.children[0], {**env, fn.text: values[0]}, out)
    if fn.kind == "name":
        return _call(fn.text, values, out, fn.loc, [fn.loc] * len(values))
    raise InputError("expected a function name or x -> expression", fn.loc)


def _call(name: str, values: list, out: _Result, loc: SourceLocation, arg_locs) -> None:
    for v, aloc in zip(values, arg_locs, strict=False):
        if name != "dimension" and not isinstance(v, str):
            raise InputError(f"expected an object name as argument of {name}", aloc)
    if name in _OBJECTS:
        if len(values) != 1:
            raise InputError(f"{name} expects one name", loc)
        out.objects.append((values[0], name, loc))
    elif name in _CONSTRAINTS:
        if len(values) != 2:
            raise InputError(f"{name} expects two arguments", loc)
        out.constraints.append((_CONSTRAINTS[name], tuple(values), loc))
    elif name == "dimension":
        if values not in ([2], [3]):
            raise InputError("dimension expects 2 or 3", loc)
        out.dimension = values[0]
    else:
        expected = ", ".join(_OBJECTS + tuple(_CONSTRAINTS) + ("seq", "map", "op", "dimension"))
        raise InputError(f"unknown function {name!r}; expected one of {expected}", loc)
    return None


def parse_maple(text: str, source: str = "<string>"):
    """Read a configuration written in the paper's Maple syntax."""
    parser = _Parser(tokenize(text, source, _LEX), source)
    out = _Result(3, [], [])
    for stmt in parser.statements():
        _evaluate(stmt, {}, out)
    if not out.objects:
        raise InputError("no objects (an empty configuration)", SourceLocation(source, 1, 1))
    declared: dict[str, SourceLocation] = {}
    objects = []
    for name, kind, loc in out.objects:
        if name in declared:
            raise InputError(f"{name} is already declared at {declared[name]}", loc)
        declared[name] = loc
        objects.append(GeoObject(name, kind))
    kinds = {o.name: o.kind for o in objects}
    cons = []
    for kind, args, loc in out.constraints:
        check_arguments(kind, args, kinds, out.dimension, loc)
        cons.append(Constraint(kind, args, loc))
    return Configuration(out.dimension, tuple(objects), tuple(cons), (), source)
