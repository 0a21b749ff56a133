"""numba kernels of the plane-curve fitting and pose hot loops (private; imported only where
numba is installed, through :func:`bracketalg.evaluators.fitting.numba_kernels`).

Each kernel is the loop form of a numpy (or scipy) computation that runs without numba, and is
tested to agree with it:

* :func:`grid_value_gradient` -- :meth:`~bracketalg.evaluators.fitting.ImplicitPolynomial.
  value_and_gradient` for curves: nested Horner schemes, with no power tables, so that the
  many small evaluations of a pose refinement (a few hundred points each) cost microseconds
  instead of numpy's per-call set-up;
* :func:`grid_nearest` (cells from :func:`grid_members`) -- the exact nearest model point of
  each query point through a uniform grid whose cells list the model points that can be
  nearest anywhere in the cell (the KD-tree's answer, without its per-call overhead of tens
  of microseconds); :func:`grid_chamfer` -- the mean such distance of mapped-back points,
  for a stack of candidate poses;
* :func:`refine_pose` and :func:`register_translations` -- the pose refinement's whole
  Levenberg-Marquardt loop, and the candidates' batched translation registration, in one
  pass over the points per step (no (m, N, 2) temporaries, no per-call numpy set-up);
* :func:`grid_compose` -- the coefficients of ``f(A x + t)`` for a curve (the Kronecker
  convolutions of :func:`~bracketalg.evaluators.fitting.compose_affine` as loops);
* :func:`curve_monomials` -- the monomial matrix of plane points;
* :func:`count_crossings` -- the sweep of ``fitting._segment_intersections`` over the pairs
  of segments whose x-ranges overlap.

Module-level functions, so that ``cache=True`` keeps the compiled code on disk.
"""

import numba
import numpy as np

__all__ = [
    "count_crossings", "curve_monomials", "grid_chamfer", "grid_compose", "grid_members",
    "grid_nearest", "grid_value_gradient", "refine_pose",
    "register_translations",
]


@numba.njit(cache=True, inline="always")
def _horner(C, x, y):
    """``f(x, y)`` and its gradient for the coefficient grid ``C``: nested Horner schemes."""
    n = C.shape[0] - 1
    v, gx, gy = 0.0, 0.0, 0.0
    for j in range(n, -1, -1):  # Horner in y over q_j(x) = sum_i C[i, j] x^i
        q, dq = 0.0, 0.0
        for i in range(n - j, -1, -1):  # Horner in x, with the derivative
            dq = dq * x + q
            q = q * x + C[i, j]
        gy = gy * y + v
        v = v * y + q
        gx = gx * y + dq
    return v, gx, gy


@numba.njit(cache=True)
def grid_value_gradient(C, pts):
    """``f = sum_ij C[i, j] x^i y^j`` (zero for ``i + j > n``) and its gradient at each
    point: values (N,) and gradients (N, 2)."""
    N = pts.shape[0]
    value = np.empty(N)
    grad = np.empty((N, 2))
    for p in range(N):
        value[p], grad[p, 0], grad[p, 1] = _horner(C, pts[p, 0], pts[p, 1])
    return value, grad


@numba.njit(cache=True, inline="always")
def _pose_row(C, d0, d1, c, s, s1, s2, t0, t1, nscale, row):
    """One data point of the refinement: ``u = D^-1 R^T (d - t)``, ``f(u)`` and, in ``row``,
    the derivatives of ``f(u)`` in ``(theta, t, log-scales)``."""
    q0, q1 = d0 - t0, d1 - t1
    u0 = (c * q0 + s * q1) / s1
    u1 = (-s * q0 + c * q1) / s2
    v, g0, g1 = _horner(C, u0, u1)
    row[0] = g0 * (-s * q0 + c * q1) / s1 + g1 * (-c * q0 - s * q1) / s2
    row[1] = -(g0 * c / s1 - g1 * s / s2)
    row[2] = -(g0 * s / s1 + g1 * c / s2)
    if nscale == 1:
        row[3] = -(g0 * u0 + g1 * u1)
    elif nscale == 2:
        row[3] = -g0 * u0
        row[4] = -g1 * u1
    return u0, u1, v


@numba.njit(cache=True)
def _pose_normal_equations(C, pts, params, nscale, on_model, model, origin, h, nx, ny, start,
                           members):
    """``J^T J``, ``J^T r`` and ``r . r`` of the refinement residual ``f(u_i) - f(m_i)`` at
    ``params = (theta, t, log-scales)``, ``m_i`` the model point nearest to ``u_i`` (no offset
    when ``on_model`` is empty)."""
    k = 3 + nscale
    c, s = np.cos(params[0]), np.sin(params[0])
    s1, s2 = 1.0, 1.0
    if nscale == 1:
        s1 = s2 = np.exp(params[3])
    elif nscale == 2:
        s1, s2 = np.exp(params[3]), np.exp(params[4])
    H = np.zeros((k, k))
    g = np.zeros(k)
    cost = 0.0
    row = np.empty(k)
    for p in range(pts.shape[0]):
        u0, u1, v = _pose_row(C, pts[p, 0], pts[p, 1], c, s, s1, s2, params[1], params[2],
                              nscale, row)
        if on_model.shape[0]:
            _d, m = _nearest_one(model, origin, h, nx, ny, start, members, u0, u1)
            v -= on_model[m]
        cost += v * v
        for a in range(k):
            g[a] += row[a] * v
            for b in range(a, k):
                H[a, b] += row[a] * row[b]
    for a in range(k):
        for b in range(a):
            H[a, b] = H[b, a]
    return H, g, cost


@numba.njit(cache=True)
def refine_pose(C, pts, params, nscale, step_unit, iterations, step_tol, on_model, model,
                origin, h, nx, ny, start, members):
    """Levenberg-Marquardt of ``_pose_verify._levenberg_marquardt`` on the refinement residual
    (:func:`_pose_normal_equations`): damping ``1e-3``, divided by 10 on success and
    multiplied by 10 on failure; a step below ``step_tol`` (in ``step_unit``) is taken and
    ends, as does a relative decrease below ``1e-8``."""
    k = params.shape[0]
    lam = 1e-3
    H, g, cost = _pose_normal_equations(C, pts, params, nscale, on_model, model, origin, h,
                                        nx, ny, start, members)
    for _it in range(iterations):
        A = H.copy()
        for a in range(k):
            A[a, a] += lam * (H[a, a] + 1e-12)
        step = np.linalg.solve(A, -g)
        trial = params + step
        if np.max(np.abs(step) / step_unit) < step_tol:
            return trial
        H2, g2, cost2 = _pose_normal_equations(C, pts, trial, nscale, on_model, model, origin,
                                               h, nx, ny, start, members)
        if cost2 < cost:
            done = cost - cost2 < 1e-8 * cost
            params, H, g, cost = trial, H2, g2, cost2
            lam = max(lam / 10, 1e-9)
            if done:
                break
        else:
            lam *= 10
    return params


@numba.njit(cache=True)
def register_translations(C, pts, Linv, t, target, iterations, tol):
    """Gauss-Newton on ``sum_i (f(L_m^-1 (d_i - t_m)) - target[m, i])^2`` for each candidate
    m at once, from ``t`` (updated in place), until every step is below ``tol`` (the loop form
    of ``_pose_verify._register_translation``); a numerically singular ``J^T J`` gives no
    step."""
    m, N = Linv.shape[0], pts.shape[0]
    for _it in range(iterations):
        biggest = 0.0
        for k in range(m):
            a, b, cc, d = Linv[k, 0, 0], Linv[k, 0, 1], Linv[k, 1, 0], Linv[k, 1, 1]
            h00, h01, h11, r0, r1 = 0.0, 0.0, 0.0, 0.0, 0.0
            for p in range(N):
                q0, q1 = pts[p, 0] - t[k, 0], pts[p, 1] - t[k, 1]
                v, g0, g1 = _horner(C, a * q0 + b * q1, cc * q0 + d * q1)
                res = v - target[k, p]
                j0 = -(g0 * a + g1 * cc)  # d res / d t = -g^T Linv
                j1 = -(g0 * b + g1 * d)
                h00 += j0 * j0
                h01 += j0 * j1
                h11 += j1 * j1
                r0 += j0 * res
                r1 += j1 * res
            det = h00 * h11 - h01 * h01
            if np.isfinite(det) and abs(det) > 1e-14 * abs(h00 * h11):
                s0 = (h01 * r1 - h11 * r0) / det
                s1 = (h01 * r0 - h00 * r1) / det
                t[k, 0] += s0
                t[k, 1] += s1
                biggest = max(biggest, abs(s0), abs(s1))
        if biggest < tol:
            break
    return t


@numba.njit(cache=True, inline="always")
def _nearest_one(model, origin, h, nx, ny, start, members, x, y):
    """Distance to, and index of, the model point nearest to ``(x, y)`` (see
    :func:`grid_nearest`)."""
    if not (np.isfinite(x) and np.isfinite(y)):
        return np.inf, 0
    fx = (x - origin[0]) / h
    fy = (y - origin[1]) / h
    best = np.inf
    bi = 0
    if 0.0 <= fx < nx and 0.0 <= fy < ny:
        c = int(fx) * ny + int(fy)
        for k in range(start[c], start[c + 1]):
            m = members[k]
            dx = model[m, 0] - x
            dy = model[m, 1] - y
            d = dx * dx + dy * dy
            if d < best:
                best = d
                bi = m
    else:
        for m in range(model.shape[0]):
            dx = model[m, 0] - x
            dy = model[m, 1] - y
            d = dx * dx + dy * dy
            if d < best:
                best = d
                bi = m
    return np.sqrt(best), bi


@numba.njit(cache=True)
def grid_nearest(model, origin, h, nx, ny, start, members, q):
    """Distance to, and index of, the nearest row of ``model`` for each row of ``q``.

    Cell ``(i, j)`` (``origin + h * (i, j)``, row-major ``i * ny + j``) lists
    ``members[start[c]:start[c + 1]]``: every model point that can be nearest to a point of
    the cell.  Points outside the grid are compared with all model points; a non-finite
    query gets distance inf and index 0.
    """
    N = q.shape[0]
    dist = np.empty(N)
    idx = np.zeros(N, dtype=np.int64)
    for p in range(N):
        dist[p], idx[p] = _nearest_one(model, origin, h, nx, ny, start, members, q[p, 0],
                                       q[p, 1])
    return dist, idx


@numba.njit(cache=True)
def grid_chamfer(model, origin, h, nx, ny, start, members, pts, Linv, t):
    """For each candidate m, the mean distance from ``Linv[m] (d_i - t[m])`` to the nearest
    model point (``_pose_verify._chamfer`` in one pass)."""
    out = np.empty(Linv.shape[0])
    N = pts.shape[0]
    for k in range(Linv.shape[0]):
        a, b, c, d = Linv[k, 0, 0], Linv[k, 0, 1], Linv[k, 1, 0], Linv[k, 1, 1]
        total = 0.0
        for p in range(N):
            q0, q1 = pts[p, 0] - t[k, 0], pts[p, 1] - t[k, 1]
            dist, _m = _nearest_one(model, origin, h, nx, ny, start, members,
                                    a * q0 + b * q1, c * q0 + d * q1)
            total += dist
        out[k] = total / N
    return out


@numba.njit(cache=True)
def curve_monomials(pts, ei, ej):
    """``M[p, k] = x_p^ei[k] y_p^ej[k]``: the monomial matrix of plane points (the loop
    form of :func:`~bracketalg.evaluators.fitting.monomial_matrix`)."""
    N, K = pts.shape[0], ei.shape[0]
    n = 0
    for k in range(K):
        n = max(n, ei[k], ej[k])
    px = np.empty(n + 1)
    py = np.empty(n + 1)
    M = np.empty((N, K))
    for p in range(N):
        px[0], py[0] = 1.0, 1.0
        for d in range(1, n + 1):
            px[d] = px[d - 1] * pts[p, 0]
            py[d] = py[d - 1] * pts[p, 1]
        for k in range(K):
            M[p, k] = px[ei[k]] * py[ej[k]]
    return M


@numba.njit(cache=True)
def grid_members(model, centres, reach):
    """The cell lists of :func:`grid_nearest`: the model points within ``reach[c]`` of
    ``centres[c]``, as ``(start, members)`` (two passes: count, then fill)."""
    K = centres.shape[0]
    M = model.shape[0]
    start = np.zeros(K + 1, dtype=np.int64)
    for c in range(K):
        r2 = reach[c] * reach[c]
        n = 0
        for m in range(M):
            dx = model[m, 0] - centres[c, 0]
            dy = model[m, 1] - centres[c, 1]
            if dx * dx + dy * dy <= r2:
                n += 1
        start[c + 1] = start[c] + n
    members = np.empty(start[K], dtype=np.int64)
    for c in range(K):
        r2 = reach[c] * reach[c]
        k = start[c]
        for m in range(M):
            dx = model[m, 0] - centres[c, 0]
            dy = model[m, 1] - centres[c, 1]
            if dx * dx + dy * dy <= r2:
                members[k] = m
                k += 1
    return start, members


@numba.njit(cache=True)
def grid_compose(C, A, t):
    """``D[i, j]``, the coefficients of ``x^i y^j`` in ``f(A x + t)``, for
    ``f = sum_ij C[i, j] x^i y^j`` of total degree ``n = C.shape[0] - 1``."""
    n = C.shape[0] - 1
    # powers of the two linear forms l_v = A[v, 0] x + A[v, 1] y + t[v], as grids
    P = np.zeros((2, n + 1, n + 1, n + 1))  # P[v, k] = l_v ** k
    for v in range(2):
        P[v, 0, 0, 0] = 1.0
        for k in range(1, n + 1):
            for i in range(k):
                for j in range(k - i):
                    c = P[v, k - 1, i, j]
                    if c != 0.0:
                        P[v, k, i, j] += c * t[v]
                        P[v, k, i + 1, j] += c * A[v, 0]
                        P[v, k, i, j + 1] += c * A[v, 1]
    D = np.zeros((n + 1, n + 1))
    for a in range(n + 1):
        for b in range(n + 1 - a):
            c = C[a, b]
            if c == 0.0:
                continue
            # l_0^a l_1^b: total degree a + b, so only i1 + j1 <= a, i2 + j2 <= b contribute
            for i1 in range(a + 1):
                for j1 in range(a + 1 - i1):
                    p1 = P[0, a, i1, j1]
                    if p1 == 0.0:
                        continue
                    for i2 in range(b + 1):
                        for j2 in range(b + 1 - i2):
                            D[i1 + i2, j1 + j2] += c * p1 * P[1, b, i2, j2]
    return D


@numba.njit(cache=True)
def count_crossings(a, b, order, ends, closed):
    """Crossing or touching pairs of non-adjacent segments ``a[k] -> b[k]``; ``order`` sorts
    the segments by their left end and ``ends[r]`` is one past the last sorted segment whose
    left end is at most the right end of sorted segment ``r``."""
    m = a.shape[0]
    count = 0
    for r in range(m):
        I = order[r]
        px, py, qx, qy = a[I, 0], a[I, 1], b[I, 0], b[I, 1]
        for s in range(r + 1, ends[r]):
            J = order[s]
            gap = abs(I - J)
            if gap <= 1 or (closed and gap == m - 1):
                continue
            ux, uy, vx, vy = a[J, 0], a[J, 1], b[J, 0], b[J, 1]
            d1 = _orient(px, py, qx, qy, ux, uy)
            d2 = _orient(px, py, qx, qy, vx, vy)
            d3 = _orient(ux, uy, vx, vy, px, py)
            d4 = _orient(ux, uy, vx, vy, qx, qy)
            if (d1 * d2 < 0 and d3 * d4 < 0) or (
                (d1 == 0 and _on_segment(px, py, qx, qy, ux, uy))
                or (d2 == 0 and _on_segment(px, py, qx, qy, vx, vy))
                or (d3 == 0 and _on_segment(ux, uy, vx, vy, px, py))
                or (d4 == 0 and _on_segment(ux, uy, vx, vy, qx, qy))
            ):
                count += 1
    return count


@numba.njit(cache=True, inline="always")
def _orient(px, py, qx, qy, rx, ry):
    return (qx - px) * (ry - py) - (qy - py) * (rx - px)


@numba.njit(cache=True, inline="always")
def _on_segment(px, py, qx, qy, rx, ry):
    return min(px, qx) <= rx <= max(px, qx) and min(py, qy) <= ry <= max(py, qy)
