"""Coordinates of objects, constraints as polynomials, and degrees of freedom.

Coordinates (the paper's charts, section 5.1; a generic frame avoids the missed sets):

* point: ``(x, y)`` / ``(x, y, z)``;
* line in the plane: ``a x + b y + 1 = 0`` -> ``(a, b)``;
  line in space: ``x = l1 + l3 z, y = l2 + l4 z`` -> ``(l1, l2, l3, l4)``;
* plane: ``h1 x + h2 y + h3 z + 1 = 0`` -> ``(h1, h2, h3)``;
* circle: ``x^2 + y^2 + a x + b y + c = 0``; sphere: ``|x|^2 + a x + b y + c z + d = 0``.

Every constraint is then linear in the coordinates of each of its objects once the others are
fixed, except that a point on a circle/sphere or in an ``equal_distance`` adds ``±|X|^2`` --
the same quadratic part for all of them.  So the system of the newest object ``X`` along a
constructive order is a linear system plus at most one sphere equation ``|X|^2 + L(X) = 0``
(differences of two such equations are linear): its solution set is an affine space of
dimension ``k`` cut by that quadric, of dimension ``k`` or ``k - 1`` or empty, which
:func:`analyze` decides exactly over GF(p) or QQ.

The equations are written once, generically (:func:`constraint_equations`): the coordinates may
be numbers (``flint.nmod``, ``fmpq``), symbolic polynomials, or :class:`Form` (a polynomial of
degree <= 2 in the unknown object's coordinates), so the planner, the reductor and the goals
share them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import flint
from flint.utils.flint_exceptions import DomainError

from bracketalg.geometry.config import Configuration, Constraint

__all__ = [
    "SPLIT_PRIME",
    "Analysis",
    "Field",
    "Form",
    "analyze",
    "constraint_equations",
    "coordinate_names",
    "line_direction",
    "ncoords",
    "object_equations",
]

#: A 62-bit prime p = 1 mod 120: -1, 2, 3 and 5 are squares mod p, so scenes whose points
#: need sqrt(2), sqrt(3), sqrt(5) or i (equilateral triangles, regular polygons) have points
#: mod p.  The planner and the prover fall back on it when a point has none in their field.
SPLIT_PRIME = 4611686018427387241


def ncoords(kind: str, dimension: int) -> int:
    """Number of coordinates of an object of ``kind`` in ``dimension``."""
    return {
        "point": dimension,
        "line": 2 if dimension == 2 else 4,
        "plane": 3,
        "circle": 3,
        "sphere": 4,
    }[kind]


def coordinate_names(name: str, kind: str, dimension: int) -> list[str]:
    """Polynomial variable names of an object's coordinates, ``p4_1`` for the paper's ``p4[1]``."""
    return [f"{name}_{i + 1}" for i in range(ncoords(kind, dimension))]


# ----------------------------------------------------------------------------- forms


class Form:
    """A polynomial of degree <= 2 in ``n`` unknowns with coefficients in any ring.

    Keys are sorted tuples of unknown indices (``()`` constant, ``(i,)`` linear, ``(i, j)``
    quadratic).  Supports ``+ - *`` with ring elements and other forms.
    """

    __slots__ = ("terms",)

    def __init__(self, terms: dict[tuple[int, ...], Any]):
        self.terms = terms

    @staticmethod
    def variable(i: int) -> Form:
        return Form({(i,): 1})

    def _binary(self, other, sign: int) -> Form:
        out = dict(self.terms)
        if isinstance(other, Form):
            for k, v in other.terms.items():
                out[k] = out[k] + sign * v if k in out else sign * v
        else:
            out[()] = out[()] + sign * other if () in out else sign * other
        return Form(out)

    def __add__(self, other):
        return self._binary(other, 1)

    __radd__ = __add__

    def __sub__(self, other):
        return self._binary(other, -1)

    def __rsub__(self, other):
        return (-self)._binary(other, 1)

    def __neg__(self):
        return Form({k: -v for k, v in self.terms.items()})

    def __mul__(self, other):
        if not isinstance(other, Form):
            return Form({k: v * other for k, v in self.terms.items()})
        out: dict[tuple[int, ...], Any] = {}
        for k1, v1 in self.terms.items():
            for k2, v2 in other.terms.items():
                k = tuple(sorted(k1 + k2))
                if len(k) > 2:
                    raise ValueError("degree > 2 in the unknown object's coordinates")
                out[k] = out[k] + v1 * v2 if k in out else v1 * v2
        return Form(out)

    __rmul__ = __mul__

    def degree(self) -> int:
        return max((len(k) for k, v in self.terms.items() if v != 0), default=-1)

    def coefficient(self, key: tuple[int, ...]):
        return self.terms.get(key, 0)


# ----------------------------------------------------------------------------- equations


def _dot(u, v):
    total: Any = 0
    for a, b in zip(u, v, strict=False):
        total = total + a * b
    return total


def _cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def line_direction(coords: Sequence, dimension: int) -> list:
    """A direction vector of a line (``(b, -a)`` in the plane, ``(l3, l4, 1)`` in space)."""
    if dimension == 2:
        return [coords[1], -coords[0]]
    return [coords[2], coords[3], 1]


def _sq(v):
    return _dot(v, v)


def constraint_equations(
    kind: str, kinds: Sequence[str], coords: Sequence[Sequence], dimension: int
) -> list:
    """The polynomials (generic in the coordinate ring) that vanish when ``kind(args)`` holds.

    ``kinds`` and ``coords`` are the kinds and coordinate tuples of the arguments.  Only the
    primitive constraints of :attr:`Configuration.normalized` are accepted.
    """
    sig = tuple(kinds)
    if kind == "on":
        x, y = coords
        if sig == ("point", "line"):
            if dimension == 2:
                return [y[0] * x[0] + y[1] * x[1] + 1]
            return [x[0] - y[0] - y[2] * x[2], x[1] - y[1] - y[3] * x[2]]
        if sig == ("point", "plane"):
            return [_dot(x, y) + 1]
        if sig in (("point", "circle"), ("point", "sphere")):
            return [_sq(x) + _dot(x, y[:dimension]) + y[dimension]]
        if sig == ("line", "plane"):
            return [_dot(line_direction(x, 3), y), x[0] * y[0] + x[1] * y[1] + 1]
    elif kind in ("parallel", "perpendicular"):
        a, b = coords
        par = kind == "parallel"
        if sig == ("line", "line"):
            if dimension == 2:  # normals (a, b)
                return [a[0] * b[1] - a[1] * b[0]] if par else [_dot(a, b)]
            da, db = line_direction(a, 3), line_direction(b, 3)
            return _cross(da, db) if par else [_dot(da, db)]
        if sig == ("plane", "plane"):
            return _cross(a, b) if par else [_dot(a, b)]
        if sig in (("line", "plane"), ("plane", "line")):
            d, h = (line_direction(a, 3), b) if sig[0] == "line" else (line_direction(b, 3), a)
            return [_dot(d, h)] if par else _cross(d, h)
    elif kind == "midpoint":
        m, a, b = coords
        return [2 * m[i] - a[i] - b[i] for i in range(dimension)]
    elif kind == "center":
        o, c = coords
        return [2 * o[i] + c[i] for i in range(dimension)]
    elif kind == "equal_distance":
        a, b, c, d = coords
        return [
            _sq([a[i] - b[i] for i in range(dimension)])
            - _sq([c[i] - d[i] for i in range(dimension)])
        ]
    raise ValueError(f"no equations for {kind} {sig} in dimension {dimension}")


# ----------------------------------------------------------------------------- fields


@dataclass(frozen=True)
class Field:
    """GF(p) (``p`` an int) or QQ (``p`` None): makes elements and matrices."""

    p: int | None = None

    def __call__(self, x):
        return flint.nmod(int(x), self.p) if self.p else flint.fmpq(x)

    def matrix(self, rows: list[list], ncols: int):
        if self.p:
            return flint.nmod_mat(len(rows), ncols, [int(x) for r in rows for x in r], self.p)
        return flint.fmpq_mat(len(rows), ncols, [x for r in rows for x in r])

    def random(self, rng) -> Any:
        """A random element: uniform in GF(p); a small random rational in QQ."""
        if self.p:
            return flint.nmod(rng.randrange(self.p), self.p)
        return flint.fmpq(rng.randrange(-97, 98), rng.randrange(1, 17))

    def sqrt(self, x):
        """A square root of ``x`` in the field, or None."""
        try:
            r = x.sqrt()
        except DomainError:  # no square root in the field
            return None
        return r if r * r == x else None


# ----------------------------------------------------------------------------- analysis


@dataclass(frozen=True)
class Analysis:
    """The solution set of an object's active constraints at one instance of its parents.

    ``x0 + sum t_j basis[j]`` parametrizes the linear part (``free`` are the coordinates used
    as parameters, ``pivots`` the dependent ones); ``sphere`` is the remaining quadratic form
    (``None`` if there is none, or if it vanishes on the linear part), restricted to ``t``.
    ``used`` and ``redundant`` index the constraints that lowered the dimension or did not.
    """

    n: int
    dof: int
    consistent: bool
    x0: tuple
    basis: tuple
    pivots: tuple[int, ...]
    free: tuple[int, ...]
    sphere: Form | None
    used: tuple[int, ...]
    redundant: tuple[int, ...]
    rows: tuple[int, ...]  # indices (into the flat equation list) of independent linear rows


def _linear_rows(forms: list[Form], n: int, field: Field):
    """Split equations into linear rows ``[c_0..c_{n-1}, const]`` and quadratic forms; a
    quadratic form must have the spherical part ``q |X|^2`` (checked)."""
    rows, quads = [], []
    for f in forms:
        if not isinstance(f, Form):
            f = Form({(): f})
        if f.degree() <= 1:
            rows.append([field(f.coefficient((i,))) for i in range(n)] + [field(f.coefficient(()))])
        else:
            quads.append(f)
    return rows, quads


def _sphere_part(f: Form, m: int, field: Field):
    """The coefficient q if the quadratic part of ``f`` is ``q (X_0^2 + ... + X_{m-1}^2)``."""
    q = field(f.coefficient((0, 0)))
    for k, v in f.terms.items():
        if len(k) == 2:
            want = q if (k[0] == k[1] and k[0] < m) else 0
            if field(v) != want:
                raise NotImplementedError(
                    "a quadratic system that is not spherical (|X|^2 + linear)"
                )
    return q


def _solve_affine(rows: list[list], n: int, field: Field):
    """rank(A), rank([A|b]) and, when consistent, x0, a kernel basis, pivots, free columns.

    Pivots are taken from the *last* coordinates first, so that the first coordinates are the
    free parameters, as in the paper's lists (``p4[1]`` free, ``p4[2], p4[3]`` dependent).
    """
    if not rows:
        zero = field(0)
        return (
            0,
            0,
            tuple([zero] * n),
            tuple(tuple(field(int(i == j)) for i in range(n)) for j in range(n)),
            (),
            tuple(range(n)),
        )
    perm = list(range(n - 1, -1, -1))  # reversed columns
    mat = field.matrix([[r[j] for j in perm] + [-r[n]] for r in rows], n + 1)
    red, rank_aug = mat.rref()
    red = red.tolist()
    pivots_perm = []
    for i in range(rank_aug):
        j = next(j for j, x in enumerate(red[i]) if x != 0)
        pivots_perm.append(j)
    if pivots_perm and pivots_perm[-1] == n:
        return rank_aug - 1, rank_aug, None, None, None, None
    rank = rank_aug
    pivots = tuple(perm[j] for j in pivots_perm)
    free = tuple(sorted(set(range(n)) - set(pivots)))
    zero = field(0)
    x0 = [zero] * n
    for i, jp in enumerate(pivots_perm):
        x0[perm[jp]] = red[i][n]
    basis = []
    for f in free:
        v = [zero] * n
        v[f] = field(1)
        fp = perm.index(f)
        for i, jp in enumerate(pivots_perm):
            v[perm[jp]] = -red[i][fp]
        basis.append(tuple(v))
    return rank, rank_aug, tuple(x0), tuple(basis), pivots, free


def _restrict(sphere: Form, x0, basis, field: Field) -> Form:
    """The form ``sphere(x0 + sum t_j basis_j)`` in the parameters ``t``."""
    k = len(basis)
    xs = [
        Form({(): x0[i]}) + sum((Form({(j,): basis[j][i]}) for j in range(k)), Form({}))
        for i in range(len(x0))
    ]
    total = Form({})
    for key, c in sphere.terms.items():
        term = Form({(): field(c)})
        for i in key:
            term = term * xs[i]
        total = total + term
    return Form({kk: v for kk, v in total.terms.items() if v != 0})


def _dimension(rows, quad, n, field):
    rank, rank_aug, x0, basis, pivots, free = _solve_affine(rows, n, field)
    if x0 is None:
        return None
    k = n - rank
    if quad is None:
        return k, x0, basis, pivots, free, None
    q = _restrict(quad, x0, basis, field)
    deg = q.degree()
    if deg < 0:
        return k, x0, basis, pivots, free, None
    if deg == 0:
        return None
    return k - 1, x0, basis, pivots, free, q


def analyze(equations: Sequence[Sequence], n: int, field: Field, point_dim: int = 0) -> Analysis:
    """Degree of freedom of an object with ``n`` coordinates whose active constraints give the
    equation lists ``equations`` (one list of :class:`Form` per constraint, values in ``field``).

    ``point_dim`` is the dimension when the object is a point (only points carry the sphere
    term).  A constraint is *redundant* when adding it leaves the dimension unchanged.
    """
    rows: list[list] = []
    row_owner: list[int] = []
    quad: Form | None = None
    used, redundant = [], []
    dim = n
    state = (
        n,
        tuple([field(0)] * n),
        tuple(tuple(field(int(i == j)) for i in range(n)) for j in range(n)),
        (),
        tuple(range(n)),
        None,
    )
    for ci, eqs in enumerate(equations):
        new_rows, quads = _linear_rows(list(eqs), n, field)
        new_quad = quad
        for f in quads:
            q = _sphere_part(f, point_dim, field)
            f = Form({k: field(v) for k, v in f.terms.items()})
            if new_quad is None:
                new_quad = f * (1 / q) if field.p else f * (flint.fmpq(1) / q)
            else:  # f - q * sphere is linear
                diff = f - new_quad * q
                new_rows += _linear_rows([diff], n, field)[0]
        trial = _dimension(rows + new_rows, new_quad, n, field)
        if trial is None:
            return Analysis(n, -1, False, (), (), (), (), None, tuple(used), tuple(redundant), ())
        if trial[0] < dim:
            used.append(ci)
        else:
            redundant.append(ci)
        rows += new_rows
        row_owner += [ci] * len(new_rows)
        quad = new_quad
        dim, state = trial[0], trial
    k, x0, basis, pivots, free, q = state
    return Analysis(
        n,
        dim,
        True,
        x0,
        basis,
        pivots,
        free,
        q,
        tuple(used),
        tuple(redundant),
        _independent_rows(rows, n, field),
    )


def _independent_rows(rows, n, field) -> tuple[int, ...]:
    """Indices of a maximal independent subset of the rows ``[A | b]`` (greedy, in order)."""
    chosen: list[int] = []
    rank = 0
    for i in range(len(rows)):
        trial = [rows[j] for j in chosen + [i]]
        r = field.matrix(trial, n + 1).rank()
        if r > rank:
            chosen.append(i)
            rank = r
    return tuple(chosen)


def object_equations(
    config: Configuration,
    cons: Sequence[Constraint],
    unknown: str,
    values: dict[str, Sequence],
    field: Field,
) -> list[list]:
    """For each constraint, its equations with ``unknown``'s coordinates as :class:`Form`
    variables and every other argument at its value in ``values``."""
    n = ncoords(config.kind_of(unknown), config.dimension)
    xs = [Form.variable(i) for i in range(n)]
    out = []
    for c in cons:
        coords = [xs if a == unknown else values[a] for a in c.args]
        kinds = [config.kind_of(a) for a in c.args]
        out.append(constraint_equations(c.kind, kinds, coords, config.dimension))
    return out
