"""numba kernels of the registration stage of :mod:`bracketalg.evaluators.recognize.register`.

Imported only where numba is installed; each kernel is the loop form of a numpy function
there (:func:`~bracketalg.evaluators.recognize.register._nearest_numpy`, ``_rotation_scores``,
``_icp_numpy``), tested to agree with it.  Module-level functions, so that ``cache=True``
keeps the compiled code on disk across processes.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def closest(x, y, origin, step, cells, V, seg, seg2, window):
    """The closest point to (x, y) on the segments around the grid's vertex of one polyline:
    squared distance, point and the unit normal of its segment."""
    G = cells.shape[0]
    v = cells[_cell(x, origin[0], 1.0 / step, G), _cell(y, origin[1], 1.0 / step, G)]
    best, bx, by, tx, ty = np.inf, 0.0, 0.0, 0.0, 0.0
    for w in range(window.shape[1]):
        k = window[v, w]
        ax, ay, ux, uy = V[k, 0], V[k, 1], seg[k, 0], seg[k, 1]
        s = min(max(((x - ax) * ux + (y - ay) * uy) / seg2[k], 0.0), 1.0)
        cx, cy = ax + s * ux, ay + s * uy
        e = (x - cx) ** 2 + (y - cy) ** 2
        if e < best:
            best, bx, by, tx, ty = e, cx, cy, ux, uy
    norm = max(np.sqrt(tx * tx + ty * ty), 1e-300)
    return best, bx, by, -ty / norm, tx / norm


@numba.njit(cache=True)
def nearest(X, models, origin, step, cells, V, seg, seg2, window):
    """Closest points on the model polylines: distances, points and segment normals."""
    B, n = X.shape[0], X.shape[1]
    d = np.empty((B, n))
    C = np.empty((B, n, 2))
    N = np.empty((B, n, 2))
    for b in range(B):
        m = models[b]
        for i in range(n):
            e, C[b, i, 0], C[b, i, 1], N[b, i, 0], N[b, i, 1] = closest(
                X[b, i, 0], X[b, i, 1], origin[m], step[m], cells[m], V, seg, seg2, window)
            d[b, i] = np.sqrt(e)
    return d, C, N


@numba.njit(cache=True)
def rotation_scores(qa, R, cand, origin, step, cells, V, trim):
    """Trimmed mean squared grid-vertex distance of each rotation onto each candidate (the sum
    less the ``n - keep`` largest terms, removed one by one: ``n - keep`` is small)."""
    n, K, G = qa.shape[0], R.shape[0], cells.shape[1]
    keep = max(1, int(np.ceil(trim * n)))
    out = np.empty((len(cand), K))
    e = np.empty(n)
    for c in range(len(cand)):
        m = cand[c]
        ox, oy, inv = origin[m, 0], origin[m, 1], 1.0 / step[m]
        for k in range(K):
            r00, r01, r10, r11 = R[k, 0, 0], R[k, 0, 1], R[k, 1, 0], R[k, 1, 1]
            total = 0.0
            for i in range(n):
                x = r00 * qa[i, 0] + r01 * qa[i, 1]
                y = r10 * qa[i, 0] + r11 * qa[i, 1]
                v = cells[m, _cell(x, ox, inv, G), _cell(y, oy, inv, G)]
                e[i] = (x - V[v, 0]) ** 2 + (y - V[v, 1]) ** 2
                total += e[i]
            for _ in range(n - keep):  # few: one pass each, no sort
                j = np.argmax(e)
                total -= e[j]
                e[j] = -1.0
            out[c, k] = total / keep
    return out


@numba.njit(cache=True)
def _cell(x, origin, inv_step, G):
    """The grid index of coordinate ``x`` (``floor((x - origin) / step)`` clipped to the
    grid)."""
    if x <= origin:
        return 0
    return min(int((x - origin) * inv_step), G - 1)


@numba.njit(cache=True)
def _tangent_row(rows, q, nx, ny, x, y, affine):
    """Row ``q`` of the linearised point-to-line system: the unknown map applied to
    ``(x, y)``, projected on the unit normal ``(nx, ny)`` (parameters ``a00 a01 a10 a11 t0
    t1``, or ``c s t0 t1`` of a similarity)."""
    if affine:
        rows[q, 0], rows[q, 1], rows[q, 2] = nx * x, nx * y, ny * x
        rows[q, 3], rows[q, 4], rows[q, 5] = ny * y, nx, ny
    else:
        rows[q, 0], rows[q, 1] = nx * x + ny * y, ny * x - nx * y
        rows[q, 2], rows[q, 3] = nx, ny


@numba.njit(cache=True)
def icp(qs, M, t, mods, Ms, origin, step, cells, V, seg, seg2, window, originq, stepq, cellsq,
        Vq, segq, seg2q, windowq, trim, coverage, iterations, affine, damping, tol):
    """ICP steps in place on ``M``, ``t``, each map stopping after ``iterations`` steps or
    after a step changing no parameter by more than ``tol``; returns the residual before its
    last step."""
    B, n, m = M.shape[0], qs.shape[0], Ms.shape[1]
    p = 6 if affine else 4
    f_keep = max(1, int(np.ceil(trim * n)))
    r_keep = max(1, int(np.ceil(coverage * m)))
    last = np.full(B, np.inf)
    rows = np.empty((n + m, p))
    ys = np.empty(n + m)
    d2 = np.empty(n)
    r2 = np.empty(m)
    sd = np.empty(n)
    sr = np.empty(m)
    for b in range(B):
        k = mods[b]
        ok, ck = origin[k], cells[k]
        for _ in range(iterations):
            a00, a01, a10, a11, t0, t1 = M[b, 0, 0], M[b, 0, 1], M[b, 1, 0], M[b, 1, 1], \
                t[b, 0], t[b, 1]
            for i in range(n):  # query -> model: the tangent line at the closest point
                px, py = qs[i, 0], qs[i, 1]
                e, cx, cy, nx, ny = closest(a00 * px + a01 * py + t0,
                                            a10 * px + a11 * py + t1, ok, step[k], ck, V,
                                            seg, seg2, window)
                d2[i] = e
                _tangent_row(rows, i, nx, ny, px, py, affine)
                ys[i] = nx * cx + ny * cy
            det = a00 * a11 - a01 * a10
            i00, i01, i10, i11 = a11 / det, -a01 / det, -a10 / det, a00 / det
            for j in range(m):  # model -> query: the mapped query tangent at its closest
                mx, my = Ms[b, j, 0] - t0, Ms[b, j, 1] - t1
                _, cx, cy, nx, ny = closest(i00 * mx + i01 * my, i10 * mx + i11 * my,
                                            originq, stepq, cellsq, Vq, segq, seg2q,
                                            windowq)
                ex = a00 * cx + a01 * cy + t0 - Ms[b, j, 0]
                ey = a10 * cx + a11 * cy + t1 - Ms[b, j, 1]
                r2[j] = ex * ex + ey * ey
                ux, uy = nx * i00 + ny * i10, nx * i01 + ny * i11  # M^-T n
                norm = max(np.sqrt(ux * ux + uy * uy), 1e-300)
                nx, ny = ux / norm, uy / norm
                _tangent_row(rows, n + j, nx, ny, cx, cy, affine)
                ys[n + j] = nx * Ms[b, j, 0] + ny * Ms[b, j, 1]
            sd[:] = d2
            sd.sort()
            sr[:] = r2
            sr.sort()
            last[b] = max(sd[:f_keep].mean(), sr[:r_keep].mean())
            H = np.zeros((p, p))
            g = np.zeros(p)
            for q in range(n + m):
                if (q < n and d2[q] <= sd[f_keep - 1]) or (q >= n and
                                                          r2[q - n] <= sr[r_keep - 1]):
                    for u in range(p):
                        g[u] += rows[q, u] * ys[q]
                        for v in range(u, p):
                            H[u, v] += rows[q, u] * rows[q, v]
            for u in range(p):  # the lower triangle by symmetry
                for v in range(u):
                    H[u, v] = H[v, u]
            mu = damping * np.trace(H)
            if affine:
                beta0 = np.array([a00, a01, a10, a11, t0, t1])
            else:
                beta0 = np.array([a00, a10, t0, t1])
            for u in range(p):
                H[u, u] += mu
                g[u] += mu * beta0[u]
            beta = np.linalg.solve(H, g)
            change = np.abs(beta - beta0).max()
            if affine:
                M[b, 0, 0], M[b, 0, 1], M[b, 1, 0], M[b, 1, 1] = beta[0], beta[1], \
                    beta[2], beta[3]
                t[b, 0], t[b, 1] = beta[4], beta[5]
            else:
                M[b, 0, 0], M[b, 0, 1], M[b, 1, 0], M[b, 1, 1] = beta[0], -beta[1], \
                    beta[1], beta[0]
                t[b, 0], t[b, 1] = beta[2], beta[3]
            if change <= tol:
                break
    return last


__all__ = ["closest", "icp", "nearest", "rotation_scores"]
