"""ROS-free recovery policy of the live plant: what happens when a model step fails.

``Recovery`` wraps one ``engine.solvers.simulation.Simulation`` and does all of its stepping
for the node. The policy:

1. Every chunk of steps asked for is model time done, whatever happens: model time (and so
   ``/clock`` and the output stamps) never stops.
2. A failed chunk (the solver's status) or a non-finite operating point at the end of a tick
   puts the model back at the last good state and re-trims it at once: the NR steady state of
   the held commands seeds the solver, and stepping goes on from there.
3. When no steady state exists at the held commands the plant holds the last good outputs
   (model time goes on) and tries the re-trim again every ``retry_s`` of model time and at
   every command change, so a command the engine can hold (the design command) brings it back.
4. An episode starts at the first failure after a clean run and ends after ``clean_s`` of
   model time without a failure. Each episode gives one error line (at most one per
   ``log_gap_s`` of clock time; the others are counted) and one info line when it ends;
   the error line and ``diagnostics()`` give the commands held at the failure (so it can be
   replayed offline), ``diagnostics()`` also the episode count, cause, time and how the
   plant recovered.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from vce_ros.engine.solvers.point import OperatingPoint

RUNNING, RECOVERING, HOLDING = "running", "recovering", "holding"
RETRIM = "re-trim at the held commands"


@dataclass
class Episode:
    """One failure episode: from the first failure to ``clean_s`` of clean stepping."""

    number: int
    cause: str
    start_s: float
    commands: str  # the commands held when it started (``Conditions.held_text``)
    failures: int = 1
    recovered_by: str = ""
    logged: bool = False  # its error line went out (else the rate limit held it back)


class Recovery:
    """Steps a Simulation for the plant and recovers from failed steps (module docstring)."""

    def __init__(self, sim, retry_s: float = 1.0, clean_s: float = 1.0,
                 log_gap_s: float = 10.0):
        self.sim = sim
        self.retry_s, self.clean_s = float(retry_s), float(clean_s)
        self.log_gap_s = float(log_gap_s)
        self._good = sim.snapshot()
        self.point = sim.point(self._good)  # the last good operating point (what is published)
        if not self.point.finite:
            raise ValueError("the starting operating point is not finite")
        self.state = RUNNING
        self.episode: Episode | None = None  # the open episode
        self.last: Episode | None = None  # the last one that ended
        self.episodes = 0
        self.failures = 0
        self.retrims = 0
        self.unlogged = 0  # episodes whose error line the rate limit held back
        self._clean_since_s = 0.0
        self._next_retry_s = math.inf
        self._last_log_clock = -math.inf
        self.messages: list[tuple[str, str]] = []  # (level, text) for the node to log

    @property
    def record(self) -> dict:
        """The JSON record of the last good operating point."""
        return self.point.record

    @property
    def holding(self) -> bool:
        """True while the outputs hold the last good state (no steady state to re-trim to)."""
        return self.state == HOLDING

    def step(self, n: int, clock_s: float, inputs=None) -> None:
        """Integrate ``n`` steps at the held commands (or let time pass while holding).

        ``inputs``: per-step commands (n rows as ``Conditions.u``, the actuator positions),
        None for the held ``cond.u``; either way ``cond.u`` ends at the last row.
        """
        sim = self.sim
        if self.holding:
            sim.hold(n)
            if inputs is not None:
                sim.cond.u[:] = inputs[-1]
            if sim.time_s >= self._next_retry_s:
                self._retrim(clock_s)
            return
        status = sim.advance(n) if inputs is None else sim.advance_inputs(inputs)
        if status != 0:
            self._fail(sim.reason() or "model step failed", clock_s)

    def commands_changed(self, clock_s: float) -> None:
        """A command changed: while holding, try the re-trim at once."""
        if self.holding:
            self._retrim(clock_s)

    def retrim_now(self) -> bool:
        """Start from the steady state of the held commands now; True if there is one.

        For the plant's reset and trim services; without a steady state the model state
        stays as it was.
        """
        sim = self.sim
        if not sim.retrim():
            return False
        saved = sim.snapshot()
        point = sim.point(saved)
        if not point.finite:
            sim.restore(self._good)
            return False
        self.point, self._good = point, saved
        self.state, self.episode, self._next_retry_s = RUNNING, None, math.inf
        return True

    def end_tick(self, clock_s: float) -> OperatingPoint:
        """Close a tick: check the operating point, keep it as the good state; the good point.

        That is this one, or the last good one when it is not finite or while holding.
        """
        if self.holding:
            return self.point
        saved = self.sim.snapshot()
        point = self.sim.point(saved)
        if not point.finite:
            self._fail("non-finite operating point", clock_s)
            return self.point
        self.point, self._good = point, saved
        if self.state == RECOVERING and self.sim.time_s - self._clean_since_s >= self.clean_s:
            self._end_episode()
        return point

    def _fail(self, reason: str, clock_s: float) -> None:
        """A failed chunk: count it, open or extend the episode, restore and re-trim."""
        self.failures += 1
        t = self.sim.time_s
        if self.episode is None:
            self.episodes += 1
            self.episode = Episode(self.episodes, reason, t, self.sim.cond.held_text())
            if clock_s - self._last_log_clock >= self.log_gap_s:
                self._last_log_clock = clock_s
                self.episode.logged = True
                self.messages.append(("error", f"model step failed at t = {t:.3f} s: {reason}; "
                                      f"held commands: {self.episode.commands}; restoring "
                                      f"the last good state and re-trimming (episode "
                                      f"{self.episodes})"))
            else:
                self.unlogged += 1
        else:
            self.episode.failures += 1
        self.sim.restore(self._good)
        self._retrim(clock_s)

    def _retrim(self, clock_s: float) -> None:
        """Re-trim at the held commands; hold the last good outputs if that fails."""
        sim = self.sim
        saved = sim.snapshot() if sim.retrim() else None
        point = None if saved is None else sim.point(saved)
        if point is not None and point.finite:
            self.retrims += 1
            self.state = RECOVERING
            self._clean_since_s = sim.time_s
            self._next_retry_s = math.inf
            self.episode.recovered_by = f"{RETRIM} at t = {sim.time_s:.3f} s"
            self.point, self._good = point, saved
            return
        sim.restore(self._good)
        self.state = HOLDING
        self._next_retry_s = sim.time_s + self.retry_s
        self.episode.recovered_by = (f"not yet: no steady state at the held commands; holding "
                                     f"the last good outputs, retrying every {self.retry_s:g} s "
                                     "and at every command change")

    def _end_episode(self) -> None:
        """The model has stepped cleanly for ``clean_s``: the episode is over."""
        ep = self.episode
        self.state = RUNNING
        if ep.logged:
            self.messages.append(("info", f"recovered from the failure at t = {ep.start_s:.3f} "
                                  f"s ({ep.cause}) by {ep.recovered_by}; {ep.failures} failed "
                                  f"chunk(s) in episode {ep.number}"))
        self.last, self.episode = ep, None

    def take_messages(self) -> list[tuple[str, str]]:
        """Log lines due (level ``error`` or ``info``, text), then cleared."""
        out, self.messages = self.messages, []
        return out

    def status(self) -> tuple[bool, str]:
        """(stepping, reason): False and the cause while holding the last good outputs."""
        if self.holding:
            return False, f"{self.episode.cause}; {self.episode.recovered_by}"
        return True, ""

    def recovering(self) -> str:
        """What the model recovers from while it does (``RECOVERING``), else empty."""
        ep = self.episode
        if self.state != RECOVERING or ep is None:
            return ""
        return (f"recovering from the failure at t = {ep.start_s:.3f} s ({ep.cause}) by "
                f"{ep.recovered_by}")

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/values of the recovery for ``/diagnostics``."""
        ep = self.episode or self.last
        kv = [("recovery_state", self.state), ("failure_episodes", str(self.episodes)),
              ("failed_chunks", str(self.failures)), ("retrims", str(self.retrims)),
              ("failed_steps", str(self.sim.failures))]
        if ep is not None:
            kv += [("last_failure_cause", ep.cause),
                   ("last_failure_time_s", f"{ep.start_s:.3f}"),
                   ("last_failure_commands", ep.commands),
                   ("last_recovery", ep.recovered_by),
                   ("last_episode_failures", str(ep.failures))]
        return kv
