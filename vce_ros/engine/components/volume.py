"""Fixed control volume (paper Eqs. 1-6): mass and energy storage of an ideal gas.

``M = P V / (R T)``, ``u = h - R T``; with inflow ``m_in`` at enthalpy ``h_in``, heat added
``q_add`` (W, fuel energy ``m_f (eta_C Hf + h_f)`` in the combustor), fuel mass ``m_f`` and
outflow ``m_out`` at the volume's own state:

    dT/dt = R T / (P V cv) [m_in h_in + q_add - m_out h - u (m_in + m_f - m_out)]
    dP/dt = R T / V (m_in + m_f - m_out) + P / T dT/dt

``cv = du/dT = cp - R`` is taken analytically (the paper's psi_h, there by central difference).
"""
from numba import njit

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
