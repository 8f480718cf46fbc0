"""The plant parameters a scenario sets while it plays (ROS-free, unit-tested).

``vce_scenario`` publishes a scenario's commands on the command topics; its health tables
and its fault table it plays through the plant's parameters: ``health.<component>.<quantity>``
(linear between the table's points, sent at most every ``HEALTH_PERIOD_S`` of scenario time
while they change, and at the end) and ``faults`` (the lines active at the scenario time,
without their times, sent when that set changes: the plant takes a line's onset when it
first gets it and keeps it while the line stays in the list).
"""
from __future__ import annotations

import numpy as np

from vce_ros.engine.health import QUANTITIES
from vce_ros.engine.inputs import InputError, clip
from vce_ros.engine.vocabulary import COMPONENTS
from vce_ros.devices.faults import ACTUATOR_KINDS, parse_faults
from vce_ros.devices.sensors import channels
from vce_ros.plant.param_table import STATION_LABELS
from vce_ros.devices.actuators import ACTUATED

HEALTH_PERIOD_S = 0.1  # s of scenario time between two health updates


def check_fault_lines(lines) -> list:
    """Fault lines checked as the plant checks them, before any plant exists.

    Every station counts as sensed and every actuator as modelled with a rate limit;
    InputError naming the line if one is bad.
    """
    sensed = {topic: kind for topic, kind, _ in channels(STATION_LABELS)}
    return parse_faults(lines, sensed, {a: ACTUATOR_KINDS for a in ACTUATED})


def scenario_faults(scenario) -> list:
    """The scenario's fault lines, checked (``check_fault_lines``; the file named if bad)."""
    try:
        return check_fault_lines(scenario.fault_lines)
    except InputError as exc:
        raise InputError(f"{clip(scenario.source)}: faults: {exc}") from None


def _untimed(text: str) -> str:
    return " ".join(w for w in text.split() if not w.startswith(("start_s=", "end_s=")))


class ParameterSchedule:
    """What to set on the plant at each scenario time (``due``)."""

    def __init__(self, scenario, period_s: float = HEALTH_PERIOD_S):
        self.faults = scenario_faults(scenario)
        self.tables = {f"health.{COMPONENTS[i]}.{QUANTITIES[j]}": tab
                       for (i, j), tab in scenario.health_tables.items()}
        self.duration_s = scenario.duration
        self.period_s = period_s
        self.sent: dict = {}
        self.last_health_s = -np.inf

    @property
    def empty(self) -> bool:
        """True when the scenario sets no parameter."""
        return not (self.faults or self.tables)

    def due(self, t: float) -> dict:
        """Parameter name -> value to set at scenario time ``t`` (s); {} if none changed."""
        out = {}
        if self.faults:
            active = [_untimed(f.text) for f in self.faults
                      if (f.start_s or 0.0) <= t < f.end_s]
            if active != self.sent.get("faults"):
                out["faults"] = active
        if self.tables and (t - self.last_health_s >= self.period_s or t >= self.duration_s):
            for name, tab in self.tables.items():
                value = float(np.interp(t, tab[:, 0], tab[:, 1]))
                if value != self.sent.get(name):
                    out[name] = value
            if any(name in out for name in self.tables):
                self.last_health_s = t
        self.sent.update(out)
        return out
