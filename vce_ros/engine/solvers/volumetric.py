"""CLM_V (conventional) and CLM_ImV (improved) volumetric dynamics: one flow path per step.

State ``x`` (indices ``X_*``): rotor speeds (rpm), the outlet total pressure (Pa) and total
temperature (K) of seven volumes, the static pressures the outer streams met at the two
mixers in the last step (warm starts, and Eq. 12 of the conventional method) and the MSV
opening (1 open, 0 shut).

| volume | where | its pressure sets |
| --- | --- | --- |
| I,s | fan-CDFS duct 21 -> 22 | fan exit, ``Pt21 = P_Is / sigma_fc`` |
| I,d | first bypass, 224 | CDFS exit, ``Pt24 = Pt224 / sigma1`` |
| II | rear combustor, 32 -> 4 | HPC exit, ``Pt3 = Pt4 / sigma2`` |
| III | HPT-LPT duct, 43 -> 44 | HPT exit, ``Pt42 = Pt44 / sigma3`` |
| IV | mixer inner inlet, 6 | LPT exit, ``Pt5 = Pt6 / sigma4`` |
| V | rear afterburner, 67 -> 7 | mixer exit, ``Pt65 = Pt7 / sigma5`` |
| RB | rear bypass duct, 15 -> 163 | front-mixer exit Pt15, rear-mixer outer inlet Pt163 |

Each step sets the pressure ratios from the volume pressures, runs the flow path once,
takes each volume's inflow and outflow, and integrates the volume equations (``volume``)
and the shafts by explicit Euler. The two methods differ only at the mixers, which decide
the flows out of the volumes that feed them (I,s through the MSV, I,d, RB, IV):

* conventional (CLM_V): the inner streams keep their own volume state and their outflow
  follows the paper's Eq. 12, ``m_out = m_in Ps_inner / Ps_outer`` (outer static pressure
  of the last step); momentum with the exit pressure (RB, or V through sigma5) then fixes
  only the outer stream's static pressure and flow. Volume V's pressure reaches upstream
  through the outer (bypass) streams only, and nothing holds the mixer static pressures
  equal during a transient (they are equal at a steady state, where Eq. 12 balances).
* improved (CLM_ImV), pressure ratio collaborative updating: each mixer is solved for the
  common inlet static pressure that satisfies momentum with the exit pressure
  (``mixer.mix_back_solve``, static pressure balance ``Ps_inner = Ps_outer`` at every step), so
  the pressure of volume V acts on both streams at once: the rear mixer sets the outflows of
  volume IV (LPT side) and of the rear bypass, the front mixer those of I,d (CDFS side) and
  of I,s through the MSV (fan side).

Deviations from the paper, on purpose (good physics over the letter), none of which moves
a steady state: (1) volumes I,s and I,d are both always present and a rear-bypass volume
RB is added. Setting a compressor pressure ratio straight from a back-solved mixer pressure
(Pt13 -> fan, Pt224 -> CDFS) closes algebraic loops such as
W13 = W2 - W_CDFS -> Pt13 -> PR_fan -> W2 whose gain on this engine's maps is well above
one (W13 is a small difference of two large flows, and the CDFS line is steep), so they
diverge at any step size; and a mixer fed from two given total pressures towards a given
exit total pressure is nearly singular (its inlet static pressure is weakly determined), so
the rear-bypass duct's capacitance is what makes the split between the streams well posed.
(2) The MSV is an opening that scales the second-bypass inlet area at the front mixer; a
mode switch is a continuous change of that area and needs no change of volume set.
"""
import math

import numpy as np
from numba import njit

from vce_ros.engine.thermo import gas
from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.solvers.flowpath import (A_DNH, A_DNL, A_MIXOK, A_MSV, AMB_PT0, PS, PT, S13,
                                             S15, S163, S2, S21, S22, S224, S24, S25, S27, S3, S4,
                                             S42, S44, S5, S6, S65, S7, TT, U_ALT, U_MSV, U_WF, W,
                                             compression, fvabi_areas, hp_turbine, lp_turbine,
                                             mixer_statics, nozzle_and_performance, set_station,
                                             shaft_powers, trace_into)
from vce_ros.engine.thermo.gasdyn import impulse, orifice_flow, total_pressure_from_impulse
from vce_ros.engine.solvers.nr import move_valve
from vce_ros.engine.components.mixer import (exit_impulse, mix_back_solve, mixed_stagnation,
                                             stream_static)
from vce_ros.engine.components.shaft import speed_rate
from vce_ros.engine.components.volume import volume_rates

(X_NL, X_NH, X_PIS, X_TIS, X_PID, X_TID, X_P2, X_T2, X_P3, X_T3, X_P4, X_T4, X_P5, X_T5,
 X_PS13, X_PS224, X_PS6, X_MSV) = range(18)
N_STATE = 18
N_VOL = 6
VOLUME_LABELS = ("I_s", "I_d", "II", "III", "IV", "V")
# status codes of a step
OK, NON_FINITE, OUT_OF_RANGE, UNSTABLE = 0, 3, 4, 5
MAX_REL_CHANGE = 0.2  # largest relative change of a volume pressure in one step
EQ12_EXPONENT = 0.5


@njit(cache=True, error_model="numpy")
def _pressure_ratios(prm, amb, x):
    """Fan, CDFS, HPC, HPT and LPT pressure ratios from the volume pressures."""
    pt21 = x[X_PIS] / prm.sigma_fc
    pt24 = x[X_PID] / prm.sigma_1
    return (pt21 / (amb[AMB_PT0] * prm.sigma_inlet), pt24 / (pt21 * prm.sigma_fc),
            x[X_P2] / prm.sigma_2 / (pt24 * prm.sigma_cs), x[X_P2] / (x[X_P3] / prm.sigma_3),
            x[X_P3] / (x[X_P4] / prm.sigma_4))


@njit(cache=True, error_model="numpy")
def _eq12(w_in, pt_own, tt, far, a, ps_ref):
    """Volume outflow into a mixer after the paper's Eq. 12 (kg/s).

    ``m_out = m_in (Ps_own / Ps_ref)^EQ12_EXPONENT``, ``Ps_own`` the static pressure of the
    inflow at the volume's state and ``Ps_ref`` the mixer's. The paper's ratio is linear;
    the square root halves the gain of the loop that Ps_ref closes through the outflow
    (above one for a single stream dumping into the front mixer with the MSV shut) and
    leaves every steady state unchanged (ratio 1).
    """
    if w_in <= 0.0 or a <= 0.0:
        return 0.0
    return w_in * (stream_static(w_in, pt_own, tt, far, a) / ps_ref) ** EQ12_EXPONENT


@njit(cache=True, error_model="numpy")
def _second_bypass_flow(w_in, pt13, tt21, a13_open, ps_ref):
    """Flow through the MSV into the front mixer (kg/s).

    Eq. 12 of the fan-exit volume, limited by what the MSV opening passes from Pt13 into
    the mixer static pressure, so that the second-bypass flow goes to zero as the MSV
    shuts (the NR residual uses the same valve relation).
    """
    if a13_open <= 0.0:
        return 0.0
    k, r = gas.gamma(tt21, 0.0), gas.gas_constant(0.0)
    return min(_eq12(w_in, pt13, tt21, 0.0, a13_open, ps_ref),
               max(orifice_flow(pt13, tt21, a13_open, ps_ref, k, r), 0.0))


@njit(cache=True, error_model="numpy")
def _conventional_mixers(prm, x, msv, w13, w224, tt15, w6, far6, st):
    """Outer-path propagation: momentum with the inner streams at their volume states.

    Returns (pt13, pt163, ps13, ps224, ps163, ps6) at the mixer inlets; the reference
    statics for Eq. 12 of the next step are the outer streams' (Ps13 for 13 and 224,
    Ps163 for 6).
    """
    tt6, tt21, tt224 = x[X_T4], st[S21, TT], x[X_TID]
    w15 = w13 + w224
    tt65, far65 = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far6)
    k6, r6 = gas.gamma(tt6, far6), gas.gas_constant(far6)
    r0 = gas.gas_constant(0.0)
    imp163 = (exit_impulse(w15 + w6, x[X_P5] / prm.sigma_5, tt65, far65, prm.a65)
              - impulse(w6, x[X_P4], tt6, prm.a6, k6, r6))
    pt163 = total_pressure_from_impulse(imp163, w15, tt15, prm.a163, gas.gamma(tt15, 0.0), r0)
    ps163 = stream_static(w15, pt163, tt15, 0.0, prm.a163)
    ps6 = stream_static(w6, x[X_P4], tt6, far6, prm.a6)
    pt15 = pt163 / prm.sigma_rb
    a13, a224 = fvabi_areas(prm, msv)
    ps224 = stream_static(w224, x[X_PID], tt224, 0.0, a224)
    pt13, ps13 = st[S21, PT] * prm.sigma_sb, ps224
    if w13 > 0.0 and msv > 0.0:
        imp13 = (exit_impulse(w15, pt15, tt15, 0.0, prm.a15)
                 - impulse(w224, x[X_PID], tt224, a224, gas.gamma(tt224, 0.0), r0))
        pt13_m = total_pressure_from_impulse(imp13, w13, tt21, a13, gas.gamma(tt21, 0.0), r0)
        if imp13 > 0.0 and pt13_m > 0.0 and math.isfinite(pt13_m):
            pt13 = pt13_m
            ps13 = stream_static(w13, pt13, tt21, 0.0, a13)
    else:
        _, _, ps13, _ = mix_back_solve(0.0, tt21, 0.0, 0.0, w224, tt224, 0.0, a224, pt15,
                                       prm.a15, x[X_PS224])
    x[X_PS13], x[X_PS224], x[X_PS6] = ps13, ps13, ps163
    return pt13, pt163, ps13, ps224, ps163, ps6


@njit(cache=True, error_model="numpy")
def _improved_mixers(prm, x, msv, w13, w224, tt15, w6, far6, st):
    """Pressure ratio collaborative updating: back-solve both mixers from Pt65 = Pt7/sigma5.

    Momentum plus a common inlet static pressure at the rear mixer give Pt6 and Pt163;
    Pt15 = Pt163/sigma_rb, and the front mixer likewise gives Pt13 and Pt224. Returns the
    mixer-side (pt13, pt163, ps_front, ps_front, ps_rear, ps_rear) and a converged flag.
    """
    pt163, pt6, ps_r, ok_r = mix_back_solve(w13 + w224, tt15, 0.0, prm.a163, w6, x[X_T4],
                                            far6, prm.a6, x[X_P5] / prm.sigma_5, prm.a65,
                                            x[X_PS6])
    a13, a224 = fvabi_areas(prm, msv)
    pt13, pt224, ps_f, ok_f = mix_back_solve(w13, st[S21, TT], 0.0, a13, w224,
                                             x[X_TID], 0.0, a224, pt163 / prm.sigma_rb,
                                             prm.a15, x[X_PS224])
    x[X_PS13], x[X_PS224], x[X_PS6] = ps_f, ps_f, ps_r
    st[S224, PT], st[S6, PT] = pt224, pt6
    return pt13, pt163, ps_f, ps_f, ps_r, ps_r, min(ok_r, ok_f)


@njit(cache=True, error_model="numpy")
def _integrate(x, i_p, rates, dt):
    """Euler update of one volume; returns the relative pressure change."""
    p_old = x[i_p]
    x[i_p] += rates[0] * dt
    x[i_p + 1] += rates[1] * dt
    return abs(x[i_p] - p_old) / p_old


@njit(cache=True, error_model="numpy")
def step(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax):
    """Advance the state x by one explicit Euler step dt (s). Returns (status, volume index).

    Stations and aux hold the flow path evaluated at the start of the step.
    """
    msv, nl, nh = x[X_MSV], x[X_NL], x[X_NH]
    pr_fan, pr_cdfs, pr_hpc, pr_hpt, pr_lpt = _pressure_ratios(prm, amb, x)
    compression(prm, maps, sc, amb, nl, nh, pr_fan, pr_cdfs, pr_hpc, x[X_TIS], st, ax)
    w2, w24, w25, w27 = st[S2, W], st[S24, W], st[S25, W], st[S27, W]
    wf = u[U_WF]
    far4 = wf / w25
    set_station(st, S4, x[X_P2], x[X_T2], 0.0, far4)
    st[S4, W] = hp_turbine(prm, maps, sc, nh, x[X_P2], x[X_T2], far4, pr_hpt, st, ax)
    set_station(st, S44, x[X_P3], x[X_T3], 0.0, far4)
    st[S44, W] = lp_turbine(prm, maps, sc, nl, x[X_P3], x[X_T3], far4, pr_lpt, u[U_ALT], st,
                            ax)
    w_hpt, w_lpt = st[S4, W], st[S44, W]
    tt21, tt224, tt6 = st[S21, TT], x[X_TID], x[X_T4]
    pt13_own = st[S21, PT] * prm.sigma_sb
    a13, a224 = fvabi_areas(prm, msv)
    w13 = _second_bypass_flow(w2 - w24, pt13_own, tt21, a13, x[X_PS13])
    w224 = _eq12(w27, x[X_PID], tt224, 0.0, a224, x[X_PS224])
    w6 = _eq12(w_lpt, x[X_P4], tt6, far4, prm.a6, x[X_PS6])
    w15 = w13 + w224
    tt15, _ = mixed_stagnation(w13, tt21, 0.0, w224, tt224, 0.0)
    set_station(st, S224, x[X_PID], tt224, w224, 0.0)
    set_station(st, S6, x[X_P4], tt6, w6, far4)
    if improved:
        pt13, pt163, ps13, ps224, ps163, ps6, ax[A_MIXOK] = _improved_mixers(
            prm, x, msv, w13, w224, tt15, w6, far4, st)
    else:
        pt13, pt163, ps13, ps224, ps163, ps6 = _conventional_mixers(prm, x, msv, w13, w224,
                                                                    tt15, w6, far4, st)
        ax[A_MIXOK] = 1.0
    tt65, far65 = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far4)
    w65 = w15 + w6
    set_station(st, S13, pt13, tt21, w13, 0.0)
    set_station(st, S15, pt163 / prm.sigma_rb, tt15, w15, 0.0)
    set_station(st, S163, pt163, tt15, w15, 0.0)
    set_station(st, S65, x[X_P5] / prm.sigma_5, tt65, w65, far65)
    set_station(st, S7, x[X_P5], x[X_T5], w65, far65)
    w_noz = nozzle_and_performance(prm, amb, u, x[X_P5], x[X_T5], far65, st, ax)
    mixer_statics(prm, msv, st)
    st[S13, PS], st[S224, PS], st[S163, PS], st[S6, PS] = ps13, ps224, ps163, ps6
    ax[A_MSV] = msv
    net_low, net_high = shaft_powers(prm, ax)
    ax[A_DNL] = speed_rate(net_low, prm.j_low, nl)
    ax[A_DNH] = speed_rate(net_high, prm.j_high, nh)
    flows = np.array([
        [x[X_PIS], x[X_TIS], 0.0, w2, gas.h(st[S21, TT], 0.0), 0.0, 0.0, w24 + w13],
        [x[X_PID], tt224, 0.0, w27, gas.h(st[S24, TT], 0.0), 0.0, 0.0, w224],
        [x[X_P2], x[X_T2], far4, w25, gas.h(st[S3, TT], 0.0), wf,
         heat_release(wf, prm.eta_c, prm.t_fuel), w_hpt],
        [x[X_P3], x[X_T3], far4, w_hpt, gas.h(st[S42, TT], far4), 0.0, 0.0, w_lpt],
        [x[X_P4], tt6, far4, w_lpt, gas.h(st[S5, TT], far4), 0.0, 0.0, w6],
        [x[X_P5], x[X_T5], far65, w65, gas.h(tt65, far65), 0.0, 0.0, w_noz]])
    worst, worst_i = 0.0, -1
    for i in range(N_VOL):
        f = flows[i]
        rates = volume_rates(f[0], f[1], f[2], vols[i], f[3], f[4], f[5], f[6], f[7])
        c = _integrate(x, X_PIS + 2 * i, rates, dt)
        if c > worst:
            worst, worst_i = c, i
    x[X_NL] += dt * ax[A_DNL]
    x[X_NH] += dt * ax[A_DNH]
    x[X_MSV] = move_valve(x[X_MSV], u[U_MSV], prm.msv_rate, dt)
    return _check(x, worst, worst_i)


@njit(cache=True, error_model="numpy")
def _check(x, worst, worst_i):
    """Stability guard: finite, physical, and no volume pressure jumping in one step."""
    for i in range(N_STATE):
        if not math.isfinite(x[i]):
            return NON_FINITE, worst_i
    if worst > MAX_REL_CHANGE:
        return UNSTABLE, worst_i
    for i in range(N_VOL):
        p, t = x[X_PIS + 2 * i], x[X_PIS + 2 * i + 1]
        if not (1e3 < p < 1e8) or not (150.0 < t < 3500.0):
            return OUT_OF_RANGE, i
    if x[X_NL] <= 0.0 or x[X_NH] <= 0.0:
        return OUT_OF_RANGE, -1
    return OK, worst_i


@njit(cache=True, error_model="numpy")
def run_steps(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax, n):
    """Advance n steps at constant inputs; stops at the first failing step."""
    status, which = OK, -1
    for _ in range(n):
        status, which = step(prm, maps, sc, amb, u, vols, dt, improved, x, st, ax)
        if status != OK:
            break
    return status, which


STATUS_WORDS = {NON_FINITE: "a non-finite state", OUT_OF_RANGE: "a state outside its "
                "physical range", UNSTABLE: "a volume pressure changing by over 20 % in one "
                "step (step too large for the volume)"}


def describe(status, which, dt, vols):
    """Error text for a failed step naming the step size and the volumes."""
    where = VOLUME_LABELS[which] if 0 <= which < len(VOLUME_LABELS) else "rotor speeds"
    sizes = ", ".join(f"{n}={v:g}" for n, v in zip(VOLUME_LABELS, vols))
    return (f"stability guard: {STATUS_WORDS.get(status, 'failure')} at volume {where}, "
            f"step {dt:g} s, volumes m^3 [{sizes}]; use a smaller step or larger volumes")


def initial_state(st, x_nr, msv):
    """Volumetric state at a (steady) NR operating point: volumes at their stations."""
    x = np.zeros(N_STATE)
    x[X_NL], x[X_NH] = x_nr[5], x_nr[6]
    for i, label in enumerate((S22, S224, S4, S44, S6, S7)):
        x[X_PIS + 2 * i], x[X_PIS + 2 * i + 1] = st[label, PT], st[label, TT]
    x[X_PS13], x[X_PS224], x[X_PS6] = st[S13, PS], st[S224, PS], st[S163, PS]
    x[X_MSV] = msv
    return x


@njit(cache=True, error_model="numpy")
def run_inputs(prm, maps, sc, amb, inputs, vols, dt, improved, t0, x, st, ax, rows):
    """Transient over the rows of ``inputs`` (per-step commands); traces into ``rows``.

    Stops at the first failing step. Returns (steps done, status, volume index).
    """
    for i in range(inputs.shape[0]):
        status, which = step(prm, maps, sc, amb, inputs[i], vols, dt, improved, x, st, ax)
        trace_into(t0 + i * dt, inputs[i], st, ax, status, 0.0, rows[i])
        if status != OK:
            return i + 1, status, which
    return inputs.shape[0], OK, -1
