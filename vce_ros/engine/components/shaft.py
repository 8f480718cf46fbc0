"""Shaft dynamics: dn/dt = (30/pi)^2 (eta_m P_turbine - sum P_compressors) / (J n), n in rpm.

A step advances the rotor's kinetic energy ``J (pi n / 30)^2 / 2`` by dt x the net power
(``speed_after``), so that the energy the shaft stores over a run is the work done on it:
explicit Euler on n itself stores ``J (pi / 30)^2 (n dn + dn^2 / 2)``, dn^2 / 2 more a step.
"""
import math

from vce_ros.engine.jit import njit

RPM_FACTOR = (30.0 / math.pi) ** 2


@njit(cache=True, error_model="numpy")
def speed_rate(net_power, inertia, n_rpm):
    """Shaft acceleration dn/dt (rpm/s) from net power eta_m P_t - sum P_c (W), J in kg m^2."""
    return RPM_FACTOR * net_power / (inertia * n_rpm)


@njit(cache=True, error_model="numpy")
def speed_after(n_rpm, rate, dt):
    """Speed (rpm) after dt (s) at acceleration ``rate`` (rpm/s, ``speed_rate`` at n_rpm).

    ``n^2 + 2 dt n rate``: the kinetic energy grows by dt x the net power exactly. A rotor
    the step would stop or reverse gets 0 (the solvers' speed guard fails the step).
    """
    square = n_rpm * (n_rpm + 2.0 * dt * rate)
    return math.sqrt(square) if square > 0.0 else 0.0
