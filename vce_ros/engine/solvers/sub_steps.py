"""A step taken again in sub-steps: how many, and the commands over them.

Both volumetric solvers (``improved_run``, ``volumetric``) try a step that failed again from
the last good state as 2, 4, ... ``2**MAX_HALVINGS`` sub-steps, the commands taken from the
last step's to the new ones in equal parts (``ramped_commands``): a command jump the flow
path cannot take from the last good state at once goes in over the step, as through an
actuator as fast as the step. A step that ends with a compressor past its surge line
(``surging``) goes in sub-steps of at most ``SURGE_STEP_S`` (``sub_steps_wanted``).
"""
import math

from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.flowpath import A_SMCDFS, A_SMFAN, A_SMHPC, U_MSV

MAX_HALVINGS = 4  # a failed step is tried again as up to 2**4 = 16 sub-steps
# surge is a fast excursion along the past-surge characteristic that volumes sized or tuned
# for a coarse step (outside surge) do not follow: a step in surge goes in sub-steps of at
# most this
SURGE_STEP_S = 1e-3


@njit(cache=True, error_model="numpy")
def ramped_commands(u_from, u_to, frac):
    """Commands ``frac`` (0..1) of the way from u_from to u_to.

    The MSV target is u_to's, and so is a geometry command that is or was on its schedule
    (NaN at either end: there is nothing to ramp between).
    """
    u = u_to.copy()
    for j in range(len(u)):
        if j != U_MSV and not (math.isnan(u_from[j]) or math.isnan(u_to[j])):
            u[j] = u_from[j] + frac * (u_to[j] - u_from[j])
    return u


@njit(cache=True, error_model="numpy", inline="always")
def previous_commands(inputs, i, u_last):
    """The commands of the step before row i of ``inputs``.

    Row i - 1; before the first row ``u_last``, the last run's last row (NaN: none, then
    row 0's).
    """
    if i > 0:
        return inputs[i - 1]
    return u_last if u_last[0] == u_last[0] else inputs[0]


@njit(cache=True, error_model="numpy", inline="always")
def surging(ax):
    """True when fan, CDFS or HPC runs past its surge line (a negative surge margin)."""
    return min(ax[A_SMFAN], ax[A_SMCDFS], ax[A_SMHPC]) < 0.0


@njit(cache=True, error_model="numpy")
def sub_steps_wanted(accepted, in_surge, dt, n):
    """Sub-steps the step dt wants after a try in n: n when it stands, else more.

    Twice n when the try was not ``accepted`` (failed, or moved a volume too far); in surge,
    the fewest of 2, 4, ... for sub-steps of at most ``SURGE_STEP_S``; never above
    ``2**MAX_HALVINGS``.
    """
    wanted = n if accepted else 2 * n
    if in_surge:
        while dt / wanted > SURGE_STEP_S * (1.0 + 1e-9):
            wanted *= 2
    return min(wanted, 2 ** MAX_HALVINGS)
