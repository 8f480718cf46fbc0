"""Convergent nozzle with variable throat area A8: flow, choking and gross thrust."""
import math

from numba import njit

from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import flow_constant, lam_from_pi, pi_lam, q_lam


@njit(cache=True, error_model="numpy")
def convergent_nozzle(pt, tt, far, a8, p0, cd, cv):
    """Flow (kg/s), gross thrust (N), throat static pressure (Pa), choked flag (1.0/0.0).

    Choked when p0/pt is below the critical ratio; gross thrust m V8 + A8 (P8 - P0) with V8
    scaled by the velocity coefficient cv, flow by the discharge coefficient cd.
    """
    r = gas.gas_constant(far)
    k = gas.gamma(tt, far)
    ratio = p0 / pt
    lam = lam_from_pi(ratio, k)
    choked = 1.0 if lam >= 1.0 else 0.0
    p8 = pt * pi_lam(lam, k) if choked > 0.5 else p0
    w = cd * flow_constant(k, r) * pt * a8 * q_lam(lam, k) / math.sqrt(tt)
    v8 = cv * lam * math.sqrt(2.0 * k / (k + 1.0) * r * tt)
    return w, w * v8 + a8 * (p8 - p0), p8, choked
