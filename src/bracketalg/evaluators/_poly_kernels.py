"""numba kernel of :meth:`bracketalg.evaluators.fitting.ImplicitPolynomial.value_and_gradient`
for plane curves (private; imported only where numba is installed).

The loop form of the numpy evaluation there, tested to agree with it: nested Horner
schemes, with no power tables, so that the many small evaluations of a pose refinement (a
few hundred points each) cost microseconds instead of numpy's per-call set-up.  A
module-level function, so that ``cache=True`` keeps the compiled code on disk.
"""

import numba
import numpy as np

__all__ = ["grid_value_gradient"]


@numba.njit(cache=True)
def grid_value_gradient(C, pts):
    """``f = sum_ij C[i, j] x^i y^j`` (zero for ``i + j > n``) and its gradient at each
    point: values (N,) and gradients (N, 2)."""
    n = C.shape[0] - 1
    N = pts.shape[0]
    value = np.empty(N)
    grad = np.empty((N, 2))
    for p in range(N):
        x, y = pts[p, 0], pts[p, 1]
        v, gx, gy = 0.0, 0.0, 0.0
        for j in range(n, -1, -1):  # Horner in y over q_j(x) = sum_i C[i, j] x^i
            q, dq = 0.0, 0.0
            for i in range(n - j, -1, -1):  # Horner in x, with the derivative
                dq = dq * x + q
                q = q * x + C[i, j]
            gy = gy * y + v
            v = v * y + q
            gx = gx * y + dq
        value[p] = v
        grad[p, 0] = gx
        grad[p, 1] = gy
    return value, grad
