"""Mixers (FVABI front mixer, RVABI rear mixer): two streams, one exit, constant exit area.

Mass and energy are conserved; momentum reads
``pt_out f(lam_out) a_out = pt_a f(lam_a) a_a + pt_b f(lam_b) a_b + ps_b (a_out - a_a - a_b)``
(the part of the exit area not fed by an open inlet, e.g. a partly closed MSV, is a base
at the inner stream's static pressure). With a common inlet static pressure ``ps`` the
inlet side is ``ps a_out + w_a v_a + w_b v_b``. Stream ``a`` is the outer (bypass) stream,
stream ``b`` the inner one.
"""

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import (choked_static, choked_total, f_lam, impulse, pi_lam,
                                          static_pressure, total_from_static,
                                          total_pressure_from_impulse, velocity_at_static)


@njit(cache=True, error_model="numpy")
def mixed_stagnation(w_a, tt_a, far_a, w_b, tt_b, far_b):
    """Total temperature (K) and fuel-air ratio of the fully mixed stream."""
    far = gas.far_of_mixture(w_a, far_a, w_b, far_b)
    h_mix = (w_a * gas.h(tt_a, far_a) + w_b * gas.h(tt_b, far_b)) / (w_a + w_b)
    return gas.t_from_h(h_mix, far, 0.5 * (tt_a + tt_b)), far


@njit(cache=True, error_model="numpy")
def stream_static(w, pt, tt, far, a):
    """Static pressure (Pa) of a stream at a mixer inlet."""
    return static_pressure(w, pt, tt, a, gas.gamma(tt, far), gas.gas_constant(far))


@njit(cache=True, error_model="numpy")
def mix_forward(w_a, pt_a, tt_a, far_a, a_a, w_b, pt_b, tt_b, far_b, a_b, a_out):
    """Exit total pressure (Pa), total temperature (K) and far from the inlet states."""
    tt_out, far_out = mixed_stagnation(w_a, tt_a, far_a, w_b, tt_b, far_b)
    k_a, r_a = gas.gamma(tt_a, far_a), gas.gas_constant(far_a)
    k_b, r_b = gas.gamma(tt_b, far_b), gas.gas_constant(far_b)
    ps_b = static_pressure(w_b, pt_b, tt_b, a_b, k_b, r_b)
    imp = impulse(w_b, pt_b, tt_b, a_b, k_b, r_b) + ps_b * (a_out - a_a - a_b)
    if w_a > 0.0:
        imp += impulse(w_a, pt_a, tt_a, a_a, k_a, r_a)
    else:
        imp += ps_b * a_a
    k_o, r_o = gas.gamma(tt_out, far_out), gas.gas_constant(far_out)
    pt_out = total_pressure_from_impulse(imp, w_a + w_b, tt_out, a_out, k_o, r_o)
    return pt_out, tt_out, far_out


@njit(cache=True, error_model="numpy")
def exit_impulse(w, pt, tt, far, a):
    """Impulse (N) of the mixed exit stream at total pressure pt."""
    return impulse(w, pt, tt, a, gas.gamma(tt, far), gas.gas_constant(far))


@njit(cache=True, error_model="numpy")
def _momentum_gap(ps, w_a, tt_a, a_a, k_a, r_a, w_b, tt_b, a_b, k_b, r_b, a_out, target):
    """Inlet-side impulse at a common static pressure ps minus the exit impulse (N).

    Returns (gap N, d gap / d ps m^2); a stream with no flow drops out.
    """
    v_a, dv_a = velocity_at_static(w_a, tt_a, a_a, ps, k_a, r_a)
    v_b, dv_b = velocity_at_static(w_b, tt_b, a_b, ps, k_b, r_b)
    return (ps * a_out + w_a * v_a + w_b * v_b - target,
            a_out + w_a * dv_a + w_b * dv_b)


@njit(cache=True, error_model="numpy")
def mix_back_solve(w_a, tt_a, far_a, a_a, w_b, tt_b, far_b, a_b, pt_out, a_out, ps_guess):
    """Inlet total pressures from the exit total pressure (pressure ratio collaborative update).

    Finds the common inlet static pressure ``ps`` that satisfies momentum conservation for
    the given flows and exit total pressure (safeguarded Newton, relative tolerance 1e-13,
    between the static pressure at which an inlet would choke and the exit impulse over the
    exit area), then each stream's total pressure at ``ps``. When an inlet chokes before
    momentum balances, that inlet runs at Mach 1 with its own (higher) static pressure, its
    total pressure is the one its flow needs choked, and ``ps`` is the other stream's.
    Returns (pt_a, pt_b, ps, converged flag).
    """
    tt_out, far_out = mixed_stagnation(w_a, tt_a, far_a, w_b, tt_b, far_b)
    return mix_back_solve_mixed(w_a, tt_a, far_a, a_a, w_b, tt_b, far_b, a_b, pt_out, a_out,
                                ps_guess, tt_out, far_out)


@njit(cache=True, error_model="numpy")
def mix_back_solve_mixed(w_a, tt_a, far_a, a_a, w_b, tt_b, far_b, a_b, pt_out, a_out,
                         ps_guess, tt_out, far_out):
    """``mix_back_solve`` with the mixed stream's total temperature (K) and far given."""
    target = exit_impulse(w_a + w_b, pt_out, tt_out, far_out, a_out)
    k_a, r_a = gas.gamma(tt_a, far_a), gas.gas_constant(far_a)
    k_b, r_b = gas.gamma(tt_b, far_b), gas.gas_constant(far_b)
    cs_a, cs_b = choked_static(w_a, tt_a, a_a, k_a, r_a), choked_static(w_b, tt_b, a_b, k_b, r_b)
    hi = target / a_out
    lo = max(cs_a, cs_b)
    if _momentum_gap(lo, w_a, tt_a, a_a, k_a, r_a, w_b, tt_b, a_b, k_b, r_b, a_out,
                     target)[0] < 0.0:
        ps, ok = _two_stream_static(w_a, tt_a, a_a, k_a, r_a, w_b, tt_b, a_b, k_b, r_b,
                                    a_out, target, ps_guess, lo, hi)
        v_a, _ = velocity_at_static(w_a, tt_a, a_a, ps, k_a, r_a)
        v_b, _ = velocity_at_static(w_b, tt_b, a_b, ps, k_b, r_b)
        return (total_from_static(ps, v_a, tt_a, k_a, r_a),
                total_from_static(ps, v_b, tt_b, k_b, r_b), ps, ok)
    if cs_a >= cs_b:  # stream a chokes; b meets the mixer at ps
        pt_a = choked_total(w_a, tt_a, a_a, k_a, r_a)
        ps, ok = _beside_choked(w_b, tt_b, a_b, k_b, r_b, pt_a, a_a, k_a, a_out, target,
                                ps_guess, cs_b, hi)
        v_b, _ = velocity_at_static(w_b, tt_b, a_b, ps, k_b, r_b)
        return pt_a, total_from_static(ps, v_b, tt_b, k_b, r_b), ps, ok
    pt_b = choked_total(w_b, tt_b, a_b, k_b, r_b)
    ps, ok = _beside_choked(w_a, tt_a, a_a, k_a, r_a, pt_b, a_b, k_b, a_out, target, ps_guess,
                            cs_a, hi)
    v_a, _ = velocity_at_static(w_a, tt_a, a_a, ps, k_a, r_a)
    return total_from_static(ps, v_a, tt_a, k_a, r_a), pt_b, ps, ok


@njit(cache=True, error_model="numpy")
def _beside_choked(w, tt, a, k, r, pt_c, a_c, k_c, a_out, target, ps, lo, hi):
    """Static pressure of the stream beside a choked one (total pt_c in area a_c).

    Momentum with the choked stream's impulse ``pt_c a_c f(1)``; with no flow or no area
    beside it, the choked stream's own static ``pt_c pi(1)``. Returns (ps, converged flag).
    """
    if w <= 0.0 or a <= 0.0 or a_out <= a_c:
        return pt_c * pi_lam(1.0, k_c), 1.0
    return _two_stream_static(w, tt, a, k, r, 0.0, tt, a_c, k_c, r, a_out - a_c,
                              target - pt_c * a_c * f_lam(1.0, k_c), ps, lo, hi)


@njit(cache=True, error_model="numpy")
def _two_stream_static(w_a, tt_a, a_a, k_a, r_a, w_b, tt_b, a_b, k_b, r_b, a_out, target,
                       ps, lo, hi):
    """Common static pressure of two subsonic inlets that balances momentum (Newton, 1e-13).

    ``ps a_out + w_a v_a(ps) + w_b v_b(ps) = target`` in (lo, hi); a stream with no flow
    drops out. Returns (ps, converged flag).
    """
    if not lo < ps < hi:
        ps = 0.5 * (lo + hi)
    for _ in range(60):
        g, dg = _momentum_gap(ps, w_a, tt_a, a_a, k_a, r_a, w_b, tt_b, a_b, k_b, r_b, a_out,
                              target)
        if g > 0.0:
            hi = ps
        else:
            lo = ps
        ps_new = ps - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not (lo < ps_new < hi):
            ps_new = 0.5 * (lo + hi)
        if abs(ps_new - ps) <= 1e-13 * ps:
            return ps_new, 1.0
        ps = ps_new
    return ps, 0.0
