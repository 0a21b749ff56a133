"""numba kernels of :mod:`bracketalg.scan`.

Imported only where numba is installed; each kernel is the loop form of a numpy function
that runs without numba (eigenpairs and orientation in :mod:`~bracketalg.scan.normals`,
window moments and scan steps in :mod:`~bracketalg.scan.smooth`, incidence, connectivity,
nearest centres, erosion and growth in :mod:`~bracketalg.scan.segment`, per-label scatter in
:mod:`~bracketalg.scan.planes`), tested to agree with it.  Module-level functions, so that
``cache=True`` keeps the compiled code on disk across processes.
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


@numba.njit(cache=True)
def _row_sums(points, valid, origin, half, r, line, v, out):
    """Window sums along row ``r`` of the 10 moments (1, x, y, z, xx, yy, zz, xy, xz, yz)."""
    w = valid.shape[1]
    for k in range(10):
        line[0, k] = 0.0
    for c in range(w):
        for k in range(10):
            v[k] = 0.0
        if valid[r, c]:
            x = points[r, c, 0] - origin[0]
            y = points[r, c, 1] - origin[1]
            z = points[r, c, 2] - origin[2]
            v[0], v[1], v[2], v[3] = 1.0, x, y, z
            v[4], v[5], v[6] = x * x, y * y, z * z
            v[7], v[8], v[9] = x * y, x * z, y * z
        for k in range(10):
            line[c + 1, k] = line[c, k] + v[k]
    for c in range(w):
        lo = max(c - half, 0)
        hi = min(c + half + 1, w)
        for k in range(10):
            out[c, k] = line[hi, k] - line[lo, k]


@numba.njit(cache=True)
def window_moments(points, valid, half):
    """Box sums of a (2h+1)² window: see :func:`bracketalg.scan.smooth.local_fit` (the
    numpy form, ``uniform_filter``).  Returns the origin (the mean return, about which the
    moments are taken), count (H × W), mean (H × W × 3) and covariance (H × W × 6, NaN where
    no return)."""
    h, w = valid.shape
    origin = np.zeros(3)
    total = 0
    for r in range(h):
        for c in range(w):
            if valid[r, c]:
                total += 1
                for k in range(3):
                    origin[k] += points[r, c, k]
    for k in range(3):
        origin[k] /= max(total, 1)
    ring = 2 * half + 2  # row sums of rows r - half - 1 .. r + half
    rows = np.zeros((ring, w, 10))
    line = np.zeros((w + 1, 10))
    v = np.zeros(10)
    count = np.zeros((h, w))
    mean = np.empty((h, w, 3))
    cov = np.empty((h, w, 6))
    acc = np.zeros((w, 10))  # sums over rows r - half .. r + half
    for r in range(min(half, h)):
        _row_sums(points, valid, origin, half, r, line, v, rows[r % ring])
        for c in range(w):
            for k in range(10):
                acc[c, k] += rows[r % ring, c, k]
    for r in range(h):
        if r + half < h:
            slot = (r + half) % ring
            _row_sums(points, valid, origin, half, r + half, line, v, rows[slot])
            for c in range(w):
                for k in range(10):
                    acc[c, k] += rows[slot, c, k]
        if r - half - 1 >= 0:
            slot = (r - half - 1) % ring
            for c in range(w):
                for k in range(10):
                    acc[c, k] -= rows[slot, c, k]
        for c in range(w):
            n = np.rint(acc[c, 0])
            count[r, c] = n
            m = max(n, 1.0)
            mx, my, mz = acc[c, 1] / m, acc[c, 2] / m, acc[c, 3] / m
            mean[r, c, 0], mean[r, c, 1], mean[r, c, 2] = mx, my, mz
            if valid[r, c]:
                cov[r, c, 0] = acc[c, 4] / m - mx * mx
                cov[r, c, 1] = acc[c, 5] / m - my * my
                cov[r, c, 2] = acc[c, 6] / m - mz * mz
                cov[r, c, 3] = acc[c, 7] / m - mx * my
                cov[r, c, 4] = acc[c, 8] / m - mx * mz
                cov[r, c, 5] = acc[c, 9] / m - my * mz
            else:
                for k in range(6):
                    cov[r, c, k] = np.nan
    return origin, count, mean, cov


@numba.njit(cache=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def grid_components(points, normals, nodes, cluster, cos_t, jump, min_size):
    """Grid connectivity of :func:`bracketalg.scan.segment.segment` by union–find: 4-neighbours
    both in ``nodes`` join when their clusters are equal, their normals agree (dot ≥ ``cos_t``)
    and the step between them along the first one's normal is below ``jump``.  Components of
    ≥ ``min_size`` readings are labelled 0.. in the order of their first reading (row-major),
    the rest −1 — the labels of the numpy form (``connected_components``)."""
    h, w = nodes.shape
    parent = np.arange(h * w)
    for r in range(h):
        for c in range(w):
            if not nodes[r, c]:
                continue
            for rr, cc in ((r, c + 1), (r + 1, c)):
                if rr >= h or cc >= w or not nodes[rr, cc]:
                    continue
                if cluster[r, c] != cluster[rr, cc]:
                    continue
                dot = (normals[r, c, 0] * normals[rr, cc, 0] + normals[r, c, 1] * normals[rr, cc, 1]
                       + normals[r, c, 2] * normals[rr, cc, 2])
                if not dot >= cos_t:
                    continue
                gap = abs((points[rr, cc, 0] - points[r, c, 0]) * normals[r, c, 0]
                          + (points[rr, cc, 1] - points[r, c, 1]) * normals[r, c, 1]
                          + (points[rr, cc, 2] - points[r, c, 2]) * normals[r, c, 2])
                if not gap < jump:
                    continue
                a = _root(parent, r * w + c)
                b = _root(parent, rr * w + cc)
                if a != b:
                    if a < b:
                        parent[b] = a
                    else:
                        parent[a] = b
    size = np.zeros(h * w, dtype=np.int64)
    for i in range(h * w):
        if nodes[i // w, i % w]:
            size[_root(parent, i)] += 1
    label = np.full(h * w, -1, dtype=np.int64)
    out = np.full((h, w), -1, dtype=np.int64)
    k = 0
    for i in range(h * w):
        if not nodes[i // w, i % w]:
            continue
        root = _root(parent, i)
        if size[root] < min_size:
            continue
        if label[root] < 0:
            label[root] = k
            k += 1
        out[i // w, i % w] = label[root]
    return out


@numba.njit(cache=True)
def incidence(points, normals):
    """|normal · beam| of every reading (NaN where no return)."""
    h, w = normals.shape[:2]
    out = np.empty((h, w))
    for r in range(h):
        for c in range(w):
            x, y, z = points[r, c, 0], points[r, c, 1], points[r, c, 2]
            t = np.sqrt(x * x + y * y + z * z)
            out[r, c] = abs(x * normals[r, c, 0] + y * normals[r, c, 1]
                            + z * normals[r, c, 2]) / t
    return out


@numba.njit(cache=True)
def face_sensor(normals, means, lam):
    """Flip the unit normals (N × 3, in place) to face the sensor at the origin (n · mean ≤ 0)
    and return the rms residuals √max(λ, 0): see :func:`bracketalg.scan.normals.local_normals`."""
    n = normals.shape[0]
    rms = np.empty(n)
    for i in range(n):
        d = normals[i, 0] * means[i, 0] + normals[i, 1] * means[i, 1] + normals[i, 2] * means[i, 2]
        if d > 0:
            for k in range(3):
                normals[i, k] = -normals[i, k]
        rms[i] = np.sqrt(max(lam[i], 0.0)) if lam[i] == lam[i] else np.nan
    return rms


@numba.njit(cache=True)
def nearest_centre(normals, pool, centres):
    """For each reading ``pool[i]`` (a flat index into the N × 3 ``normals``): the centre of
    largest dot product and that dot product (the first on ties, as ``argmax``)."""
    m = len(pool)
    best = np.zeros(m, dtype=np.int64)
    dot = np.empty(m)
    for i in range(m):
        j = pool[i]
        top = -np.inf
        for k in range(centres.shape[0]):
            d = (normals[j, 0] * centres[k, 0] + normals[j, 1] * centres[k, 1]
                 + normals[j, 2] * centres[k, 2])
            if d > top:
                top, best[i] = d, k
        dot[i] = top
    return best, dot


@numba.njit(cache=True)
def eroded(labels, radius):
    """``labels`` where every reading up to ``radius`` along rows and columns has the same
    label, else −1: see :func:`bracketalg.scan.segment._eroded`."""
    h, w = labels.shape
    out = labels.copy()
    for r in range(h):
        for c in range(w):
            lab = labels[r, c]
            keep = True
            for s in range(1, radius + 1):
                if (r - s < 0 or labels[r - s, c] != lab or r + s >= h
                        or labels[r + s, c] != lab or c - s < 0 or labels[r, c - s] != lab
                        or c + s >= w or labels[r, c + s] != lab):
                    keep = False
                    break
            if not keep:
                out[r, c] = -1
    return out


@numba.njit(cache=True)
def scan_steps(points):
    """Second differences of range along the scan lines and the distances between row and
    column neighbours, each over the readings where they are finite (flat arrays): the
    inputs of :func:`bracketalg.scan.smooth.choose_half`."""
    h, w = points.shape[:2]
    rng = np.empty((h, w))
    for r in range(h):
        for c in range(w):
            rng[r, c] = np.sqrt(points[r, c, 0] ** 2 + points[r, c, 1] ** 2
                                + points[r, c, 2] ** 2)
    d2 = np.empty(h * max(w - 2, 0))
    n2 = 0
    for r in range(h):
        for c in range(1, w - 1):
            v = rng[r, c + 1] - 2 * rng[r, c] + rng[r, c - 1]
            if np.isfinite(v):
                d2[n2] = v
                n2 += 1
    down = np.empty(max(h - 1, 0) * w)
    nd = 0
    for r in range(h - 1):
        for c in range(w):
            v = np.sqrt((points[r + 1, c, 0] - points[r, c, 0]) ** 2
                        + (points[r + 1, c, 1] - points[r, c, 1]) ** 2
                        + (points[r + 1, c, 2] - points[r, c, 2]) ** 2)
            if np.isfinite(v):
                down[nd] = v
                nd += 1
    across = np.empty(h * max(w - 1, 0))
    na = 0
    for r in range(h):
        for c in range(w - 1):
            v = np.sqrt((points[r, c + 1, 0] - points[r, c, 0]) ** 2
                        + (points[r, c + 1, 1] - points[r, c, 1]) ** 2
                        + (points[r, c + 1, 2] - points[r, c, 2]) ** 2)
            if np.isfinite(v):
                across[na] = v
                na += 1
    return d2[:n2], down[:nd], across[:na]


@numba.njit(cache=True)
def label_scatter(points, labels, k):
    """Per label 0..k-1 of the N × 3 ``points``: count, centroid and scatter about it (two
    passes, summed in the order of the points as ``np.bincount``): see
    :func:`bracketalg.scan.planes.fit_planes`."""
    counts = np.zeros(k)
    cent = np.zeros((k, 3))
    for i in range(points.shape[0]):
        lab = labels[i]
        if lab < 0 or lab >= k:
            continue
        counts[lab] += 1.0
        for a in range(3):
            cent[lab, a] += points[i, a]
    for j in range(k):
        for a in range(3):
            cent[j, a] /= max(counts[j], 1.0)
    scat = np.zeros((k, 3, 3))
    for i in range(points.shape[0]):
        lab = labels[i]
        if lab < 0 or lab >= k:
            continue
        d0 = points[i, 0] - cent[lab, 0]
        d1 = points[i, 1] - cent[lab, 1]
        d2 = points[i, 2] - cent[lab, 2]
        scat[lab, 0, 0] += d0 * d0
        scat[lab, 0, 1] += d0 * d1
        scat[lab, 0, 2] += d0 * d2
        scat[lab, 1, 1] += d1 * d1
        scat[lab, 1, 2] += d1 * d2
        scat[lab, 2, 2] += d2 * d2
    for j in range(k):
        scat[j, 1, 0], scat[j, 2, 0], scat[j, 2, 1] = scat[j, 0, 1], scat[j, 0, 2], scat[j, 1, 2]
    return counts, cent, scat
