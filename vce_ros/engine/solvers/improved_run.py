"""CLM_ImV over per-step commands: a step that fails, or goes too far, is taken in sub-steps.

``improved.step`` advances the state by one step; ``run_inputs`` runs it over the rows of a
command array with a trace, from the last good state each time. A step that fails, moves a
volume pressure by more than ``SPLIT_CHANGE`` of itself, or ends with a compressor past its
surge line is tried again in sub-steps (``traced_step``); a step that fails even so is traced
with its status and the state before it restored.
"""
from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.flowpath import trace_into
from vce_ros.engine.solvers.improved import step
from vce_ros.engine.solvers.status import OK
from vce_ros.engine.solvers.sub_steps import (previous_commands, ramped_commands,
                                              sub_steps_wanted, surging)

SPLIT_CHANGE = 1.0  # a step moving a volume pressure by more than this (relative) is split


@njit(cache=True, error_model="numpy")
def traced_step(model, amb, u, u_prev, dt, t, work, st, ax, row):
    """One step dt from the last good state ``work.good`` (= x), traced into ``row`` at t.

    A step that fails, or moves a volume pressure by more than ``SPLIT_CHANGE`` of itself
    (an accuracy limit: such a step is far outside the linearisation of the implicit update,
    and after a large command step at 20 ms it rings), is tried again from the good state as
    2, 4, ... ``2**MAX_HALVINGS`` sub-steps of the same volumes; so is a step that ends with a
    compressor past its surge line, in sub-steps of at most ``SURGE_STEP_S``
    (``sub_steps.sub_steps_wanted``). Once a try has failed, the sub-steps also take the
    commands from the last step's ``u_prev`` to ``u`` in equal parts: a command jump the
    loop cannot take from the last good state at once (from deep surge, say) goes in over
    the step, as through an actuator as fast as the step. The row then holds the start of
    the first sub-step. Returns (status, volume index, loop residual, sub-steps: 1 if the
    step went in one).
    """
    n, ramp = 1, False
    while True:
        largest = 0.0
        for k in range(n):
            u_k = ramped_commands(u_prev, u, (k + 1) / n) if ramp else u
            status, which, err, change = step(model, amb, u_k, dt / n, work, st, ax)
            largest = max(largest, change)
            if k == 0 or status != OK:
                status = trace_into(t, u, st, ax, status, err, row)
            if status != OK:
                break
        wanted = sub_steps_wanted(status == OK and largest <= SPLIT_CHANGE, surging(ax), dt, n)
        if wanted == n:
            return status, which, err, n
        ramp = ramp or status != OK
        _back_to_good(work)
        n = wanted


@njit(cache=True, error_model="numpy", inline="always")
def _back_to_good(work):
    """The state back to the last good one, with fresh loop and volume Jacobians."""
    work.x[:] = work.good
    work.jac[0, 0] = work.lin[0] = 0.0


@njit(cache=True, error_model="numpy")
def run_inputs(model, amb, inputs, dt, t0, work, st, ax, rows):
    """Transient over the rows of ``inputs`` (per-step commands); traces into ``rows``.

    A step that fails even in sub-steps (``traced_step``) is traced with its status, then
    the state before it is restored (the last good state) and the run goes on.
    ``work.u_last`` (``N_U``,): the commands of the step before the first (NaN: none); left
    at the last row's. Returns (worst status, last loop residual, failed steps, volume index
    of the first failure, steps that needed sub-steps).
    """
    u_last = work.u_last
    work.good[:] = work.x
    worst, err, failures, where, split = OK, 0.0, 0, -1, 0
    for i in range(inputs.shape[0]):
        u_prev = previous_commands(inputs, i, u_last)
        status, which, err, n = traced_step(model, amb, inputs[i], u_prev, dt, t0 + i * dt,
                                            work, st, ax, rows[i])
        if status == OK:
            split += n > 1
            work.good[:] = work.x
            continue
        if failures == 0:
            where = which
        failures += 1
        worst = max(worst, status)
        _back_to_good(work)
    if inputs.shape[0]:
        u_last[:] = inputs[inputs.shape[0] - 1]
    return worst, err, failures, where, split
