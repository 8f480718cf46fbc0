"""Offline run files: ``vce_sim run SCENARIO --out FILE.mcap`` (the plant's MCAP layout).

The scenario is stepped by ``plant.offline.ScenarioDriver``, one chunk per publish instant,
exactly as ``vce_plant`` schedules its steps on a publish tick
(``plant.step_timing.StepScheduler``: at publish instant ``j`` of period ``1/publish_rate``
the steps up to ``floor(j * period / step)`` are done; with a step longer than the period
some instants get no new step and republish the held operating point, like the live plant).
After each chunk ``sim.point()`` goes through ``vce_ros.runs.outputs.OutputMessages`` and is
written with ``RunLog`` under the namespace (``/vce``), stamped with model time (like
``clock: sim``). A chunk ends every ``FLUSH_PERIOD_S`` of model time (a live plant's chunks at
real time), not of wall time, so the same run gives the same file.

Commands: at every publish instant the four commands that the *next* steps use (the
scenario's values at that instant) are written on ``cmd/fuel_flow``, ``cmd/nozzle_area``,
``cmd/lpt_guide_area`` and ``cmd/mode`` (and, for a flight profile, ``cmd/altitude_m``,
``cmd/mach``, ``cmd/isa_deviation_k``; the condition held between publish instants; the
variable geometry's ``cmd/cdfs_igv_angle`` etc. when the scenario has their tables), as
``vce_scenario`` publishes them to a live plant.
The first command is written at t = 0, so model time and scenario time coincide.
``/diagnostics`` is written at t = 0 and then every second (solver, step, model status).
The scenario's health tables apply at each publish instant and hold until the next one.

With devices (``devices`` ``ideal`` or ``modelled``, ``plant.offline.OfflineDevices``) the
commands are the demands of the live plant's actuators, the file also has
``actuators/<command>`` and ``sensed/<topic>`` at every publish instant (a dropped-out
channel left out, as live) and ``faults`` (the fault states) at t = 0 and at every start and
end: the same topics and types as a live plant's run file.

Metadata record ``vce_ros_run``: source ``vce_sim run``, solver, step_s, volumes_m3, engine
path, name and sha256, package version, scenario (name, path, sha256), publish_rate_hz,
published_stations, devices, faults (the lines injected), clock ``offline``, started_utc.

``recover(FILE, OUT)`` (``vce_sim recover``) rewrites a run file whole, as ``mcap recover``
does: the metadata, every schema and channel and the messages of every intact chunk, as they
are, then a summary and footer; damaged chunks are skipped and counted, and every message is
checked against its type with the readers' decoder (unknown types and undecodable payloads
are kept and counted).
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import math
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.writer import Writer
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import String

from vce_ros import __version__
from vce_ros.engine import vocabulary
from vce_ros.plant import limits, param_table
from vce_ros.engine.definition import portable_path
from vce_ros.engine.inputs import InputError, shown, shown_path
from vce_ros.engine.output_files import open_output
from vce_ros.engine.solvers.flowpath import TRACE, U_MSV
from vce_ros.engine.solvers.simulation import RunResult, Simulation
from vce_ros.engine.vocabulary import AMBIENT_COMMANDS, GEOMETRY_COMMANDS, REHEAT_COMMANDS
from vce_ros.runs.cdr import encode_diagnostics, encode_string
from vce_ros.plant.offline import MODE_NAMES, OfflineDevices, ScenarioDriver, device_config
from vce_ros.runs.outputs import (COMMAND_TOPICS, DIAGNOSTICS_FRAME_ID, DIAGNOSTICS_TOPIC,
                                   FRAME_ID, OutputMessages, command_messages, device_topics)
from vce_ros.runs.mcap_records import (DamagedChunkError, RunFileError, message_class,
                                        records)
from vce_ros.runs.runlog import FLUSH_PERIOD_S, RunLog, decode_message
from vce_ros.runs.qos import FAULTS_QOS, QOS
from vce_ros.runs.rosbag2_meta import ROSBAG2_METADATA, TopicCount, rosbag2_record_metadata

NAMESPACE = "/vce"


def _sha256(path):
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _recorded(topic, scenario):
    """True when a run file of ``scenario`` has command topic ``topic`` (``cmd/<name>``).

    The flight condition's for a profile, the reheat ones when the scenario has reheat
    tables, the variable geometry's where it has their tables.
    """
    name = topic[4:]
    if name in AMBIENT_COMMANDS:
        return scenario.ambient_changes
    if name in REHEAT_COMMANDS:
        return scenario.has_reheat
    return name not in GEOMETRY_COMMANDS or name in scenario.tables


def _diagnostics(sim, sec, nanosec, publish_rate, engine, commands):
    """The offline run's /diagnostics at (sec, nanosec), serialized (``encode_diagnostics``)."""
    rec = sim.record()
    m_level, m_msg, m_kv = limits.model_status(
        rec, sim.ok, sim.reason(), limits.TT4_LIMIT_K, tuple(engine.design.n_rpm))
    loop_kv = [("solver", sim.solver), ("step_s", f"{sim.step_s:g}"), ("clock", "offline"),
               ("publish_rate_hz", f"{publish_rate:g}"),
               ("model_time_s", f"{sim.time_s:.3f}"), ("model_steps", str(sim.steps)),
               ("volumes_m3", " ".join(f"{x:g}" for x in sim.volumes))]
    c_kv = [(f"{k}_held", f"{v}") for k, v in commands.items()]
    name = "vce_sim run"
    return encode_diagnostics(sec, nanosec, DIAGNOSTICS_FRAME_ID, (
        (f"{name}: loop", vocabulary.OK, "offline run", FRAME_ID, loop_kv),
        (f"{name}: model", m_level, m_msg, FRAME_ID, m_kv),
        (f"{name}: commands", vocabulary.OK, "scenario commands", FRAME_ID, c_kv)))


def _metadata(engine, scenario, sim, publish_rate, stations, devices, faults):
    """The ``vce_ros_run`` metadata of an offline run file."""
    return {
        "source": "vce_sim run", "package_version": __version__, "solver": sim.solver,
        "step_s": sim.step_s, "volumes_m3": [float(x) for x in sim.volumes],
        "engine_path": portable_path(engine.path), "engine_sha256": engine.sha256,
        "engine_name": engine.name, "scenario": scenario.name,
        "scenario_path": str(scenario.source),
        "scenario_sha256": _sha256(scenario.source) if scenario.source != "<dict>" else "",
        "publish_rate_hz": float(publish_rate), "published_stations": list(stations),
        "devices": devices, "faults": list(faults),
        "clock": "offline", "time_origin": "model time 0 = scenario time 0 = first command",
        "started_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(),
    }


def _add_topics(log, ns, outputs, scenario, stations, devices):
    """The run file's channels: outputs, /diagnostics, commands (and the devices, faults)."""
    topics = dict(outputs.topics())
    if devices is not None:
        topics.update(device_topics(stations), faults=String)
    for topic, kind in topics.items():
        log.add_topic(f"{ns}/{topic}", kind, FAULTS_QOS if topic == "faults" else QOS)
    log.add_topic(DIAGNOSTICS_TOPIC, DiagnosticArray, QOS)
    for topic, kind in COMMAND_TOPICS.items():
        if _recorded(topic, scenario):
            log.add_topic(f"{ns}/{topic}", kind, QOS)


@dataclass(frozen=True)
class RecordedRun(RunResult):
    """An offline run written to a run file: ``run_to_file``'s result."""

    info: dict  # path, messages, publish_rate_hz, bytes of the file


def run_to_file(engine, scenario, path, solver="improved", step=None, volumes=None,
                publish_rate=100.0, stations=param_table.DEFAULT_STATIONS, namespace=NAMESPACE,
                extra_metadata=None, devices="none", devices_file="", faults=(),
                overwrite=False):
    """Run ``scenario`` and write the run file ``path`` (an existing one only ``overwrite``).

    ``devices`` (``plant.offline.DEVICES``): ``none``, or ``ideal``/``modelled`` devices
    (``devices_file``) with the fault lines ``faults``; the file then also has the actuator
    and sensed topics at every publish instant and ``faults`` (the fault states, at t = 0
    and at every start and end), as a live plant's.

    Returns a ``RecordedRun``.
    """
    if not 0.1 <= publish_rate <= 1000.0:
        raise InputError(f"publish rate {publish_rate!r} Hz outside 0.1..1000 Hz")
    bad = [s for s in stations if s not in param_table.STATION_LABELS]
    if bad:
        raise InputError(f"unknown station label(s) {shown(', '.join(bad))}; allowed: "
                         + " ".join(param_table.STATION_LABELS))
    sim = Simulation(engine, solver, step, scenario.start_conditions(engine), volumes,
                     scenario.health_at(0.0, engine))
    dev = None if devices == "none" else OfflineDevices(
        sim, device_config(devices, devices_file), faults, stations)
    drive = ScenarioDriver(engine, scenario, sim, 1.0 / publish_rate, dev)
    metadata = _metadata(engine, scenario, sim, publish_rate, stations, devices, faults)
    metadata.update(extra_metadata or {})
    outputs = OutputMessages(stations)
    ns = namespace.rstrip("/")

    def full_name(topic):
        return f"{ns}/{topic}"

    fault_changes = -1
    t0 = time.perf_counter()
    flush_every = max(1, int(round(FLUSH_PERIOD_S * publish_rate)))  # instants a chunk
    with RunLog(path, metadata, flush_period_s=math.inf, overwrite=overwrite) as log:
        _add_topics(log, ns, outputs, scenario, stations, dev)
        next_diag = 0
        for j in drive.instants():
            t_ns = int(round(drive.done * sim.step_s * 1e9))
            sec, nanosec = divmod(t_ns, 1_000_000_000)
            mode = MODE_NAMES[float(sim.cond.u[U_MSV])]
            frame = outputs.frame(sim.point(), sec, nanosec, mode,
                                  None if dev is None else dev.devices.frame_values())
            log.write_frame(frame, t_ns, full_name)
            if dev is not None and dev.devices.faults.changes != fault_changes:
                fault_changes = dev.devices.faults.changes
                log.write_serialized(f"{ns}/faults", encode_string(
                    dev.devices.faults.record(sim.steps * sim.step_s)), t_ns)
            commands = drive.next_commands()
            for topic, msg in command_messages(commands):
                log.write(f"{ns}/{topic}", msg, t_ns)
            if j >= next_diag:
                next_diag = j + int(round(publish_rate))
                log.write_serialized(DIAGNOSTICS_TOPIC, _diagnostics(
                    sim, sec, nanosec, publish_rate, engine, commands), t_ns)
            if j % flush_every == flush_every - 1:
                log.flush()
        messages = log.message_count
    if log.error:  # vce_sim: exit 2 with this line; the file is whole up to its last chunk
        raise OSError(f"run file {path}: writing stopped: {log.error}; {messages} messages "
                      f"kept (the file opens in every reader), {log.dropped} not written")
    wall = time.perf_counter() - t0
    rows = drive.rows[:drive.done]
    failures = int(np.count_nonzero(rows[:, TRACE.index("status")]))
    step_us = float(np.median(drive.per_step_s) * 1e6) if drive.per_step_s else math.nan
    info = {"path": str(path), "messages": messages, "publish_rate_hz": float(publish_rate),
            "bytes": sum(int(p.stat().st_size) for p in log.paths)}
    return RecordedRun(rows, sim.record(), wall, failures, step_us, info)


def recovered_path(path):
    """Default output of ``vce_sim recover FILE``: FILE with ``.recovered`` before ``.mcap``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.recovered{path.suffix or '.mcap'}")


class _Recovery:
    """What ``recover`` found and copied: damage, schemas, channels, messages and their checks."""

    def __init__(self, writer):
        self.writer = writer
        self.damage: list[str] = []
        self.damaged_chunks = 0
        self.schemas: dict[int, tuple[int, Schema]] = {}  # source id -> (new id, record)
        self.channels: dict[int, tuple] = {}  # source id -> (new id, class or None, type, topic)
        self.messages = self.orphans = 0
        self.counts: dict[int, int] = {}  # new channel id -> messages copied
        self.unknown_types: Counter = Counter()  # type name -> messages
        self.undecodable: Counter = Counter()  # topic -> messages
        self.t_ns = [None, None]

    def on_damage(self, error):
        self.damage.append(str(error))
        self.damaged_chunks += isinstance(error, DamagedChunkError)

    def add(self, record):
        """Copy one record: metadata, a schema or channel (once per id), a message."""
        if isinstance(record, Message):
            self.copy(record)
        elif isinstance(record, Channel) and record.id not in self.channels:
            new_schema, schema = self.schemas.get(record.schema_id, (0, None))
            name = schema.name if schema else "(no schema)"
            cls = None
            if schema and schema.encoding == "ros2msg" and record.message_encoding == "cdr":
                with contextlib.suppress(RunFileError):
                    cls = message_class(schema.name)
            elif schema:
                name = f"{schema.name} ({schema.encoding}, {record.message_encoding})"
            new = self.writer.register_channel(record.topic, record.message_encoding, new_schema,
                                               dict(record.metadata))
            self.channels[record.id] = (new, cls, name, record.topic, dict(record.metadata))
        elif isinstance(record, Schema) and record.id not in self.schemas:
            self.schemas[record.id] = (self.writer.register_schema(
                record.name, record.encoding, record.data), record)
        elif isinstance(record, Metadata) and record.name != ROSBAG2_METADATA:
            self.writer.add_metadata(record.name, dict(record.metadata))  # rosbag2's: anew

    def rosbag2_metadata(self, file_name):
        """The recovered file's own rosbag2 record (``runs.rosbag2_meta``): what was copied."""
        topics = [TopicCount(topic, name, meta.get("offered_qos_profiles", "[]"),
                             meta.get("topic_type_hash", ""), self.counts.get(new, 0))
                  for new, _, name, topic, meta in self.channels.values()]
        t0, t1 = self.t_ns
        return rosbag2_record_metadata(file_name, topics, t0 or 0, t1 or 0)

    def copy(self, record):
        """Copy one message as it is; check it against its type with the readers' decoder."""
        if record.channel_id not in self.channels:
            self.orphans += 1  # no topic to write it on
            return
        new, cls, name, topic, _ = self.channels[record.channel_id]
        self.writer.add_message(new, record.log_time, record.data, record.publish_time,
                                record.sequence)
        self.messages += 1
        self.counts[new] = self.counts.get(new, 0) + 1
        if cls is None:
            self.unknown_types[name] += 1
        else:
            try:
                decode_message(record.data, cls, topic)
            except RunFileError:
                self.undecodable[topic] += 1
        t0, t1 = self.t_ns
        self.t_ns = [record.log_time if t0 is None else min(t0, record.log_time),
                     record.log_time if t1 is None else max(t1, record.log_time)]


def _nothing_to_recover(src, damage):
    return InputError(f"recover: run file {shown_path(src)} holds no message (a header only"
                      + "".join(f"; {d}" for d in damage[:1]) + "): nothing to recover")


def recover(src, out=None, overwrite=False):
    """Rewrite run file ``src`` whole into ``out``: every intact chunk, a summary and footer.

    ``out`` is a new file, or an existing one only with ``overwrite`` (never a symbolic
    link's target: ``engine.output_files``).

    Damaged chunks (CRC, compression) are skipped and counted; reading stops at a torn or
    damaged record (the rest of the file cannot be framed). Every message read is kept as it
    is and checked against its type: messages of types not installed here and payloads that
    do not decode are counted (``ok`` False then). Returns an info dict.
    """
    if not str(src).strip():
        raise InputError(f"recover: FILE {shown_path(src)} is empty; give a run file (MCAP)")
    out = Path(out) if out else recovered_path(src)
    if out.resolve() == Path(src).resolve():
        raise InputError(f"recover: OUT must differ from FILE ({src})")
    first = next(records(src, emit_chunks=True, on_damage=lambda error: None), None)
    if first is None:
        raise InputError(f"recover: run file {shown_path(src)} holds no MCAP record (empty or "
                         "no MCAP magic): nothing to recover")
    damage = []  # a file without a message is refused before OUT is opened (or replaced)
    if not any(isinstance(r, Message) for r in records(src, on_damage=damage.append)):
        raise _nothing_to_recover(src, damage)
    with open_output(out, "recover OUT", overwrite, binary=True) as f:
        writer = Writer(f)
        writer.start(first.profile if isinstance(first, Header) else "ros2",
                     f"vce_ros {__version__} recover")
        found = _Recovery(writer)
        for record in records(src, on_damage=found.on_damage):
            found.add(record)
        writer.add_metadata(ROSBAG2_METADATA, found.rosbag2_metadata(out.name))
        writer.finish()
    if not found.messages:  # every message on a channel the file does not define
        out.unlink()
        raise _nothing_to_recover(src, found.damage + ["its messages' channels undefined"])
    t0, t1 = found.t_ns
    if found.orphans:
        found.damage.append(f"{found.orphans} messages on channels the file does not define "
                            "before them: not copied")
    unknown, undecodable = sum(found.unknown_types.values()), sum(found.undecodable.values())
    return {"path": str(src), "out": str(out), "messages": found.messages,
            "channels": len(found.channels), "damaged_chunks": found.damaged_chunks,
            "damage": found.damage, "unknown_type_messages": unknown,
            "unknown_types": dict(found.unknown_types), "undecodable_messages": undecodable,
            "undecodable_topics": dict(found.undecodable), "ok": not (unknown or undecodable),
            "start_ns": t0, "end_ns": t1,
            "duration_s": (t1 - t0) * 1e-9 if found.messages else 0.0,
            "bytes": int(out.stat().st_size)}
