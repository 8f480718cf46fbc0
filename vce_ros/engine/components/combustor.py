"""Main combustor: energy balance m_in h_in + m_f (eta_C Hf + h_f) = m_out h_out(T4, far4).

``FAR_LEAN`` is the weak-extinction (lean blow-out) limit of the overall fuel-air ratio of a
modern annular combustor at high inlet pressure (about 0.003-0.005; 0.004 taken here). The
model burns every fuel flow it is given; a fuel-air ratio below the limit is reported (the
record's ``lean_limit``, a WARN in the plant's diagnostics), and the accepted fuel range
keeps a step from design to the minimum fuel flow above it. ``FAR_RICH`` caps the fuel that
burns (``burned_fuel``); the record's ``rich_limit`` says when it acts.
"""

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas

FAR_LEAN = 0.004  # overall fuel-air ratio below which the flame would blow out
FAR_RICH = 0.05   # most fuel per unit air the combustor burns (lean products, alpha 1.36)


@njit(cache=True, error_model="numpy")
def burned_fuel(wf, w_air):
    """Fuel flow (kg/s) that burns: all of wf up to the rich limit ``FAR_RICH`` x w_air.

    A fuel step from idle to maximum would otherwise ask for more fuel than the air can
    burn; the excess passes through unburned (its mass counted, not its energy).
    """
    return min(wf, FAR_RICH * max(w_air, 0.0))


@njit(cache=True, error_model="numpy")
def heat_release(wf, eta_c, t_fuel):
    """Heat added per second by fuel flow wf (kg/s): wf (eta_C Hf + h_f), W."""
    return wf * (eta_c * gas.HF_LHV + gas.h_fuel(t_fuel))


@njit(cache=True, error_model="numpy")
def burner_exit(w_air, tt_in, wf, eta_c, t_fuel):
    """Exit total temperature (K) and burned fuel-air ratio of air flow w_air given fuel wf."""
    burned = burned_fuel(wf, w_air)
    far = burned / w_air
    h_out = (w_air * gas.h(tt_in, 0.0) + heat_release(burned, eta_c, t_fuel)) / (w_air + wf)
    return gas.t_from_h(h_out, far, tt_in + 800.0 * far / 0.025), far
