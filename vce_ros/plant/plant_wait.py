"""What a player waits for before it plays into a plant, ROS-free: readiness and a deadline.

``vce_scenario`` and ``vce_replay`` wait until the plant is ready for them (its command
subscription matched, its parameter service up, with ``use_sim_time`` a ``/clock``): they say
once what they wait for and until when, start ``MATCH_DELAY_S`` after the plant is first seen
(a new publisher's first messages can be lost until the subscriber's side has matched it too)
and give up after ``wait_s`` with one line. A plant on a cold numba cache compiles for about
``kernel_cache.COMPILE_S`` before it subscribes, hence the default ``WAIT_S``.
"""
from __future__ import annotations

import math

from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.kernel_cache import COMPILE_S

WAIT_S = 120.0  # s, the players' default --wait-s: a cold plant's compile with room to spare
MAX_WAIT_S = 86400.0
MATCH_DELAY_S = 0.5


def check_wait_s(value: float) -> float:
    """``--wait-s`` checked: a finite number of seconds in 0 < value <= MAX_WAIT_S."""
    if not (isinstance(value, (int, float)) and math.isfinite(value)
            and 0.0 < value <= MAX_WAIT_S):
        raise InputError(f"--wait-s {shown(value)}: allowed 0 < seconds <= {MAX_WAIT_S:g}")
    return float(value)


class PlantWait:
    """The wait for a plant: ``update(ready, now_s)`` -> ``waiting``, ``go`` or ``gave_up``.

    ``what`` names what is awaited, without an article ("plant subscribed to /vce/cmd/...").
    """

    def __init__(self, what: str, wait_s: float, now_s: float):
        self.what, self.wait_s = what, wait_s
        self.deadline = now_s + wait_s
        self.seen = None  # when the plant was first seen ready (s, steady clock)

    def announcement(self) -> str:
        """The one line a player prints as it starts to wait."""
        return (f"waiting for a {self.what} (up to {self.wait_s:g} s, --wait-s; a plant "
                f"compiling its numba kernels on its first run takes about {COMPILE_S} s)")

    def failure(self, missing: str = "") -> str:
        """The one line a player prints as it gives up."""
        return f"no {self.what}{missing} after {self.wait_s:g} s (--wait-s); nothing played"

    def update(self, ready: bool, now_s: float) -> str:
        """The state of the wait at ``now_s`` (s, steady) with the plant ``ready`` or not."""
        if not ready:
            self.seen = None
            return "gave_up" if now_s > self.deadline else "waiting"
        if self.seen is None:
            self.seen = now_s
        return "go" if now_s - self.seen >= MATCH_DELAY_S else "waiting"
