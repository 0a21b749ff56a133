"""numba kernels of :mod:`bracketalg.scan`.

Imported only where numba is installed; each kernel is the loop form of a numpy function
(:func:`bracketalg.scan.normals.smallest_eigen` and :func:`bracketalg.scan.segment.grow`),
tested to agree with it.  Module-level functions, so that ``cache=True`` keeps the compiled
code on disk across processes.
"""

import numba
import numpy as np


@numba.njit(cache=True)
def smallest_eigen(cov6):
    """Smallest eigenvalue and unit eigenvector of each row (a00 a11 a22 a01 a02 a12)."""
    n = cov6.shape[0]
    lam = np.empty(n)
    vec = np.empty((n, 3))
    for i in range(n):
        a00, a11, a22, a01, a02, a12 = (cov6[i, 0], cov6[i, 1], cov6[i, 2], cov6[i, 3],
                                        cov6[i, 4], cov6[i, 5])
        q = (a00 + a11 + a22) / 3.0
        p1 = a01 * a01 + a02 * a02 + a12 * a12
        b00, b11, b22 = a00 - q, a11 - q, a22 - q
        p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * p1) / 6.0)
        if not p > 0:  # isotropic, zero or NaN
            lam[i] = q
            vec[i, 0], vec[i, 1], vec[i, 2] = 0.0, 0.0, 1.0
            if not np.isfinite(q):
                vec[i, 0], vec[i, 1], vec[i, 2] = np.nan, np.nan, np.nan
            continue
        det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
               + a02 * (a01 * a12 - b11 * a02)) / p**3
        r = min(max(det / 2.0, -1.0), 1.0)
        phi = np.arccos(r) / 3.0
        ev = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
        lam[i] = ev
        m00, m11, m22 = a00 - ev, a11 - ev, a22 - ev
        # cross products of the rows of A - ev I; the longest is the eigenvector
        c0 = (a01 * a12 - a02 * m11, a02 * a01 - m00 * a12, m00 * m11 - a01 * a01)
        c1 = (a01 * m22 - a02 * a12, a02 * a02 - m00 * m22, m00 * a12 - a01 * a02)
        c2 = (m11 * m22 - a12 * a12, a12 * a02 - a01 * m22, a01 * a12 - m11 * a02)
        best, bx, by, bz = -1.0, 0.0, 0.0, 1.0
        for cx, cy, cz in (c0, c1, c2):
            nn = cx * cx + cy * cy + cz * cz
            if nn > best:
                best, bx, by, bz = nn, cx, cy, cz
        s = np.sqrt(best)
        vec[i, 0], vec[i, 1], vec[i, 2] = bx / s, by / s, bz / s
    return lam, vec


@numba.njit(cache=True)
def grow(points, valid, labels, normals, offsets, tol, steps):
    """Grid region growth: see :func:`bracketalg.scan.segment.grow`."""
    h, w = labels.shape
    lab = labels.copy()
    new = lab.copy()
    for _ in range(steps):
        changed = 0
        for r in range(h):
            for c in range(w):
                if lab[r, c] >= 0 or not valid[r, c]:
                    continue
                best_d, best_l = np.inf, -1
                for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
                    rr, cc = r + dr, c + dc
                    if rr < 0 or rr >= h or cc < 0 or cc >= w:
                        continue
                    k = lab[rr, cc]
                    if k < 0:
                        continue
                    d = abs(points[r, c, 0] * normals[k, 0] + points[r, c, 1] * normals[k, 1]
                            + points[r, c, 2] * normals[k, 2] + offsets[k])
                    if d < tol[k] and d < best_d:
                        best_d, best_l = d, k
                if best_l >= 0:
                    new[r, c] = best_l
                    changed += 1
        if changed == 0:
            break
        lab[:, :] = new
    return lab
