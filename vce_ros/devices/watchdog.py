"""The fuel command watchdog of the live plant (ROS-free, unit-tested).

A controller that stops sending ``cmd/fuel_flow`` (crashed, disconnected) leaves the plant
at its last fuel flow. With ``command_timeout_s`` > 0 the watchdog trips when no fuel command
has been accepted for that long of model time (model time, so a ``commands_from`` re-run and
a sim clock trip at the same model step). It is armed by the first accepted fuel command
(at start-up or after it is switched on), so a plant waiting for its controller does not
trip. ``watchdog_action``:

- ``hold``: keep the last fuel command (and report);
- ``safe_fuel``: command ``safe_fuel_flow`` (kg/s), through the fuel metering valve.

A trip is reported once in the log (the caller logs the returned text) and on
``/diagnostics`` while it lasts; the next accepted fuel command clears it (logged once too).
"""

from __future__ import annotations

import math

ACTIONS = ("hold", "safe_fuel")


class CommandWatchdog:
    """Trips after ``timeout_s`` of model time without an accepted fuel command (0 = off)."""

    def __init__(self, timeout_s: float = 0.0, action: str = "hold",
                 safe_fuel_flow: float = 0.0):
        self.last_s: float | None = None  # model time of the last accepted fuel command
        self.tripped_at_s: float | None = None
        self._timeout_s = 0.0
        self.timeout_s = timeout_s
        self.action = action
        self.safe_fuel_flow = float(safe_fuel_flow)
        self.trips = 0

    @property
    def timeout_s(self) -> float:
        """Model seconds without a fuel command that trip it (0 = off)."""
        return self._timeout_s

    @timeout_s.setter
    def timeout_s(self, value: float) -> None:
        """Switched on (from 0), it waits for the next fuel command to arm; 0 clears a trip."""
        if self._timeout_s <= 0 or value <= 0:
            self.last_s = self.tripped_at_s = None
        self._timeout_s = float(value)

    @property
    def tripped(self) -> bool:
        """True from a trip until the next accepted fuel command."""
        return self.tripped_at_s is not None

    @property
    def deadline_s(self) -> float:
        """Model time at which it trips if no fuel command comes (inf: off, unarmed, tripped)."""
        if self.timeout_s <= 0 or self.last_s is None or self.tripped:
            return math.inf
        return self.last_s + self.timeout_s

    def fed(self, model_s: float) -> str:
        """A fuel command was accepted at ``model_s``; returns the clearing text ('' = none)."""
        self.last_s = float(model_s)
        if not self.tripped:
            return ""
        silent = model_s - self.tripped_at_s + self.timeout_s
        self.tripped_at_s = None
        return (f"command watchdog cleared at t = {model_s:.3f} s: fuel commands resumed "
                f"after {silent:.3f} s without one")

    def check(self, model_s: float) -> str:
        """Trip if the deadline has passed at ``model_s``; returns the trip text ('' = none)."""
        if model_s < self.deadline_s - 1e-9:
            return ""
        self.tripped_at_s = float(model_s)
        self.trips += 1
        what = (f"commanding the safe fuel flow {self.safe_fuel_flow:g} kg/s"
                if self.action == "safe_fuel" else "holding the last fuel command")
        return (f"command watchdog tripped at t = {model_s:.3f} s: no fuel command for "
                f"{self.timeout_s:g} s; {what} until fuel commands resume")

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/values for ``/diagnostics``."""
        if self.timeout_s <= 0:
            state = "off"
        elif self.tripped:
            state = f"tripped at t = {self.tripped_at_s:.3f} s ({self.action})"
        else:
            state = "armed" if self.last_s is not None else "waiting for the first fuel command"
        return [("watchdog", state), ("watchdog_timeout_s", f"{self.timeout_s:g}"),
                ("watchdog_action", self.action), ("watchdog_trips", str(self.trips))]
