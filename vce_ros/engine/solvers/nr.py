"""CLM_NR: Newton-Raphson matching of the flow path.

Unknowns ``x`` = [PR_fan, PR_cdfs, PR_hpc, PR_hpt, PR_lpt, nL rpm, nH rpm, Pt15 / Pt2]: the
paper's seven and the front mixer's exit total pressure over the fan inlet's (scale-free like
the pressure ratios, so a guess holds at any flight condition). Residuals, each normalised:

0. the fan condition and 5. the CDFS condition of ``front_mixer`` at Pt15 (the front
   mixer back-solved from its exit, as CLM_ImV does: with the MSV shut the fan condition
   is fan-CDFS flow continuity; with the bypass duct choked, at the total its flow needs,
   ``front_mixer.exit_total``);
1. HPT flow continuity (at 41, the NGV cooling in); 2. LPT flow continuity (at 44, the
   HPT rotor cooling in);
3. rear mixer static pressure balance Ps163 = Ps6 (flow form), Pt163 = Pt15 sigma_rb;
4. nozzle flow continuity (the afterburner between, ``flowpath.afterburner``); 6. low-shaft
   and 7. high-shaft power balance (steady only).

Why Pt15 is an unknown: in deep fuel cuts the bypass streams reach the front mixer inlets'
choking capacity. A choked inlet's flow is set by the pressure upstream of it, and the
pressure downstream no longer reaches back up; the back-solve keeps that (the condition holds
the flow at capacity), where the forward form, each stream's static computed from its flow,
had an infinite slope and no root there.

A steady solve uses all eight; a transient step fixes the speeds (integrated explicitly
from the power imbalance) and solves the other six. Finite-difference Jacobian, damped
and limited Newton steps with backtracking, Broyden rank-one updates between Jacobian
evaluations, the previous solution as the initial guess.
"""
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from vce_ros.engine.jit import njit
from vce_ros.engine.thermo import gas
from vce_ros.engine.solvers.flowpath import (A_DNH, A_DNL, A_MSV, AMB_PT0, FAR, PS, PT, S13,
                                             S15, S163, S2, S21, S224, S24, S27, S41, S43, S44, S5,
                                             S6, S65, S7, TT, U_ALT, U_MSV, U_WF, W, afterburner,
                                             combustion, compression, fvabi_areas, hp_turbine,
                                             lp_turbine, mixer_statics, nozzle_and_performance,
                                             rear_mixer_areas, set_station, shaft_powers,
                                             trace_into)
from vce_ros.engine.thermo.gasdyn import orifice_flow
from vce_ros.engine.solvers.linalg import broyden_update, lu_solve, max_abs
from vce_ros.engine.components.mixer import mix_forward, stream_static
from vce_ros.engine.solvers.front_mixer import exit_total, front_conditions, front_inflows
from vce_ros.engine.solvers.status import NOT_CONVERGED, OK, SINGULAR
from vce_ros.engine.components.shaft import speed_after, speed_rate



class XN(IntEnum):
    """Indices of the CLM_NR unknowns: pressure ratios, speeds (rpm), Pt15 / Pt2."""

    PR_FAN = 0
    PR_CDFS = 1
    PR_HPC = 2
    PR_HPT = 3
    PR_LPT = 4
    NL = 5
    NH = 6
    PT15 = 7  # the front mixer exit total pressure over the fan inlet total pressure


class Work(NamedTuple):
    """What a CLM_NR run works on, besides the model and the station tables."""

    msv: np.ndarray  # (1,): the MSV opening (1 open, 0 shut)
    x: np.ndarray    # the unknowns (``XN``)
    jac: np.ndarray  # the Jacobian, (N_UNKNOWNS, N_UNKNOWNS); jac[0, 0] == 0: form afresh


N_UNKNOWNS = len(XN)
N_STEADY = N_UNKNOWNS
N_TRANSIENT = 6
N_RATIOS = XN.PR_LPT + 1  # the unknowns before this are pressure ratios
# solver order of the unknowns: a transient step solves the first N_TRANSIENT (speeds last)
ORDER = np.array([XN.PR_FAN, XN.PR_CDFS, XN.PR_HPC, XN.PR_HPT, XN.PR_LPT, XN.PT15, XN.NL,
                  XN.NH])
RES_TOL = 1e-10
PR_FLOOR = 1.0005  # lowest pressure ratio of the fan, HPC and turbines in a Newton step
CDFS_PR_FLOOR = 0.5  # lowest CDFS ratio: past choke it throttles (ratio below 1)


@njit(cache=True, error_model="numpy")
def residuals(model, amb, u, msv, x, st, ax, res):
    """One flow-path pass from inlet to nozzle at unknowns x; fills the eight residuals."""
    prm, nrm = model.prm, model.nrm
    nl, nh = x[XN.NL], x[XN.NH]
    compression(model, amb, u, msv, nl, nh, x[XN.PR_FAN], x[XN.PR_CDFS], x[XN.PR_HPC],
                0.0, st, ax)
    combustion(prm, u[U_WF], st)
    w_hpt = hp_turbine(model, nh, st[S41, PT], st[S41, TT], st[S41, FAR], x[XN.PR_HPT], st,
                       ax)
    set_station(st, S44, st[S43, PT] * prm.sigma_3, st[S43, TT], st[S43, W], st[S43, FAR])
    w_lpt = lp_turbine(model, nl, st[S44, PT], st[S44, TT], st[S44, FAR], x[XN.PR_LPT],
                       u[U_ALT], st, ax)
    w6, far6 = st[S5, W], st[S5, FAR]
    set_station(st, S6, st[S5, PT] * prm.sigma_4, st[S5, TT], w6, far6)
    split13, w27 = st[S13, W], st[S27, W]
    tt21, tt24 = st[S21, TT], st[S24, TT]
    pt13, pt224 = st[S21, PT] * prm.sigma_sb, st[S24, PT] * prm.sigma_1
    a13, a224 = fvabi_areas(prm, msv, ax)
    a163, a6 = rear_mixer_areas(prm, ax)
    w13, w224, tt15 = front_inflows(a13, split13, w27, tt21, tt24)
    w15 = max(split13 + w27, 1e-6)  # signed: flow reversed into a bypass leaves the mixer
    pt15_rear = x[XN.PT15] * amb[AMB_PT0] * prm.sigma_inlet  # the rear mixer's Pt163 / sigma_rb
    pt15 = exit_total(pt15_rear, w15, tt15, prm.a15)
    res[0], res[5], ps_f, _ = front_conditions(msv, a13, a224, prm.a15, split13, w27, w13, w224,
                                               st[S2, W], tt21, tt24, tt15, pt13, pt224, pt15,
                                               st[S15, PS])
    set_station(st, S13, pt13, tt21, w13, 0.0)
    set_station(st, S224, pt224, tt24, w224, 0.0)
    set_station(st, S15, pt15, tt15, w15, 0.0)
    st[S15, PS] = ps_f  # the front mixer's common static: the next back-solve's first guess
    set_station(st, S163, pt15_rear * prm.sigma_rb, tt15, w15, 0.0)
    ps6 = stream_static(w6, st[S6, PT], st[S6, TT], far6, a6)
    w_rb = orifice_flow(st[S163, PT], tt15, a163, ps6, gas.gamma(tt15, 0.0),
                        gas.gas_constant(0.0))
    res[3] = (w15 - w_rb) / nrm[0]
    pt65, tt65, far65 = mix_forward(w15, st[S163, PT], tt15, 0.0, a163, w6,
                                    st[S6, PT], st[S6, TT], far6, a6, prm.a65)
    w65 = w15 + w6
    set_station(st, S65, pt65, tt65, w65, far65)
    afterburner(prm, u, st, ax)
    w_noz = nozzle_and_performance(prm, amb, u, st[S7, PT], st[S7, TT], st[S7, FAR], st, ax)
    res[1] = (w_hpt - st[S41, W]) / nrm[1]
    res[2] = (w_lpt - st[S44, W]) / nrm[1]
    res[4] = (w_noz - st[S7, W]) / nrm[2]
    net_low, net_high = shaft_powers(prm, ax)
    res[6] = net_low / nrm[3]
    res[7] = net_high / nrm[4]
    mixer_statics(prm, msv, st, ax)
    ax[A_MSV] = msv
    ax[A_DNL] = speed_rate(net_low, prm.j_low, nl)
    ax[A_DNH] = speed_rate(net_high, prm.j_high, nh)


@njit(cache=True, error_model="numpy")
def _jacobian(model, amb, u, msv, x, n, r0, st, ax, jac):
    """Forward-difference Jacobian of the first n residuals in the first n of ``ORDER``."""
    xp = x.copy()
    rp = np.empty(N_UNKNOWNS)
    for j in range(n):
        k = ORDER[j]
        dx = 1e-7 * abs(x[k]) + 1e-9
        xp[k] = x[k] + dx
        residuals(model, amb, u, msv, xp, st, ax, rp)
        for i in range(n):
            jac[i, j] = (rp[i] - r0[i]) / dx
        xp[k] = x[k]


@njit(cache=True, error_model="numpy")
def _limit_step(x, dx, n):
    """Largest step fraction keeping each PR above its floor, no unknown moved over 15 %.

    dx is in solver order (``ORDER``).
    The floor is ``PR_FLOOR`` but for the CDFS (``CDFS_PR_FLOOR``), which throttles below a
    ratio of 1 past choke (``turbomachine.past_choke_flow``).
    """
    lam = 1.0
    for j in range(n):
        k = ORDER[j]
        cap = 0.15 * abs(x[k])
        if k < N_RATIOS:
            cap = min(cap, 0.15 * abs(x[k] - 1.0) + 0.02)
        if abs(dx[j]) * lam > cap:
            lam = cap / abs(dx[j])
        floor = CDFS_PR_FLOOR if k == XN.PR_CDFS else PR_FLOOR
        if k < N_RATIOS and x[k] + lam * dx[j] <= floor:
            lam = min(lam, 0.5 * (x[k] - floor) / abs(dx[j]))
    return lam


@njit(cache=True, error_model="numpy")
def solve(model, amb, u, msv, x, n, jac, max_iter, st, ax):
    """Newton-Raphson on the first n unknowns of ``ORDER`` (x in place), jac reused.

    Returns (status, max |residual|, iterations). ``jac[0, 0] == 0`` forces a fresh
    finite-difference Jacobian.
    """
    r = np.empty(N_UNKNOWNS)
    r_new = np.empty(N_UNKNOWNS)
    x_new = x.copy()
    residuals(model, amb, u, msv, x, st, ax, r)
    err = max_abs(r, n)
    if err <= RES_TOL:
        return OK, err, 0
    fresh = jac[0, 0] == 0.0
    if fresh:
        _jacobian(model, amb, u, msv, x, n, r, st, ax, jac)
    it = 0
    while it < max_iter:
        it += 1
        if not np.isfinite(jac[:n, :n]).all():
            return SINGULAR, err, it
        try_dx = lu_solve(jac, -r, n)
        if not np.isfinite(try_dx).all():
            return SINGULAR, err, it
        lam = _limit_step(x, try_dx, n)
        improved = False
        for _ in range(12):
            for j in range(n):
                x_new[ORDER[j]] = x[ORDER[j]] + lam * try_dx[j]
            residuals(model, amb, u, msv, x_new, st, ax, r_new)
            err_new = max_abs(r_new, n)
            if err_new < err:
                improved = True
                break
            lam *= 0.5
        if not improved:
            if fresh:
                residuals(model, amb, u, msv, x, st, ax, r)
                return NOT_CONVERGED, err, it
            _jacobian(model, amb, u, msv, x, n, r, st, ax, jac)
            fresh = True
            continue
        broyden_update(jac, r_new - r, lam * try_dx, n)  # with the step actually taken
        for j in range(n):
            x[ORDER[j]] = x_new[ORDER[j]]
        for i in range(N_UNKNOWNS):
            r[i] = r_new[i]
        slow = err_new > 0.3 * err
        err = err_new
        fresh = False
        if err <= RES_TOL:
            return OK, err, it
        if slow:
            _jacobian(model, amb, u, msv, x, n, r, st, ax, jac)
            fresh = True
    return NOT_CONVERGED, err, it


@njit(cache=True, error_model="numpy")
def transient_step(model, amb, u, msv, x, jac, dt, st, ax):
    """Solve the six matching unknowns at the current speeds, then advance speeds by dt.

    Stations and aux hold the solved state at the start of the step. Returns
    (status, residual, iterations).
    """
    status, err, it = solve(model, amb, u, msv, x, N_TRANSIENT, jac, 30, st, ax)
    if status != OK:
        jac[0, 0] = 0.0
        status, err, it = solve(model, amb, u, msv, x, N_TRANSIENT, jac, 40, st,
                                ax)
    x[XN.NL] = speed_after(x[XN.NL], ax[A_DNL], dt)
    x[XN.NH] = speed_after(x[XN.NH], ax[A_DNH], dt)
    return status, err, it


@njit(cache=True, error_model="numpy")
def move_valve(opening, target, rate, dt):
    """MSV opening after dt (s) moving towards target at rate (1/s)."""
    step = rate * dt
    return min(target, opening + step) if target > opening else max(target, opening - step)


@njit(cache=True, error_model="numpy")
def run_steps(model, amb, u, dt, work, st, ax, n):
    """N transient steps at constant inputs. Returns (worst status, last residual)."""
    worst, err = OK, 0.0
    for _ in range(n):
        status, err = _advance(model, amb, u, dt, work, st, ax)
        worst = max(worst, status)
    return worst, err


@njit(cache=True, error_model="numpy")
def run_inputs(model, amb, inputs, dt, t0, work, st, ax, rows):
    """Transient over the rows of ``inputs`` (per-step commands); traces into ``rows``.

    A step that does not converge is recorded with its status and the run goes on from
    its last iterate (its speeds integrated with that iterate's power: frozen at the last
    good state, the matching would meet the same singular point at every later step).
    Returns the number of failed steps.
    """
    failures = 0
    for i in range(inputs.shape[0]):
        status, err = _advance(model, amb, inputs[i], dt, work, st, ax)
        failures += trace_into(t0 + i * dt, inputs[i], st, ax, status, err, rows[i]) != OK
    return failures


@njit(cache=True, error_model="numpy", inline="always")
def _advance(model, amb, u, dt, work, st, ax):
    """One transient step and the MSV's move over it; returns (status, residual)."""
    msv = work.msv
    status, err, _ = transient_step(model, amb, u, msv[0], work.x, work.jac, dt, st, ax)
    msv[0] = move_valve(msv[0], u[U_MSV], model.prm.msv_rate, dt)
    return status, err


def new_work(x, msv):
    """A run's arrays: the unknowns x (used in place), the MSV opening ``msv``, a Jacobian."""
    return Work(np.array([msv], dtype=float), x, np.zeros((N_UNKNOWNS, N_UNKNOWNS)))
