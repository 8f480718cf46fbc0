"""The front mixer's two matching conditions from its exit total pressure (CLM_ImV and CLM_NR).

Given the exit total pressure Pt15, the flows of the second-bypass (13) and first-bypass
(224) streams and their total temperatures, the inlet total pressures are back-solved by
momentum and the static pressure balance (the paper's Eqs. 16-18, ``mix_back_solve_mixed``);
the conditions compare them with the pressures the fan and CDFS deliver:

- the fan condition, ``Pt13 / Pt13_bs - 1``, weighted by ``pressure_form_weight`` of the MSV
  opening, plus second-bypass flow continuity through the MSV into the back-solved static
  (over W2) weighted by its closure: the two vanish together while the MSV is open, and the
  flow form alone holds fan-CDFS continuity when it is shut (the pressure form is smooth
  through zero second-bypass flow, the flow form is not; both rise with Pt21, so the blend
  keeps one root);
- the CDFS condition, ``Pt224 / Pt224_bs - 1``.

A stream that chokes at its inlet gets the total pressure its flow needs at Mach 1, so the
condition then holds its flow at the inlet's capacity and no longer depends on Pt15: the
pressure downstream of a choked inlet does not reach back up it. The same holds at the
mixer's exit (``exit_total``): when the bypass duct cannot pass the mixed flow subsonic at the
Pt15 the rear mixer asks for, the duct chokes and Pt15 is the total its flow needs at Mach 1.
"""

from vce_ros.engine.components.mixer import mix_back_solve_mixed, mixed_stagnation
from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import choked_total, orifice_flow, static_pressure

MSV_FLOW_FORM, MSV_PRESSURE_FORM = 0.2, 0.6  # openings where the fan condition changes form


@njit(cache=True, error_model="numpy")
def exit_total(pt15_downstream, w15, tt15, a15):
    """Front mixer exit total pressure (Pa) for the Pt15 the rear mixer back-solved.

    That Pt15 while the bypass duct (area ``a15`` m^2) passes the mixed flow ``w15`` (kg/s,
    at ``tt15`` K) subsonic; else the duct is choked and Pt15 is the total the flow needs at
    Mach 1 (the rear mixer's lower Pt163 then follows a shock). Without this the exit
    impulse of a too-low Pt15 is taken at Mach 1 of that Pt15, which no longer rises with the
    flow, and the loop's residual folds: past the fold the collaborative update has no root.
    """
    return max(pt15_downstream, choked_total(w15, tt15, a15, gas.gamma(tt15, 0.0),
                                              gas.gas_constant(0.0)))


@njit(cache=True, error_model="numpy")
def pressure_form_weight(msv):
    """Weight of the pressure form of the fan condition at an MSV opening (0..1).

    0 below an opening of ``MSV_FLOW_FORM``, 1 above ``MSV_PRESSURE_FORM``, a smoothstep
    between. Through a nearly shut MSV the inlet total pressure a given flow needs is extremely
    steep in that flow, so there the flow form alone is used.
    """
    z = min(max((msv - MSV_FLOW_FORM) / (MSV_PRESSURE_FORM - MSV_FLOW_FORM), 0.0), 1.0)
    return z * z * (3.0 - 2.0 * z)


@njit(cache=True, error_model="numpy")
def front_inflows(a13, split13, w27, tt21, tt24):
    """Forward flows into the front mixer and their mixed total temperature.

    ``split13``: fan flow beyond the CDFS (kg/s, negative when reversed); ``w27``: CDFS flow
    into the first bypass; ``a13``: the open second-bypass inlet area (m^2); temperatures
    K. Returns (W13, W224 kg/s, Tt15 K); a reversed flow enters with none.
    """
    w13 = max(split13, 0.0) if a13 > 0.0 else 0.0
    w224 = max(w27, 0.0)
    tt15 = mixed_stagnation(w13, tt21, 0.0, w224, tt24, 0.0)[0] if w13 + w224 > 0.0 else tt24
    return w13, w224, tt15


@njit(cache=True, error_model="numpy")
def front_conditions(msv, a13, a224, a15, split13, w27, w13, w224, w2, tt21, tt24, tt15, pt13,
                     pt224, pt15, ps_guess):
    """Fan and CDFS conditions (relative) at exit total pressure pt15 (Pa).

    ``split13``, ``w27`` and the forward flows ``w13``, ``w224`` (kg/s) as ``front_inflows``
    gives them; ``pt13``, ``pt224``: the totals the fan and CDFS deliver at the inlets (Pa);
    areas m^2, temperatures K; ``ps_guess``: the last common static (Pa).
    Returns (fan condition, CDFS condition, common static Pa, back-solve converged flag).
    """
    pt13_bs, pt224_bs, ps_f, ok = pt15, pt15, pt15, 1.0
    if w13 + w224 > 0.0:
        pt13_bs, pt224_bs, ps_f, ok = mix_back_solve_mixed(w13, tt21, 0.0, a13, w224, tt24, 0.0,
                                                           a224, pt15, a15, ps_guess, tt15, 0.0)
    k21, r21 = gas.gamma(tt21, 0.0), gas.gas_constant(0.0)
    if split13 < 0.0:  # reverse flow: the mixer discharges into the second bypass
        pt13_bs = static_pressure(-split13, ps_f, tt21, a13, k21, r21)
    if w27 < 0.0:      # and into the first bypass
        pt224_bs = static_pressure(-w27, ps_f, tt24, a224, gas.gamma(tt24, 0.0), r21)
    wp = pressure_form_weight(msv)
    fan = wp * (pt13 / pt13_bs - 1.0) if wp > 0.0 else 0.0
    if wp < 1.0:
        w_msv = orifice_flow(pt13, tt21, a13, ps_f, k21, r21)
        fan += (1.0 - wp) * (w_msv - split13) / max(w2, 1.0)
    return fan, pt224 / pt224_bs - 1.0, ps_f, ok
