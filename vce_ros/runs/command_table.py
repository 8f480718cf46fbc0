"""Command time tables read from a run file (MCAP), without ROS (used by replay and re-runs).

A run file of ``vce_plant`` (or ``vce_sim run``) holds every accepted-or-not command it
received on ``<ns>/cmd/fuel_flow``, ``cmd/nozzle_area``, ``cmd/lpt_guide_area`` (std_msgs/Float64)
and ``cmd/mode`` (std_msgs/String), logged at the model time the plant applied it from.
``CommandTable.from_run_file()`` turns them into per-command ``(t_s, value)`` tables with
times relative to the run's model time 0: log times are model times in a run with
``clock: sim`` (from the metadata's ``log_time_origin_ns``, the run's start date, or 0) or an
offline ``vce_sim run`` (from 0); with the wall clock, model time 0 is the time
of the first output message (the plant publishes its first outputs at model time 0; commands
logged before it count as t = 0). A file without outputs starts at its first command.

``value_at()`` is a sample-and-hold lookup (the plant holds the last command); ``StepCursor``
hands out the commands due before each fixed model step, which is how ``vce_plant`` with
``commands_from`` re-runs a recording deterministically, and how it plays a table a player
hands it on ``~/play`` (``to_text``/``from_text``: ``{"name": ..., "events": [[t_s, command,
value], ...]}``; ``from_scenario`` samples a scenario file as ``vce_scenario`` plays it).

The two message types are decoded here from their CDR bytes, so this module needs neither
rclpy nor the message packages.
"""

from __future__ import annotations

import bisect
import json
import math
import os
import struct
from dataclasses import dataclass, field
from typing import Any

from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.vocabulary import COMMANDS, MODES
from vce_ros.runs.mcap_records import RunFileError, read_messages

TYPES = {"fuel_flow": "std_msgs/msg/Float64", "nozzle_area": "std_msgs/msg/Float64",
         "lpt_guide_area": "std_msgs/msg/Float64", "mode": "std_msgs/msg/String",
         "altitude_m": "std_msgs/msg/Float64", "mach": "std_msgs/msg/Float64",
         "isa_deviation_k": "std_msgs/msg/Float64",
         "afterburner_fuel_flow": "std_msgs/msg/Float64",
         "nozzle_exit_ratio": "std_msgs/msg/Float64", "cdfs_igv_angle": "std_msgs/msg/Float64",
         "fvabi_area": "std_msgs/msg/Float64", "rvabi_area": "std_msgs/msg/Float64"}
MODEL_TIME_CLOCKS = ("sim", "offline")  # run metadata clocks whose log times are model time
# commands in a table: handed over on ~/play (about 15 MB of text; parsed, 200 bytes each),
# read from a run file or sampled from a scenario
MAX_EVENTS = 500_000
MAX_TABLE_S = 1e6  # s, the latest command time of a handed-over table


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
            if len(events) >= MAX_EVENTS:
                raise RunFileError(f"{path}: more than {MAX_EVENTS} command messages; a table "
                                   "holds at most that many")
            try:
                events.append((t_ns, name, decode_cdr(TYPES[name], message.data)))
            except InputError as exc:
                raise RunFileError(f"{path}: {topic} at log time {t_ns} ns: {exc}") from None
            found_ns = topic.rpartition("/cmd/")[0]
        if not events:
            raise RunFileError(f"{path}: no command messages (.../cmd/fuel_flow, ...) in this "
                               "file")
        events.sort(key=lambda e: e[0])  # stable: equal times keep file order
        run = meta.get("vce_ros_run", {})
        if run.get("clock") in MODEL_TIME_CLOCKS:  # log times are model times (+ an origin)
            origin = _origin_ns(run)
        else:
            origin = first_output if first_output is not None else events[0][0]
        table = cls(source=str(path), origin_ns=origin, namespace=found_ns)
        for t_ns, name, value in events:  # a command taken before the first step: at t = 0
            table.times.setdefault(name, []).append(max(0, t_ns - origin) * 1e-9)
            table.values.setdefault(name, []).append(value)
        return table

    @classmethod
    def from_events(cls, events, source: str = "") -> CommandTable:
        """A table of ``(t_s, name, value)`` events (any order; equal times keep theirs)."""
        table = cls(source=source)
        for t_s, name, value in sorted(events, key=lambda e: e[0]):
            table.times.setdefault(name, []).append(float(t_s))
            table.values.setdefault(name, []).append(value)
        return table

    @classmethod
    def from_scenario(cls, scenario, rate_hz: float) -> CommandTable:
        """The commands ``vce_scenario`` plays: the scenario at every 1/rate_hz, from t = 0.

        Its numeric tables, the flight condition when it moves, and the mode, at each instant
        of the grid up to the scenario's duration (linear between table points).
        """
        n = int(math.floor(scenario.duration * rate_hz + 1e-9))
        per_instant = (len(scenario.tables) + 1  # the tables and the mode, the ambient if it moves
                       + len(scenario.ambient_tables) * scenario.ambient_changes)
        if (n + 1) * per_instant > MAX_EVENTS:
            raise InputError(f"{scenario.name} at {rate_hz:g} Hz makes {(n + 1) * per_instant} "
                             f"commands; a table holds at most {MAX_EVENTS} (a lower "
                             "--rate-hz)")
        events = []
        for k in range(n + 1):
            t_s = k / rate_hz
            events += [(t_s, name, scenario.value(name, t_s)) for name in scenario.tables]
            if scenario.ambient_changes:
                events += list((t_s, name, value) for name, value in
                               scenario.ambient_at(t_s).items())
            events.append((t_s, "mode", scenario.mode_at(t_s)))
        return cls.from_events(events, scenario.name)

    @classmethod
    def from_text(cls, text: str) -> CommandTable:
        """The table of a ``to_text`` JSON text; InputError naming what is wrong."""
        try:
            doc = json.loads(text)
        except (ValueError, RecursionError):
            raise InputError("a command table must be JSON: {\"name\": ..., \"events\": "
                             "[[t_s, command, value], ...]}") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("events"), list):
            raise InputError("a command table needs \"events\": [[t_s, command, value], ...]")
        events = doc["events"]
        if not 0 < len(events) <= MAX_EVENTS:
            raise InputError(f"a command table holds {len(events)} events; allowed "
                             f"1..{MAX_EVENTS}")
        checked, name = [_checked_event(e) for e in events], str(doc.get("name", ""))
        del doc, events  # the parsed lists (about 100 bytes an event) go before the table
        return cls.from_events(checked, name)

    def to_text(self, name: str = "") -> str:
        """This table as the JSON text ``from_text`` reads (``~/play`` of ``vce_plant``)."""
        return json.dumps({"name": name or self.source,
                           "events": [list(e) for e in self.events()]}, separators=(",", ":"))

    def shifted(self, rate: float = 1.0) -> CommandTable:
        """This table with its first command at t = 0 and times divided by ``rate``."""
        t0 = min((t[0] for t in self.times.values()), default=0.0)
        return CommandTable.from_events([((t - t0) / rate, name, v) for t, name, v in
                                         self.events()], self.source)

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

    def cursor(self, step_s: float, start_step: int = 0) -> StepCursor:
        """A ``StepCursor`` over this table, its t = 0 at model step ``start_step``."""
        return StepCursor(self, step_s, start_step)


def _origin_ns(run: dict) -> int:
    """Log time of model time 0 in a model-time run file (``log_time_origin_ns``, else 0)."""
    try:
        return int(run.get("log_time_origin_ns", 0))
    except ValueError:
        raise RunFileError(f"log_time_origin_ns {shown(run['log_time_origin_ns'])} in the "
                           "run metadata is not an integer") from None


def _checked_event(event) -> tuple[float, str, Any]:
    """One ``[t_s, command, value]`` of a handed-over table, checked; InputError if bad.

    The value's type is checked here (a number, a mode name); its range is the plant's to
    check as for a topic's command.
    """
    if not (isinstance(event, list) and len(event) == 3):
        raise InputError(f"command table event {shown(event)}: [t_s, command, value] expected")
    t_s, name, value = event
    if name not in COMMANDS:
        raise InputError(f"command table event {shown(event)}: command {shown(name)} unknown; "
                         f"allowed: {', '.join(COMMANDS)}")
    if not (isinstance(t_s, (int, float)) and not isinstance(t_s, bool)
            and 0.0 <= t_s <= MAX_TABLE_S):
        raise InputError(f"command table event {shown(event)}: time {shown(t_s)} s; allowed "
                         f"0..{MAX_TABLE_S:g} s")
    if name == "mode" and value not in MODES:
        raise InputError(f"command table event {shown(event)}: mode {shown(value)}; allowed: "
                         f"{', '.join(MODES)}")
    if name != "mode" and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise InputError(f"command table event {shown(event)}: {name} must be a number")
    return float(t_s), name, value if name == "mode" else float(value)


class StepCursor:
    """Commands due before each model step: one at ``t`` applies from step ``ceil(t / dt)``.

    (A live plant applies a command it received at model time t before the next step it
    integrates; its log time is t, so this reproduces the original run step for step.)
    """

    def __init__(self, table: CommandTable, step_s: float, start_step: int = 0):
        if not step_s > 0:
            raise ValueError("step_s must be positive")
        self.step_s = float(step_s)
        self.start_step = start_step
        self.events = [(start_step + max(0, int(math.ceil(t / self.step_s - 1e-6))), t, name,
                        value) for t, name, value in table.events()]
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
