"""The constructive order as a numeric parameterization of the constrained scene (section 2.1).

Along the planner's order (:func:`bracketalg.geometry.planner.plan`) every object is the
solution of its used constraints given the objects before it.  For points, lines and planes
these equations are affine in the new object (:mod:`bracketalg.geometry.dof`), so the
object is ``A_S,D x_D = -(c_S + A_S,F t)``: ``t`` its free coordinates (the scene's
parameters), ``D`` its dependent coordinates, ``S`` independent rows.  The planner fixes how
many coordinates are free (its exact degree of freedom); *which* ones, and which rows, are
chosen here numerically, by QR with column pivoting at the initial estimate, so that the
solve is well conditioned in float64.

The Jacobian of every coordinate in the parameters is exact (implicit function theorem along
the order: ``dx_D = -A_SD^{-1} (A_SF dt + sum_parents dG/dy dy)``, the partial derivatives
of the constraint polynomials by :func:`~bracketalg.adjust.relations.constraint_jacobian`),
not a finite difference.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from bracketalg.adjust.relations import check_scene, constraint_jacobian
from bracketalg.errors import InfeasibleError
from bracketalg.geometry.config import Configuration, Constraint
from bracketalg.geometry.dof import constraint_equations, coordinate_names, ncoords
from bracketalg.geometry.planner import Plan

__all__ = ["ObjectRule", "Parameterization"]


@dataclass(frozen=True)
class ObjectRule:
    """How one object is computed: its used constraints, free and dependent coordinates
    (indices into its chart), the equation rows solved, and its parameters' positions."""

    name: str
    kind: str
    constraints: tuple[Constraint, ...]
    parents: tuple[str, ...]
    free: tuple[int, ...]
    dependent: tuple[int, ...]
    rows: tuple[int, ...]
    params: tuple[int, ...]  # indices into the parameter vector, one per free coordinate


class Parameterization:
    """The scene's objects as functions of the free coordinates of the constructive order.

    Parameters
    ----------
    plan
        The planner's constructive order of the (normalized) configuration.
    initial
        Chart coordinates of (some) objects in the solver's frame: they fix which
        coordinates are free and the initial parameters; objects missing here start at the
        least-norm solution of their equations.

    Raises
    ------
    InputError
        For 2D scenes, circles, spheres or distance constraints (their rules are not
        affine).
    InfeasibleError
        When an object's equations are singular at the initial estimate.
    """

    def __init__(self, plan: Plan, initial: Mapping[str, np.ndarray]):
        self.plan = plan
        self.config: Configuration = plan.config
        cfg = self.config
        check_scene(cfg)
        self.order = plan.order
        self.offset: dict[str, int] = {}
        pos = 0
        for name in self.order:
            self.offset[name] = pos
            pos += ncoords(cfg.kind_of(name), cfg.dimension)
        self.ncoords = pos
        self._cache: tuple[np.ndarray, dict, dict] | None = None
        rules, theta, values = [], [], {}
        for name in self.order:
            rule, x = self._choose(name, initial.get(name), values, len(theta))
            theta.extend(x[list(rule.free)])
            values[name] = x
            rules.append(rule)
        self.rules: tuple[ObjectRule, ...] = tuple(rules)
        self.initial = np.array(theta)

    @property
    def nparams(self) -> int:
        return len(self.initial)

    @property
    def free_parameters(self) -> list[str]:
        """Names of the parameters (``p1_3`` is the third coordinate of ``p1``)."""
        out = []
        for r in self.rules:
            names = coordinate_names(r.name, r.kind, self.config.dimension)
            out.extend(names[i] for i in r.free)
        return out

    @property
    def free_objects(self) -> dict[str, int]:
        """Objects with a degree of freedom and how many parameters each has."""
        return {r.name: len(r.free) for r in self.rules if r.free}

    def _affine(self, name, cons, values):
        """``A, c`` with ``g(x) = A x + c`` the equations of ``name`` (affine in its chart
        ``x``): float evaluations at ``x = 0`` and at the unit vectors."""
        cfg = self.config
        n = ncoords(cfg.kind_of(name), cfg.dimension)
        if not cons:
            return np.zeros((0, n)), np.zeros(0)
        vals = {a: [float(v) for v in values[a]] for c in cons for a in c.args if a != name}
        rows = []
        for j in range(-1, n):
            vals[name] = [float(i == j) for i in range(n)]
            row: list[float] = []
            for c in cons:
                row += constraint_equations(c.kind, [cfg.kind_of(a) for a in c.args],
                                            [vals[a] for a in c.args], cfg.dimension)
            rows.append(row)
        M = np.array(rows, dtype=float)
        return (M[1:] - M[0]).T, M[0]

    def _parents_jacobian(self, name, cons, values):
        """Per constraint (its number of equations, {parent: d g / d parent}) at ``values``."""
        blocks = []
        for c in cons:
            parents = [a for a in dict.fromkeys(c.args) if a != name]
            g, J = constraint_jacobian(self.config, c, values, wrt=parents)
            start, parts = 0, {}
            for a in parents:
                n = len(values[a])
                parts[a] = J[:, start:start + n]
                start += n
            blocks.append((len(g), parts))
        return blocks

    def _choose(self, name, guess, values, first_param):
        cfg = self.config
        op = self.plan.objects[name]
        n = ncoords(cfg.kind_of(name), cfg.dimension)
        dof = op.dof
        x0 = np.zeros(n) if guess is None else np.asarray(guess, dtype=float)
        A, c0 = self._affine(name, op.constraints, values)
        g = A @ x0 + c0
        r = n - dof
        if r:
            _, _, cols = scipy.linalg.qr(A, pivoting=True)
            dep = tuple(sorted(cols[:r]))
            _, _, rows = scipy.linalg.qr(A[:, list(dep)].T, pivoting=True)
            rows = tuple(sorted(rows[:r]))
        else:
            dep, rows = (), ()
        free = tuple(i for i in range(n) if i not in dep)
        parents = tuple(dict.fromkeys(a for c in op.constraints for a in c.args if a != name))
        rule = ObjectRule(name, cfg.kind_of(name), op.constraints, parents, free, dep, rows,
                          tuple(range(first_param, first_param + len(free))))
        if guess is None and r:  # least-norm solution for the free coordinates
            x0 = x0 - np.linalg.lstsq(A, g, rcond=None)[0]
        x = self._solve(rule, x0[list(free)], values, check=True)
        return rule, x

    def _solve(self, rule: ObjectRule, t: np.ndarray, values, check: bool = False,
               store: dict | None = None) -> np.ndarray:
        n = ncoords(rule.kind, self.config.dimension)
        x = np.zeros(n)
        x[list(rule.free)] = t
        if not rule.dependent:
            return x
        A, c0 = self._affine(rule.name, rule.constraints, values)
        if store is not None:
            store[rule.name] = A
        S, D, F = list(rule.rows), list(rule.dependent), list(rule.free)
        A = A[S]
        M = A[:, D]
        if check and np.linalg.cond(M) > 1e13:
            raise InfeasibleError(f"{rule.name}: its constraints are singular here "
                                  f"({', '.join(map(str, rule.constraints))})")
        try:
            x[D] = -np.linalg.solve(M, c0[S] + A[:, F] @ t)
        except np.linalg.LinAlgError:  # a degenerate configuration: no value (the solver
            x[D] = np.nan              # rejects the step)
        return x

    def evaluate(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """Every object's chart coordinates at the parameters ``theta``."""
        theta = np.asarray(theta, dtype=float)
        if self._cache is not None and np.array_equal(self._cache[0], theta):
            return dict(self._cache[1])
        values: dict[str, np.ndarray] = {}
        matrices: dict[str, np.ndarray] = {}
        for rule in self.rules:
            values[rule.name] = self._solve(rule, theta[list(rule.params)], values,
                                            store=matrices)
        self._cache = (theta.copy(), dict(values), matrices)
        return values

    def jacobian(self, theta: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The values and ``d coordinates / d theta``: a ``(ncoords, nparams)`` array, rows in
        :attr:`offset` order."""
        values = self.evaluate(theta)
        matrices = self._cache[2]
        P = self.nparams
        dY = np.zeros((self.ncoords, P))
        for rule in self.rules:
            o = self.offset[rule.name]
            n = ncoords(rule.kind, self.config.dimension)
            block = np.zeros((n, P))
            for i, p in zip(rule.free, rule.params, strict=True):
                block[i, p] = 1.0
            if rule.dependent:
                A = matrices[rule.name]
                parts = self._parents_jacobian(rule.name, rule.constraints, values)
                S, D, F = list(rule.rows), list(rule.dependent), list(rule.free)
                rhs = A[np.ix_(S, F)] @ block[F]
                full = np.zeros((A.shape[0], P))
                start = 0
                for k, parts_c in parts:
                    for a, Ja in parts_c.items():
                        oa = self.offset[a]
                        full[start:start + k] += Ja @ dY[oa:oa + len(values[a])]
                    start += k
                rhs = rhs + full[S]
                block[D] = -np.linalg.solve(A[np.ix_(S, D)], rhs)
            dY[o:o + n] = block
        return values, dY
