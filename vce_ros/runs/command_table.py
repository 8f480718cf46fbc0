"""Command time tables read from a run file (MCAP), without ROS (used by replay and re-runs).

A run file of ``vce_plant`` (or ``vce_sim run``) holds every accepted-or-not command it
received on ``<ns>/cmd/fuel_flow``, ``cmd/nozzle_area``, ``cmd/lpt_guide_area`` (std_msgs/Float64)
and ``cmd/mode`` (std_msgs/String), logged at the model time the plant applied it from.
``CommandTable.from_run_file()`` turns them into per-command ``(t_s, value)`` tables with
times relative to the run's model time 0: log times are model times in a run with
``clock: sim`` (or an offline ``vce_sim run``); with the wall clock, model time 0 is the time
of the first output message (the plant publishes its first outputs at model time 0; commands
logged before it count as t = 0). A file without outputs starts at its first command.

``value_at()`` is a sample-and-hold lookup (the plant holds the last command); ``StepCursor``
hands out the commands due before each fixed model step, which is how ``vce_plant`` with
``commands_from`` re-runs a recording deterministically.

The two message types are decoded here from their CDR bytes, so this module needs neither
rclpy nor the message packages.
"""

from __future__ import annotations

import bisect
import math
import os
import struct
from dataclasses import dataclass, field
from typing import Any

from vce_ros.engine.inputs import InputError
from vce_ros.engine.vocabulary import COMMANDS
from vce_ros.runs.mcap_records import RunFileError, read_messages

TYPES = {"fuel_flow": "std_msgs/msg/Float64", "nozzle_area": "std_msgs/msg/Float64",
         "lpt_guide_area": "std_msgs/msg/Float64", "mode": "std_msgs/msg/String",
         "altitude_m": "std_msgs/msg/Float64", "mach": "std_msgs/msg/Float64",
         "isa_deviation_k": "std_msgs/msg/Float64",
         "afterburner_fuel_flow": "std_msgs/msg/Float64",
         "nozzle_exit_ratio": "std_msgs/msg/Float64", "cdfs_igv_angle": "std_msgs/msg/Float64",
         "fvabi_area": "std_msgs/msg/Float64", "rvabi_area": "std_msgs/msg/Float64"}
MODEL_TIME_CLOCKS = ("sim", "offline")  # run metadata clocks whose log times are model time


def command_of_topic(topic: str, namespace: str | None = None) -> str | None:
    """Command name of a topic such as ``/vce/cmd/fuel_flow`` (None if it is not one).

    With ``namespace`` the topic must be in it (``/vce``), otherwise any namespace matches.
    """
    head, sep, name = topic.rpartition("/cmd/")
    if not sep or name not in COMMANDS:
        return None
    if namespace is not None and head != "/" + namespace.strip("/") and not (
            namespace.strip("/") == "" and head == ""):
        return None
    return name


def decode_cdr(type_name: str, data: bytes) -> Any:
    """Value of a CDR-serialized std_msgs/Float64 (float) or std_msgs/String (str).

    InputError if ``data`` is not such a payload.
    """
    if not type_name.endswith(("Float64", "String")):
        raise InputError(f"cannot decode {type_name}; allowed: std_msgs/msg/Float64, String")
    end = "<" if data[1:2] in (b"\x01", b"\x03") else ">"  # CDR_LE / PL_CDR_LE
    try:
        if type_name.endswith("Float64"):
            return struct.unpack_from(end + "d", data, 4)[0]
        (n,) = struct.unpack_from(end + "I", data, 4)
        raw = data[8:8 + n]
        if len(raw) < n:
            raise struct.error("string past the end")
        return raw[:-1].decode("utf-8") if raw.endswith(b"\0") else raw.decode("utf-8")
    except (struct.error, UnicodeDecodeError):
        raise InputError(f"a payload of {len(data)} bytes is not a valid {type_name} "
                         "message") from None


@dataclass
class CommandTable:
    """Per-command time tables: ``times[name]`` (s, non-decreasing) and ``values[name]``."""

    times: dict[str, list[float]] = field(default_factory=dict)
    values: dict[str, list[Any]] = field(default_factory=dict)
    source: str = ""
    origin_ns: int = 0  # log time of model time 0 in the source file
    namespace: str = ""  # namespace of the command topics found ("/vce")

    @classmethod
    def from_run_file(cls, path: str | os.PathLike, namespace: str | None = None
                      ) -> CommandTable:
        """Read the command topics of a run file (optionally only those in ``namespace``).

        The shared run-file reader underneath: RunFileError (an InputError) if the file
        cannot be read, holds a bad command message or none at all.
        """
        events: list[tuple[int, str, Any]] = []
        first_output = None
        found_ns = ""
        meta: dict = {}
        for schema_record, channel, message in read_messages(path, meta):
            schema, topic, t_ns = (schema_record.name if schema_record else "", channel.topic,
                                   message.log_time)
            name = command_of_topic(topic, namespace)
            if name is None:
                if first_output is None and topic != "/diagnostics" and (
                        namespace is None or topic.startswith("/" + namespace.strip("/"))):
                    first_output = t_ns
                continue
            if schema and schema != TYPES[name]:
                raise RunFileError(f"{path}: {topic} has type {schema}, expected {TYPES[name]}")
            try:
                events.append((t_ns, name, decode_cdr(TYPES[name], message.data)))
            except InputError as exc:
                raise RunFileError(f"{path}: {topic} at log time {t_ns} ns: {exc}") from None
            found_ns = topic.rpartition("/cmd/")[0]
        if not events:
            raise RunFileError(f"{path}: no command messages (.../cmd/fuel_flow, ...) in this "
                               "file")
        events.sort(key=lambda e: e[0])  # stable: equal times keep file order
        if meta.get("vce_ros_run", {}).get("clock") in MODEL_TIME_CLOCKS:
            origin = 0  # log times are model times
        else:
            origin = first_output if first_output is not None else events[0][0]
        table = cls(source=str(path), origin_ns=origin, namespace=found_ns)
        for t_ns, name, value in events:  # a command taken before the first step: at t = 0
            table.times.setdefault(name, []).append(max(0, t_ns - origin) * 1e-9)
            table.values.setdefault(name, []).append(value)
        return table

    @property
    def commands(self) -> tuple[str, ...]:
        """Names of the commands present, in the order of ``COMMANDS``."""
        return tuple(c for c in COMMANDS if c in self.times)

    @property
    def duration_s(self) -> float:
        """Time of the last command (s after model time 0)."""
        return max((t[-1] for t in self.times.values()), default=0.0)

    def value_at(self, name: str, t_s: float, default: Any = None) -> Any:
        """Sample-and-hold: the last value of ``name`` at or before ``t_s`` (else ``default``)."""
        times = self.times.get(name)
        if not times:
            return default
        i = bisect.bisect_right(times, t_s + 1e-12) - 1
        return default if i < 0 else self.values[name][i]

    def events(self) -> list[tuple[float, str, Any]]:
        """All commands as ``(t_s, name, value)`` in time order."""
        out = [(t, name, v) for name in self.commands
               for t, v in zip(self.times[name], self.values[name])]
        out.sort(key=lambda e: e[0])
        return out

    def cursor(self, step_s: float) -> StepCursor:
        """A ``StepCursor`` over this table for a model with fixed step ``step_s``."""
        return StepCursor(self, step_s)


class StepCursor:
    """Commands due before each model step: one at ``t`` applies from step ``ceil(t / dt)``.

    (A live plant applies a command it received at model time t before the next step it
    integrates; its log time is t, so this reproduces the original run step for step.)
    """

    def __init__(self, table: CommandTable, step_s: float):
        if not step_s > 0:
            raise ValueError("step_s must be positive")
        self.step_s = float(step_s)
        self.events = [(max(0, int(math.ceil(t / self.step_s - 1e-6))), t, name, value)
                       for t, name, value in table.events()]
        self.index = 0

    def due(self, step: int) -> list[tuple[str, Any, float]]:
        """``(name, value, t_s)`` of the commands not yet handed out that apply by ``step``."""
        out = []
        while self.index < len(self.events) and self.events[self.index][0] <= step:
            _, t, name, value = self.events[self.index]
            out.append((name, value, t))
            self.index += 1
        return out

    def next_step(self) -> int | None:
        """Step index of the next command still to come (None when the table is done)."""
        return self.events[self.index][0] if self.index < len(self.events) else None

    @property
    def finished(self) -> bool:
        """True when every command has been handed out."""
        return self.index >= len(self.events)
