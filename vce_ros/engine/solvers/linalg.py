"""Small dense linear algebra of the Newton solvers (no LAPACK dependency inside numba).

``lu_solve`` for the steps, ``max_abs`` for the residual norm, ``broyden_update`` for the
Jacobian between evaluations; shared by CLM_NR and CLM_ImV's loop.
"""
import math

import numpy as np

from vce_ros.engine.jit import njit


@njit(cache=True, error_model="numpy")
def lu_solve(a, b, n):
    """Solve a[:n,:n] x = b[:n] by Gaussian elimination with partial pivoting.

    Works on copies; returns x, all NaN when the matrix is singular to working precision.
    """
    m = a[:n, :n].copy()
    x = b[:n].copy()
    if not solve_in_place(m, x, n):
        x[:] = np.nan
    return x


@njit(cache=True, error_model="numpy")
def solve_in_place(m, x, n):
    """Solve m[:n,:n] y = x[:n] in place (no allocation): y into x, m overwritten.

    Gaussian elimination with partial pivoting; False (x undefined) when m is singular to
    working precision.
    """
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
            return False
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
    return True


@njit(cache=True, error_model="numpy")
def max_abs(r, n):
    """Largest |r[i]| of the first n entries; inf if one is not finite."""
    m = 0.0
    for i in range(n):
        if not math.isfinite(r[i]):
            return np.inf
        m = max(m, abs(r[i]))
    return m


@njit(cache=True, error_model="numpy")
def broyden_update(jac, dr, s, n):
    """Broyden rank-one update of jac[:n, :n] with residual change dr over the step s."""
    ss = 0.0
    for j in range(n):
        ss += s[j] * s[j]
    for i in range(n):
        js = 0.0
        for j in range(n):
            js += jac[i, j] * s[j]
        c = (dr[i] - js) / ss
        for j in range(n):
            jac[i, j] += c * s[j]
