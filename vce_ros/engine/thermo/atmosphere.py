"""ISA standard atmosphere and flight condition (ambient static state, inlet total state)."""
import math

from vce_ros.engine.inputs import Num, check_number
from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas

P_SL = 101325.0  # Pa, ISA sea-level static pressure
T_SL = 288.15  # K, ISA sea-level static temperature
LAPSE = 0.0065  # K/m, troposphere lapse rate
H_TROPOPAUSE = 11000.0  # m
G0 = 9.80665  # m/s^2
R_AIR = 287.053  # J/(kg K), ISA gas constant
# the flight envelope this atmosphere and free-stream model covers: the one statement of
# these ranges (engine YAML design point, scenario ambient, the plant's parameters)
ALTITUDE_M = Num(-500.0, 20000.0, "m")  # troposphere and the lower stratosphere
MACH = Num(0.0, 3.0)
ISA_DEVIATION_K = Num(-60.0, 60.0, "K")
AMBIENT = {"altitude_m": ALTITUDE_M, "mach": MACH, "isa_deviation_k": ISA_DEVIATION_K}


def isa(altitude_m, isa_deviation_k=0.0):
    """Ambient static pressure (Pa) and temperature (K) at a geopotential altitude (m)."""
    check_number("altitude", altitude_m, *ALTITUDE_M)
    if altitude_m <= H_TROPOPAUSE:
        t_std = T_SL - LAPSE * altitude_m
        p = P_SL * (t_std / T_SL) ** (G0 / (LAPSE * R_AIR))
    else:
        t_trop = T_SL - LAPSE * H_TROPOPAUSE
        p_trop = P_SL * (t_trop / T_SL) ** (G0 / (LAPSE * R_AIR))
        t_std = t_trop
        p = p_trop * math.exp(-G0 * (altitude_m - H_TROPOPAUSE) / (R_AIR * t_trop))
    return p, t_std + isa_deviation_k


@njit(cache=True, error_model="numpy")
def free_stream_total(p0, t0, mach):
    """Free-stream total pressure (Pa), total temperature (K) and velocity (m/s) of dry air."""
    r = gas.gas_constant(0.0)
    k = gas.gamma(t0, 0.0)
    v0 = mach * math.sqrt(k * r * t0)
    tt = gas.t_from_h(gas.h(t0, 0.0) + 0.5 * v0 * v0, 0.0, t0)
    pt = p0 * math.exp((gas.phi(tt, 0.0) - gas.phi(t0, 0.0)) / r)
    return pt, tt, v0


def ram_recovery(mach):
    """Inlet shock total-pressure recovery of MIL-E-5008B (1 subsonic).

    ``1 - 0.075 (M - 1)^1.35`` for 1 < M <= 5, ``800 / (M^4 + 935)`` above: the standard
    recovery of a supersonic inlet, which multiplies the free-stream total pressure before
    the subsonic diffuser's own ``losses.inlet``.
    """
    if mach <= 1.0:
        return 1.0
    if mach <= 5.0:
        return 1.0 - 0.075 * (mach - 1.0) ** 1.35
    return 800.0 / (mach ** 4 + 935.0)


def flight_condition(altitude_m, mach, isa_deviation_k=0.0):
    """Ambient (p0, t0) and free-stream total state (pt0, tt0, v0) for a flight condition."""
    check_number("Mach", mach, *MACH)
    check_number("ISA deviation", isa_deviation_k, *ISA_DEVIATION_K)
    p0, t0 = isa(altitude_m, isa_deviation_k)
    pt0, tt0, v0 = free_stream_total(p0, t0, mach)
    return p0, t0, pt0, tt0, v0
