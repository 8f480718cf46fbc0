"""Shaft dynamics: dn/dt = (30/pi)^2 (eta_m P_turbine - sum P_compressors) / (J n), n in rpm."""
import math

from numba import njit

RPM_FACTOR = (30.0 / math.pi) ** 2


@njit(cache=True, error_model="numpy")
def speed_rate(net_power, inertia, n_rpm):
    """Shaft acceleration dn/dt (rpm/s) from net power eta_m P_t - sum P_c (W), J in kg m^2."""
    return RPM_FACTOR * net_power / (inertia * n_rpm)
