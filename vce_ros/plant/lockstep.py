"""ROS-free timing of the plant on model time: publish grid, lockstep gate, sample join.

The lockstep protocol (``sync: lockstep``, docs/INTERFACE.md "Lockstep"): the plant publishes
the outputs of model time t_k (every output topic, then ``/clock``) and waits. A controller
that has the inputs it needs with header stamp t_k publishes its commands for the period and
then one ack on ``lockstep/ack`` (std_msgs/UInt64MultiArray, ``data = [t_k in ns, number of
command messages it published for this period]``). The plant integrates the next period
(t_k .. t_k+1, 1/publish_rate of model time) once it has the ack for t_k *and* that many
command messages since its last period: commands sent for period k are applied at period k,
whatever order DDS delivers the two topics in. ``~/step`` (std_srvs/Trigger) advances one
period without an ack.

- ``PublishGrid``: the model steps at which samples (or diagnostics, or run-file chunk ends)
  fall, 1/rate of model time apart, in whole steps (no float drift).
- ``LockstepGate``: the plant's side of the protocol (ack matching, command counting, stalls).
- ``SampleJoin``: a controller's side: the stamp at which all its inputs came, once a sample
  (a sample the plant sends again, its answer lost, comes again).
- ``RecentWarn``: a diagnostics WARN that clears after a clean period of model time.
"""

from __future__ import annotations

import math

ACK_TOPIC = "lockstep/ack"


class PublishGrid:
    """Sample boundaries every ``period_s`` of model time on a model of step ``step_s``.

    Boundary k is the first step at or after ``k * period_s``; with a period shorter than the
    step every step is a boundary.
    """

    def __init__(self, step_s: float, period_s: float):
        if step_s <= 0 or period_s <= 0:
            raise ValueError("step_s and period_s must be positive")
        self.ratio = float(period_s) / float(step_s)  # steps per period (not always whole)

    def boundary(self, k: int) -> int:
        """Step count of boundary k."""
        return int(math.ceil(k * self.ratio - 1e-9))

    def next_after(self, steps: int) -> int:
        """The first boundary strictly after step count ``steps``."""
        k = int(math.floor(steps / self.ratio + 1e-9)) + 1
        while self.boundary(k) <= steps:
            k += 1
        return self.boundary(k)

    def first_at_or_after(self, steps: int) -> int:
        """The first boundary at or after step count ``steps``."""
        return self.next_after(steps - 1)

    def steps_to_next(self, steps: int) -> int:
        """Steps from ``steps`` to the next boundary (at least 1)."""
        return self.next_after(steps) - steps


class LockstepGate:
    """The plant's side of lockstep: whether the next period may be integrated.

    ``published(t_ns)`` opens a wait for the sample at t_ns; ``ack(t_ns, n)`` takes a
    controller's ack (one not for the sample waited on is stale: counted, ignored);
    ``command()`` counts a command message; ``step()`` is a ``~/step`` request. ``take()``
    says whether the next period may go (and starts it). All in model time: nothing here
    depends on the wall clock.
    """

    def __init__(self):
        self.t_ns: int | None = None  # the sample waited on (None before the first)
        self.acked = False
        self.commands_due = 0  # command messages the ack announced for this period
        self.commands_seen = 0  # command messages received since the last period
        self.steps_requested = 0
        self.exchanges = 0  # periods integrated
        self.stale_acks = 0
        self.first_ack = False  # an ack (or step) has ever come

    def published(self, t_ns: int) -> None:
        """The outputs of model time ``t_ns`` are out: wait for their ack."""
        self.t_ns = t_ns
        self.acked = False
        self.commands_due = 0

    def ack(self, t_ns: int, commands: int) -> bool:
        """A controller's ack of the sample at ``t_ns`` with its command count; False if stale."""
        if self.t_ns is None or t_ns != self.t_ns or self.acked:
            self.stale_acks += 1
            return False
        self.acked = self.first_ack = True
        self.commands_due = int(commands)
        return True

    def command(self) -> None:
        """A command message arrived (on any cmd/ topic)."""
        self.commands_seen += 1

    def step(self) -> None:
        """A ``~/step`` request: the next period goes without an ack."""
        self.steps_requested += 1
        self.first_ack = True

    def take(self) -> bool:
        """True (and the period counts as started) when the next period may go now.

        On a complete ack (the ack and the commands it announced), else on a step request.
        """
        if not (self.acked and self.commands_seen >= self.commands_due):
            if not self.steps_requested:
                return False
            self.steps_requested -= 1
        self.skip()
        return True

    def skip(self) -> None:
        """A period integrated while paused (``~/step``): an ack of the old sample is void."""
        self.acked = False
        self.commands_seen = 0
        self.commands_due = 0
        self.exchanges += 1

    def waiting_for(self) -> str:
        """What the plant waits for, as text (for /diagnostics)."""
        if not self.acked:
            return f"the ack of t = {self.t_ns * 1e-9:.3f} s on {ACK_TOPIC}"
        return (f"{self.commands_due - self.commands_seen} more command message(s) announced "
                f"by the ack of t = {self.t_ns * 1e-9:.3f} s")


class SampleJoin:
    """A controller's side: the stamp (ns) at which every named input came, once a sample.

    ``put(name, stamp_ns)`` records an input's newest stamp; ``ready()`` returns the common
    stamp once every input has come again since the last return and all share it, else
    None. A stamp not newer than the last returned one is a sample the plant sent again (it
    has no complete answer to it: see ``SampleJoin.repeats``); the caller answers it again.
    """

    def __init__(self, names):
        self.stamps = dict.fromkeys(names)
        self.fresh: set = set()  # inputs come since the last return
        self.last_ns = -1
        self.repeats = 0  # samples that came again (stamp not newer than the last)

    def put(self, name: str, stamp_ns: int) -> None:
        """The input ``name`` arrived with header stamp ``stamp_ns``."""
        self.stamps[name] = stamp_ns
        self.fresh.add(name)

    def drop(self, name: str) -> None:
        """Stop waiting for the input ``name``: a sample is complete without it from now on."""
        del self.stamps[name]
        self.fresh.discard(name)

    def ready(self) -> int | None:
        """The common stamp of a complete sample (new or sent again), or None."""
        if len(self.fresh) < len(self.stamps):
            return None
        values = set(self.stamps.values())
        if len(values) != 1:
            return None
        (t_ns,) = values
        self.fresh.clear()
        if t_ns <= self.last_ns:
            self.repeats += 1
        self.last_ns = max(self.last_ns, t_ns)
        return t_ns


class RecentWarn:
    """WARN while a counter rose within the last ``clear_s`` of model time, then OK again."""

    def __init__(self, clear_s: float = 10.0):
        self.clear_s = float(clear_s)
        self.count = 0
        self.last_rise_s = -math.inf

    def update(self, count: int, now_s: float) -> bool:
        """Take the counter's value at model time ``now_s``; True while it warns."""
        if count > self.count:
            self.last_rise_s = now_s
        self.count = count
        return now_s - self.last_rise_s < self.clear_s
