"""CLM_V (conventional) and CLM_ImV (improved) volumetric dynamics: one flow path per step.

Status: work in progress, not yet used by any command or test (issue 3). Known defect:
the second-bypass flow and the front-mixer static pressure are updated explicitly from
one step to the next, and that loop has a gain above one, so a perturbation grows; the fix
is to solve W13 and the front mixer together in one 1-D solve each step.

State ``x`` (indices ``X_*``): rotor speeds, the outlet (Pt, Tt) of the volumes I,s (fan-CDFS
duct 21->22), I,d (first bypass, 224), II (rear combustor, 4), III (HPT-LPT duct, 44), IV
(mixer inner inlet, 6), V (rear afterburner, 7), the mixer-side pressures carried to the
next step (Pt13, Pt224, Pt163, Pt6 and the two mixer static pressures) and the MSV opening.

Each step computes the pressure ratios from the volume pressures (Eqs. 7-11), runs the flow
path once, takes every volume's inflow and outflow, integrates the volume equations and the
shafts by explicit Euler, and then propagates volume V's pressure upstream:

* conventional: through the outer (bypass) stream only, by momentum at each mixer with the
  inner stream's total pressure taken from its volume (I,d or IV); the inner outflows follow
  the paper's Eq. 12, ``m_out = m_in Ps_inner / Ps_outer``, so that nothing holds the
  mixer static pressures equal during a transient (they are equal at a steady state);
* improved: pressure ratio collaborative updating, ``Pt65 = Pt7 / sigma5`` back-solved
  through both mixers from momentum plus ``Ps_inner = Ps_outer`` (``mixer.mix_back_solve``),
  giving Pt6 (LPT), Pt163 -> Pt15, then Pt13 (fan) and Pt224 (CDFS).

Deviation from the paper, on purpose: the fan-CDFS volume I,s is kept in double-bypass mode
too. Setting the fan pressure ratio straight from the back-solved Pt13 closes an algebraic
loop (W13 = W2 - W_CDFS -> Pt13 -> PR_fan -> W2) whose gain on this engine's fan map is
about 10 per step, so it diverges at any step size; with the fan-exit plenum the fan
pressure ratio is a state and the MSV/second-bypass flow W13 passes from it into the front
mixer's static pressure (common inlet static pressure of the back-solve for CLM_ImV, the
static pressure of the momentum-derived Pt13 for CLM_V). At a steady state this changes
nothing. Volume I,d exists while the MSV is open at all; the MSV moves at ``prm.msv_rate``
per second towards its target and I,d, when it comes into play, starts from the current
first-bypass state, so a mode switch has no jump.
"""
import math

from numba import njit

from . import gas
from .combustor import heat_release
from .flowpath import (A_DNH, A_DNL, A_MSV, A_MIXOK, AMB_PT0, PT, S13, S15, S163, S2,
                       S21, S224, S24, S25, S27, S3, S4, S42, S44, S5, S6, S65, S7, TT,
                       U_ALT, U_MSV, U_WF, W, compression, hp_turbine, lp_turbine,
                       mixer_statics, nozzle_and_performance, set_station, shaft_powers)
from .gasdyn import impulse, orifice_flow, total_pressure_from_impulse
from .mixer import exit_impulse, mix_back_solve, mixed_stagnation, stream_static
from .shaft import speed_rate
from .volume import volume_rates

(X_NL, X_NH, X_PIS, X_TIS, X_PID, X_TID, X_P2, X_T2, X_P3, X_T3, X_P4, X_T4, X_P5, X_T5,
 X_PT13, X_PT224, X_PT163, X_PT6, X_PSF, X_PSR, X_MSV) = range(21)
N_STATE = 21
V_IS, V_ID, V_II, V_III, V_IV, V_V = range(6)
# status codes of a step
OK, NON_FINITE, OUT_OF_RANGE, UNSTABLE = 0, 3, 4, 5
MAX_REL_CHANGE = 0.2  # largest relative change of a volume pressure in one step


@njit(cache=True)
def _pressure_ratios(prm, amb, x, improved, msv):
    pt2 = amb[AMB_PT0] * prm.sigma_inlet
    pt21 = x[X_PIS] / prm.sigma_fc
    pt224 = x[X_PID] if (not improved and msv > 0.0) else x[X_PT224]
    pt24 = pt224 / prm.sigma_1
    pt6 = x[X_PT6] if improved else x[X_P4]
    pr_fan = pt21 / pt2
    pr_cdfs = pt24 / (pt21 * prm.sigma_fc)
    pr_hpc = x[X_P2] / prm.sigma_2 / (pt24 * prm.sigma_cs)
    pr_hpt = x[X_P2] / (x[X_P3] / prm.sigma_3)
    pr_lpt = x[X_P3] / (pt6 / prm.sigma_4)
    return pr_fan, pr_cdfs, pr_hpc, pr_hpt, pr_lpt, pt224, pt6


@njit(cache=True)
def _second_bypass_flow(prm, x, msv, st):
    """Flow through the MSV into the front mixer's static pressure (kg/s)."""
    tt21 = st[S21, TT]
    w = orifice_flow(st[S21, PT] * prm.sigma_sb, tt21, msv * prm.a13, x[X_PSF],
                     gas.gamma(tt21, 0.0), gas.gas_constant(0.0))
    return max(w, 0.0)


@njit(cache=True)
def _conventional_mixers(prm, x, msv, w13, w224, pt224, tt224, w6, pt6, tt6, far6, st):
    """Outer-path propagation: momentum with the inner streams' volume pressures."""
    w15 = w13 + w224
    tt15 = st[S15, TT]
    w65, pt65 = w15 + w6, x[X_P5] / prm.sigma_5
    tt65, far65 = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far6)
    k15, r15 = gas.gamma(tt15, 0.0), gas.gas_constant(0.0)
    imp163 = (exit_impulse(w65, pt65, tt65, far65, prm.a65)
              - impulse(w6, pt6, tt6, prm.a6, gas.gamma(tt6, far6), gas.gas_constant(far6)))
    pt163 = total_pressure_from_impulse(imp163, w15, tt15, prm.a163, k15, r15)
    pt15 = pt163 / prm.sigma_rb
    if msv > 0.0:
        ps224 = stream_static(w224, pt224, tt224, 0.0, prm.a224)
        imp13 = (exit_impulse(w15, pt15, tt15, 0.0, prm.a15)
                 - impulse(w224, pt224, tt224, prm.a224, gas.gamma(tt224, 0.0), r15)
                 - ps224 * (prm.a15 - msv * prm.a13 - prm.a224))
        tt21 = st[S21, TT]
        pt13 = total_pressure_from_impulse(imp13, w13, tt21, msv * prm.a13,
                                           gas.gamma(tt21, 0.0), r15)
        x[X_PSF] = stream_static(w13, pt13, tt21, 0.0, msv * prm.a13) if w13 > 0.0 else ps224
    else:
        _, pt224, x[X_PSF], _ = mix_back_solve(0.0, st[S21, TT], 0.0, 0.0, w224, tt224, 0.0,
                                               prm.a224, pt15, prm.a15, x[X_PSF])
        x[X_PT224] = pt224
        pt13 = st[S21, PT] * prm.sigma_sb
    x[X_PT13], x[X_PT163] = pt13, pt163
    x[X_PSR] = stream_static(w6, pt6, tt6, far6, prm.a6)
    return 1.0


@njit(cache=True)
def _improved_mixers(prm, x, msv, w13, w224, tt224, w6, tt6, far6, st):
    """Pressure ratio collaborative updating: back-solve both mixers from Pt65 = Pt7/sigma5."""
    w15 = w13 + w224
    tt15 = st[S15, TT]
    pt163, pt6, psr, ok_r = mix_back_solve(w15, tt15, 0.0, prm.a163, w6, tt6, far6, prm.a6,
                                           x[X_P5] / prm.sigma_5, prm.a65, x[X_PSR])
    pt13, pt224, psf, ok_f = mix_back_solve(w13, st[S21, TT], 0.0, msv * prm.a13, w224, tt224,
                                            0.0, prm.a224, pt163 / prm.sigma_rb, prm.a15,
                                            x[X_PSF])
    x[X_PT163], x[X_PT6], x[X_PSR] = pt163, pt6, psr
    x[X_PT224], x[X_PSF] = pt224, psf
    x[X_PT13] = pt13 if (w13 > 0.0 and msv > 0.0) else st[S21, PT] * prm.sigma_sb
    return min(ok_r, ok_f)


@njit(cache=True)
def _move_msv(prm, u, x, dt, st):
    """Move the MSV towards its target; initialise volume I,d when it comes into play."""
    msv = x[X_MSV]
    target = u[U_MSV]
    step = prm.msv_rate * dt
    new = min(target, msv + step) if target > msv else max(target, msv - step)
    if msv <= 0.0 and new > 0.0:
        x[X_PID], x[X_TID] = st[S224, PT], st[S224, TT]
        x[X_PT13] = st[S21, PT] * prm.sigma_sb
    x[X_MSV] = new


@njit(cache=True)
def _integrate(x, i_p, dp, dtt, dt):
    p_old = x[i_p]
    x[i_p] += dp * dt
    x[i_p + 1] += dtt * dt
    return abs(x[i_p] - p_old) / p_old


@njit(cache=True)
def step(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax):
    """Advance the state x by one explicit Euler step dt (s). Returns (status, volume index).

    Stations and aux hold the flow path evaluated at the start of the step.
    """
    msv = x[X_MSV]
    nl, nh = x[X_NL], x[X_NH]
    pr_fan, pr_cdfs, pr_hpc, pr_hpt, pr_lpt, pt224, pt6 = _pressure_ratios(prm, amb, x,
                                                                           improved, msv)
    compression(prm, maps, sc, amb, nl, nh, pr_fan, pr_cdfs, pr_hpc, x[X_TIS], st, ax)
    w2, w24, w25, w27 = st[S2, W], st[S24, W], st[S25, W], st[S27, W]
    w13 = _second_bypass_flow(prm, x, msv, st)
    tt21 = st[S21, TT]
    tt224 = x[X_TID] if msv > 0.0 else st[S24, TT]
    wf = u[U_WF]
    far4 = wf / w25
    set_station(st, S4, x[X_P2], x[X_T2], 0.0, far4)
    w_hpt = hp_turbine(prm, maps, sc, nh, x[X_P2], x[X_T2], far4, pr_hpt, st, ax)
    st[S4, W] = w_hpt
    set_station(st, S44, x[X_P3], x[X_T3], 0.0, far4)
    w_lpt = lp_turbine(prm, maps, sc, nl, x[X_P3], x[X_T3], far4, pr_lpt, u[U_ALT], st, ax)
    st[S44, W] = w_lpt
    tt6 = x[X_T4]
    w224, w6 = w27, w_lpt
    if not improved:
        if msv > 0.0:
            w224 = w27 * stream_static(w27, pt224, tt224, 0.0, prm.a224) / x[X_PSF]
        w6 = w_lpt * stream_static(w_lpt, pt6, tt6, far4, prm.a6) / stream_static(
            w13 + w224, x[X_PT163], st[S15, TT] if st[S15, TT] > 0.0 else tt21, 0.0, prm.a163)
    tt15, _ = mixed_stagnation(w13, tt21, 0.0, w224, tt224, 0.0)
    st[S15, TT] = tt15
    if improved:
        ax[A_MIXOK] = _improved_mixers(prm, x, msv, w13, w224, tt224, w6, tt6, far4, st)
    else:
        ax[A_MIXOK] = _conventional_mixers(prm, x, msv, w13, w224, pt224, tt224, w6, pt6, tt6,
                                           far4, st)
    tt65, far65 = mixed_stagnation(w13 + w224, tt15, 0.0, w6, tt6, far4)
    w65 = w13 + w224 + w6
    set_station(st, S13, x[X_PT13], tt21, w13, 0.0)
    set_station(st, S224, x[X_PT224] if improved else pt224, tt224, w224, 0.0)
    set_station(st, S15, x[X_PT163] / prm.sigma_rb, tt15, w13 + w224, 0.0)
    set_station(st, S163, x[X_PT163], tt15, w13 + w224, 0.0)
    set_station(st, S6, x[X_PT6] if improved else pt6, tt6, w6, far4)
    set_station(st, S65, x[X_P5] / prm.sigma_5, tt65, w65, far65)
    set_station(st, S7, x[X_P5], x[X_T5], w65, far65)
    w_noz = nozzle_and_performance(prm, amb, u, x[X_P5], x[X_T5], far65, st, ax)
    mixer_statics(prm, msv, st)
    net_low, net_high = shaft_powers(prm, ax)
    ax[A_DNL] = speed_rate(net_low, prm.j_low, nl)
    ax[A_DNH] = speed_rate(net_high, prm.j_high, nh)
    ax[A_MSV] = msv
    dp, dtt = volume_rates(x[X_PIS], x[X_TIS], 0.0, vols[V_IS], w2, gas.h(tt21, 0.0), 0.0,
                           0.0, w24 + w13)
    worst, worst_i = _integrate(x, X_PIS, dp, dtt, dt), V_IS
    if msv > 0.0:
        dp, dtt = volume_rates(x[X_PID], x[X_TID], 0.0, vols[V_ID], w27,
                               gas.h(st[S24, TT], 0.0), 0.0, 0.0, w224)
        c = _integrate(x, X_PID, dp, dtt, dt)
        if c > worst:
            worst, worst_i = c, V_ID
    dp, dtt = volume_rates(x[X_P2], x[X_T2], far4, vols[V_II], w25, gas.h(st[S3, TT], 0.0),
                           wf, heat_release(wf, prm.eta_c, prm.t_fuel), w_hpt)
    c = _integrate(x, X_P2, dp, dtt, dt)
    if c > worst:
        worst, worst_i = c, V_II
    dp, dtt = volume_rates(x[X_P3], x[X_T3], far4, vols[V_III], w_hpt,
                           gas.h(st[S42, TT], far4), 0.0, 0.0, w_lpt)
    c = _integrate(x, X_P3, dp, dtt, dt)
    if c > worst:
        worst, worst_i = c, V_III
    dp, dtt = volume_rates(x[X_P4], x[X_T4], far4, vols[V_IV], w_lpt, gas.h(st[S5, TT], far4),
                           0.0, 0.0, w6)
    c = _integrate(x, X_P4, dp, dtt, dt)
    if c > worst:
        worst, worst_i = c, V_IV
    dp, dtt = volume_rates(x[X_P5], x[X_T5], far65, vols[V_V], w65, gas.h(tt65, far65), 0.0,
                           0.0, w_noz)
    c = _integrate(x, X_P5, dp, dtt, dt)
    if c > worst:
        worst, worst_i = c, V_V
    if improved:
        x[X_PID], x[X_P4] = x[X_PT224], x[X_PT6]
    x[X_NL] += dt * ax[A_DNL]
    x[X_NH] += dt * ax[A_DNH]
    _move_msv(prm, u, x, dt, st)
    return _check(x, worst, worst_i)


@njit(cache=True)
def _check(x, worst, worst_i):
    for i in range(N_STATE):
        if not math.isfinite(x[i]):
            return NON_FINITE, worst_i
    if worst > MAX_REL_CHANGE:
        return UNSTABLE, worst_i
    for i in range(X_PIS, X_T5 + 1, 2):
        if not (1e3 < x[i] < 1e8) or not (150.0 < x[i + 1] < 3500.0):
            return OUT_OF_RANGE, (i - X_PIS) // 2
    if x[X_NL] <= 0.0 or x[X_NH] <= 0.0:
        return OUT_OF_RANGE, -1
    return OK, worst_i


@njit(cache=True)
def run_steps(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax, n):
    """Advance n steps at constant inputs; stops at the first failing step."""
    status, which = OK, -1
    for _ in range(n):
        status, which = step(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax)
        if status != OK:
            break
    return status, which
