"""Command intake of the live plant, ROS-free: checks, sample-and-hold, rejection bursts.

``check_command()`` says why a command value is refused ('' when it is accepted);
``CommandIntake`` holds the latest accepted value of each command until the next model step
takes it, counts rejections and saturations, and ``BurstGate`` warns once per burst.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from vce_ros.engine.inputs import shown
from vce_ros.engine.vocabulary import COMMANDS, MODES
from vce_ros.plant.param_table import AMBIENT_LIMITS, COMMAND_UNITS, is_number

BURST_GAP_S = 1.0  # a burst of rejections ends after this long without one


def check_command(name: str, value: Any, low: float = -math.inf, high: float = math.inf) -> str:
    """Return '' when a command value is acceptable, else the reason (cheap; never raises).

    Numbers below 0 are refused except for the flight condition (altitude down to -500 m,
    a cold day's negative ISA deviation) and the CDFS guide vane angle (opened past 0).
    """
    if name == "mode":
        if value in MODES:
            return ""
        return f"mode {shown(value)} unknown; allowed: {', '.join(MODES)}"
    unit = COMMAND_UNITS.get(name, "")
    if not is_number(value):
        return f"{name} {shown(value)} is not a number; allowed {low:g}..{high:g} {unit}"
    if not math.isfinite(value):
        return f"{name} {shown(value)} is not finite; allowed {low:g}..{high:g} {unit}"
    if value < 0 and name not in AMBIENT_LIMITS and name != "cdfs_igv_angle":
        return f"{name} {value:g} {unit} is negative; allowed {low:g}..{high:g} {unit}"
    if not low <= value <= high:
        return f"{name} {value:g} {unit} is outside the allowed {low:g}..{high:g} {unit}"
    return ""


class BurstGate:
    """Warn once per burst: a burst ends after ``gap_s`` without an event."""

    __slots__ = ("active", "count", "gap_s", "last")

    def __init__(self, gap_s: float = BURST_GAP_S):
        self.gap_s = gap_s
        self.last = -math.inf
        self.active = False
        self.count = 0  # events in the current burst

    def event(self, now_s: float) -> bool:
        """Register an event; True if it starts a new burst (the caller warns)."""
        new = now_s - self.last > self.gap_s
        if new:
            self.count = 0
        self.last = now_s
        self.active = True
        self.count += 1
        return new

    def ended(self, now_s: float) -> int:
        """If the current burst has just ended, return its event count once; else 0."""
        if self.active and now_s - self.last > self.gap_s:
            self.active = False
            return self.count
        return 0


@dataclass
class CommandIntake:
    """Validated, sample-and-hold commands with rejection bookkeeping.

    ``offer()`` is what a subscription callback calls: it validates, stores the latest accepted
    value in ``pending`` (the next model step takes it with ``take_pending()``) and counts
    rejections. ``held`` is the last accepted value of every command.
    """

    limits: dict[str, tuple[float, float]]
    held: dict[str, Any]
    gap_s: float = BURST_GAP_S
    policy: str = "reject"  # or saturate: an out-of-range number is clamped and counted
    pending: dict[str, Any] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    saturated: dict[str, int] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)
    last_reason: dict[str, str] = field(default_factory=dict)
    last_saturation: dict[str, str] = field(default_factory=dict)
    gates: dict[str, BurstGate] = field(default_factory=dict)

    def __post_init__(self):
        for name in COMMANDS:
            self.rejected.setdefault(name, 0)
            self.saturated.setdefault(name, 0)
            self.received.setdefault(name, 0)
            self.gates.setdefault(name, BurstGate(self.gap_s))

    def offer(self, name: str, value: Any, now_s: float) -> tuple[bool, str, bool]:
        """Take one received command; return (accepted, reason, warn_now).

        Accepted with a reason: saturated (policy ``saturate``), the clamped value applied.
        """
        low, high = self.limits.get(name, (-math.inf, math.inf))
        reason = check_command(name, value, low, high)
        if reason and self.policy == "saturate" and name != "mode" and is_number(
                value) and math.isfinite(value):
            self.received[name] += 1
            self.saturated[name] += 1
            value = min(max(float(value), low), high)
            self.last_saturation[name] = f"{reason}: clamped to {value:g} {COMMAND_UNITS[name]}"
            self.pending[name] = self.held[name] = value
            return True, self.last_saturation[name], self.gates[name].event(now_s)
        if not reason:
            self.received[name] += 1
            self.pending[name] = value
            self.held[name] = value
            return True, "", False
        return self.refuse(name, reason, now_s)

    def refuse(self, name: str, reason: str, now_s: float) -> tuple[bool, str, bool]:
        """Count one received command of ``name`` as rejected for ``reason``; as ``offer``."""
        self.received[name] += 1
        self.rejected[name] += 1
        self.last_reason[name] = reason
        return False, reason, self.gates[name].event(now_s)

    def take_pending(self) -> dict[str, Any]:
        """Commands accepted since the last call (latest value each), then cleared."""
        pending, self.pending = self.pending, {}
        return pending

    def ended_bursts(self, now_s: float) -> dict[str, int]:
        """Commands whose rejection burst ended now, with the burst's rejection count."""
        out = {}
        for name, gate in self.gates.items():
            n = gate.ended(now_s)
            if n:
                out[name] = n
        return out

    def total_rejected(self) -> int:
        """Rejected commands over all topics."""
        return sum(self.rejected.values())
