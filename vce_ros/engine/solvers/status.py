"""The one set of status codes of the three solvers and the steady solve, and the volume guard.

A code says how a step or a solve ended; ``STATUS_TEXT`` names it in messages.
"""
import math

from vce_ros.engine.jit import njit

# status codes: 0 fine; NR (steps and steady solves) uses 1-3, the volumetric models 1 and 3-5
OK, NOT_CONVERGED, SINGULAR, NON_FINITE, OUT_OF_RANGE, UNSTABLE = range(6)
STATUS_TEXT = {
    OK: "converged",
    NOT_CONVERGED: "the iteration did not converge",
    SINGULAR: "singular Jacobian",
    NON_FINITE: "a non-finite state or residual",
    OUT_OF_RANGE: "a state outside its physical range",
    UNSTABLE: "a volume pressure changing fourfold (or more) in one step",
}
MAX_REL_CHANGE = 3.0  # largest relative change of a volume pressure in one step
# rotor speeds beyond this fraction of design leave the model's domain (the maps end at a
# corrected speed of 1.25; a rotor spun up in a flow breakdown, deep in surge, ends there)
MAX_SPEED_OF_DESIGN = 1.3


@njit(cache=True, error_model="numpy")
def check_volumes(x, n_state, first_p, changes, prm):
    """Stability guard of a volumetric state: (status, volume index).

    ``x[:n_state]`` must be finite, no volume pressure may change by more than
    ``MAX_REL_CHANGE`` in the step (``changes``), the volume (P, T) pairs stored from
    ``first_p`` on must be physical, and both speeds (x[0], x[1]) positive and at most
    ``MAX_SPEED_OF_DESIGN`` x their design speeds (``prm``).
    """
    worst, worst_i = 0.0, -1
    for i in range(len(changes)):
        if changes[i] > worst:
            worst, worst_i = changes[i], i
    for i in range(n_state):
        if not math.isfinite(x[i]):
            return NON_FINITE, worst_i
    if worst > MAX_REL_CHANGE:
        return UNSTABLE, worst_i
    for i in range(len(changes)):
        p, t = x[first_p + 2 * i], x[first_p + 2 * i + 1]
        if not (1e3 < p < 1e8) or not (150.0 < t < 3500.0):
            return OUT_OF_RANGE, i
    if x[0] <= 0.0 or x[1] <= 0.0 or x[0] > MAX_SPEED_OF_DESIGN * prm.n_low_design \
            or x[1] > MAX_SPEED_OF_DESIGN * prm.n_high_design:
        return OUT_OF_RANGE, -1
    return OK, worst_i


def describe_volume_failure(status, which, dt, labels, vols):
    """Error text for a failed volumetric step naming the step size and the volumes."""
    where = labels[which] if 0 <= which < len(labels) else "the loop or rotor speeds"
    sizes = ", ".join(f"{n}={v:g}" for n, v in zip(labels, vols))
    return (f"step failed: {STATUS_TEXT.get(status, 'failure')} at volume {where}, "
            f"step {dt:g} s, volumes m^3 [{sizes}]; the last good state is kept")
