"""Afterburner (reheat) between the rear mixer exit 65 and the nozzle inlet 7.

Energy: ``w65 h65(Tt65) + m_b (eta_AB Hf + h_f) = (w65 + m_f) h7(Tt7, far7)``, the fuel that
burns ``m_b`` capped by the oxygen left (overall ``far7 <= FAR_AB_MAX``), the fuel that does
not burn counted in the mass, not the energy (as in the main combustor). ``eta_AB`` is
``ETA_AB`` times a flame factor (``flame_factor``): 0 below the lean blow-out fuel-air ratio
``FAR_AB_BLOWOUT`` (fuel per kg of air in stream 65) or below the blow-out inlet pressure
``PT_AB_BLOWOUT_PA`` (altitude relight limit), rising smoothly (a smoothstep, so the
matching stays differentiable) to 1 at the light-off ratio ``FAR_AB_LIGHT`` and pressure
``PT_AB_LIGHT_PA``. The flame is ``lit`` where the factor is above 0.

Total pressure: the dry loss ``sigma5`` (flame holders, liner) times the fundamental
(Rayleigh) loss of heat added at the flame-holder Mach number ``MACH_AB``,
``1 - (k/2) M^2 (Tt7/Tt65 - 1)`` (the low-Mach Rayleigh-line result; Walsh and Fletcher,
*Gas Turbine Performance*, 2nd ed., on afterburner pressure losses), 1 when dry.

The nozzle throat is scheduled with reheat (``throat_schedule``): the commanded A8 is the
dry throat, and the throat opens by the factor that passes the reheated flow at the dry
Pt65 when choked, ``(w7 / w65) sqrt(Tt7 / Tt65) (K65 / K7) / sigma_hot`` (``K`` the flow
constant of ``gasdyn``), so the fan's operating point holds through a light-off.

Limits (``TT7_LIMIT_K``): a Tt7 above 2050 K (afterburner exit limits are typically
2000-2100 K) is reported (the record's ``tt7_limit``, a WARN in the plant's diagnostics);
max reheat is Tt7 at the limit (``engine.reheat.trim_tt7``). Dry (no afterburner fuel)
every function returns the dry values exactly.
"""
import math

from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import flow_constant

ETA_AB = 0.92             # combustion efficiency of a stable reheat flame
FAR_AB_BLOWOUT = 0.002    # afterburner fuel per kg of air in stream 65 below which it is out
FAR_AB_LIGHT = 0.005      # ... above which it burns at ETA_AB (light-off)
PT_AB_BLOWOUT_PA = 20e3   # inlet total pressure below which the flame blows out
PT_AB_LIGHT_PA = 35e3     # ... above which it burns at ETA_AB
FAR_AB_MAX = 0.95 * gas.FAR_STOICH  # overall fuel-air ratio the afterburner burns up to
MACH_AB = 0.2             # flame-holder Mach number of the fundamental heat-addition loss
K_HOT = 1.3               # ratio of specific heats of that loss
TT7_LIMIT_K = 2050.0      # afterburner exit temperature limit
# accepted afterburner fuel at sea-level static (kg/s; it widens with the condition as the
# main fuel range does): about Tt7 2300 K at the design airflow, beyond the limit
WF_AB_MAX_KG_S = 4.0
AREA_RATIO_RANGE = (1.0, 2.5)  # accepted nozzle exit-to-throat area ratio A9/A8


@njit(cache=True, error_model="numpy", inline="always")
def _smoothstep(z):
    """0 below 0, 1 above 1, z^2 (3 - 2 z) between (C1)."""
    z = min(max(z, 0.0), 1.0)
    return z * z * (3.0 - 2.0 * z)


@njit(cache=True, error_model="numpy")
def flame_factor(far_ab, pt65):
    """Fraction (0..1) of ``ETA_AB`` the flame reaches at fuel-air ratio far_ab, Pt65 (Pa)."""
    return (_smoothstep((far_ab - FAR_AB_BLOWOUT) / (FAR_AB_LIGHT - FAR_AB_BLOWOUT))
            * _smoothstep((pt65 - PT_AB_BLOWOUT_PA) / (PT_AB_LIGHT_PA - PT_AB_BLOWOUT_PA)))


@njit(cache=True, error_model="numpy")
def reheat_heat(wf_ab, w65, far65, pt65, t_fuel):
    """Heat released (W), exit fuel-air ratio and flame factor of afterburner fuel wf_ab.

    ``w65`` kg/s of stream 65 at fuel-air ratio far65, inlet total pressure pt65 (Pa),
    fuel at t_fuel (K). The burned fuel's composition counts as burned (as the main
    combustor's), its energy at ``ETA_AB`` x the flame factor.
    """
    air = w65 / (1.0 + far65)
    burned = min(wf_ab, max((FAR_AB_MAX - far65) * air, 0.0))
    lit = flame_factor(wf_ab / air, pt65)
    return heat_release(burned, ETA_AB * lit, t_fuel), far65 + burned / air, lit


@njit(cache=True, error_model="numpy")
def hot_recovery(tt7, tt65):
    """Fundamental (Rayleigh) total pressure recovery of heating Tt65 -> Tt7 (K)."""
    return 1.0 - 0.5 * K_HOT * MACH_AB * MACH_AB * (tt7 / tt65 - 1.0)


@njit(cache=True, error_model="numpy")
def afterburner_exit(wf_ab, sigma_5, t_fuel, pt65, tt65, w65, far65):
    """Station 7 (Pt Pa, Tt K, W kg/s, far) and flame factor from station 65 and wf_ab."""
    if wf_ab <= 0.0:
        return pt65 * sigma_5, tt65, w65, far65, 0.0
    q, far7, lit = reheat_heat(wf_ab, w65, far65, pt65, t_fuel)
    w7 = w65 + wf_ab
    h7 = (w65 * gas.h(tt65, far65) + q) / w7
    tt7 = gas.t_from_h(h7, far7, tt65 + 1000.0 * (far7 - far65) / 0.025)
    return pt65 * sigma_5 * hot_recovery(tt7, tt65), tt7, w7, far7, lit


@njit(cache=True, error_model="numpy")
def throat_schedule(wf_ab, tt65, w65, far65, tt7, far7):
    """Factor (>= 1 lit) on the commanded (dry) A8 that holds Pt65 at w65 when choked."""
    if wf_ab <= 0.0:
        return 1.0
    k65, k7 = gas.gamma(tt65, far65), gas.gamma(tt7, far7)
    c65 = flow_constant(k65, gas.gas_constant(far65))
    c7 = flow_constant(k7, gas.gas_constant(far7))
    return ((w65 + wf_ab) / w65 * math.sqrt(tt7 / tt65) * c65 / c7
            / hot_recovery(tt7, tt65))
