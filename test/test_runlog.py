"""Tests for vce_ros.runs.runlog: rosbag2-compatible MCAP run files."""

from __future__ import annotations

import functools
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSProfile,
    QoSReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Temperature
from std_msgs.msg import Float64, String

from vce_ros.runs import mcap_records
from vce_ros.runs.cdr import StampedEncoder
from vce_ros.runs.sample_frame import SampleFrame
from vce_ros.runs.runlog import (
    RunFileError,
    RunLog,
    message_class,
    message_definition,
    read_messages,
    read_run_metadata,
    type_name,
)

REPO = Path(__file__).resolve().parents[1]
T0 = 1_700_000_000_000_000_000
DT = 10_000_000
N = 120
RELIABLE = QoSProfile(depth=10)
LATCHED = QoSProfile(
    depth=1,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
)
TOPICS = {  # topic -> (type, qos, reliability string, write every k-th step)
    "/vce/thrust": (Float64, RELIABLE, "reliable", 1),
    "/vce/mode": (String, RELIABLE, "reliable", 4),
    "/vce/p3": (FluidPressure, qos_profile_sensor_data, "best_effort", 1),
    "/vce/t4": (Temperature, qos_profile_sensor_data, "best_effort", 1),
    "/vce/mount": (WrenchStamped, RELIABLE, "reliable", 1),
    "/diagnostics": (DiagnosticArray, LATCHED, "reliable", 10),
    "/clock": (Clock, RELIABLE, "reliable", 1),
}
RUN_CONFIG = {"scenario": "takeoff", "rate_hz": 100, "gains": {"kp": 1.5}, "seeds": [1, 2]}


def stamp(t_ns: int) -> Time:
    return Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def make_messages(i: int, t_ns: int) -> dict:
    """Messages of step i, keyed by topic (only topics due at this step)."""
    st = stamp(t_ns)
    all_msgs = {
        "/vce/thrust": Float64(data=0.5 * i),
        "/vce/mode": String(data=f"mode-{i}"),
        "/vce/p3": FluidPressure(fluid_pressure=1.0e5 + i, variance=0.25),
        "/vce/t4": Temperature(temperature=300.0 + i),
        "/vce/mount": WrenchStamped(),
        "/diagnostics": DiagnosticArray(
            status=[
                DiagnosticStatus(
                    level=DiagnosticStatus.WARN,
                    name="vce/fuel",
                    values=[KeyValue(key="step", value=str(i))],
                )
            ]
        ),
        "/clock": Clock(clock=st),
    }
    for topic in ("/vce/p3", "/vce/t4", "/vce/mount", "/diagnostics"):
        all_msgs[topic].header.stamp = st
        all_msgs[topic].header.frame_id = "engine"
    all_msgs["/vce/mount"].wrench.force.x = float(i)
    all_msgs["/vce/mount"].wrench.torque.z = -float(i)
    return {k: v for k, v in all_msgs.items() if i % TOPICS[k][3] == 0}


@functools.cache
def serialized_messages(i: int, t_ns: int) -> tuple:
    """``make_messages`` serialized once: ((topic, bytes), ...) (rclpy's padding varies)."""
    return tuple((topic, serialize_message(msg)) for topic, msg in make_messages(i, t_ns).items())


def write_run(path: Path, writes: str, flush_period_s: float = 0.5) -> list:
    """Write the test run to ``path``; the list of (topic, i, t_ns) written, in order.

    ``writes``: "batch": each step's messages in one ``write_batch`` (as the plant writes a
    sample); "serialized": one ``write_serialized`` a message; "message": one ``write``.
    """
    written = []
    with RunLog(path, RUN_CONFIG, flush_period_s=flush_period_s) as log:
        for topic, (msg_type, qos, _, _) in TOPICS.items():
            log.add_topic(topic, msg_type, qos)
            log.add_topic(topic, msg_type, qos)  # idempotent
        for i in range(N):
            t_ns = T0 + i * DT
            messages = make_messages(i, t_ns)
            if writes == "batch":
                log.write_batch(serialized_messages(i, t_ns), t_ns)
            for topic, data in serialized_messages(i, t_ns):
                if writes == "serialized":
                    log.write_serialized(topic, data, t_ns)
                elif writes == "message":
                    log.write(topic, messages[topic], t_ns)
                written.append((topic, i, t_ns))
        assert log.message_count == len(written)
        assert log.path == path
    return written


@pytest.fixture(scope="module", params=["message", "batch"])
def run_file(tmp_path_factory, request) -> tuple[Path, list]:
    """A finished run file plus the list of (topic, i, t_ns) written, in order."""
    path = tmp_path_factory.mktemp("runlog") / "sub" / "run.mcap"
    return path, write_run(path, request.param)


def test_batches_write_the_same_bytes_as_single_messages(tmp_path):
    one, many = tmp_path / "one" / "run.mcap", tmp_path / "many" / "run.mcap"  # same name: the rosbag2 record names it
    write_run(one, "serialized", flush_period_s=math.inf)
    write_run(many, "batch", flush_period_s=math.inf)
    assert one.read_bytes() == many.read_bytes()


FRAME_TOPICS = {"/vce/p3": (FluidPressure, 2), "/vce/t4": (Temperature, 2),
                "/vce/mount": (WrenchStamped, 6)}  # topic -> (type, float64 values)


def sample_frames() -> dict:
    """Two sample layouts over FRAME_TOPICS: all three topics, and p3 and mount only."""
    frames = {}
    for topics in (tuple(FRAME_TOPICS), ("/vce/p3", "/vce/mount")):
        messages = []
        for topic in topics:
            template, first = StampedEncoder("engine", FRAME_TOPICS[topic][1]).template()
            messages.append((topic, template, [first, first + 8], True))
        frames[topics] = SampleFrame(messages)
    return frames


def write_frames(path: Path, as_frames: bool, background: bool = False) -> list:
    """Samples of two layouts, with single messages on a frame channel and on /clock between.

    ``as_frames``: each sample in one ``write_frame``, else its messages one by one (the
    reference). Chunks end every 40 samples (``background``: handed to the run log's writer
    thread). Returns the (topic, values) written, in order.
    """
    frames, written = sample_frames(), []
    with RunLog(path, RUN_CONFIG, flush_period_s=math.inf, background=background) as log:
        for topic, (msg_type, _) in FRAME_TOPICS.items():
            log.add_topic(topic, msg_type, RELIABLE)
        log.add_topic("/clock", Clock, RELIABLE)
        t4 = [0.0, 0.0]  # the template's values, until the full frame is filled
        for i in range(300):
            t_ns = T0 + i * DT
            full = i % 7 != 0
            frame = frames[tuple(FRAME_TOPICS) if full else ("/vce/p3", "/vce/mount")]
            values = [float(i + k) for k in range(frame.n_values)]
            if full:
                t4 = values[2:4]  # what the full frame's t4 holds until it is filled again
            frame.fill(np.array(values), *divmod(t_ns, 1_000_000_000))
            if as_frames:
                log.write_frame(frame, t_ns, str)  # the frames' topics are the full names
            else:
                for topic, data in frame.messages():
                    log.write_serialized(topic, data, t_ns)
            written += [(topic, values[2 * k:2 * k + 2]) for k, topic in enumerate(frame.topics)]
            if i % 5 == 0:  # a channel of the frame written on its own, then /clock
                data = frames[tuple(FRAME_TOPICS)].payload(1)
                log.write_serialized("/vce/t4", data, t_ns)
                written.append(("/vce/t4", t4))
                log.write_serialized("/clock", serialize_message(Clock(clock=stamp(t_ns))), t_ns)
            if i % 40 == 39:
                log.flush(wait=not background)
            if i == 159:  # a channel added while the chunk just ended may be in the writer thread
                log.add_topic("/clock_late", Clock, RELIABLE)
                log.write_serialized("/clock_late", serialize_message(Clock()), t_ns)
    return written


def test_sample_frames_write_the_same_bytes_as_single_messages(tmp_path):
    one, framed = tmp_path / "one" / "run.mcap", tmp_path / "framed" / "run.mcap"
    write_frames(one, as_frames=False)
    written = write_frames(framed, as_frames=True)
    assert framed.read_bytes() == one.read_bytes()
    with open(framed, "rb") as f:  # an independent reader: sequences, indexes, values
        reader = make_reader(f, validate_crcs=True)
        seen, sequences = [], {}
        for _, channel, message in reader.iter_messages(log_time_order=False):
            sequences[channel.topic] = sequences.get(channel.topic, 0) + 1
            assert message.sequence == sequences[channel.topic]
            if channel.topic in FRAME_TOPICS:
                msg = deserialize_message(message.data, FRAME_TOPICS[channel.topic][0])
                got = ([msg.wrench.force.x, msg.wrench.force.y] if channel.topic == "/vce/mount"
                       else [msg.fluid_pressure, msg.variance] if channel.topic == "/vce/p3"
                       else [msg.temperature, msg.variance])
                seen.append((channel.topic, got))
        assert reader.get_summary().statistics.channel_message_counts == {
            c.id: sequences[c.topic] for c in reader.get_summary().channels.values()}
    assert len(seen) == len(written)
    for (topic, got), (want_topic, want) in zip(seen, written):
        assert (topic, got) == (want_topic, want)


def test_chunks_written_by_the_writer_thread_make_the_same_file(tmp_path):
    """A lockstep plant's run log compresses and writes its chunks in a thread: same bytes."""
    here, background = tmp_path / "here" / "run.mcap", tmp_path / "background" / "run.mcap"
    write_frames(here, as_frames=True)
    write_frames(background, as_frames=True, background=True)
    assert background.read_bytes() == here.read_bytes()


def expected_counts(written: list) -> dict[str, int]:
    counts: dict[str, int] = {}
    for topic, _, _ in written:
        counts[topic] = counts.get(topic, 0) + 1
    return counts


def test_type_name():
    assert type_name(Float64) == "std_msgs/msg/Float64"
    assert type_name(WrenchStamped) == "geometry_msgs/msg/WrenchStamped"
    assert type_name(Clock) == "rosgraph_msgs/msg/Clock"


def test_message_definition_has_all_dependencies_once():
    text = message_definition(WrenchStamped)
    assert text.startswith("# A wrench with reference coordinate frame and timestamp")
    delimiter = "=" * 80 + "\n"
    for dep in (
        "std_msgs/Header",
        "geometry_msgs/Wrench",
        "geometry_msgs/Vector3",
        "builtin_interfaces/Time",
    ):
        assert text.count(f"\n{delimiter}MSG: {dep}\n") == 1, dep
    assert text.count("MSG: ") == 4
    nested = message_definition(DiagnosticArray)  # Array -> Status -> KeyValue
    assert "MSG: diagnostic_msgs/DiagnosticStatus\n" in nested
    assert "MSG: diagnostic_msgs/KeyValue\n" in nested
    assert "MSG: " not in message_definition(Float64)


def test_rosbags_reads_back(run_file):
    path, written = run_file
    counts = expected_counts(written)
    with AnyReader([path]) as reader:
        assert set(reader.topics) == set(TOPICS)
        for topic, info in reader.topics.items():
            assert info.msgtype == type_name(TOPICS[topic][0])
            assert info.msgcount == counts[topic]
        assert reader.message_count == len(written)
        for conn in reader.connections:
            qos = conn.ext.offered_qos_profiles
            assert len(qos) == 1
            assert qos[0].reliability.name.lower() == TOPICS[conn.topic][2]
        seen = []
        for conn, t_ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            i = (t_ns - T0) // DT
            seen.append((conn.topic, i, t_ns))
            if conn.topic == "/vce/thrust":
                assert msg.data == 0.5 * i
            elif conn.topic == "/vce/mode":
                assert msg.data == f"mode-{i}"
            elif conn.topic == "/vce/p3":
                assert msg.fluid_pressure == 1.0e5 + i
                assert msg.variance == 0.25
            elif conn.topic == "/vce/t4":
                assert msg.temperature == 300.0 + i
            elif conn.topic == "/vce/mount":
                assert msg.wrench.force.x == float(i)
                assert msg.wrench.torque.z == -float(i)
                assert msg.header.frame_id == "engine"
            elif conn.topic == "/diagnostics":
                assert msg.status[0].values[0].value == str(i)
            elif conn.topic == "/clock":
                assert msg.clock.sec * 1_000_000_000 + msg.clock.nanosec == t_ns
            if hasattr(msg, "header"):
                assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == t_ns
    assert sorted(seen) == sorted(written)


def test_mcap_reads_back(run_file):
    path, written = run_file
    classes = {type_name(t): t for t, _, _, _ in TOPICS.values()}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        header = reader.get_header()
        assert header.profile == "ros2"
        assert header.library.startswith("vce_ros ")
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics.message_count == len(written)
        assert summary.statistics.message_start_time == T0
        assert summary.statistics.message_end_time == T0 + (N - 1) * DT
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        assert {s.name for s in summary.schemas.values()} == set(classes)
        wrench = next(s for s in summary.schemas.values() if s.name.endswith("WrenchStamped"))
        assert wrench.data.decode() == message_definition(WrenchStamped)
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert isinstance(profiles, list)
            assert len(profiles) == 1
            assert profiles[0]["reliability"] == TOPICS[channel.topic][2]
            assert profiles[0]["history"] == "keep_last"
            assert profiles[0]["deadline"] == {"sec": 0, "nsec": 0}
        diag = next(c for c in summary.channels.values() if c.topic == "/diagnostics")
        diag_qos = yaml.safe_load(diag.metadata["offered_qos_profiles"])[0]
        assert diag_qos["durability"] == "transient_local"
        assert diag_qos["depth"] == 1

        sequences: dict[str, int] = {}
        seen = []
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time == message.publish_time
            sequences[channel.topic] = sequences.get(channel.topic, 0) + 1
            assert message.sequence == sequences[channel.topic]
            msg = deserialize_message(message.data, classes[schema.name])
            i = (message.log_time - T0) // DT
            seen.append((channel.topic, i, message.log_time))
            if channel.topic == "/vce/p3":
                assert msg.fluid_pressure == 1.0e5 + i
            if channel.topic == "/vce/mount":
                assert msg.wrench.force.x == float(i)
        assert seen == written
        assert sequences == expected_counts(written)
    with open(path, "rb") as f:
        records = list(make_reader(f).iter_metadata())
    assert [r.name for r in records] == ["vce_ros_run", "rosbag2"]  # rosbag2's at the close


def test_run_metadata(run_file):
    path, _ = run_file
    meta = read_run_metadata(path)
    assert meta == {
        "scenario": "takeoff",
        "rate_hz": "100",
        "gains": '{"kp": 1.5}',
        "seeds": "[1, 2]",
    }
    assert json.loads(meta["gains"]) == {"kp": 1.5}


def test_close_twice_and_write_after_close(tmp_path):
    log = RunLog(tmp_path / "c.mcap", {})
    log.add_topic("/x", Float64, RELIABLE)
    log.write("/x", Float64(data=1.0), T0)
    with pytest.raises(KeyError, match="add_topic"):
        log.write("/unknown", Float64(), T0)
    with pytest.raises(ValueError, match="already registered"):
        log.add_topic("/x", String, RELIABLE)
    log.close()
    log.close()
    assert log.closed
    with pytest.raises(RuntimeError, match="closed"):
        log.write("/x", Float64(data=2.0), T0 + DT)
    with pytest.raises(RuntimeError, match="closed"):
        log.add_topic("/y", Float64, RELIABLE)
    values = [deserialize_message(m.data, Float64).data for _, _, m in read_messages(log.path)]
    assert values == [1.0]


def test_empty_run_is_valid(tmp_path):
    path = tmp_path / "empty.mcap"
    with RunLog(path, {"k": "v"}):
        pass
    with AnyReader([path]) as reader:
        assert reader.message_count == 0
    assert read_run_metadata(path) == {"k": "v"}


def _write_chunked(path: Path, n: int) -> None:
    log = RunLog(path, {"n": n}, flush_period_s=0.0)  # flush (one chunk) per message
    log.add_topic("/x", Float64, RELIABLE)
    for i in range(n):
        log.write("/x", Float64(data=float(i)), T0 + i * DT)
    log.close()


def test_truncated_file_reads_a_prefix(tmp_path):
    full = tmp_path / "full.mcap"
    _write_chunked(full, 200)
    data = full.read_bytes()
    expected = [deserialize_message(m.data, Float64).data for _, _, m in read_messages(full)]
    assert expected == [float(i) for i in range(200)]
    cut = tmp_path / "cut.mcap"
    previous = 0
    for size in range(0, len(data), max(1, len(data) // 97)):
        cut.write_bytes(data[:size])
        got = [deserialize_message(m.data, Float64).data for _, _, m in read_messages(cut)]
        assert got == expected[: len(got)]
        assert len(got) >= previous
        previous = len(got)
        if size > 1000:
            assert read_run_metadata(cut) == {"n": "200"}
    assert previous > 150


def test_periodic_flush_reaches_disk_without_close(tmp_path):
    path = tmp_path / "open.mcap"
    log = RunLog(path, {}, flush_period_s=0.05)
    log.add_topic("/x", Float64, RELIABLE)  # the first look-up of a .msg text may take long
    log.flush()  # nothing to write: the period starts again
    for i in range(10):
        log.write("/x", Float64(data=float(i)), T0 + i * DT)
    assert list(read_messages(path)) == []  # still in the open chunk
    time.sleep(0.06)
    log.write("/x", Float64(data=10.0), T0 + 10 * DT)  # triggers the periodic flush
    assert len(list(read_messages(path))) == 11
    log.close()


CHILD = """
import sys, time
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
from vce_ros.runs.runlog import RunLog
log = RunLog(sys.argv[1], {"child": True})
topics = ["/x"] + (["/y"] if sys.argv[2] == "batch" else [])
for topic in topics:
    log.add_topic(topic, Float64, QoSProfile(depth=10))
n = 0
next_t = time.monotonic()
while True:
    if len(topics) == 1:
        log.write("/x", Float64(data=float(n)), time.time_ns())
    else:  # a sample of two topics
        data = serialize_message(Float64(data=float(n)))
        log.write_batch([(topic, data) for topic in topics], time.time_ns())
    n += 1
    print(n, time.monotonic(), flush=True)
    next_t += 0.01
    time.sleep(max(0.0, next_t - time.monotonic()))
"""


@pytest.mark.parametrize("writes", ["message", "batch"])
def test_sigkill_loses_at_most_the_last_second(tmp_path, writes):
    """Killed, a run file keeps every message flushed; a batch is never split."""
    path = tmp_path / "killed.mcap"
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), writes],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    lines: list[tuple[int, float]] = []
    started = threading.Event()

    def pump():
        for line in proc.stdout:
            fields = line.split()
            if len(fields) != 2:  # the line the kill cut short
                continue
            lines.append((int(fields[0]), float(fields[1])))
            started.set()

    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    try:
        assert started.wait(30), proc.stderr.read() if proc.poll() is not None else "no output"
        time.sleep(3.0)
        t_kill = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    reader.join(10)
    assert proc.returncode == -signal.SIGKILL
    must_have = sum(1 for _, t in lines if t <= t_kill - 1.2)
    assert must_have >= 100, lines[-1]
    seen: dict[str, list] = {}
    for _, channel, m in read_messages(path):
        seen.setdefault(channel.topic, []).append(deserialize_message(m.data, Float64).data)
    values = seen["/x"]
    assert seen.get("/y", values) == values
    assert len(values) >= must_have
    assert len(values) <= lines[-1][0] + 1  # at most the message being printed at the kill
    assert values == [float(i) for i in range(len(values))]
    assert read_run_metadata(path) == {"child": "true"}


def test_message_class_is_looked_up_once_and_refuses_unknown_types():
    message_class("std_msgs/msg/Float64")
    hits = mcap_records._installed_class.cache_info().hits
    assert message_class("std_msgs/msg/Float64") is Float64
    assert mcap_records._installed_class.cache_info().hits == hits + 1
    for name in ("no_such/msg/Type", "os/path/join", "", None, "std_msgs/msg/NoSuch"):
        with pytest.raises(RunFileError, match="unknown here"):
            message_class(name, "x.mcap")
