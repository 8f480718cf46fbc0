"""CLM_V: conventional volumetric dynamics (the paper's baseline), one flow path per step.

State ``x`` (indices ``XV``): rotor speeds (rpm), the outlet total pressure (Pa) and total
temperature (K) of six volumes, the static pressures the outer streams met at the two
mixers in the last step (Eq. 12 references) and the MSV opening (1 open, 0 shut).

| volume | where | its pressure sets |
| --- | --- | --- |
| I,s | fan-CDFS duct 21 -> 22 | fan exit, ``Pt21 = P_Is / sigma_fc`` |
| I,d | first bypass, 224 | CDFS exit, ``Pt24 = Pt224 / sigma1`` |
| II | rear combustor and NGV, 32 -> 41 | HPC exit, ``Pt3 = Pt4 / sigma2`` |
| III | HPT-LPT duct, 43 -> 44 | HPT exit, ``Pt42 = Pt44 / sigma3`` |
| IV | mixer inner inlet, 6 | LPT exit, ``Pt5 = Pt6 / sigma4`` |
| V | rear afterburner, 67 -> 7 | mixer exit, ``Pt65 = Pt7 / sigma5`` (dry; ``reheat_pt65``) |

Each step sets the pressure ratios from the volume pressures, runs the flow path once,
takes each volume's inflow and outflow, and updates the volumes (``volume``, semi-implicit)
and the shafts (explicit Euler). At the mixers the inner streams keep their own volume
state and their outflow follows the paper's Eq. 12, ``m_out = m_in (Ps_own / Ps_ref)^0.5``
(outer static pressure of the last step); momentum with the exit pressure (volume V through
sigma5) then fixes only the outer stream's static pressure and flow. Volume V's pressure
thus reaches upstream through the outer (bypass) streams only, and nothing holds the mixer
static pressures equal during a transient (they are equal at a steady state, where Eq. 12
balances). Reported mixer-inlet statics come from each stream's own state (fan exit for 13,
volume I,d for 224, volume IV for 6, the forward-mixed front-mixer exit for 163).

Departures from the paper, none of which moves a steady state: volumes I,s and I,d are
both always present; the MSV is an opening that scales the second-bypass inlet area, so a
mode switch is a continuous change of that area; Eq. 12 takes a square root (see
``_eq12``); the volumes are updated by the linearly implicit step of ``volume``.
"""
import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.vocabulary import VOLUME_NAMES
from vce_ros.engine.components.bleed import burner_air, core_fars
from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.solvers.flowpath import (A_DNH, A_DNL, A_MIXOK, A_MSV, A_WNGV, AMB_PT0, FAR,
                                             PS, PT, S13, S15, S163, S2, S21, S22, S224, S24, S25,
                                             S27, S3, S41, S43, S44, S5, S6, S65, S7, TT, U_ALT,
                                             N_U, U_MSV, U_WF, U_WFAB, W, compression, fvabi_areas,
                                             hpt_from_volume, lp_turbine, mixer_statics,
                                             nozzle_and_performance,
                                             rear_mixer_areas, reheat_pt65, reheat_volume,
                                             set_station, shaft_powers, trace_into)
from vce_ros.engine.thermo.gasdyn import impulse, orifice_flow, total_pressure_from_impulse
from vce_ros.engine.solvers.nr import XN, move_valve
from vce_ros.engine.components.mixer import (exit_impulse, mix_back_solve, mix_forward,
                                             mixed_stagnation, stream_static)
from vce_ros.engine.components.shaft import speed_after, speed_rate
from vce_ros.engine.components.volume import advance_volume
from vce_ros.engine.solvers.status import OK, check_volumes, describe_volume_failure
from vce_ros.engine.solvers.sub_steps import (previous_commands, ramped_commands,
                                              sub_steps_wanted, surging)

class XV(IntEnum):
    """Indices of the CLM_V state vector."""

    NL = 0
    NH = 1
    PIS = 2
    TIS = 3
    PID = 4
    TID = 5
    P2 = 6
    T2 = 7
    P3 = 8
    T3 = 9
    P4 = 10
    T4 = 11
    P5 = 12
    T5 = 13
    PS13 = 14
    PS224 = 15
    PS6 = 16
    MSV = 17


N_STATE = len(XV)
N_DYNAMIC = XV.T5 + 1  # speeds and volume states: what settles
N_VOL = 6
VOLUME_LABELS = VOLUME_NAMES
EQ12_EXPONENT = 0.5


@njit(cache=True, error_model="numpy")
def _pressure_ratios(prm, amb, x):
    """Fan, CDFS, HPC, HPT and LPT pressure ratios from the volume pressures."""
    pt21 = x[XV.PIS] / prm.sigma_fc
    pt24 = x[XV.PID] / prm.sigma_1
    return (pt21 / (amb[AMB_PT0] * prm.sigma_inlet), pt24 / (pt21 * prm.sigma_fc),
            x[XV.P2] / prm.sigma_2 / (pt24 * prm.sigma_cs), x[XV.P2] / (x[XV.P3] / prm.sigma_3),
            x[XV.P3] / (x[XV.P4] / prm.sigma_4))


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
def _conventional_mixers(prm, ax, x, msv, w13, w224, tt15, w6, far6, pt65, st):
    """Outer-path propagation: momentum with the inner streams at their volume states.

    Sets the reference statics of Eq. 12 for the next step in x: the outer streams' (Ps13
    for 13 and 224, Ps163 for 6).
    """
    tt6, tt21, tt224 = x[XV.T4], st[S21, TT], x[XV.TID]
    w15 = w13 + w224
    tt65, far65 = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far6)
    k6, r6 = gas.gamma(tt6, far6), gas.gas_constant(far6)
    r0 = gas.gas_constant(0.0)
    a163, a6 = rear_mixer_areas(prm, ax)
    imp163 = (exit_impulse(w15 + w6, pt65, tt65, far65, prm.a65)
              - impulse(w6, x[XV.P4], tt6, a6, k6, r6))
    pt163 = total_pressure_from_impulse(imp163, w15, tt15, a163, gas.gamma(tt15, 0.0), r0)
    ps163 = stream_static(w15, pt163, tt15, 0.0, a163)
    pt15 = pt163 / prm.sigma_rb
    a13, a224 = fvabi_areas(prm, msv, ax)
    ps224 = stream_static(w224, x[XV.PID], tt224, 0.0, a224)
    pt13, ps13 = st[S21, PT] * prm.sigma_sb, ps224
    if w13 > 0.0 and msv > 0.0:
        imp13 = (exit_impulse(w15, pt15, tt15, 0.0, prm.a15)
                 - impulse(w224, x[XV.PID], tt224, a224, gas.gamma(tt224, 0.0), r0))
        pt13_m = total_pressure_from_impulse(imp13, w13, tt21, a13, gas.gamma(tt21, 0.0), r0)
        if imp13 > 0.0 and pt13_m > 0.0 and math.isfinite(pt13_m):
            pt13 = pt13_m
            ps13 = stream_static(w13, pt13, tt21, 0.0, a13)
    else:
        _, _, ps13, _ = mix_back_solve(0.0, tt21, 0.0, 0.0, w224, tt224, 0.0, a224, pt15,
                                       prm.a15, x[XV.PS224])
    x[XV.PS13], x[XV.PS224], x[XV.PS6] = ps13, ps13, ps163


@njit(cache=True, error_model="numpy")
def _own_mixer_stations(prm, ax, msv, pt65, tt65, far65, st):
    """Stations 15, 163, 65 from the streams' own states; each inlet's own static."""
    a13, a224 = fvabi_areas(prm, msv, ax)
    pt15, tt15, _ = mix_forward(st[S13, W], st[S13, PT], st[S13, TT], 0.0, a13, st[S224, W],
                                st[S224, PT], st[S224, TT], 0.0, a224, prm.a15)
    w15 = st[S13, W] + st[S224, W]
    set_station(st, S15, pt15, tt15, w15, 0.0)
    set_station(st, S163, pt15 * prm.sigma_rb, tt15, w15, 0.0)
    set_station(st, S65, pt65, tt65, w15 + st[S6, W], far65)
    mixer_statics(prm, msv, st, ax)


@njit(cache=True, error_model="numpy")
def step(model, amb, u, vols, dt, x, st, ax):
    """Advance the state x by one step dt (s). Returns (status, volume index).

    Stations and aux hold the flow path evaluated at the start of the step.
    """
    prm = model.prm
    msv, nl, nh = x[XV.MSV], x[XV.NL], x[XV.NH]
    pr_fan, pr_cdfs, pr_hpc, pr_hpt, pr_lpt = _pressure_ratios(prm, amb, x)
    compression(model, amb, u, msv, nl, nh, pr_fan, pr_cdfs, pr_hpc, x[XV.TIS], st, ax)
    w2, w24, w25, w27 = st[S2, W], st[S24, W], st[S25, W], st[S27, W]
    wf = u[U_WF]
    burned, far41, far43, far6 = core_fars(prm, wf, w25)
    w_hpt = hpt_from_volume(model, wf, nh, x[XV.P2], x[XV.T2], far41, pr_hpt, st, ax)
    set_station(st, S44, x[XV.P3], x[XV.T3], 0.0, far43)
    st[S44, W] = lp_turbine(model, nl, x[XV.P3], x[XV.T3], far43, pr_lpt, u[U_ALT], st,
                            ax)
    w_lpt = st[S44, W]
    tt21, tt224, tt6 = st[S21, TT], x[XV.TID], x[XV.T4]
    pt13_own = st[S21, PT] * prm.sigma_sb
    a13, a224 = fvabi_areas(prm, msv, ax)
    w13 = _second_bypass_flow(w2 - w24, pt13_own, tt21, a13, x[XV.PS13])
    w224 = _eq12(w27, x[XV.PID], tt224, 0.0, a224, x[XV.PS224])
    w6 = _eq12(st[S5, W], x[XV.P4], tt6, far6, rear_mixer_areas(prm, ax)[1], x[XV.PS6])
    w15 = w13 + w224
    tt15, _ = mixed_stagnation(w13, tt21, 0.0, w224, tt224, 0.0)
    set_station(st, S224, x[XV.PID], tt224, w224, 0.0)
    set_station(st, S6, x[XV.P4], tt6, w6, far6)
    pt65 = reheat_pt65(prm, u, x[XV.P5], x[XV.T5], w15, tt15, w6, tt6, far6)
    _conventional_mixers(prm, ax, x, msv, w13, w224, tt15, w6, far6, pt65, st)
    ax[A_MIXOK] = 1.0
    tt65, far65 = mixed_stagnation(w15, tt15, 0.0, w6, tt6, far6)
    w65 = w15 + w6
    set_station(st, S13, pt13_own, tt21, w13, 0.0)
    _own_mixer_stations(prm, ax, msv, pt65, tt65, far65, st)
    q_ab, far7 = reheat_volume(prm, u, x[XV.P5], x[XV.T5], st, ax)
    w_noz = nozzle_and_performance(prm, amb, u, x[XV.P5], x[XV.T5], far7, st, ax)
    ax[A_MSV] = msv
    net_low, net_high = shaft_powers(prm, ax)
    ax[A_DNL] = speed_rate(net_low, prm.j_low, nl)
    ax[A_DNH] = speed_rate(net_high, prm.j_high, nh)
    q_fuel = heat_release(burned, prm.eta_c, prm.t_fuel)  # burned fuel's heat
    w_air41 = burner_air(prm, w25) + ax[A_WNGV]  # combustor and NGV cooling air into II
    changes = (
        advance_volume(x, XV.PIS, 0.0, vols[0], w2, gas.h(st[S21, TT], 0.0), 0.0, 0.0,
                       w24 + w13, dt),
        advance_volume(x, XV.PID, 0.0, vols[1], w27, gas.h(st[S24, TT], 0.0), 0.0, 0.0, w224,
                       dt),
        advance_volume(x, XV.P2, far41, vols[2], w_air41, gas.h(st[S3, TT], 0.0), wf,
                       q_fuel, w_hpt, dt),
        advance_volume(x, XV.P3, far43, vols[3], st[S43, W], gas.h(st[S43, TT], st[S43, FAR]),
                       0.0, 0.0, w_lpt, dt),
        advance_volume(x, XV.P4, far6, vols[4], st[S5, W], gas.h(st[S5, TT], st[S5, FAR]), 0.0,
                       0.0, w6, dt),
        advance_volume(x, XV.P5, far7, vols[5], w65, gas.h(tt65, far65), u[U_WFAB], q_ab, w_noz,
                       dt))
    x[XV.NL] = speed_after(x[XV.NL], ax[A_DNL], dt)
    x[XV.NH] = speed_after(x[XV.NH], ax[A_DNH], dt)
    x[XV.MSV] = move_valve(x[XV.MSV], u[U_MSV], prm.msv_rate, dt)
    return check_volumes(x, N_DYNAMIC, XV.PIS, changes, prm)


def describe(status, which, dt, vols):
    """Error text for a failed step naming the step size and the volumes."""
    return describe_volume_failure(status, which, dt, VOLUME_LABELS, vols)


def initial_state(st, x_nr, msv):
    """Volumetric state at a (steady) NR operating point: volumes at their stations."""
    x = np.zeros(N_STATE)
    x[XV.NL], x[XV.NH] = x_nr[XN.NL], x_nr[XN.NH]
    for i, label in enumerate((S22, S224, S41, S44, S6, S7)):
        x[XV.PIS + 2 * i], x[XV.PIS + 2 * i + 1] = st[label, PT], st[label, TT]
    x[XV.PS13], x[XV.PS224], x[XV.PS6] = st[S13, PS], st[S224, PS], st[S163, PS]
    x[XV.MSV] = msv
    return x


class Work(NamedTuple):
    """What a CLM_V run works on, besides the model and the station tables."""

    vols: np.ndarray    # the virtual volumes, m^3 (``VOLUME_LABELS``)
    x: np.ndarray       # the state (``XV``)
    good: np.ndarray    # the last good state
    u_last: np.ndarray  # the commands of the last step (NaN: none yet)


def new_work(vols, x):
    """A run's arrays for volumes ``vols`` (m^3) from the state x (used in place)."""
    return Work(np.asarray(vols, dtype=float), x, x.copy(), np.full(N_U, np.nan))


@njit(cache=True, error_model="numpy")
def traced_step(model, amb, u, u_prev, dt, t, work, st, ax, row):
    """One step dt from the last good state ``work.good`` (= x), traced into ``row`` at t.

    As CLM_ImV's (``improved_run.traced_step``): a step that fails is tried again from the
    good state as 2, 4, ... ``2**MAX_HALVINGS`` sub-steps, and once a try has failed the
    sub-steps take the commands from ``u_prev`` to ``u`` in equal parts; a step that ends
    with a compressor past its surge line goes in sub-steps of at most ``SURGE_STEP_S``
    (``sub_steps``). The row then holds the start of the first sub-step. Returns (status,
    volume index, sub-steps: 1 if the step went in one).
    """
    x, n, ramp = work.x, 1, False
    while True:
        for k in range(n):
            u_k = ramped_commands(u_prev, u, (k + 1) / n) if ramp else u
            status, which = step(model, amb, u_k, work.vols, dt / n, x, st, ax)
            if k == 0 or status != OK:
                status = trace_into(t, u, st, ax, status, 0.0, row)
            if status != OK:
                break
        wanted = sub_steps_wanted(status == OK, surging(ax), dt, n)
        if wanted == n:
            return status, which, n
        ramp = ramp or status != OK
        x[:] = work.good
        n = wanted


@njit(cache=True, error_model="numpy")
def run_inputs(model, amb, inputs, dt, t0, work, st, ax, rows):
    """Transient over the rows of ``inputs`` (per-step commands); traces into ``rows``.

    A step that fails even in sub-steps (``traced_step``) is traced with its status, then
    the last good state is restored and the run goes on. ``work.u_last``: the commands of
    the step before the first (NaN: none); left at the last row's. Returns (worst status,
    0.0, failed steps, volume of the first failure, steps that needed sub-steps).
    """
    x, good, u_last = work.x, work.good, work.u_last
    good[:] = x
    worst, failures, where, split = OK, 0, -1, 0
    for i in range(inputs.shape[0]):
        u_prev = previous_commands(inputs, i, u_last)
        status, which, n = traced_step(model, amb, inputs[i], u_prev, dt, t0 + i * dt, work,
                                       st, ax, rows[i])
        if status != OK:
            where = which if failures == 0 else where
            failures += 1
            worst = max(worst, status)
            x[:] = good
        split += status == OK and n > 1
        good[:] = x
    if inputs.shape[0]:
        u_last[:] = inputs[inputs.shape[0] - 1]
    return worst, 0.0, failures, where, split
