"""Relations between found planes and edges, decided by χ² tests on their covariances.

Each relation is a residual r(θ) of the parameters θ of the planes involved (4 per plane:
normal and offset), zero when the relation holds.  Its covariance is J C Jᵀ with C the block
diagonal of the planes' covariances (independent fits of disjoint readings) and J the
Jacobian (central differences; the residuals normalise the normals first, so the radial
direction, where C is singular, plays no part); the statistic rᵀ (J C Jᵀ)⁻¹ r is χ² with
dim r degrees of freedom when the relation holds, and the relation is accepted when it is
below the 1 − α quantile.  With m pairs tested, the expected number of true relations
rejected is at most α·m.

Pairs are first screened by a bound that cannot change a verdict: for the direction part r
of a residual, rᵀ S⁻¹ r ≥ |r|² / tr S and tr S ≤ (√tr C_a + √tr C_b)² whatever the
correlation, so a pair with |r|² above the threshold times that bound fails every test
and is not evaluated.

==============  ========================================================  ====
relation        residual                                                  dof
==============  ========================================================  ====
parallel P Q    B (n_P − s n_Q)   (B: basis of the plane ⟂ n_P, s = ±1)    2
perpendicular   n_P · n_Q                                                   1
coplanar        B (n_P − s n_Q), d_P − s d_Q                                3
parallel E F    B (u_E − s u_F)   (u: unit direction n × n')                2
collinear E F   B (u_E − s u_F), B (x_F − x_E)  (x: line points)            4
==============  ========================================================  ====
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.stats import chi2

from bracketalg.scan.model import Edge, Plane, Relation, RelationKind

__all__ = ["chi2_test", "plane_relations", "edge_relations", "relations", "line_point"]

_STEP = 1e-7


def _basis(n: np.ndarray) -> np.ndarray:
    """2 × 3 orthonormal rows perpendicular to ``n``."""
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = np.cross(n, a)
    b1 /= np.linalg.norm(b1)
    return np.vstack([b1, np.cross(n, b1)])


def chi2_test(f: Callable[[list[np.ndarray]], np.ndarray], params: Sequence[np.ndarray],
              covs: Sequence[np.ndarray]) -> tuple[float, int]:
    """χ² statistic and degrees of freedom of the residual ``f(params)``.

    Examples
    --------
    >>> c = np.diag([1e-6, 1e-6, 0.0, 1e-6])
    >>> p, q = np.array([0.0, 0.0, 1.0, 2.0]), np.array([0.001, 0.0, 1.0, 2.0])
    >>> stat, dof = chi2_test(lambda t: np.array([t[0][3] - t[1][3]]), [p, q], [c, c])
    >>> round(stat, 6), dof
    (0.0, 1)
    """
    r0 = np.atleast_1d(f(list(params)))
    cols = []
    for i, p in enumerate(params):
        for j in range(len(p)):
            plus = [q.copy() for q in params]
            minus = [q.copy() for q in params]
            plus[i][j] += _STEP
            minus[i][j] -= _STEP
            cols.append((np.atleast_1d(f(plus)) - np.atleast_1d(f(minus))) / (2 * _STEP))
    jac = np.array(cols).T
    big = np.zeros((jac.shape[1], jac.shape[1]))
    k = 0
    for c in covs:
        big[k:k + len(c), k:k + len(c)] = c
        k += len(c)
    s = jac @ big @ jac.T
    stat = float(r0 @ np.linalg.lstsq(s, r0, rcond=1e-12)[0])
    return stat, len(r0)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def line_point(p: np.ndarray, q: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Point of the line ``p ∩ q`` (plane 4-vectors) nearest ``ref``, and its unit direction."""
    n1, n2 = _unit(p[:3]), _unit(q[:3])
    u = _unit(np.cross(n1, n2))
    a = np.vstack([n1, n2, u])
    x = np.linalg.solve(a, np.array([-p[3], -q[3], u @ ref]))
    return x, u


def _screen(dirs: np.ndarray, traces: np.ndarray, alpha: float, perpendicular: bool) -> np.ndarray:
    """Index pairs i < j that may pass a parallel (or, with ``perpendicular``, a
    perpendicular) test; the others fail it for sure (see the module docstring)."""
    thr = chi2.ppf(1 - alpha, 4)
    bound = thr * (np.sqrt(traces)[:, None] + np.sqrt(traces)[None, :]) ** 2
    dots = np.clip(np.abs(dirs @ dirs.T), 0.0, 1.0)
    keep = 1.0 - dots**2 <= bound  # |n1 x n2|^2 small: may be parallel
    if perpendicular:
        keep |= dots**2 <= bound
    i, j = np.nonzero(np.triu(keep, 1))
    return np.stack([i, j], axis=1)


def plane_relations(planes: Sequence[Plane], alpha: float) -> list[Relation]:
    """Parallel, perpendicular and coplanar pairs among ``planes``."""
    if len(planes) < 2:
        return []
    dirs = np.array([p.normal for p in planes])
    traces = np.array([np.trace(p.covariance[:3, :3]) for p in planes])
    out: list[Relation] = []
    for i, j in _screen(dirs, traces, alpha, True):
        out.extend(_plane_pair(planes[i], planes[j], alpha))
    return out


def _cross_matrix(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _direction_trace(e: Edge, by: dict[str, Plane]) -> float:
    """Trace of the first-order covariance of an edge's unit direction."""
    a, b = by[e.planes[0]], by[e.planes[1]]
    c = np.cross(a.normal, b.normal)
    proj = (np.eye(3) - np.outer(e.direction, e.direction)) / np.linalg.norm(c)
    ja, jb = -proj @ _cross_matrix(b.normal), proj @ _cross_matrix(a.normal)
    return float(np.trace(ja @ a.covariance[:3, :3] @ ja.T + jb @ b.covariance[:3, :3] @ jb.T))


def _plane_pair(a: Plane, b: Plane, alpha: float) -> list[Relation]:
    s = 1.0 if a.normal @ b.normal >= 0 else -1.0
    basis = _basis(a.normal)
    params, covs = [a.params, b.params], [a.covariance, b.covariance]

    def par(t):
        return basis @ (_unit(t[0][:3]) - s * _unit(t[1][:3]))

    def perp(t):
        return np.array([_unit(t[0][:3]) @ _unit(t[1][:3])])

    def copl(t):
        return np.concatenate([par(t), [t[0][3] / np.linalg.norm(t[0][:3])
                                        - s * t[1][3] / np.linalg.norm(t[1][:3])]])

    out = []
    names = (a.name, b.name)
    for kind, f in ((RelationKind.PARALLEL, par), (RelationKind.PERPENDICULAR, perp),
                    (RelationKind.COPLANAR, copl)):
        stat, dof = chi2_test(f, params, covs)
        thr = float(chi2.ppf(1 - alpha, dof))
        if stat <= thr:
            out.append(Relation(kind, names, stat, dof, thr))
    return out


def edge_relations(edges: Sequence[Edge], planes: Sequence[Plane], alpha: float) -> list[Relation]:
    """Parallel and collinear pairs among ``edges`` (covariances through their planes)."""
    by = {p.name: p for p in planes}
    out: list[Relation] = []
    if len(edges) < 2:
        return out
    dirs = np.array([e.direction for e in edges])
    traces = np.array([_direction_trace(e, by) for e in edges])
    for i, j in _screen(dirs, traces, alpha, False):
        e, f = edges[i], edges[j]
        names = list(dict.fromkeys(e.planes + f.planes))
        params = [by[n].params for n in names]
        covs = [by[n].covariance for n in names]
        ie = [names.index(n) for n in e.planes]
        jf = [names.index(n) for n in f.planes]
        s = 1.0 if e.direction @ f.direction >= 0 else -1.0
        basis = _basis(e.direction)
        ref_f = (f.endpoints[0] + f.endpoints[1]) / 2

        def par(t, ie=ie, jf=jf, s=s, basis=basis):
            ue = _unit(np.cross(t[ie[0]][:3], t[ie[1]][:3]))
            uf = _unit(np.cross(t[jf[0]][:3], t[jf[1]][:3]))
            return basis @ (ue - s * uf)

        def col(t, ie=ie, jf=jf, basis=basis, ref_f=ref_f, par=par):
            xf, _ = line_point(t[jf[0]], t[jf[1]], ref_f)
            xe, _ = line_point(t[ie[0]], t[ie[1]], xf)
            return np.concatenate([par(t), basis @ (xf - xe)])

        for kind, fn in ((RelationKind.PARALLEL, par), (RelationKind.COLLINEAR, col)):
            stat, dof = chi2_test(fn, params, covs)
            thr = float(chi2.ppf(1 - alpha, dof))
            if stat <= thr:
                out.append(Relation(kind, (e.name, f.name), stat, dof, thr))
            elif kind is RelationKind.PARALLEL:
                break  # not parallel: not collinear either
    return out


def relations(planes: Sequence[Plane], edges: Sequence[Edge],
              alpha: float = 1e-4) -> list[Relation]:
    """Every accepted relation between ``planes`` and between ``edges``.

    Parameters
    ----------
    planes, edges : sequences of Plane, Edge
    alpha : float
        Significance level of each test (probability of rejecting a true relation).

    Returns
    -------
    list of Relation
    """
    return plane_relations(planes, alpha) + edge_relations(edges, planes, alpha)
