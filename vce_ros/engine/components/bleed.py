"""Customer bleed and turbine cooling flows: fixed shares of the HPC exit flow W3.

All four leave the HPC exit (station 3) ahead of the combustor, as fractions of W3 set by
the engine file's ``bleeds`` (Walsh & Fletcher, *Gas Turbine Performance*, 2nd ed., chapters 5
and 7; pyCycle's and NPSS's "chargeable / non-chargeable" turbine cooling; MODEL.md 3.6):

* the customer (overboard) bleed leaves the engine (cabin and avionics air);
* the HPT nozzle guide vane cooling re-enters ahead of the HPT rotor (station 41): it does
  work in the HPT, whose map sees the mixed flow and temperature (non-chargeable);
* the HPT rotor cooling re-enters behind the rotor (station 43) and does no work there;
* the LPT cooling re-enters behind the LPT (station 5), doing no work in either turbine.

Each re-entry is an adiabatic mix at the main stream's total pressure (the coolant's higher
pressure is lost in the injection): mass, fuel and ``W h(T, FAR)`` are conserved with the
model's gas properties (``cooled``).
"""

from vce_ros.engine.components.combustor import burned_fuel
from vce_ros.engine.inputs import Num
from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas

# the engine file's ``bleeds`` group: shares of the HPC exit flow W3
_SHARE = Num(0.0, 0.2)
BLEED_SCHEMA = {"customer_bleed_of_w3": _SHARE, "hpt_ngv_cooling_of_w3": _SHARE,
                "hpt_rotor_cooling_of_w3": _SHARE, "lpt_cooling_of_w3": _SHARE}


def bleed_params(doc):
    """``EngineParams`` fields of a checked engine document's ``bleeds`` (fractions of W3)."""
    b = doc["bleeds"]
    return dict(f_bleed=b["customer_bleed_of_w3"], f_ngv=b["hpt_ngv_cooling_of_w3"],
                f_rotor=b["hpt_rotor_cooling_of_w3"], f_lpt_cool=b["lpt_cooling_of_w3"])


@njit(cache=True, error_model="numpy")
def offtake_flows(prm, w3):
    """Customer bleed, NGV, HPT rotor and LPT cooling flows (kg/s) out of the HPC exit flow."""
    return prm.f_bleed * w3, prm.f_ngv * w3, prm.f_rotor * w3, prm.f_lpt_cool * w3


@njit(cache=True, error_model="numpy")
def burner_air(prm, w3):
    """Air flow (kg/s) the combustor gets: W3 less the bleed and every cooling flow."""
    return w3 * (1.0 - prm.f_bleed - prm.f_ngv - prm.f_rotor - prm.f_lpt_cool)


@njit(cache=True, error_model="numpy")
def core_fars(prm, wf, w3):
    """Fuel that burns (kg/s) and the fuel-air ratios at 41, 43 and 5, cooling air mixed in.

    Each ratio is the burned fuel over the air that has reached the station (the volumes'
    quasi-steady composition) of fuel flow wf (kg/s) and HPC exit flow w3 (kg/s).
    """
    air4 = burner_air(prm, w3)
    burned = burned_fuel(wf, air4)
    air41 = air4 + prm.f_ngv * w3
    air43 = air41 + prm.f_rotor * w3
    return burned, burned / air41, burned / air43, burned / (air43 + prm.f_lpt_cool * w3)


@njit(cache=True, error_model="numpy")
def cooled(w, tt, far, w_cool, tt_cool):
    """Flow (kg/s), total temperature (K) and fuel-air ratio once air w_cool at tt_cool is in.

    ``mixer.mixed_stagnation``'s balance, its temperature iteration started from the
    flow-weighted temperature (within a few K of the answer for a coolant stream).
    """
    if w_cool <= 0.0:
        return w, tt, far
    w_out = w + w_cool
    far_out = gas.far_of_mixture(w, far, w_cool, 0.0)
    h_out = (w * gas.h(tt, far) + w_cool * gas.h(tt_cool, 0.0)) / w_out
    return w_out, gas.t_from_h(h_out, far_out, (w * tt + w_cool * tt_cool) / w_out), far_out
