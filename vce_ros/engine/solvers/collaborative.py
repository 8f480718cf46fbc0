"""The pressure ratio collaborative update of CLM_ImV: the state layout and the loop.

``X`` indexes the CLM_ImV state vector (speeds, volume states, loop warm starts, MSV).
``loop_residuals`` runs the flow path from the inlet to the mixers at the loop unknowns
(Pt21, Pt24, Pt5), with both mixers back-solved from volume V's pressure (the paper's
Eqs. 13-18); ``solve_loop`` solves the three by a warm-started Newton iteration. The method
and its departures from the paper are described in ``improved``'s docstring.
"""
from enum import IntEnum

import numpy as np

from vce_ros.engine.components.bleed import core_fars
from vce_ros.engine.components.mixer import mix_back_solve
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.flowpath import (AMB_PT0, FAR, S13, S15, S163, S2, S21, S224, S24,
                                             S25, S27, S5, S6, TT, U_ALT, U_WF, W, compression,
                                             fvabi_areas, lp_turbine, rear_mixer_areas,
                                             reheat_pt65, set_station)
from vce_ros.engine.solvers.front_mixer import exit_total, front_conditions, front_inflows
from vce_ros.engine.solvers.linalg import broyden_update, max_abs, solve_in_place


class X(IntEnum):
    """Indices of the CLM_ImV state vector."""

    NL = 0
    NH = 1
    P_II = 2
    T_II = 3
    P_III = 4
    T_III = 5
    P_V = 6
    T_V = 7
    PT21 = 8
    PT24 = 9
    PT5 = 10
    PT21_PREV = 11
    PT24_PREV = 12
    PT5_PREV = 13
    PS_FRONT = 14
    PS_REAR = 15
    MSV = 16
    PT21_PREV2 = 17
    PT24_PREV2 = 18
    PT5_PREV2 = 19


N_STATE = len(X)
N_DYNAMIC = X.T_V + 1  # speeds and volume states: what settles
N_LOOP = 3


class WORK(IntEnum):
    """Rows of the loop's Jacobian array after the Jacobian's own rows 0-2.

    A step works in these rows (shape ``LOOP_JAC_SHAPE``), so it allocates nothing.
    """

    LU = 3        # rows 3-5: the Jacobian factorised for a Newton step
    Y = 6         # the loop unknowns being iterated
    R = 7         # their residuals
    R_NEW = 8     # the residuals at the trial point
    STEP = 9      # the Newton step
    TRIAL = 10    # unknowns plus step
    Y_START = 11  # the unknowns at the start of the model step
    PS_START = 12  # the front and rear mixer statics at the start of the model step


LOOP_JAC_SHAPE = (WORK.PS_START + 1, N_LOOP)
LOOP_TOL = 1e-8        # relative loop residual the iteration aims for
# largest residual a step accepts: where a mixer inlet starts to choke the residual has a
# kink that can stall Newton above LOOP_TOL (the residual goes into the trace)
LOOP_ACCEPT = 1e-4
LOOP_TOL_STEADY = 1e-12  # iterated down to this as the loop unknowns stop moving
LOOP_MAX_ITER = 40


@njit(cache=True, error_model="numpy")
def loop_residuals(model, amb, u, x, y, st, ax, r):
    """Flow path from inlet to mixers at loop unknowns y = (Pt21, Pt24, Pt5) Pa; fills r.

    r0, r1: the fan and CDFS conditions of ``front_mixer`` at Pt15 = Pt163 / sigma_rb (or,
    the bypass duct choked, the total its flow needs: ``front_mixer.exit_total``);
    r2: ``Pt5 sigma4 / Pt6 - 1`` with Pt163, Pt6 back-solved from Pt65 (``Pt7 / sigma5``
    dry, ``flowpath.reheat_pt65``). Returns the loop's
    mixer convergence flag (1 when both back-solves converged).
    """
    prm = model.prm
    pt2 = amb[AMB_PT0] * prm.sigma_inlet
    pr_hpc = x[X.P_II] / prm.sigma_2 / (y[1] * prm.sigma_cs)
    compression(model, amb, u, x[X.MSV], x[X.NL], x[X.NH], y[0] / pt2,
                y[1] / (y[0] * prm.sigma_fc), pr_hpc, 0.0, st, ax)
    far43 = core_fars(prm, u[U_WF], st[S25, W])[2] if st[S25, W] > 0.0 else 0.0
    lp_turbine(model, x[X.NL], x[X.P_III], x[X.T_III], far43, x[X.P_III] / y[2],
               u[U_ALT], st, ax)
    w6, tt6, far6 = st[S5, W], st[S5, TT], st[S5, FAR]
    set_station(st, S6, y[2] * prm.sigma_4, tt6, w6, far6)
    split13, w27 = st[S13, W], st[S27, W]
    a13, a224 = fvabi_areas(prm, x[X.MSV], ax)
    w15 = max(split13 + w27, 1e-6)  # signed: flow reversed into a bypass leaves the mixer
    tt21, tt24 = st[S21, TT], st[S24, TT]
    w13, w224, tt15 = front_inflows(a13, split13, w27, tt21, tt24)
    pt65 = reheat_pt65(prm, u, x[X.P_V], x[X.T_V], w15, tt15, w6, tt6, far6)
    a163, a6 = rear_mixer_areas(prm, ax)
    pt163, pt6, ps_r, ok_r = mix_back_solve(w15, tt15, 0.0, a163, w6, tt6, far6, a6, pt65,
                                            prm.a65, x[X.PS_REAR])
    pt15 = exit_total(pt163 / prm.sigma_rb, w15, tt15, prm.a15)
    r[0], r[1], ps_f, ok_f = front_conditions(x[X.MSV], a13, a224, prm.a15, split13, w27, w13,
                                              w224, st[S2, W], tt21, tt24, tt15,
                                              y[0] * prm.sigma_sb, y[1] * prm.sigma_1, pt15,
                                              x[X.PS_FRONT])
    r[2] = y[2] * prm.sigma_4 / pt6 - 1.0
    set_station(st, S13, y[0] * prm.sigma_sb, tt21, w13, 0.0)
    set_station(st, S224, y[1] * prm.sigma_1, tt24, w224, 0.0)
    set_station(st, S15, pt15, tt15, w15, 0.0)
    set_station(st, S163, pt163, tt15, w15, 0.0)
    x[X.PS_FRONT], x[X.PS_REAR] = ps_f, ps_r
    return min(ok_r, ok_f)


@njit(cache=True, error_model="numpy")
def _loop_jacobian(model, amb, u, x, y, r0, st, ax, jac):
    """Forward-difference Jacobian of the loop residuals (relative steps 1e-7).

    Works in rows ``WORK.TRIAL`` and ``WORK.R_NEW`` of jac.
    """
    yp, rp = jac[WORK.TRIAL], jac[WORK.R_NEW]
    for j in range(N_LOOP):
        yp[j] = y[j]
    for j in range(N_LOOP):
        dy = 1e-7 * y[j]
        yp[j] = y[j] + dy
        loop_residuals(model, amb, u, x, yp, st, ax, rp)
        for i in range(N_LOOP):
            jac[i, j] = (rp[i] - r0[i]) / dy
        yp[j] = y[j]


@njit(cache=True, error_model="numpy")
def _damped(y, dy):
    """Fraction of the Newton step dy that moves no pressure by over 10 %."""
    lam = 1.0
    for j in range(N_LOOP):
        if abs(dy[j]) * lam > 0.1 * y[j]:
            lam = 0.1 * y[j] / abs(dy[j])
    return lam


@njit(cache=True, error_model="numpy")
def _newton_step(jac, r):
    """The Newton step -J^-1 r into row ``WORK.STEP`` (J factorised in rows ``WORK.LU``).

    False when J is singular or the step is not finite.
    """
    lu, dy = jac[WORK.LU:WORK.LU + N_LOOP], jac[WORK.STEP]
    for i in range(N_LOOP):
        dy[i] = -r[i]
        for j in range(N_LOOP):
            lu[i, j] = jac[i, j]
    return solve_in_place(lu, dy, N_LOOP) and max_abs(dy, N_LOOP) < np.inf


@njit(cache=True, error_model="numpy")
def _trial(y, s, trial, scale):
    """Scale the step s in place and set trial = y + s."""
    for j in range(N_LOOP):
        s[j] *= scale
        trial[j] = y[j] + s[j]


@njit(cache=True, error_model="numpy")
def solve_loop(model, amb, u, x, jac, extrapolate, st, ax):
    """Solve the collaborative update for (Pt21, Pt24, Pt5) in x; stations at the solution.

    Starts from the last solution, or with ``extrapolate`` from the quadratic extrapolation
    of the last three; a fresh Newton step that does not reduce the residual is halved until
    it does; iterates until the largest residual is below 10 % of the larger of the last two
    steps' relative changes of the unknowns (at most ``LOOP_TOL``, at least ``LOOP_TOL_STEADY``, so
    a steady state is solved exactly); converged when below ``LOOP_ACCEPT`` (the residual
    goes into the trace, so a step that stalled above ``LOOP_TOL`` shows). Returns (converged,
    largest residual, residual evaluations); ``jac`` (shape ``LOOP_JAC_SHAPE``) is kept
    between steps and holds the iteration's work rows ``WORK``.
    """
    y, r, r_new = jac[WORK.Y], jac[WORK.R], jac[WORK.R_NEW]
    s, trial = jac[WORK.STEP], jac[WORK.TRIAL]
    moved = 0.0
    for j in range(N_LOOP):
        y0, y1, y2 = x[X.PT21 + j], x[X.PT21_PREV + j], x[X.PT21_PREV2 + j]
        moved = max(moved, abs(y0 - y1) / y0, abs(y1 - y2) / y0)
        y[j] = 3.0 * (y0 - y1) + y2 if extrapolate else y0
    tol = min(LOOP_TOL, max(LOOP_TOL_STEADY, 0.1 * moved))
    mix_ok = loop_residuals(model, amb, u, x, y, st, ax, r)
    err, evals, fresh = max_abs(r, N_LOOP), 1, jac[0, 0] == 0.0
    while err > tol and evals < LOOP_MAX_ITER:
        if fresh:
            _loop_jacobian(model, amb, u, x, y, r, st, ax, jac)
            evals += N_LOOP
        if not _newton_step(jac, r):
            break
        _trial(y, s, trial, _damped(y, s))
        mix_ok = loop_residuals(model, amb, u, x, trial, st, ax, r_new)
        evals += 1
        err_new = max_abs(r_new, N_LOOP)
        while fresh and not err_new < err and evals < LOOP_MAX_ITER:
            _trial(y, s, trial, 0.5)  # backtrack along a fresh Newton direction
            mix_ok = loop_residuals(model, amb, u, x, trial, st, ax, r_new)
            evals += 1
            err_new = max_abs(r_new, N_LOOP)
        if not err_new < err:
            if fresh:
                break
            fresh = True
            mix_ok = loop_residuals(model, amb, u, x, y, st, ax, r)
            evals += 1
            continue
        for j in range(N_LOOP):
            trial[j] = r_new[j] - r[j]  # the residual change, for the secant update
            y[j] += s[j]
            r[j] = r_new[j]
        broyden_update(jac, trial, s, N_LOOP)
        fresh = err_new > 0.2 * err
        err = err_new
    converged = err <= LOOP_ACCEPT and mix_ok > 0.0
    if not converged:
        loop_residuals(model, amb, u, x, y, st, ax, r)
    elif err > 0.0:
        _warm_start_past(jac, r, y)
    for j in range(N_LOOP):
        x[X.PT21 + j] = y[j]
    return converged, err, evals


@njit(cache=True, error_model="numpy")
def _warm_start_past(jac, r, y):
    """Move the accepted unknowns y by the Newton step of their residual r (no evaluation).

    The stations stay at the accepted point; only the warm start of the next step (and its
    extrapolation) starts closer to the root, so the residual accepted in one step is not
    carried, doubled by the extrapolation, into the next.
    """
    if _newton_step(jac, r) and _damped(y, jac[WORK.STEP]) == 1.0:
        for j in range(N_LOOP):
            y[j] += jac[WORK.STEP, j]
