"""Independent oracles for the adjustment tests: the tests' own constraint residuals, a
plain bundle adjustment (scipy rotations, finite-difference Jacobian), a similarity fit."""

from __future__ import annotations

import numpy as np
import scipy.optimize
from scipy.spatial.transform import Rotation

from bracketalg.geometry.config import Configuration

#: A small constrained scene: two perpendicular frontages F, S meeting along the edge l,
#: a roof line m on F parallel to l, a window line w on S parallel to the ground line g.
CORNER = Configuration.build(
    3,
    [(f"p{i}", "point") for i in range(9)]
    + [("F", "plane"), ("S", "plane"), ("l", "line"), ("m", "line"), ("g", "line"),
       ("w", "line")],
    [("on", p, "F") for p in ("p0", "p1", "p2", "p3", "p4")]
    + [("on", p, "S") for p in ("p2", "p3", "p5", "p6", "p7", "p8")]
    + [("on", "p2", "l"), ("on", "p3", "l"), ("on", "p0", "m"), ("on", "p1", "m"),
       ("on", "p3", "g"), ("on", "p5", "g"), ("on", "p6", "w"), ("on", "p7", "w"),
       ("perpendicular", "F", "S"), ("parallel", "l", "m"), ("parallel", "g", "w")],
)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def own_residuals(config: Configuration, points, planes, lines) -> dict[str, float]:
    """Every constraint's residual, computed from the output's plain geometry (plane
    ``[a, b, c, d]``, line point + direction) without the adjuster's code."""
    out = {}
    for c in config.normalized.constraints:
        kinds = tuple(config.normalized.kind_of(a) for a in c.args)
        key = f"{c.kind} {' '.join(c.args)}"
        if c.kind == "on" and kinds == ("point", "plane"):
            a, b, cc, d = planes[c.args[1]]
            n = np.array([a, b, cc])
            out[key] = abs(n @ points[c.args[0]] + d) / np.linalg.norm(n)
        elif c.kind == "on" and kinds == ("point", "line"):
            p, u = lines[c.args[1]]
            out[key] = np.linalg.norm(np.cross(np.asarray(points[c.args[0]]) - p, _unit(u)))
        elif c.kind == "on" and kinds == ("line", "plane"):
            p, u = lines[c.args[0]]
            a, b, cc, d = planes[c.args[1]]
            n = np.array([a, b, cc])
            out[key] = max(abs(n @ _unit(u)), abs(n @ p + d)) / np.linalg.norm(n)
        else:
            def direction(name):
                if config.normalized.kind_of(name) == "plane":
                    return _unit(planes[name][:3])
                return _unit(lines[name][1])
            u, v = direction(c.args[0]), direction(c.args[1])
            if c.kind == "parallel" and kinds[0] == kinds[1]:
                out[key] = np.linalg.norm(np.cross(u, v))
            elif c.kind == "perpendicular" and kinds[0] == kinds[1]:
                out[key] = abs(u @ v)
            else:
                raise AssertionError(f"oracle has no residual for {key}")
    return out


def aligned_error(estimate: dict, truth: dict) -> float:
    """RMS distance after the best similarity (Horn's quaternion method, an algorithm
    different from the adjuster's SVD one)."""
    names = sorted(truth)
    A = np.array([estimate[n] for n in names], dtype=float)
    B = np.array([truth[n] for n in names], dtype=float)
    a, b = A - A.mean(0), B - B.mean(0)
    S = a.T @ b
    N = np.array([
        [S[0, 0] + S[1, 1] + S[2, 2], S[1, 2] - S[2, 1], S[2, 0] - S[0, 2], S[0, 1] - S[1, 0]],
        [S[1, 2] - S[2, 1], S[0, 0] - S[1, 1] - S[2, 2], S[0, 1] + S[1, 0], S[2, 0] + S[0, 2]],
        [S[2, 0] - S[0, 2], S[0, 1] + S[1, 0], -S[0, 0] + S[1, 1] - S[2, 2], S[1, 2] + S[2, 1]],
        [S[0, 1] - S[1, 0], S[2, 0] + S[0, 2], S[1, 2] + S[2, 1], -S[0, 0] - S[1, 1] + S[2, 2]],
    ])
    q = np.linalg.eigh(N)[1][:, -1]
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    ra = a @ R.T
    s = (ra * b).sum() / (ra * ra).sum()
    return float(np.sqrt(((s * ra - b) ** 2).sum(axis=1).mean()))


def plain_bundle_adjustment(obs, names):
    """A textbook bundle adjustment: camera 0 held, the scale by camera 1's centre's largest
    coordinate relative to camera 0, rotations as scipy rotation vectors, points by linear
    triangulation, scipy's 2-point finite differences.  Returns the points."""
    cams = obs.cameras
    P0 = []
    for name in names:
        rows = []
        for im in obs.images:
            if name in im.points:
                c = cams[im.camera]
                P = c.K @ np.hstack([c.R, c.t[:, None]])
                u, v = im.points[name]
                rows += [u * P[2] - P[0], v * P[2] - P[1]]
        h = np.linalg.svd(np.array(rows))[2][-1]
        P0.append(h[:3] / h[3])
    C = [-c.R.T @ c.t for c in cams]
    j = int(np.argmax(np.abs(C[1] - C[0])))
    fixed_value = C[1][j]
    x0 = [np.array(P0).ravel()]
    for k in range(1, len(cams)):
        x0.append(Rotation.from_matrix(cams[k].R).as_rotvec())
        x0.append(np.delete(C[k], j) if k == 1 else C[k])
    x0 = np.concatenate(x0)
    index = {n: i for i, n in enumerate(names)}
    npts = 3 * len(names)

    def unpack(x):
        X = x[:npts].reshape(-1, 3)
        Rs, Cs = [cams[0].R], [C[0]]
        pos = npts
        for k in range(1, len(cams)):
            Rs.append(Rotation.from_rotvec(x[pos:pos + 3]).as_matrix())
            pos += 3
            if k == 1:
                c = np.insert(x[pos:pos + 2], j, fixed_value)
                pos += 2
            else:
                c = x[pos:pos + 3]
                pos += 3
            Cs.append(c)
        return X, Rs, Cs

    def fun(x):
        X, Rs, Cs = unpack(x)
        out = []
        for im in obs.images:
            K, R, Cc = cams[im.camera].K, Rs[im.camera], Cs[im.camera]
            for name, uv in im.points.items():
                p = K @ (R @ (X[index[name]] - Cc))
                out.append(p[:2] / p[2] - uv)
        return np.concatenate(out) / obs.sigma

    sol = scipy.optimize.least_squares(fun, x0, method="trf", xtol=1e-14, ftol=1e-14,
                                       gtol=1e-14, max_nfev=200)
    X = unpack(sol.x)[0]
    return {n: X[index[n]] for n in names}, float(np.sqrt(np.mean(
        fun(sol.x).reshape(-1, 2) ** 2 @ [1, 1])) * obs.sigma)
