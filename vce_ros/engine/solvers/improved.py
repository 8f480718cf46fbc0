"""CLM_ImV: improved volumetric dynamics with pressure ratio collaborative updating.

The paper's Section 3.1, solved as a well-posed algebraic loop inside each explicit step.

States (indices ``X``): rotor speeds nL, nH (rpm); outlet total pressure (Pa) and total
temperature (K) of volume II (combustor, 32 -> 4), III (HPT-LPT duct, 43 -> 44) and V
(afterburner, 67 -> 7); the MSV opening (1 open, 0 shut). Also kept, as warm starts: the
three loop unknowns Pt21, Pt24, Pt5 of this and the two previous steps, and the two common
mixer static pressures.

One step:

1. HPT between volumes II and III (``Pt42 = Pt44 / sigma3``), nozzle from volume V.
2. Collaborative update. ``Pt65 = Pt7 / sigma5``; the rear mixer is back-solved by
   momentum (Eq. 13) with static pressure balance (Eqs. 14-15) for ``Pt6`` and ``Pt163``;
   ``Pt15 = Pt163 / sigma_rb`` (or, the bypass duct choked, the total its flow needs:
   ``front_mixer.exit_total``); the front mixer is back-solved the same way (Eqs. 16-18)
   for ``Pt13`` and ``Pt224``. ``Pt6`` sets the LPT ratio (``Pt5 = Pt6 / sigma4``),
   ``Pt224`` the CDFS ratio (``Pt24 = Pt224 / sigma1``) and ``Pt13`` the fan ratio
   (``Pt21 = Pt13 / sigma_sb``). The mixer inflows depend on those ratios through the maps
   (``W13 = W2 - W24`` and so on), so the update is a fixed point in (Pt21, Pt24, Pt5).
   Iterated directly its loop gain is above one on this engine (W13 is a small difference
   of two large flows), so it is solved by a warm-started Newton iteration on the three
   unknowns (Broyden updates, a finite-difference Jacobian when convergence slows, quadratic
   extrapolation from the last three steps as the first guess, the accepted unknowns moved
   by their last Newton step as the next warm start), to a residual of 10 % of the last
   steps' change of the unknowns (at most ``LOOP_TOL``; ``LOOP_TOL_STEADY`` at rest).
   The fan condition is the paper's ``Pt21 = Pt13 / sigma_sb`` while the MSV is open and
   turns, as it shuts, into its flow form ``W2 - W24 = W_MSV(Pt21 sigma_sb -> Ps13)``,
   which with the MSV shut is fan-CDFS continuity ``W2 = W24``: single-bypass mode, where
   volume V updates the CDFS and LPT ratios together (the paper's words). Flow reversed
   through the second bypass leaves the front mixer (mass kept, its momentum neglected).
3. The six states of volumes II, III and V together by a linearly implicit Euler step
   with their Jacobian taken through the loop (the paper: explicit Euler), the shafts and
   the MSV by explicit Euler. With ``Work.implicit`` (conservative volumes) the volumes'
   mass and energy then go by backward Euler from that step's result
   (``_implicit_volumes``).

Departures from the paper, on purpose: the pressures of volumes I,d and IV, which the
collaborative update replaces as the setters of the CDFS and LPT ratios, are not kept as
second, competing states (the paper leaves both); in single-bypass mode fan-CDFS
continuity is held by the loop instead of a fan-CDFS duct volume I,s (that duct holds about
2 ms of flow, too little to matter, too stiff for explicit Euler at 1 ms); the volumes are
sized from the duct geometry of the engine file (a few ms of flow each), and updated
semi-implicitly so that a volume faster than the step neither rings nor diverges. Every
station reported is the one the model uses: each mixer inlet's total pressure is its own
stream's, from the component upstream, and its static pressure follows from that stream's
own state, so the static-pressure balance reported is the one the loop achieved.
"""
from typing import NamedTuple

import numpy as np

from vce_ros.engine.components.shaft import speed_after, speed_rate
from vce_ros.engine.components.volume import balance_correction, relaxed
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.collaborative import (LOOP_JAC_SHAPE, N_DYNAMIC, N_LOOP, N_STATE,
                                                  WORK, X, loop_residuals, solve_loop)
from vce_ros.engine.solvers.flowpath import (A_DNH, A_DNL, A_FVABI, A_IGV, A_MIXOK, A_MSV,
                                             A_RVABI, N_U, PS, PT, S21, S224, S24, S41, S44, S5,
                                             S6, S7, TT, U_A8, U_A9R, U_ALT, U_MSV, U_WF,
                                             U_WFAB, new_tables, shaft_powers)
from vce_ros.engine.solvers.linalg import solve_in_place
from vce_ros.engine.solvers.nr import XN, move_valve
from vce_ros.engine.solvers.status import (NOT_CONVERGED, check_volumes,
                                           describe_volume_failure)
from vce_ros.engine.solvers.volume_flows import volume_flows

__all__ = ["LOOP_JAC_SHAPE", "N_DYNAMIC", "N_LIN", "N_LOOP", "N_STATE", "N_VOL",
           "N_VOLUME_STATES", "VJAC_SHAPE", "VOLUME_LABELS", "Work", "X", "describe",
           "initial_state", "loop_residuals", "new_work", "state_rates", "step"]

VOLUME_LABELS = ("II", "III", "V")
N_VOL = len(VOLUME_LABELS)
N_VOLUME_STATES = 2 * N_VOL  # (P, T) of each volume
# the volume Jacobian array: the Jacobian, then the update's matrix and right-hand side
VJAC_SHAPE = (N_VOLUME_STATES, 2 * N_VOLUME_STATES + 1)
N_LIN = 19  # formed flag + the 18 values the volume Jacobian was formed at
JAC_EPS = 1e-6  # relative pressure step of the volume Jacobian's differences
LIN_MSV, LIN_MODE, LIN_IGV = 8, 12, 15  # linearisation-point entries compared absolutely
JAC_MOVE = 0.02  # the volume Jacobian is formed again when its state or commands moved this
# backward Euler: the balance residual (of M, of M cv T) it iterates to, the largest a step
# accepts when the iterations run out (the loop's own tolerance bounds how far it can go)
BALANCE_TOL = 1e-10
BALANCE_ACCEPT = 1e-7
BALANCE_MAX_ITER = 12


class Work(NamedTuple):
    """What a CLM_ImV run works on, besides the model and the station tables."""

    vols: np.ndarray    # volumes II, III, V, m^3
    x: np.ndarray       # the state (``X``)
    good: np.ndarray    # the last good state
    jac: np.ndarray     # the loop Jacobian and its work rows (``LOOP_JAC_SHAPE``)
    vjac: np.ndarray    # the volume Jacobian and its update's work columns (``VJAC_SHAPE``)
    lin: np.ndarray     # formed flag and the point the volume Jacobian was formed at
    u_last: np.ndarray  # the commands of the last step (NaN: none yet)
    explicit: bool      # volumes by explicit Euler (the paper's update), no volume Jacobian
    implicit: bool      # volumes by backward Euler on their mass and energy (conservative)
    scratch: np.ndarray  # backward Euler's rows: the step's start state, the guess's state
    keep_st: np.ndarray  # the stations and aux at the step's start, while it iterates
    keep_ax: np.ndarray


def new_work(vols, x, explicit=False, implicit=False):
    """A run's arrays for volumes ``vols`` (m^3) from the state x (used in place).

    ``explicit``: the volumes by explicit Euler (the paper's Eqs. 5-6) instead of the
    linearly implicit step; ``implicit``: by backward Euler on their mass and energy, which
    conserves both (``_implicit_volumes``), from that step's result.
    """
    st, ax = new_tables()
    return Work(np.asarray(vols, dtype=float), x, x.copy(), np.zeros(LOOP_JAC_SHAPE),
                np.zeros(VJAC_SHAPE), np.zeros(N_LIN), np.full(N_U, np.nan), bool(explicit),
                bool(implicit), np.zeros((2, len(x))), st, ax)


@njit(cache=True, error_model="numpy", inline="always")
def _linearisation_point(x, u, ax):
    """What the volume Jacobian depends on: volume states, speeds, MSV opening, commands.

    The variable geometry as in effect (``ax``: commanded or scheduled), not as commanded
    (NaN while scheduled).
    """
    return (x[X.P_II], x[X.T_II], x[X.P_III], x[X.T_III], x[X.P_V], x[X.T_V], x[X.NL],
            x[X.NH], x[X.MSV], u[U_WF], u[U_A8], u[U_ALT], u[U_MSV], u[U_WFAB], u[U_A9R],
            ax[A_IGV], ax[A_FVABI], ax[A_RVABI])


@njit(cache=True, error_model="numpy")
def _stale(lin, x, u, ax):
    """True when the volume Jacobian must be formed again.

    ``lin[0]`` is 1 once formed; ``lin[1:]`` hold the volume states, speeds, MSV opening,
    commands and geometry it was formed at; it is stale when any moved by over ``JAC_MOVE``
    (relative; MSV opening, mode command and guide vane angle, rad, absolute).
    """
    if lin[0] == 0.0:
        return True
    now = _linearisation_point(x, u, ax)
    for k in range(len(now)):
        ref = lin[1 + k]
        scale = 1.0 if k == LIN_MSV or k == LIN_MODE or k == LIN_IGV else abs(ref)
        if abs(now[k] - ref) > JAC_MOVE * scale:
            return True
    return False


@njit(cache=True, error_model="numpy")
def _volume_jacobian(model, amb, u, work, f0, st, ax):
    """Jacobian ``work.vjac`` (1/s, K/(Pa s), ...) of the volume state rates in their states.

    States and rates ordered (P, T) of II, III, V. Forward differences (relative
    ``JAC_EPS``) from the rates ``f0`` at x through the whole collaborative update: each
    perturbed state moves the loop unknowns, hence every mixer inflow, the fan and LPT
    flows, so the volumes' couplings through the loop, and each volume's pressure-temperature
    coupling (a fuel step heats the combustor and raises its pressure), are in it. Marks
    ``lin`` formed (or not, when a perturbed loop does not converge); stations and aux are
    left as they were.
    """
    x, vjac, lin = work.x, work.vjac, work.lin
    st0, ax0 = st.copy(), ax.copy()
    xp, jp = x.copy(), work.jac.copy()
    lin[0] = 0.0
    for j in range(N_VOLUME_STATES):
        xp[:] = x
        xp[X.PT21_PREV:X.PT5_PREV + 1] = x[X.PT21:X.PT5 + 1]  # at rest: solved to steady tol
        xp[X.PT21_PREV2:X.PT5_PREV2 + 1] = x[X.PT21:X.PT5 + 1]
        d = JAC_EPS * x[X.P_II + j]
        xp[X.P_II + j] += d
        if not solve_loop(model, amb, u, xp, jp, False, st, ax)[0]:
            break
        fj = volume_flows(model, amb, u, work.vols, xp, st, ax)
        for i in range(N_VOL):
            vjac[2 * i, j] = (fj[i][0] - f0[i][0]) / d
            vjac[2 * i + 1, j] = (fj[i][1] - f0[i][1]) / d
    else:
        lin[1:] = _linearisation_point(x, u, ax0)
        lin[0] = 1.0
    st[:], ax[:] = st0, ax0


@njit(cache=True, error_model="numpy")
def _advance_volumes(x, rates, vjac, lin, dt, explicit):
    """Volumes II, III, V over dt; returns their relative pressure changes.

    Linearly implicit: ``(I - dt J) dX = dt dX/dt`` over the six volume states with the
    loop-coupled Jacobian J (``vjac[:, :6]``; solved in its workspace columns, no
    allocation) when it is formed, else each state alone, ``dX = dt dX/dt / (1 + dt k)``
    (``relaxation_rates``). ``explicit``: ``dX = dt dX/dt`` (the paper's Eqs. 5-6).
    """
    n = N_VOLUME_STATES
    p_old = (x[X.P_II], x[X.P_III], x[X.P_V])
    a, dx = vjac[:, n:2 * n], vjac[:, 2 * n]
    for i in range(n):
        dx[i] = dt * rates[i // 2][i % 2]
    coupled = explicit
    if not explicit and lin[0] > 0.0:
        for i in range(n):
            for j in range(n):
                a[i, j] = (1.0 if i == j else 0.0) - dt * vjac[i, j]
        coupled = solve_in_place(a, dx, n)
    for k in range(N_VOL):
        i_p = X.P_II + 2 * k
        dp_dt, dt_dt, k_p, k_t, _ = rates[k]
        x[i_p] = x[i_p] + dx[2 * k] if coupled else relaxed(x[i_p], dp_dt, k_p, dt)
        x[i_p + 1] = x[i_p + 1] + dx[2 * k + 1] if coupled else relaxed(x[i_p + 1], dt_dt,
                                                                        k_t, dt)
    return (abs(x[X.P_II] / p_old[0] - 1.0), abs(x[X.P_III] / p_old[1] - 1.0),
            abs(x[X.P_V] / p_old[2] - 1.0))


@njit(cache=True, error_model="numpy")
def _implicit_volumes(model, amb, u, dt, work, st, ax):
    """Backward Euler of volumes II, III and V on their mass and energy (``work.implicit``).

    From the linearly implicit step's end state in x (speeds and MSV advanced), chord
    iterations: the loop solved at the iterate to ``LOOP_TOL_STEADY``, each volume's balance
    residual (``volume.balance_correction``, the start state in ``work.scratch[0]``) cleared
    through the update's matrix ``I - dt J`` (each state alone while J is not formed), until
    every residual is below ``BALANCE_TOL``. What flows in over the step is then what the
    flow path carries at the step's end state. The loop unknowns and their history, the
    mixer statics, stations and aux are put back as the step left them. True when the
    balances converged (to ``BALANCE_ACCEPT`` when the iterations ran out).
    """
    x, keep, vjac, lin, n = work.x, work.scratch[1], work.vjac, work.lin, N_VOLUME_STATES
    keep[:] = x
    work.keep_st[:], work.keep_ax[:] = st, ax
    a, dx = vjac[:, n:2 * n], vjac[:, 2 * n]
    worst = np.inf
    for _ in range(BALANCE_MAX_ITER):
        x[X.PT21_PREV:X.PT5_PREV + 1] = x[X.PT21:X.PT5 + 1]  # at rest: to the steady tol
        x[X.PT21_PREV2:X.PT5_PREV2 + 1] = x[X.PT21:X.PT5 + 1]
        if not solve_loop(model, amb, u, x, work.jac, False, st, ax)[0]:
            worst = np.inf
            break
        worst = _balance_step(x, work.scratch[0], work.vols, volume_flows(
            model, amb, u, work.vols, x, st, ax), lin[0] > 0.0, dt, dx)
        if worst <= BALANCE_TOL:
            break
        if lin[0] > 0.0:
            for i in range(n):
                for j in range(n):
                    a[i, j] = (1.0 if i == j else 0.0) - dt * vjac[i, j]
            if not solve_in_place(a, dx, n):
                break
        for i in range(n):
            x[X.P_II + i] += dx[i]
    dx[:] = x[X.P_II:X.P_II + n]
    x[:] = keep
    x[X.P_II:X.P_II + n] = dx
    st[:], ax[:] = work.keep_st, work.keep_ax
    return worst <= BALANCE_ACCEPT


@njit(cache=True, error_model="numpy")
def _balance_step(x, start, vols, rates, coupled, dt, dx):
    """Each volume's balance correction into dx; the largest relative residual.

    Uncoupled (no volume Jacobian), each state's correction is relaxed by ``1 + dt k``.
    """
    worst = 0.0
    for k in range(N_VOL):
        i_p = X.P_II + 2 * k
        dp_dt, dt_dt, k_p, k_t, far = rates[k]
        res, d_p, d_t = balance_correction(x[i_p], x[i_p + 1], start[i_p], start[i_p + 1],
                                           far, vols[k], dp_dt, dt_dt, dt)
        worst = max(worst, res)
        dx[2 * k] = d_p if coupled else d_p / (1.0 + dt * k_p)
        dx[2 * k + 1] = d_t if coupled else d_t / (1.0 + dt * k_t)
    return worst


@njit(cache=True, error_model="numpy")
def step(model, amb, u, dt, work, st, ax):
    """Advance ``work.x`` by one step dt (s).

    Returns (status, volume index, loop residual, largest relative volume pressure change).

    Stations and aux hold the flow path at the start of the step. On failure x is
    left partly updated; the caller keeps its own copy of the last good state.
    """
    prm, vols, x, jac, vjac, lin = model.prm, work.vols, work.x, work.jac, work.vjac, work.lin
    nl, nh = x[X.NL], x[X.NH]
    if work.implicit:
        work.scratch[0, :] = x  # the start state of backward Euler
    y_start, ps_start = jac[WORK.Y_START], jac[WORK.PS_START]
    y_start[:] = x[X.PT21:X.PT5 + 1]
    ps_start[:2] = x[X.PS_FRONT:X.PS_REAR + 1]
    converged, err, _ = solve_loop(model, amb, u, x, jac, True, st, ax)
    if not converged:  # again from the last solution, with a fresh Jacobian
        jac[0, 0] = 0.0
        x[X.PT21:X.PT5 + 1] = y_start
        x[X.PS_FRONT:X.PS_REAR + 1] = ps_start[:2]
        converged, err, _ = solve_loop(model, amb, u, x, jac, False, st, ax)
    x[X.PT21_PREV2:X.PT5_PREV2 + 1] = x[X.PT21_PREV:X.PT5_PREV + 1]
    x[X.PT21_PREV:X.PT5_PREV + 1] = y_start
    ax[A_MIXOK] = 1.0 if converged else 0.0
    rates = volume_flows(model, amb, u, vols, x, st, ax)
    if converged and not work.explicit and _stale(lin, x, u, ax):
        _volume_jacobian(model, amb, u, work, rates, st, ax)
    ax[A_MSV] = x[X.MSV]
    net_low, net_high = shaft_powers(prm, ax)
    ax[A_DNL] = speed_rate(net_low, prm.j_low, nl)
    ax[A_DNH] = speed_rate(net_high, prm.j_high, nh)
    changes = _advance_volumes(x, rates, vjac, lin, dt, work.explicit)
    x[X.NL] = speed_after(x[X.NL], ax[A_DNL], dt)
    x[X.NH] = speed_after(x[X.NH], ax[A_DNH], dt)
    x[X.MSV] = move_valve(x[X.MSV], u[U_MSV], prm.msv_rate, dt)
    if converged and work.implicit:
        converged = _implicit_volumes(model, amb, u, dt, work, st, ax)
    if not converged:
        return NOT_CONVERGED, -1, err, 0.0
    status, which = check_volumes(x, N_DYNAMIC, X.P_II, changes, prm)
    return status, which, err, max(changes)


@njit(cache=True, error_model="numpy")
def state_rates(model, amb, u, work, st, ax, out):
    """Time derivatives of the dynamic states at ``work.x``, the model's own (linear models).

    ``out`` gets dnL/dt, dnH/dt (rpm/s), then dP/dt (Pa/s) and dT/dt (K/s) of volumes II,
    III and V: the order of ``X``. The loop is solved from x's unknowns as at rest (to
    ``LOOP_TOL_STEADY``, a fresh Jacobian); stations and aux are left at its solution.
    Returns (converged, largest loop residual).
    """
    prm, x, jac = model.prm, work.x, work.jac
    x[X.PT21_PREV:X.PT5_PREV + 1] = x[X.PT21:X.PT5 + 1]
    x[X.PT21_PREV2:X.PT5_PREV2 + 1] = x[X.PT21:X.PT5 + 1]
    jac[0, 0] = 0.0
    converged, err, _ = solve_loop(model, amb, u, x, jac, False, st, ax)
    rates = volume_flows(model, amb, u, work.vols, x, st, ax)
    net_low, net_high = shaft_powers(prm, ax)
    ax[A_DNL] = out[X.NL] = speed_rate(net_low, prm.j_low, x[X.NL])
    ax[A_DNH] = out[X.NH] = speed_rate(net_high, prm.j_high, x[X.NH])
    for k in range(N_VOL):
        out[X.P_II + 2 * k], out[X.T_II + 2 * k] = rates[k][0], rates[k][1]
    return converged, err


def describe(status, which, dt, vols):
    """Error text for a failed step naming the step size and the volumes."""
    return describe_volume_failure(status, which, dt, VOLUME_LABELS, vols)


def initial_state(st, x_nr, msv):
    """CLM_ImV state at a (steady) NR operating point: volumes and loop at their stations."""
    x = np.zeros(N_STATE)
    x[X.NL], x[X.NH] = x_nr[XN.NL], x_nr[XN.NH]
    for i_p, label in ((X.P_II, S41), (X.P_III, S44), (X.P_V, S7)):
        x[i_p], x[i_p + 1] = st[label, PT], st[label, TT]
    for j, label in enumerate((S21, S24, S5)):
        x[X.PT21 + j] = x[X.PT21_PREV + j] = x[X.PT21_PREV2 + j] = st[label, PT]
    x[X.PS_FRONT], x[X.PS_REAR] = st[S224, PS], st[S6, PS]
    x[X.MSV] = msv
    return x

