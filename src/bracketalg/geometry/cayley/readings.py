"""Geometric readings of Cayley factorizations: words and a goal ``bracketalg prove`` accepts.

A vanishing Grassmann–Cayley scalar is a statement of incidence:

==========================================  ===================================================
expression = 0                              reading
==========================================  ===================================================
``[a b c]`` / ``[a b c d]``                 collinear / coplanar points
``[(a b ∧ c d) e f]``                       the lines a b, c d, e f are concurrent
``[(a b ∧ H) c d]``, ``H(a b ∧ c d)``       a b is parallel to c d (they meet on ``H``)
``[x y z]`` (constructed points)            the points x, y, z are collinear (coplanar, + w)
``[a b c ∧ X]``                             the plane a b c contains the point X
``[a b c (d e ∧ H)]``, ``H(d e ∧ a b c)``   (space) the plane a b c is parallel to d e
``H(x)``                                    the point x is at infinity
``[mid(a, b) m J]``                         m is the midpoint of a b (``J``: a circular point)
``[x y harm(p, q; l)]``                     l and x y meet p q harmonically w.r.t. p, q
``Q(a b ∧ H, c d ∧ H)``, ``Q*(a b, c d)``   a b is perpendicular to c d
``Q(x, y)``                                 x and y are conjugate for the absolute (orthogonal
                                            directions when both are at infinity)
``[l ∧ m]`` (space lines)                   the lines l and m are coplanar
``F G``                                     one factor vanishes: the one that holds on the
                                            configuration, when a check is given
==========================================  ===================================================

Constructed points are written as in the expression: ``a b ∧ c d`` (the intersection of the
lines), ``a b ∧ H`` (the point at infinity of a b, its direction), ``H ∧ Q(u) ∧ Q(v)`` (the
direction orthogonal to the vectors O u and O v, O the origin of the coordinates: such
readings are not invariant under translations, and say so).

The goal is in ``.geo`` goal syntax: a named goal (``collinear``, ``coplanar``,
``concurrent``, ``parallel``, ``perpendicular``) when the statement is one, else
``bracket`` with the expansion of the factor that vanishes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from bracketalg.geometry.brackets import CIRCULAR, BracketExpression
from bracketalg.geometry.cayley.expressions import (
    Bracketed,
    CayleyProduct,
    Harmonic,
    Infinity,
    Join,
    LineMetric,
    Meet,
    Metric,
    Midpoint,
    Point,
    Polar,
    expand,
    leaf_letters,
)
from bracketalg.geometry.cayley.factor import Factorization

__all__ = ["CayleyReading", "read_factorization",
    "describe",
]


@dataclass(frozen=True)
class CayleyReading:
    """``words`` for a geometer, ``goal`` for ``bracketalg prove`` (``.geo`` goal syntax),
    ``factor``: the scalar factor read (the whole expression unless it is a product)."""

    words: str
    goal: str
    factor: str
    translation_invariant: bool = True


def _leaf_names(node) -> list[str] | None:
    """The point names of a join of leaves, else None."""
    if isinstance(node, Point):
        return [node.name]
    if isinstance(node, Join) and all(isinstance(p, Point) for p in node.parts):
        return [p.name for p in node.parts]
    return None


def _is_infinity(node) -> bool:
    return isinstance(node, Infinity) or _leaf_names(node) == list(CIRCULAR)


def _direction_of(node) -> list[str] | None:
    """``a b`` when node is ``a b ∧ H`` (the point at infinity of the line a b)."""
    if isinstance(node, Meet) and len(node.parts) == 2 and _is_infinity(node.parts[1]):
        names = _leaf_names(node.parts[0])
        if names and len(names) == 2 and not set(names) & set(CIRCULAR):
            return names
    return None


def _two_lines(node) -> tuple[list[str], list[str]] | None:
    """(a b, c d) when node is the meet of two lines of leaves (plane)."""
    if isinstance(node, Meet) and len(node.parts) == 2:
        a, b = (_leaf_names(p) for p in node.parts)
        if a and b and len(a) == len(b) == 2:
            return a, b
    return None


def _origin_dependent(node) -> bool:
    if isinstance(node, Polar):
        return True
    parts = getattr(node, "parts", None)
    if parts is not None:
        return any(_origin_dependent(p) for p in parts)
    if isinstance(node, (Bracketed,)):
        return _origin_dependent(node.node)
    if isinstance(node, Metric):  # Q of finite points depends on the origin
        return not (_direction_of(node.first) and _direction_of(node.second))
    if isinstance(node, LineMetric):
        return _origin_dependent(node.first) or _origin_dependent(node.second)
    return False


def describe(node) -> str:
    """A noun phrase for an extensor."""
    names = _leaf_names(node)
    if names is not None:
        if names == list(CIRCULAR):
            return "the line at infinity"
        if len(names) == 1:
            return names[0] if names[0] not in CIRCULAR else f"the circular point {names[0]}"
        return f"{'line' if len(names) == 2 else 'plane'} {' '.join(names)}"
    if isinstance(node, Infinity):
        return "the hyperplane at infinity"
    if isinstance(node, Midpoint):
        return f"the midpoint of {node.first} {node.second}"
    if isinstance(node, Harmonic):
        return (f"the harmonic conjugate of {node.line} ∩ {node.first} {node.second} with "
                f"respect to {node.first}, {node.second}")
    direction = _direction_of(node)
    if direction:
        return f"the point at infinity of {' '.join(direction)}"
    if isinstance(node, Meet) and all(isinstance(p, (Infinity, Polar)) for p in node.parts):
        polars = [p.point for p in node.parts if isinstance(p, Polar)]
        if len(polars) == 2 and any(isinstance(p, Infinity) for p in node.parts):
            return (f"the direction orthogonal to O {polars[0]} and O {polars[1]} "
                    "(O: the origin of the coordinates)")
        if len(polars) == 3:
            return (f"the origin O of the coordinates (weighted by the volume of O {polars[0]}, "
                    f"O {polars[1]}, O {polars[2]})")
    if isinstance(node, Meet):
        return "the intersection of " + " and ".join(describe(p) for p in node.parts)
    return str(node)


def _atom_reading(atom, dimension: int) -> tuple[str, str | None]:
    """(words, named goal or None) for one scalar atom that vanishes."""
    if isinstance(atom, Bracketed):
        node = atom.node
        names = _leaf_names(node)
        if names is not None:
            if set(names) & set(CIRCULAR):
                real = [x for x in names if x not in CIRCULAR]
                if len(real) == 1 and set(CIRCULAR) <= set(names):
                    return f"{real[0]} is at infinity", None
                return (f"the line {' '.join(real)} passes through the circular point "
                        f"{''.join(x for x in names if x in CIRCULAR)} (an isotropic line)", None)
            kind = "collinear" if dimension == 2 else "coplanar"
            return f"{', '.join(names)} are {kind}", f"{kind} {' '.join(names)}"
        if isinstance(node, Join):
            parts = node.parts
            leaves = [p.name for p in parts if isinstance(p, Point)]
            built = [p for p in parts if not isinstance(p, Point)]
            if (dimension == 2 and len(built) == 1 and isinstance(built[0], Harmonic)
                    and _leaf_names(built[0].line) == list(CIRCULAR)):
                # the harmonic conjugate of the point at infinity of p q is its midpoint
                built = [Midpoint(built[0].first, built[0].second, True)]
            if (dimension == 2 and len(built) == 1 and isinstance(built[0], Midpoint)
                    and len(leaves) == 2):
                mid = built[0]
                real = [x for x in leaves if x not in CIRCULAR]
                if len(real) == 1:  # an isotropic line through a real point: the point itself
                    return (f"{real[0]} is the midpoint of {mid.first} {mid.second} (the "
                            f"isotropic line {' '.join(leaves)} holds no other real point)",
                            f"midpoint {real[0]} {mid.first} {mid.second}")
                if not set(leaves) & set(CIRCULAR):
                    return (f"the line {' '.join(leaves)} passes through the midpoint of "
                            f"{mid.first} {mid.second}", None)
            if (dimension == 2 and len(built) == 1 and isinstance(built[0], Harmonic)
                    and len(leaves) == 2 and not set(leaves) & set(CIRCULAR)):
                h = built[0]
                p, q, other = h.first, h.second, " ".join(leaves)
                if {p, q} & set(CIRCULAR):  # a point at infinity: the harmonic pair is mid
                    m = p if q in CIRCULAR else q
                    return (f"{m} is the midpoint of the points where {h.line} and {other} "
                            f"meet the isotropic line {p} {q}", None)
                return (f"{h.line} and {other} meet {p} {q} in points harmonic with respect "
                        f"to {p}, {q}", None)
            real = [x for x in leaves if x not in CIRCULAR]
            if (dimension == 2 and len(built) == 1 and len(leaves) == 2 and len(real) == 1
                    and not set(leaf_letters(built[0])) & set(CIRCULAR)):
                return (f"{real[0]} is {describe(built[0])} (the isotropic line "
                        f"{' '.join(leaves)} holds no other real point)", None)
            if dimension == 2 and len(built) == 1 and len(leaves) == 2:
                lines = _two_lines(built[0])
                direction = _direction_of(built[0])
                if direction:
                    return (f"{' '.join(leaves)} is parallel to {' '.join(direction)}",
                            f"parallel {' '.join(leaves)} {' '.join(direction)}")
                if lines and not any(set(ln) & set(CIRCULAR) for ln in lines):
                    (a, b), (c, d) = lines
                    e, f = leaves
                    return (f"the lines {a} {b}, {c} {d}, {e} {f} are concurrent",
                            f"concurrent {a} {b} {c} {d} {e} {f}")
            if dimension == 3 and len(built) == 1 and len(leaves) == 3 and _direction_of(built[0]):
                return (f"the plane {' '.join(leaves)} is parallel to "
                        f"{' '.join(_direction_of(built[0]))}", None)
            kind = "collinear" if dimension == 2 else "coplanar"
            return ("the points " + ", ".join(describe(p) for p in parts) + f" are {kind}",
                    None)
        if isinstance(node, Meet) and len(node.parts) == 2:
            a, b = node.parts
            if _is_infinity(b):
                two = _two_lines(a)
                if two and dimension == 2:
                    (p, q), (r, s) = two
                    return f"{p} {q} is parallel to {r} {s}", f"parallel {p} {q} {r} {s}"
                if (dimension == 3 and isinstance(a, Meet) and len(a.parts) == 2
                        and [len(_leaf_names(x) or ()) for x in a.parts] in ([2, 3], [3, 2])):
                    ln, pl = sorted((_leaf_names(x) for x in a.parts), key=len)
                    return f"the line {' '.join(ln)} is parallel to the plane {' '.join(pl)}", None
                return f"{describe(a)} is at infinity", None
            if _leaf_names(a) and len(_leaf_names(a)) == dimension:
                return f"the {describe(a)} contains {describe(b)}", None
            return f"{describe(a)} and {describe(b)} meet", None
        return f"{atom} vanishes", None
    if isinstance(atom, Metric):
        u, v = _direction_of(atom.first), _direction_of(atom.second)
        if u and v:
            return (f"{' '.join(u)} is perpendicular to {' '.join(v)}",
                    f"perpendicular {' '.join(u)} {' '.join(v)}")
        return (f"{describe(atom.first)} and {describe(atom.second)} are conjugate for the "
                "absolute quadric", None)
    if isinstance(atom, LineMetric):
        a, b = _leaf_names(atom.first), _leaf_names(atom.second)
        if a and b:
            return (f"{' '.join(a)} is perpendicular to {' '.join(b)}",
                    f"perpendicular {' '.join(a)} {' '.join(b)}")
    return f"{atom} vanishes", None


def _degenerate_plane(atom, dimension: int, goal_holds: Callable[[str], bool] | None
                      ) -> list[str] | None:
    """The points of a plane (a join of three leaves, in space) of the atom that are
    collinear on the configuration: the join vanishes, so does the atom."""
    if dimension != 3 or goal_holds is None:
        return None
    nodes = [atom]
    while nodes:
        node = nodes.pop()
        names = _leaf_names(node)
        if names is not None and len(names) == 3 and goal_holds(f"collinear {' '.join(names)}"):
            return names
        for attr in ("parts", "node", "first", "second"):
            sub = getattr(node, attr, None)
            if isinstance(sub, tuple):
                nodes.extend(sub)
            elif sub is not None and not isinstance(sub, str):
                nodes.append(sub)
    return None


def read_factorization(fact: Factorization, dimension: int,
                       holds: Callable[[BracketExpression], bool] | None = None,
                       goal_holds: Callable[[str], bool] | None = None) -> CayleyReading:
    """Words and a goal for a Cayley factorization.

    Parameters
    ----------
    fact : Factorization
        From :func:`~bracketalg.geometry.cayley.factor.cayley_factor`.
    dimension : int
        2 or 3.
    holds : callable, optional
        ``holds(bracket_expression) -> bool`` on the configuration; for a product it picks
        the factor that vanishes (without it, the reading lists the alternatives).
    goal_holds : callable, optional
        ``goal_holds(goal) -> bool`` for a goal in ``.geo`` syntax; in space it finds a plane
        ``a b c`` of the expression whose points are collinear (the reading is then that
        collinearity: every expression on that plane vanishes).

    Returns
    -------
    CayleyReading

    Examples
    --------
    >>> from bracketalg.geometry.brackets import parse_bracket_expression as p
    >>> from bracketalg.geometry.cayley.factor import cayley_factor
    >>> r = read_factorization(cayley_factor(p("|A B D| |C E F| - |A B C| |D E F|"), 2), 2)
    >>> r.words, r.goal
    ('the lines C D, E F, A B are concurrent', 'concurrent C D E F A B')
    """
    expr = fact.expression
    atoms = list(expr.factors) if isinstance(expr, CayleyProduct) else [expr]
    chosen = atoms
    if len(atoms) > 1 and holds is not None:
        vanishing = [a for a in atoms if holds(expand(a, dimension))]
        chosen = vanishing[:1] or atoms
    for atom in chosen:
        flat = _degenerate_plane(atom, dimension, goal_holds)
        if flat is not None:
            words = (f"{', '.join(flat)} are collinear (the plane {' '.join(flat)} degenerates, "
                     f"so {atom} vanishes)")
            return CayleyReading(words, f"collinear {' '.join(flat)}", str(atom))
    readings = [(a, *_atom_reading(a, dimension)) for a in chosen]
    invariant = not any(_origin_dependent(a) for a, _, _ in readings)
    if len(readings) == 1:
        atom, words, goal = readings[0]
        if goal is None:
            goal = f"bracket {expand(atom, dimension)}"
        if len(atoms) > 1:
            others = ", ".join(str(a) for a in atoms if a is not atom)
            words += f" (the other factor, {others}, does not vanish)"
        return CayleyReading(words, goal, str(atom), invariant)
    words = " or ".join(w for _, w, _ in readings)
    return CayleyReading(words, f"bracket {fact.expansion}", str(expr), invariant)
