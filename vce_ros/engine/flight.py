"""What a flight condition sets once for every step at it: ambient array, Reynolds factors.

Computed when the condition changes (a command, a scenario's ambient table), never in the
per-step kernels:

- ``ambient_array``: the kernels' ambient array ``[p0 Pa, t0 K, pt0 Pa, tt0 K, v0 m/s]``
  (``solvers.flowpath.AMB_*``), where ``pt0`` is the total pressure that enters the inlet's
  subsonic diffuser: the free-stream total pressure times the MIL-E-5008B shock recovery
  (``thermo.atmosphere.ram_recovery``; 1 up to Mach 1). The diffuser's ``losses.inlet``
  follows in the flow path, the ram drag ``W2 v0`` in the net thrust.
- ``reynolds_factors``: multipliers of ``Engine.scales`` for the Reynolds-number index of
  each rotating component (Walsh and Fletcher, "Gas Turbine Performance", 2nd ed., ch. 4:
  ``RNI = (P / P_STD_PA) / ((mu / mu_ref) sqrt(T / T_STD_K))``, the
  Reynolds number at a given corrected speed and Mach number over its sea-level value).
  At a flight condition every station's total pressure scales with the inlet's ``delta2``
  and its total temperature with ``theta2`` (similarity at the corrected operating
  point), so a component's RNI is that of its design inlet state scaled by them. Below
  ``RNI_CRITICAL`` the loss ``1 - eta`` grows as ``(RNI_CRITICAL / RNI)^RNI_EXPONENT`` (the
  turbulent skin-friction law of the Wassell correlation); a compressor's flow capacity
  falls by ``RNI_FLOW_SHARE`` of its relative efficiency loss, a turbine's (choked guide
  vanes) keeps its own. Above ``RNI_CRITICAL`` (all of sea level, any ISA deviation) the
  factors are exactly 1.
- ``fuel_range_factor``: the corrected-flow scale ``delta0 sqrt(theta0)`` of the free stream
  (ideal gas, k = 1.4): the accepted fuel range widens with it (``solvers.steady``).
"""
import math

import numpy as np

from vce_ros.engine.components.turbomachine import Scale
from vce_ros.engine.maps.tables import compressor_lookup, turbine_lookup
from vce_ros.engine.thermo.atmosphere import flight_condition, ram_recovery
from vce_ros.engine.vocabulary import COMPONENT_INLETS, P_STD_PA, T_STD_K

RNI_CRITICAL = 0.5   # Reynolds-number index below which the maps lose efficiency
RNI_EXPONENT = 0.2   # (1 - eta) ~ RNI^-0.2 below it
RNI_FLOW_SHARE = 0.5  # compressor flow capacity change per relative efficiency change
SUTHERLAND_K = 110.4  # Sutherland constant of air, K


def ambient_array(altitude_m, mach, isa_deviation_k=0.0):
    """The kernels' ambient array (p0, t0, pt0 after the inlet shocks, tt0, v0), SI."""
    p0, t0, pt0, tt0, v0 = flight_condition(altitude_m, mach, isa_deviation_k)
    return np.array([p0, t0, pt0 * ram_recovery(mach), tt0, v0])


def viscosity_ratio(tt_k):
    """Dynamic viscosity of air over its value at T_STD_K (Sutherland's law)."""
    return (tt_k / T_STD_K) ** 1.5 * (T_STD_K + SUTHERLAND_K) / (tt_k + SUTHERLAND_K)


def reynolds_index(pt_pa, tt_k):
    """Reynolds-number index of a stream at total pressure (Pa) and temperature (K)."""
    return (pt_pa / P_STD_PA) / (viscosity_ratio(tt_k) * math.sqrt(tt_k / T_STD_K))


def component_indices(engine, amb):
    """RNI of the five components' inlets at ambient array ``amb`` (similarity scaling)."""
    st = engine.design.stations
    delta = amb[2] * engine.prm.sigma_inlet / st["2"][0]
    theta = amb[3] / st["2"][1]
    return np.array([reynolds_index(st[s][0] * delta, st[s][1] * theta)
                     for s in COMPONENT_INLETS.values()])


def design_efficiencies(engine):
    """Each component's efficiency at its map's design point, scaled (new engine)."""
    out = []
    for i, (m, packed) in enumerate(zip(engine.maps, engine.packed_maps)):
        lookup = compressor_lookup if i < 3 else turbine_lookup
        eta_map = lookup(packed, *m.design)[2 if i < 3 else 1]
        out.append(engine.new_scales[i, Scale.ETA] * eta_map)
    return np.array(out)


def reynolds_factors(engine, amb):
    """(5, 5) multipliers of ``Engine.scales`` at ambient array ``amb`` (1 above RNI_CRITICAL)."""
    out = np.ones_like(engine.new_scales)
    rni = component_indices(engine, amb)
    for i, (index, eta) in enumerate(zip(rni, design_efficiencies(engine))):
        if index >= RNI_CRITICAL:
            continue
        loss = (RNI_CRITICAL / index) ** RNI_EXPONENT
        out[i, Scale.ETA] = (1.0 - (1.0 - eta) * loss) / eta
        if i < 3:
            out[i, Scale.WC] = 1.0 + RNI_FLOW_SHARE * (out[i, Scale.ETA] - 1.0)
    return out


def fuel_range_factor(altitude_m, mach, isa_deviation_k=0.0):
    """delta0 sqrt(theta0) of the free-stream total state (1 exactly at sea-level static ISA)."""
    p0, t0 = flight_condition(altitude_m, 0.0, isa_deviation_k)[:2]
    ram = 1.0 + 0.2 * mach * mach
    return p0 / P_STD_PA * ram ** 3.5 * math.sqrt(t0 / T_STD_K * ram)
