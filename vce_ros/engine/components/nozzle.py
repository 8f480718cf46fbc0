"""Nozzle with variable throat area A8 and exit-to-throat area ratio A9/A8.

A9/A8 = 1 is the convergent nozzle (``convergent_nozzle``). Above 1 (``cd_nozzle``), with
the constant k of the total state:

- unchoked while p0 is above the exit static at which a subsonic diverging flow just chokes
  the throat: exit static p0, flow set by A9;
- choked otherwise: throat at lambda 1; supersonic exit from the area ratio, over-expanded
  (P9 < P0) or under-expanded (P9 > P0); when p0 is above the static behind a normal shock
  at the exit, the shock stands inside the divergent part and the exit is subsonic at p0
  (flow separation is not modelled).

Gross thrust ``m V9 + A9 (P9 - P0)``, V9 scaled by the velocity coefficient cv, flow by the
discharge coefficient cd. ``ideal_velocity`` is the velocity of full isentropic expansion to
p0, the reference of the gross thrust coefficient Cfg = Fg / (m V_ideal).
"""
import math

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import flow_constant, lam_from_pi, lam_from_q, pi_lam, q_lam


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


@njit(cache=True, error_model="numpy")
def supersonic_lam(qv, k):
    """Supersonic lambda (1 .. sqrt((k+1)/(k-1))) with q(lambda) = qv (0 < qv <= 1)."""
    lo, hi = 1.0, math.sqrt((k + 1.0) / (k - 1.0))
    lam = 1.0 + 0.5 * (hi - 1.0) * math.sqrt(1.0 - qv)
    for _ in range(60):
        f = q_lam(lam, k) - qv  # q falls with lambda above 1
        if f > 0.0:
            lo = lam
        else:
            hi = lam
        base = 1.0 - (k - 1.0) / (k + 1.0) * lam * lam
        dq = q_lam(lam, k) * (1.0 / lam - 2.0 / (k + 1.0) * lam / base)
        new = lam - f / dq if dq < 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if abs(new - lam) < 1e-14:
            return new
        lam = new
    return lam


@njit(cache=True, error_model="numpy")
def _lam_shocked_exit(w, pt, tt, a9, p0, k, r):
    """Subsonic exit lambda behind a shock in the divergent part, exit static p0 (Pa).

    ``w = K pt9 A9 q / sqrt(tt)`` with ``pt9 = p0 / pi``: ``q / pi = c lam / (1 - b lam^2)``
    equals ``y = w sqrt(tt) / (K A9 p0)``, a quadratic in lambda.
    """
    c = ((k + 1.0) / 2.0) ** (1.0 / (k - 1.0))
    b = (k - 1.0) / (k + 1.0)
    y = w * math.sqrt(tt) / (flow_constant(k, r) * a9 * p0)
    return (math.sqrt(c * c + 4.0 * b * y * y) - c) / (2.0 * b * y)


@njit(cache=True, error_model="numpy")
def cd_nozzle(pt, tt, far, a8, area_ratio, p0, cd, cv):
    """Flow (kg/s), gross thrust (N), exit static pressure (Pa), choked flag (1.0/0.0).

    ``area_ratio`` = A9/A8; at 1 or below the convergent nozzle of the same A8.
    """
    if area_ratio <= 1.0:
        return convergent_nozzle(pt, tt, far, a8, p0, cd, cv)
    r, k = gas.gas_constant(far), gas.gamma(tt, far)
    a9, con = a8 * area_ratio, flow_constant(k, r) * pt / math.sqrt(tt)
    v_cr = math.sqrt(2.0 * k / (k + 1.0) * r * tt)
    if p0 >= pt * pi_lam(lam_from_q(1.0 / area_ratio, k), k):  # subsonic throughout
        lam9 = lam_from_pi(p0 / pt, k)
        w = cd * con * a9 * q_lam(lam9, k)
        return w, w * cv * lam9 * v_cr, p0, 0.0
    w = cd * con * a8
    lam9 = supersonic_lam(1.0 / area_ratio, k)
    p9 = pt * pi_lam(lam9, k)
    mach2 = 2.0 / (k + 1.0) * lam9 * lam9 / (1.0 - (k - 1.0) / (k + 1.0) * lam9 * lam9)
    if p0 > p9 * (2.0 * k * mach2 - (k - 1.0)) / (k + 1.0):  # shock inside the nozzle
        lam9 = _lam_shocked_exit(w / cd, pt, tt, a9, p0, k, r)
        p9 = p0
    return w, w * cv * lam9 * v_cr + a9 * (p9 - p0), p9, 1.0


@njit(cache=True, error_model="numpy")
def ideal_velocity(pt, tt, far, p0):
    """Velocity (m/s) of full isentropic expansion from (pt Pa, tt K) to p0 at constant k."""
    r, k = gas.gas_constant(far), gas.gamma(tt, far)
    return math.sqrt(max(2.0 * k / (k - 1.0) * r * tt * (1.0 - (p0 / pt) ** ((k - 1.0) / k)),
                         0.0))
