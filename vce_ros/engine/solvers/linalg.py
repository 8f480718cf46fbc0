"""Small dense linear solve for the Newton steps (no LAPACK dependency inside numba)."""
import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def lu_solve(a, b, n):
    """Solve a[:n,:n] x = b[:n] by Gaussian elimination with partial pivoting.

    Works on copies; returns x, all NaN when the matrix is singular to working precision.
    """
    m = a[:n, :n].copy()
    x = b[:n].copy()
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(m[i, j]))
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(m[i, c]) > abs(m[p, c]):
                p = i
        if not abs(m[p, c]) > 1e-14 * scale:
            return np.full(n, np.nan)
        if p != c:
            for j in range(n):
                m[c, j], m[p, j] = m[p, j], m[c, j]
            x[c], x[p] = x[p], x[c]
        for i in range(c + 1, n):
            f = m[i, c] / m[c, c]
            for j in range(c, n):
                m[i, j] -= f * m[c, j]
            x[i] -= f * x[c]
    for c in range(n - 1, -1, -1):
        s = x[c]
        for j in range(c + 1, n):
            s -= m[c, j] * x[j]
        x[c] = s / m[c, c]
    return x
