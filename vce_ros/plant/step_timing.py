"""Step timing of the live plant on its clock, ROS-free: steps due, fast chunks, rate.

``StepScheduler`` gives the model steps due at a publish tick so that model time follows the
clock times a real-time factor without drift; ``FastChunker`` sizes chunks for
``real_time_factor: 0``; ``RateMeter`` estimates the real-time factor.
"""

from __future__ import annotations

import math


class StepScheduler:
    """Model steps due per publish tick so that model time tracks ``rtf`` x clock time.

    Model time is ``steps * step_s``; ``due(clock_s)`` (clock seconds on a steady clock)
    returns how many steps to integrate now and counts them as done. The first call anchors
    model time 0 to that clock time. Target step counts are computed from the anchor (not
    accumulated per tick), so there is no drift. A tick may integrate at most ``cap`` steps
    (``max_catchup_periods`` publish periods worth); beyond that the backlog is dropped (model
    time slips, ``slipped_steps``) instead of spiralling. A tick is an overrun when its due
    steps exceeded the cap or it came later than ``late_factor`` periods after the previous one.
    At ``real_time_factor: 0`` there is no schedule: ``fast_tick`` counts the ticks and steps.
    """

    def __init__(self, step_s: float, period_s: float, rtf: float = 1.0,
                 max_catchup_periods: float = 5.0, late_factor: float = 2.0,
                 startup_s: float = 2.0):
        if step_s <= 0 or period_s <= 0 or rtf <= 0:
            raise ValueError("step_s, period_s and rtf must be positive")
        self.step_s = float(step_s)
        self.period_s = float(period_s)
        self.rtf = float(rtf)
        self.max_catchup_periods = float(max_catchup_periods)
        self.late_factor = float(late_factor)
        self.steps = 0
        self.ticks = 0
        self.overruns = 0
        self.startup_overruns = 0
        self.startup_s = float(startup_s)
        self.start_clock: float | None = None
        self.late_ticks = 0
        self.capped_ticks = 0
        self.slipped_steps = 0
        self.max_due = 0
        self.anchor_clock: float | None = None
        self.anchor_steps = 0
        self.prev_clock: float | None = None

    @property
    def cap(self) -> int:
        """Most steps one tick integrates."""
        return max(1, int(math.ceil(self.max_catchup_periods * self.period_s * self.rtf
                                    / self.step_s - 1e-9)))

    @property
    def model_time_s(self) -> float:
        """Model time of the steps done."""
        return self.steps * self.step_s

    def target_steps(self, clock_s: float) -> int:
        """Steps that should be done by ``clock_s``."""
        exact = (clock_s - self.anchor_clock) * self.rtf / self.step_s
        return self.anchor_steps + int(math.floor(exact + 1e-6))

    def due(self, clock_s: float) -> int:
        """Steps to integrate on the tick at ``clock_s`` (counted as done)."""
        self.ticks += 1
        if self.anchor_clock is None:
            self.anchor_clock = self.prev_clock = self.start_clock = clock_s
            self.anchor_steps = self.steps
            return 0
        overrun = False
        if clock_s - self.prev_clock > self.late_factor * self.period_s:
            self.late_ticks += 1
            overrun = True
        self.prev_clock = clock_s
        n = max(0, self.target_steps(clock_s) - self.steps)
        self.max_due = max(self.max_due, n)
        if n > self.cap:
            self.capped_ticks += 1
            overrun = True
            self.slipped_steps += n - self.cap
            n = self.cap
            self.reanchor(clock_s, self.steps + n)
        self.overruns += overrun
        if overrun and clock_s - self.start_clock < self.startup_s:
            self.startup_overruns += 1
        self.steps += n
        return n

    def fast_tick(self, steps: int) -> None:
        """Count a tick at ``real_time_factor: 0`` that integrated ``steps`` (no schedule)."""
        self.ticks += 1
        self.steps += steps
        self.max_due = max(self.max_due, steps)

    def reanchor(self, clock_s: float, steps: int | None = None) -> None:
        """Tie model step count ``steps`` (default: those done) to clock time ``clock_s``.

        Before the first tick (a plant paused, or held inactive, from its start) this is
        its start too.
        """
        if self.prev_clock is None:
            self.prev_clock = self.start_clock = clock_s
        self.anchor_clock = clock_s
        self.anchor_steps = self.steps if steps is None else steps

    def set_rtf(self, rtf: float, clock_s: float) -> None:
        """Change the real-time factor from ``clock_s`` on (continuous model time)."""
        if rtf <= 0:
            raise ValueError("rtf must be positive")
        if self.anchor_clock is not None:
            self.reanchor(clock_s)
        self.rtf = float(rtf)

    def set_period(self, period_s: float) -> None:
        """Change the publish period (the cap and the lateness test follow)."""
        self.period_s = float(period_s)

    def clock_of_model(self, model_time_s: float) -> float:
        """Clock time (s) that corresponds to a model time under the current anchor."""
        anchor = 0.0 if self.anchor_clock is None else self.anchor_clock
        return anchor + (model_time_s - self.anchor_steps * self.step_s) / self.rtf


class FastChunker:
    """Chunk size for running as fast as possible within a time budget per tick.

    Keeps an exponential average of the cost of one model step and proposes chunks that take
    about ``fraction`` of the remaining budget (at least 1 step).
    """

    def __init__(self, fraction: float = 0.25, initial_cost_s: float = 20e-6,
                 max_chunk: int = 100_000):
        self.fraction = fraction
        self.cost_s = initial_cost_s
        self.max_chunk = max_chunk

    def chunk(self, remaining_s: float) -> int:
        """Steps to run next with ``remaining_s`` of budget left."""
        return int(min(self.max_chunk, max(1.0, self.fraction * remaining_s / self.cost_s + 1e-9)))

    def observe(self, steps: int, elapsed_s: float) -> None:
        """Update the step-cost estimate from one chunk."""
        if steps > 0 and elapsed_s > 0:
            self.cost_s = 0.7 * self.cost_s + 0.3 * elapsed_s / steps


class RateMeter:
    """Real-time factor = model seconds per clock second, over the last window and overall."""

    def __init__(self):
        self.first: tuple[float, float] | None = None
        self.last: tuple[float, float] | None = None
        self.window: float = math.nan

    def sample(self, clock_s: float, model_s: float) -> float:
        """Add a sample; return the factor since the previous sample (nan on the first)."""
        if self.first is None:
            self.first = (clock_s, model_s)
        elif clock_s > self.last[0]:
            self.window = (model_s - self.last[1]) / (clock_s - self.last[0])
        self.last = (clock_s, model_s)
        return self.window

    @property
    def overall(self) -> float:
        """Factor since the first sample (nan until two samples)."""
        if self.first is None or self.last[0] <= self.first[0]:
            return math.nan
        return (self.last[1] - self.first[1]) / (self.last[0] - self.first[0])
