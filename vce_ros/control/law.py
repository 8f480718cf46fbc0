"""ROS-free low-spool speed control law for ``vce_speed_controller`` (unit-tested without ROS).

A classic engine fuel control structure, kept small enough to read in one go::

    speed PI   u_n = Kp_n (nL* - nL) + I_n           nL* demand, nL measured (rpm)
    Tt4 PI     u_t = Kp_t (Tt4_max - Tt4) + I_t       Tt4 measured (K)
    select     u   = min(u_n, u_t)                    the Tt4 loop takes over near its limit
    limits     Wf  = clamp(u, Wf_prev - decel dt, Wf_prev + accel dt)   (kg/s^2 rate limits)
               Wf  = clamp(Wf, Wf_min, Wf_max)                          (kg/s)

Anti-windup is back-calculation on both loops: each integrator also integrates
``(Wf - u_k) / tracking_time_s``, the difference between the fuel flow actually commanded and
what that loop asked for. A loop that is not in control (the other one is selected, or a rate
or range limit holds the output) therefore stays bounded, a fixed distance above the applied
fuel flow, and takes over without a bump when it becomes the smallest demand again.

Units: fuel flow kg/s, speed rpm, temperature K, time s. ``SpeedController.update()`` takes the
actual time since the previous call (the node passes ROS time differences, so the law runs the
same with the wall clock and with a simulated ``/clock``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# reasons the applied fuel flow has its value (SpeedController.active)
SPEED, TT4, ACCEL, DECEL, WF_MIN, WF_MAX = "speed", "tt4", "accel", "decel", "wf_min", "wf_max"


@dataclass
class ControlConfig:
    """Gains and limits of the control law (defaults tuned on the packaged engine, SLS)."""

    kp: float = 1.2e-3           # kg/s per rpm, speed loop proportional gain
    ki: float = 3.0e-3           # kg/s per rpm s, speed loop integral gain
    tt4_limit_k: float = 1900.0  # K, combustor exit temperature limit
    tt4_kp: float = 1.0e-3       # kg/s per K
    tt4_ki: float = 2.0e-2       # kg/s per K s
    accel_limit: float = 1.0     # kg/s^2, largest fuel flow increase rate
    decel_limit: float = 1.5     # kg/s^2, largest fuel flow decrease rate
    wf_min: float = 0.3          # kg/s, lean blow-out / minimum fuel
    wf_max: float = 2.1          # kg/s
    tracking_time_s: float = 0.1  # s, back-calculation time constant, speed loop
    tt4_tracking_time_s: float = 0.02  # s, back-calculation time constant, Tt4 loop

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{f.name} {value!r} is not a finite number")
            setattr(self, f.name, float(value))
        for name in ("kp", "ki", "tt4_kp", "tt4_ki"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} {getattr(self, name):g} must not be negative")
        for name in ("accel_limit", "decel_limit", "tracking_time_s", "tt4_tracking_time_s",
                     "tt4_limit_k"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} {getattr(self, name):g} must be positive")
        if not 0 <= self.wf_min < self.wf_max:
            raise ValueError(f"wf_min {self.wf_min:g} kg/s must be >= 0 and below wf_max "
                             f"{self.wf_max:g} kg/s")


class SpeedController:
    """PI speed loop and Tt4 limiter, min-selected, rate and range limited, with anti-windup."""

    def __init__(self, config: ControlConfig | None = None, wf_initial: float = 1.588):
        self.config = config or ControlConfig()
        self.reset(wf_initial)

    def reset(self, wf: float) -> None:
        """Start bumplessly from fuel flow ``wf`` kg/s: both loops ask for ``wf`` at zero error."""
        c = self.config
        self.wf = min(max(float(wf), c.wf_min), c.wf_max)
        self.i_speed = self.wf
        self.i_tt4 = self.wf
        self.u_speed = self.wf
        self.u_tt4 = math.inf
        self.active = SPEED

    def update(self, dt: float, nl_demand_rpm: float, nl_rpm: float,
               tt4_k: float | None = None) -> float:
        """Advance the law by ``dt`` s with the latest measurements; return the fuel flow kg/s.

        ``tt4_k`` None (not measured yet) leaves the Tt4 limiter out of the selection. A
        non-positive or non-finite ``dt`` or a non-finite input holds the previous output.
        """
        c = self.config
        if not (dt > 0 and math.isfinite(dt) and math.isfinite(nl_demand_rpm)
                and math.isfinite(nl_rpm)):
            return self.wf
        e_n = nl_demand_rpm - nl_rpm
        self.u_speed = c.kp * e_n + self.i_speed
        u, active = self.u_speed, SPEED
        have_tt4 = tt4_k is not None and math.isfinite(tt4_k)
        if have_tt4:
            e_t = c.tt4_limit_k - tt4_k
            self.u_tt4 = c.tt4_kp * e_t + self.i_tt4
            if self.u_tt4 < u:
                u, active = self.u_tt4, TT4
        else:
            self.u_tt4 = math.inf
        wf = u
        up, down = self.wf + c.accel_limit * dt, self.wf - c.decel_limit * dt
        if wf > up:
            wf, active = up, ACCEL
        elif wf < down:
            wf, active = down, DECEL
        if wf > c.wf_max:
            wf, active = c.wf_max, WF_MAX
        elif wf < c.wf_min:
            wf, active = c.wf_min, WF_MIN
        # back-calculation: integrate the error and pull each loop towards the applied output
        # (the pull is capped at the whole difference, so a tracking time below dt is stable)
        self.i_speed += dt * c.ki * e_n + min(1.0, dt / c.tracking_time_s) * (wf - self.u_speed)
        if have_tt4:
            self.i_tt4 += dt * c.tt4_ki * e_t + min(1.0, dt / c.tt4_tracking_time_s) * (
                wf - self.u_tt4)
        else:
            self.i_tt4 = wf  # no measurement: wait bumplessly at the applied fuel flow
        self.wf = wf
        self.active = active
        return wf


def step_metrics(times, values, start: float, target: float, band: float = 0.02) -> dict:
    """Overshoot and settling of a step response (plain lists or arrays, times from the step).

    ``band`` is a fraction of the step size ``target - start``: settling time is the first
    time after which the response stays within ``band`` of it around ``target``. Returns
    ``overshoot_pct`` (of the step size), ``settling_time_s`` (inf if never settled) and
    ``final_error_pct`` (of the step size, last sample).
    """
    size = target - start
    if size == 0:
        raise ValueError("step size is zero")
    sign = 1.0 if size > 0 else -1.0
    over = max(0.0, max(sign * (v - target) for v in values)) / abs(size)
    tol = band * abs(size)
    settle = math.inf
    for t, v in zip(reversed(list(times)), reversed(list(values))):
        if abs(v - target) > tol:
            break
        settle = t
    return {"overshoot_pct": 100.0 * over, "settling_time_s": settle,
            "final_error_pct": 100.0 * abs(values[-1] - target) / abs(size)}


def closed_loop(sim, controller: SpeedController, demand, duration_s: float,
                control_dt_s: float = 0.01, delay_s: float = 0.0) -> dict:
    """Run ``controller`` against an offline ``vce_ros.engine.solvers.simulation.Simulation``.

    ``demand(t)`` gives the nL demand (rpm) at time t (s from the start). Every
    ``control_dt_s`` the law sees nL and Tt4 as they were ``delay_s`` earlier (a stand-in for
    the transport and publish delays of the live loop) and sets the fuel flow, which holds for
    the next ``control_dt_s``. Returns lists ``t_s``, ``nl_rpm``, ``tt4_k``, ``wf_kg_s``,
    ``demand_rpm``, ``active`` (one entry per control period) and ``ok`` (no model failure).
    """
    n = max(1, int(round(control_dt_s / sim.step_s)))
    dt = n * sim.step_s
    lag = int(round(delay_s / dt))
    out = {"t_s": [], "nl_rpm": [], "tt4_k": [], "wf_kg_s": [], "demand_rpm": [],
           "active": [], "ok": True}
    history = []
    t = 0.0
    for _ in range(int(round(duration_s / dt))):
        rec = sim.record()
        history.append((rec["nl_rpm"], rec["stations"]["4"]["tt_k"]))
        nl_seen, tt4_seen = history[max(0, len(history) - 1 - lag)]
        nd = demand(t)
        wf = controller.update(dt, nd, nl_seen, tt4_seen)
        for key, value in (("t_s", t), ("nl_rpm", rec["nl_rpm"]),
                           ("tt4_k", rec["stations"]["4"]["tt_k"]), ("wf_kg_s", wf),
                           ("demand_rpm", nd), ("active", controller.active)):
            out[key].append(value)
        sim.set_command("fuel_flow", wf)
        if sim.advance(n) != 0:
            out["ok"] = False
            break
        t += dt
    return out
