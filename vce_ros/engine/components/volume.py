"""Fixed control volume (paper Eqs. 1-6): mass and energy storage of an ideal gas.

``M = P V / (R T)``, ``u = h - R T``; with inflow ``m_in`` at enthalpy ``h_in``, heat added
``q_add`` (W, fuel energy ``m_f (eta_C Hf + h_f)`` in the combustor), fuel mass ``m_f`` and
outflow ``m_out`` at the volume's own state:

    dT/dt = R T / (P V cv) [m_in h_in + q_add - m_out h - u (m_in + m_f - m_out)]
    dP/dt = R T / V (m_in + m_f - m_out) + P / T dT/dt

``cv = du/dT = cp - R`` is taken analytically (the paper's psi_h, there by central difference).
"""

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas


@njit(cache=True, error_model="numpy")
def volume_rates(p, t, far, vol, m_in, h_in, m_f, q_add, m_out):
    """Return (dP/dt Pa/s, dT/dt K/s) of a volume of size vol (m^3) at (p Pa, t K)."""
    r = gas.gas_constant(far)
    hv = gas.h(t, far)
    cv = gas.cp(t, far) - r
    u = hv - r * t
    dm = m_in + m_f - m_out
    dt_dt = r * t / (p * vol * cv) * (m_in * h_in + q_add - m_out * hv - u * dm)
    dp_dt = r * t / vol * dm + p / t * dt_dt
    return dp_dt, dt_dt


@njit(cache=True, error_model="numpy")
def relaxation_rates(p, t, far, vol, m_in, m_out):
    """Inverse time constants (1/s) of a volume's pressure and temperature modes.

    With a choked-like outflow (``d m_out / d P = m_out / P``) the pressure mode relaxes at
    ``1 / tau_p = gamma m_out / M`` and, with the inflow enthalpy fixed, the temperature
    mode at ``1 / tau_t = (m_in + m_out R / cv) / M``; ``M = P V / (R T)``.
    """
    r = gas.gas_constant(far)
    cv = gas.cp(t, far) - r
    mass = p * vol / (r * t)
    m_in, m_out = max(m_in, 0.0), max(m_out, 0.0)
    return (1.0 + r / cv) * m_out / mass, (m_in + m_out * r / cv) / mass


@njit(cache=True, error_model="numpy", inline="always")
def relaxed(value, rate, k, dt):
    """Linearly implicit Euler of one state with the diagonal Jacobian -k (1/s)."""
    return value + dt * rate / (1.0 + dt * k)


@njit(cache=True, error_model="numpy")
def semi_implicit_step(p, t, far, vol, m_in, m_out, rates, dt):
    """(P, T) after dt by linearly implicit Euler with the diagonal Jacobian above.

    ``x + dt f / (1 + dt / tau)``: first order like explicit Euler, the same steady state,
    and stable and free of step-to-step oscillation however fast the volume is.
    """
    k_p, k_t = relaxation_rates(p, t, far, vol, m_in, m_out)
    return relaxed(p, rates[0], k_p, dt), relaxed(t, rates[1], k_t, dt)


@njit(cache=True, error_model="numpy")
def advance_volume(x, i_p, far, vol, m_in, h_in, m_f, q_add, m_out, dt):
    """Semi-implicit update of a volume whose (P, T) sit at x[i_p], x[i_p + 1].

    Flows as in ``volume_rates``; returns the relative pressure change of the step.
    """
    p_old, t_old = x[i_p], x[i_p + 1]
    rates = volume_rates(p_old, t_old, far, vol, m_in, h_in, m_f, q_add, m_out)
    x[i_p], x[i_p + 1] = semi_implicit_step(p_old, t_old, far, vol, m_in + m_f, m_out, rates,
                                            dt)
    return abs(x[i_p] - p_old) / p_old


@njit(cache=True, error_model="numpy")
def balance_correction(p, t, p_start, t_start, far, vol, dp_dt, dt_dt, dt):
    """Backward Euler of a volume's mass and energy at its end state (p, t); what clears it.

    The residuals ``M - M_start - dt dM/dt`` (kg) and ``U - U_start - dt dU/dt`` (J), the
    storage of the start state (p_start, t_start) valued at the same fuel-air ratio and the
    rates those of ``volume_rates`` at the end state turned back into flows
    (``dM/dt = M (dP/dt / P - dT/dt / T)``, ``dU/dt = u dM/dt + M cv dT/dt``). Returns
    (the larger residual relative to the stored mass M and to M cv T, the changes dP Pa and
    dT K that clear both with the flows held).
    """
    r = gas.gas_constant(far)
    u, cv = gas.h(t, far) - r * t, gas.cp(t, far) - r
    mass = p * vol / (r * t)
    mass_start = p_start * vol / (r * t_start)
    energy_start = mass_start * (gas.h(t_start, far) - r * t_start)
    dm = mass * (dp_dt / p - dt_dt / t)
    res_m = mass - mass_start - dt * dm
    res_u = mass * u - energy_start - dt * (u * dm + mass * cv * dt_dt)
    d_t = -(res_u - u * res_m) / (mass * cv)
    d_p = p * (d_t / t - res_m / mass)
    return max(abs(res_m) / mass, abs(res_u) / (mass * cv * t)), d_p, d_t
