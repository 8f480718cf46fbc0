"""ROS-free trim of the plant: the fuel flow of a steady operating point with a target.

``trim_fuel_flow`` finds the main fuel flow (kg/s) whose NR steady state, at the other held
commands (A8, ALT, mode) and flight condition, has the target: ``fuel_flow`` (the value
itself), ``thrust`` (net thrust, N) or ``nl`` (low-shaft speed, rpm), by a secant iteration
on the fuel flow kept inside the fuel command range. The plant's ``~/trim`` service then
starts from that steady state (``Recovery.retrim_now``).
"""
from __future__ import annotations

import copy
import math

from vce_ros.engine.solvers import nr
from vce_ros.engine.solvers.flowpath import AUX, U_WF
from vce_ros.engine.solvers.steady import solve_nr_steady

TRIM_TARGETS = {"fuel_flow": "kg/s", "thrust": "N", "nl": "rpm"}
_NL_INDEX = 6 - 1  # NR unknowns: five pressure ratios, then nL and nH (rpm)
_THRUST = AUX.index("thrust_net")


def steady_value(engine, cond, target: str, fuel_flow: float) -> float:
    """The target quantity of the NR steady state at ``fuel_flow`` kg/s (nan: none)."""
    trial = copy.deepcopy(cond)
    trial.set("fuel_flow", fuel_flow)
    status, _, x, _, ax = solve_nr_steady(engine, trial)
    if status != nr.OK:
        return math.nan
    return float(ax[_THRUST]) if target == "thrust" else float(x[_NL_INDEX])


def trim_fuel_flow(engine, cond, target: str, value: float, max_iter: int = 30
                   ) -> tuple[float | None, str]:
    """(fuel flow kg/s, '') whose steady state has ``target`` = ``value``, or (None, reason).

    ``cond`` (``engine.solvers.steady.Conditions``) holds the other commands and their ranges;
    it is not changed.
    """
    unit = TRIM_TARGETS[target]
    low, high, _ = cond.limits["fuel_flow"]
    if target == "fuel_flow":
        if low <= value <= high:
            return float(value), ""
        return None, f"fuel flow {value:g} kg/s is outside the command range {low:g}..{high:g}"
    w0 = min(max(float(cond.u[U_WF]), low), high)
    w1 = min(high, w0 * 1.02) if w0 * 1.02 <= high else max(low, w0 * 0.98)
    f0 = steady_value(engine, cond, target, w0) - value
    f1 = steady_value(engine, cond, target, w1) - value
    for _ in range(max_iter):
        if not (math.isfinite(f0) and math.isfinite(f1)) or f1 == f0:
            break
        if abs(f1) <= 1e-7 * abs(value):
            return w1, ""
        w0, w1, f0 = w1, min(high, max(low, w1 - f1 * (w1 - w0) / (f1 - f0))), f1
        f1 = steady_value(engine, cond, target, w1) - value
    return None, (f"no steady state with {target} {value:g} {unit} at fuel flow "
                  f"{low:g}..{high:g} kg/s and the held areas and mode")
