"""Constraint residuals with exact local Jacobians, and bracket relations evaluated in batch.

The constraints' polynomials are the geometry's own (:func:`bracketalg.geometry.dof.
constraint_equations`) in float64; for points, lines and planes each is affine in each
argument, which gives exact partial derivatives.  The discovered consequences
(:func:`bracketalg.geometry.discover.discover`) are bracket polynomials in the points'
homogeneous coordinates ``(x, y, z, 1)``; :class:`BracketRelations` evaluates all of them at
once with numpy (determinants by cross products, the product rule over the factors).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from bracketalg.errors import InputError
from bracketalg.geometry.brackets import Bracket, BracketExpression, HForm, QForm
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import constraint_equations

__all__ = [
    "AFFINE_KINDS",
    "BracketRelations",
    "check_scene",
    "constraint_jacobian",
    "constraint_values",
]


#: Constraint kinds whose polynomials are affine in each argument's chart coordinates.
AFFINE_KINDS = ("on", "parallel", "perpendicular", "midpoint")


def check_scene(config: Configuration) -> None:
    """Refuse what the adjustment does not model: 2D scenes, circles and spheres, distance
    constraints (their polynomials are not affine in each argument).

    Raises
    ------
    InputError
        Naming the first object or constraint that is not modelled.
    """
    if config.dimension != 3:
        raise InputError("adjustment needs a 3D scene")
    for o in config.objects:
        if o.kind not in ("point", "line", "plane"):
            raise InputError(f"{o.name}: the adjustment handles points, lines and planes, "
                             f"not {o.kind}s")
    for c in config.constraints:
        if c.kind not in AFFINE_KINDS:
            raise InputError(f"{c}: {c.kind} constraints are not modelled by the adjustment")


def constraint_values(
    config: Configuration, constraint: Constraint, values: Mapping[str, Sequence[float]]
) -> np.ndarray:
    """The constraint's polynomials at the objects' chart coordinates ``values``."""
    kinds = [config.kind_of(a) for a in constraint.args]
    coords = [[float(v) for v in values[a]] for a in constraint.args]
    return np.array(constraint_equations(constraint.kind, kinds, coords, config.dimension),
                    dtype=float)


def constraint_jacobian(
    config: Configuration, constraint: Constraint, values: Mapping[str, Sequence[float]],
    wrt: Sequence[str] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The constraint's polynomials at the objects' chart coordinates ``values`` and their
    Jacobian in the coordinates of ``wrt`` (default: the distinct arguments, in order).

    For points, lines and planes every polynomial is affine in each argument's coordinates
    (the others fixed, :mod:`bracketalg.geometry.dof`), so its partial derivatives are the
    differences of its values at the unit vectors and at 0 in that argument: exact, with no
    step size.

    Raises
    ------
    InputError
        For a constraint whose polynomials are not affine in each argument (distances,
        points on circles or spheres).

    Examples
    --------
    >>> from bracketalg.geometry.config import Configuration
    >>> c = Configuration.build(3, [("P", "point"), ("H", "plane")], [("on", "P", "H")])
    >>> g, J = constraint_jacobian(c, c.constraints[0],
    ...                            {"P": np.array([1.0, 2, 3]), "H": np.array([0.5, 0, 0])})
    >>> g.tolist(), J.tolist()
    ([1.5], [[0.5, 0.0, 0.0, 1.0, 2.0, 3.0]])
    """
    kinds = [config.kind_of(a) for a in constraint.args]
    if constraint.kind not in AFFINE_KINDS or any(k in ("circle", "sphere") for k in kinds):
        raise InputError(f"{constraint}: not affine in each argument (circles, spheres and "
                         "distances are not modelled by the adjustment)")
    args = list(dict.fromkeys(constraint.args)) if wrt is None else list(wrt)
    vals = {a: [float(v) for v in values[a]] for a in constraint.args}
    kind, dim = constraint.kind, config.dimension
    rows = [constraint_equations(kind, kinds, [vals[a] for a in constraint.args], dim)]
    ncols = []
    for a in args:
        saved = vals[a]
        n = len(saved)
        for j in range(-1, n):  # at 0, then at the unit vectors
            vals[a] = [float(i == j) for i in range(n)]
            rows.append(constraint_equations(kind, kinds, [vals[a] for a in constraint.args],
                                             dim))
        vals[a] = saved
        ncols.append(n)
    M = np.array(rows, dtype=float)
    g, blocks, k = M[0], [np.zeros((0, len(M[0])))], 1
    for n in ncols:
        blocks.append(M[k + 1: k + 1 + n] - M[k])
        k += n + 1
    return g, np.vstack(blocks).T.reshape(len(g), sum(ncols))


class BracketRelations:
    """Bracket polynomials (3D, points only, ``H`` and ``Q`` allowed) compiled for batch
    evaluation at the points' affine coordinates.

    ``evaluate(X)`` with ``X`` the ``(n, 3)`` coordinates of ``points`` returns the values
    (one per relation) and the Jacobian as COO triples ``(rows, cols, vals)`` over the
    ``3 n`` coordinates.

    Examples
    --------
    >>> from bracketalg.geometry.brackets import parse_bracket_expression
    >>> rel = BracketRelations([parse_bracket_expression("|a b c d|")], ["a", "b", "c", "d"])
    >>> X = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> abs(float(rel.evaluate(X)[0][0]))
    1.0
    """

    def __init__(self, relations: Sequence[BracketExpression], points: Sequence[str]):
        self.points = list(points)
        index = {p: i for i, p in enumerate(self.points)}
        factors: dict[tuple, int] = {("one",): 0}
        terms: list[tuple[int, float, list[int]]] = []
        degree = 1
        for r, expr in enumerate(relations):
            for coef, mono in expr.terms:
                ids = []
                for f in mono.factors:
                    if isinstance(f, Bracket):
                        if len(f.letters) != 4:
                            raise InputError(f"{f} is not a bracket of 4 points in space")
                        key = ("b",) + tuple(index[x] for x in f.letters)
                    elif isinstance(f, HForm):
                        key = ("one",)  # H(P) = 1 at affine points
                    elif isinstance(f, QForm):
                        key = ("q", index[f.first], index[f.second])
                    else:  # pragma: no cover - the geometry has no other factors
                        raise InputError(f"unsupported factor {f}")
                    ids.append(factors.setdefault(key, len(factors)))
                degree = max(degree, len(ids))
                terms.append((r, float(coef), ids))
        self.count = len(relations)
        keys = list(factors)
        self._brackets = np.array([k[1:] for k in keys if k[0] == "b"], dtype=int).reshape(-1, 4)
        self._bracket_ids = np.array([i for i, k in enumerate(keys) if k[0] == "b"], dtype=int)
        self._q = np.array([k[1:] for k in keys if k[0] == "q"], dtype=int).reshape(-1, 2)
        self._q_ids = np.array([i for i, k in enumerate(keys) if k[0] == "q"], dtype=int)
        self._nfactors = len(keys)
        self._rel = np.array([t[0] for t in terms], dtype=int)
        self._coef = np.array([t[1] for t in terms])
        ids = np.zeros((len(terms), degree), dtype=int)  # padded with the factor 1
        for k, t in enumerate(terms):
            ids[k, : len(t[2])] = t[2]
        self._ids = ids

    def evaluate(self, X: np.ndarray):
        nf = self._nfactors
        val = np.ones(nf)
        # factor gradients: (nf, 4 slots) points and (nf, 4, 3) derivatives
        gpts = np.zeros((nf, 4), dtype=int)
        gder = np.zeros((nf, 4, 3))
        if len(self._brackets):
            a, b, c, d = (X[self._brackets[:, k]] for k in range(4))
            u, v, w = b - a, c - a, d - a
            # |a b c d| with rows (P, 1) equals -det[u; v; w]
            vw, wu, uv = np.cross(v, w), np.cross(w, u), np.cross(u, v)
            ids = self._bracket_ids
            val[ids] = -np.einsum("ij,ij->i", u, vw)
            gpts[ids] = self._brackets
            gder[ids, 1], gder[ids, 2], gder[ids, 3] = -vw, -wu, -uv
            gder[ids, 0] = vw + wu + uv
        if len(self._q):
            p, r = X[self._q[:, 0]], X[self._q[:, 1]]
            ids = self._q_ids
            val[ids] = np.einsum("ij,ij->i", p, r)
            gpts[ids, 0], gpts[ids, 1] = self._q[:, 0], self._q[:, 1]
            gder[ids, 0], gder[ids, 1] = r, p
        fv = val[self._ids]  # (nterms, degree)
        prod = self._coef * fv.prod(axis=1)
        values = np.bincount(self._rel, weights=prod, minlength=self.count)
        rows, cols, vals = [], [], []
        nt, deg = self._ids.shape
        for j in range(deg):  # product rule: the other factors times this one's gradient
            others = self._coef * np.prod(np.delete(fv, j, axis=1), axis=1)
            f = self._ids[:, j]
            scale = others[:, None, None] * gder[f]  # (nt, 4, 3)
            pts = gpts[f]
            rows.append(np.repeat(self._rel, 12))
            cols.append((3 * pts[:, :, None] + np.arange(3)).reshape(-1))
            vals.append(scale.reshape(-1))
        return values, (np.concatenate(rows), np.concatenate(cols), np.concatenate(vals))
