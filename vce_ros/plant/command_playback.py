"""Command tables the live plant plays at model time, and when its run ends (ROS-free).

A table (``runs.command_table.CommandTable``) comes from ``commands_from`` (a run file, from
model time 0) or from a player on ``~/play`` (``vce_scenario``, ``vce_replay``): its t = 0 is
then the sample boundary the plant takes it at (``start_step``). A command at table time t is
applied before the first model step at or after ``t0 + t``, whatever the clock, the real-time
factor or lockstep; the plant is not driven by when messages arrive. While a table plays,
its commands on the ``cmd/`` topics are refused with a reason (the table holds them); other
commands still come from the topics. A new table replaces one still playing.

The run ends (``stop_reason``) at ``run_duration_s`` of model time (0: never), or with
``stop_when: commands_end`` at the end of the last table's commands.
"""
from __future__ import annotations

STOP_WHEN = ("never", "commands_end")


class CommandPlayback:
    """The table playing now (if any), its progress in model steps, and the stop rules."""

    def __init__(self, step_s: float, run_duration_s: float = 0.0, stop_when: str = "never"):
        self.step_s = step_s
        self.run_duration_s = run_duration_s
        self.stop_when = stop_when
        self.cursor = None
        self.name = ""
        self.commands: tuple[str, ...] = ()
        self.end_step = None  # step of the last command of the table
        self.tables_done = 0
        self._done_said = True

    def load(self, table, name: str, start_step: int) -> str:
        """Play ``table`` (a ``CommandTable``) from model step ``start_step``; says so."""
        self.cursor = table.cursor(self.step_s, start_step)
        self.name, self.commands = name or table.source, table.commands
        self.end_step = self.cursor.events[-1][0] if self.cursor.events else start_step
        self._done_said = False
        t0, t1 = start_step * self.step_s, self.end_step * self.step_s
        return (f"play {self.name}: {len(self.cursor.events)} commands "
                f"({', '.join(self.commands)}) from model time {t0:.3f} s to {t1:.3f} s")

    def due(self, step: int):
        """``(name, value, t_s)`` of the table's commands to apply by model step ``step``."""
        return [] if self.cursor is None else self.cursor.due(step)

    def next_step(self) -> int | None:
        """Model step of the table's next command (None: no table, or it is done)."""
        return None if self.cursor is None else self.cursor.next_step()

    def refusal(self, cmd: str) -> str:
        """Why a topic's ``cmd`` is refused now ('' when it is taken)."""
        if self.cursor is None or self.cursor.finished or cmd not in self.commands:
            return ""
        return (f"cmd/{cmd} is played from the table {self.name} until model time "
                f"{self.end_step * self.step_s:.3f} s")

    def done(self, step: int) -> str:
        """Once, when the table's last command is applied by ``step``: the line that says so."""
        if self._done_said or self.cursor is None or not self.cursor.finished \
                or step < self.end_step:
            return ""
        self._done_said = True
        self.tables_done += 1
        return f"play {self.name} done at model time {self.end_step * self.step_s:.3f} s"

    def stop_reason(self, step: int) -> str:
        """Why the run ends at model step ``step`` ('' while it goes on)."""
        model_s = step * self.step_s
        if self.run_duration_s > 0 and model_s >= self.run_duration_s - 0.5 * self.step_s:
            return f"run_duration_s {self.run_duration_s:g} s of model time reached"
        if self.stop_when == "commands_end" and self.tables_done and self._done_said \
                and (self.cursor is None or self.cursor.finished):
            return f"the commands of {self.name} ended at model time {model_s:.3f} s"
        return ""
