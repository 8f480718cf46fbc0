"""Actuators between the accepted commands and the engine (ROS-free, unit-tested).

An accepted command (``cmd/fuel_flow``, ``cmd/nozzle_area``, ``cmd/lpt_guide_area``) is the
*demand* of its actuator; the engine gets the actuator's *position*, advanced once per model
step of ``dt`` = the solver step. Each actuator is a rate-limited first-order servo::

    dx/dt = clip((d - x) / tau, -r, r),   x in [travel_low, travel_high]

discretised per step as ``x += clip((1 - exp(-dt/tau)) (d - x), -r dt, r dt)`` (exact for
the lag alone; ``tau = 0`` is no lag, ``r`` from ``full_travel_s``: the travel is crossed in
that time, 0 = no rate limit). The position of a step is the one at its end, so an actuator
with neither lag nor rate limit acts exactly as an instant command. A position within
1e-12 (relative) of the demand snaps to it, so a settled actuator holds the demand exactly.
The travel (position limits) defaults to the accepted command range (``fuel_flow_min`` ...
``ALT_max``) and follows it when those parameters change; a demand outside the travel is
clamped to it.

Defaults (``config/devices.yaml``), typical of a fighter-engine fuel and nozzle control:

- fuel metering valve: time constant 0.03 s (FMV servo and torque motor, 20-50 ms class),
  full travel 0.2 s (a metering valve slews min to max flow in 0.1-0.3 s; the control's
  acceleration schedule, not the valve, normally bounds the fuel rate);
- nozzle throat A8: no lag, full travel 2.0 s (hydraulic or fueldraulic nozzle actuators
  slew at tens of % of their range per second: 50 %/s here);
- LPT guide vanes ALT: no lag, full travel 1.0 s (variable-vane actuators, as the
  compressor's variable stators, are faster than a nozzle: 100 %/s).

``Actuators`` holds the three; ``inputs(u, n, dt)`` gives the per-step command array of the
next ``n`` steps (columns as ``Conditions.u``), or None while every actuator is settled (the
model then steps at constant commands, as without actuators).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.jit import njit
from vce_ros.engine.solvers.steady import COMMAND_INDEX

ACTUATED = tuple(COMMAND_INDEX)  # fuel_flow, nozzle_area, lpt_guide_area
SNAP = 1e-12  # relative distance to the demand within which a position snaps to it


@njit(cache=True)
def _track(x, demand, gain, step_max, out):
    """Positions from x toward ``demand`` at the ends of ``len(out)`` steps; the last one.

    Each step moves ``gain`` of the way, at most ``step_max``; within ``SNAP`` (relative)
    of the demand the position is the demand.
    """
    for i in range(len(out)):
        if x == demand:
            out[i:] = demand
            break
        x += min(max(gain * (demand - x), -step_max), step_max)
        if abs(demand - x) <= SNAP * abs(demand):
            x = demand
        out[i] = x
    return x


@dataclass(frozen=True)
class ActuatorConfig:
    """One actuator's settings: on/off, lag time constant (s), full-travel time (s), travel.

    ``travel`` is ``()`` for the accepted command range, else (lowest, highest) in the
    command's unit.
    """

    enabled: bool = True
    time_constant_s: float = 0.0
    full_travel_s: float = 0.0
    travel: tuple = ()


class Actuator:
    """A rate-limited first-order servo (module docstring); position and demand in SI."""

    def __init__(self, config: ActuatorConfig, position: float, command_range: tuple):
        self.config = config
        self.position = self.demand = float(position)
        self.low = self.high = 0.0
        self.frozen = False  # a stuck fault (devices.faults): the position holds
        self.rate_factor = 1.0  # a slow fault: the rate limit times this
        self.set_range(command_range)

    def set_range(self, command_range: tuple) -> None:
        """The accepted command range changed: the travel follows it unless set explicitly."""
        self.low, self.high = (float(x) for x in (self.config.travel or command_range))
        self.position = min(max(self.position, self.low), self.high)
        self.demand = min(max(self.demand, self.low), self.high)

    @property
    def rate_per_s(self) -> float:
        """Largest speed (unit/s); infinite without a rate limit."""
        t = self.config.full_travel_s
        return self.rate_factor * (self.high - self.low) / t if t > 0 else math.inf

    @property
    def settled(self) -> bool:
        """True when the position holds the demand (or is frozen by a stuck fault)."""
        return self.frozen or self.position == self.demand

    def command(self, value: float) -> None:
        """A new demand (clamped to the travel)."""
        self.demand = min(max(float(value), self.low), self.high)

    def place(self, value: float) -> None:
        """Position and demand at ``value`` at once (a reset or trim starts settled there).

        A stuck actuator (``frozen``, a fault) keeps its position: only the demand moves.
        """
        self.command(value)
        if not self.frozen:
            self.position = self.demand

    def track(self, out: np.ndarray, dt: float) -> None:
        """Advance ``len(out)`` steps of ``dt`` s; the position at the end of each into ``out``."""
        if self.frozen:
            out[:] = self.position
            return
        tau = self.config.time_constant_s
        gain = -math.expm1(-dt / tau) if tau > 0 else 1.0
        self.position = _track(self.position, self.demand, gain, self.rate_per_s * dt, out)


class Actuators:
    """The enabled actuators of the three numeric commands (``ACTUATED``)."""

    def __init__(self, configs: dict, held: dict, command_ranges: dict):
        self.items = {name: Actuator(configs[name], held[name], command_ranges[name])
                      for name in ACTUATED if configs[name].enabled}

    def command(self, name: str, value: float) -> bool:
        """Give an accepted command to its actuator; False if it has none (acts at once)."""
        act = self.items.get(name)
        if act is None:
            return False
        act.command(value)
        return True

    def place(self, name: str, value: float) -> float:
        """Settle an actuator at ``value`` at once; the position the engine gets.

        ``value`` itself for a command without an actuator; a stuck one's frozen position.
        """
        act = self.items.get(name)
        if act is None:
            return value
        act.place(value)
        return act.position

    def set_range(self, name: str, command_range: tuple) -> None:
        """The accepted range of a command changed."""
        if name in self.items:
            self.items[name].set_range(command_range)

    def inputs(self, u: np.ndarray, n: int, dt: float) -> np.ndarray | None:
        """Per-step commands (n, len(u)) of the next n steps, None if all are settled."""
        rows = None
        for name, act in self.items.items():
            if act.settled:
                continue
            if rows is None:
                rows = np.empty((n, len(u)))
                rows[:] = u
            act.track(rows[:, COMMAND_INDEX[name]], dt)
        return rows

    def set_faults(self, effect) -> None:
        """Apply the faults: ``effect(name)`` gives (frozen, rate factor) of each actuator."""
        for name, act in self.items.items():
            act.frozen, act.rate_factor = effect(name)

    def fault_kinds(self) -> dict:
        """Command -> the actuator fault kinds that can act on it (``devices.faults``)."""
        return {name: (("stuck", "slow") if name in self.items and
                       self.items[name].config.full_travel_s > 0 else
                       ("stuck",) if name in self.items else ()) for name in ACTUATED}

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/values for ``/diagnostics``: each actuator's position and demand."""
        kv = [("actuators", ", ".join(self.items) or "ideal")]
        for name, act in self.items.items():
            kv += [(f"{name}_position", f"{act.position:.6g}"),
                   (f"{name}_demand", f"{act.demand:.6g}")]
        return kv
