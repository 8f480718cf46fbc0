"""Crash-safe run files: SIGKILL, damaged chunks, ``vce_sim recover``, memory, splitting, /clock.

Two real ``vce_plant`` processes (own ROS_DOMAIN_ID each, localhost discovery): one at wall
clock SIGKILLed while recording, one at sim clock recording with a size split. The rest is
in-process with ``RunLog``. Bounded waits everywhere; children are always killed.
"""
from __future__ import annotations

import json
import signal
import time
import tracemalloc
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from vce_ros.runs.mcap_records import DamagedChunkError
from vce_ros.runs.runlog import RunLog, read_messages, read_run_metadata
from vce_ros.nodes import replay_player as replay
from vce_ros.runs.runfile import recover
from vce_ros.tools import cli
from ros_helpers import domain, start, stop

KILL_DOMAIN_ID = domain(63)
SPLIT_DOMAIN_ID = domain(64)
QOS = QoSProfile(depth=10)
T0 = 1_700_000_000_000_000_000
DT = 10_000_000


def _wait_for(proc, done, timeout_s=60.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not done():
        assert proc.poll() is None, proc.log_path.read_text()[-3000:]
        time.sleep(0.1)
    assert done(), proc.log_path.read_text()[-3000:]


def _rosbags_times(path):
    with AnyReader([Path(path)]) as reader:
        return [t for _, t, _ in reader.messages()]


def _mcap_times(path):
    with open(path, "rb") as f:
        return [m.log_time for _, _, m in make_reader(f).iter_messages()]


def _log_file(path, n, flush_period_s=0.0, **split):
    """A RunLog file of ``n`` Float64 messages on /x (one chunk per message by default)."""
    log = RunLog(path, {"n": n}, flush_period_s=flush_period_s, **split)
    log.add_topic("/x", Float64, QOS)
    for i in range(n):
        log.write("/x", Float64(data=float(i)), T0 + i * DT)
    log.close()
    return log


def test_sigkilled_plant_file_reads_whole_in_both_readers(tmp_path):
    record = tmp_path / "killed.mcap"
    proc = start(tmp_path, "killed", "vce_plant", KILL_DOMAIN_ID,
                 params=("solver:=nr", "publish_rate:=50.0", f"record:={record}"))
    try:
        _wait_for(proc, lambda: record.exists() and record.stat().st_size > 100_000)
        time.sleep(2.0)
        kill_ns = time.time_ns()
    finally:
        stop(proc, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    as_is = _rosbags_times(record)
    assert as_is == _mcap_times(record) == [m.log_time for _, _, m in read_messages(record)]
    loss_s = (kill_ns - max(as_is)) * 1e-9
    assert 0.0 <= loss_s <= 1.0, loss_s
    info = recover(record, tmp_path / "recovered.mcap")
    assert info["damaged_chunks"] == 0 and info["damage"] == []
    assert info["messages"] == len(as_is)
    assert sorted(_rosbags_times(info["out"])) == sorted(as_is) == sorted(_mcap_times(
        info["out"]))
    with open(info["out"], "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count == len(as_is)
    assert read_run_metadata(info["out"])["solver"] == "nr"


def _damaged_copy(tmp_path, name="damaged.mcap"):
    good = tmp_path / "good.mcap"
    _log_file(good, 50)
    with open(good, "rb") as f:
        chunk = make_reader(f).get_summary().chunk_indexes[10]
    data = bytearray(good.read_bytes())
    mid = chunk.chunk_start_offset + chunk.chunk_length - 24
    data[mid:mid + 16] = bytes(b ^ 0xFF for b in data[mid:mid + 16])
    bad = tmp_path / name
    bad.write_bytes(bytes(data))
    return good, bad, chunk.chunk_start_offset


def test_damaged_chunk_is_an_error_naming_file_and_offset(tmp_path):
    _, bad, offset = _damaged_copy(tmp_path)
    with pytest.raises(DamagedChunkError) as err:
        list(read_messages(bad))
    assert str(bad) in str(err.value) and f"damaged chunk at byte {offset}" in str(err.value)
    assert err.value.offset == offset


def test_damaged_chunk_exits_2_in_compare_and_replay(tmp_path, capsys):
    good, bad, offset = _damaged_copy(tmp_path)
    assert cli.main(["compare", str(good), str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"damaged chunk at byte {offset}" in err
    assert "Traceback" not in err
    assert replay.main(["vce_replay", str(bad), "--topics", "all"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "damaged chunk" in err


def test_recover_skips_the_damaged_chunk_and_says_so(tmp_path, capsys):
    _, bad, offset = _damaged_copy(tmp_path)
    out = tmp_path / "fixed.mcap"
    assert cli.main(["recover", str(bad), str(out)]) == 0
    text = capsys.readouterr().out
    assert "49 messages" in text and "1 damaged chunks skipped" in text
    values = [deserialize_message(m.data, Float64).data for _, _, m in read_messages(out)]
    assert values == [float(i) for i in range(50) if i != 10]
    assert len(_rosbags_times(out)) == len(_mcap_times(out)) == 49


def test_torn_tail_is_an_error_and_recover_mends_it(tmp_path):
    full = tmp_path / "full.mcap"
    _log_file(full, 30)
    data = full.read_bytes()
    torn = tmp_path / "torn.mcap"
    # half the file before its closing rosbag2 record, then the end magic
    torn.write_bytes(data[: data.rindex(b"serialized_metadata") // 2] + data[-8:])
    with pytest.raises(ValueError, match="damaged or cut-off record"):
        list(read_messages(torn))
    info = recover(torn)
    assert info["out"].endswith("torn.recovered.mcap") and len(info["damage"]) == 1
    assert 5 < info["messages"] < 30
    assert len(_rosbags_times(info["out"])) == info["messages"]


def test_recover_cli_errors_exit_2(tmp_path, capsys):
    assert cli.main(["recover", str(tmp_path / "missing.mcap")]) == 2
    (tmp_path / "text.mcap").write_text("not a run file at all")
    assert cli.main(["recover", str(tmp_path / "text.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "not an MCAP file" in err[1]


def test_recover_refuses_a_file_with_no_message_and_writes_nothing(tmp_path, capsys):
    """Empty, the magic alone, a header and footer with no message: exit 2, one line each."""
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "magic.mcap").write_bytes(b"\x89MCAP0\r\n")
    with open(tmp_path / "header_only.mcap", "wb") as f:
        writer = Writer(f)
        writer.start("ros2", "test")
        writer.finish()
    for name, words in (("empty", "holds no MCAP record"), ("magic", "holds no MCAP record"),
                        ("header_only", "holds no message")):
        assert cli.main(["recover", str(tmp_path / f"{name}.mcap")]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0] and f"{name}.mcap" in err[0], err
        assert not (tmp_path / f"{name}.recovered.mcap").exists()
    kept = tmp_path / "kept.mcap"  # an existing OUT, even with --overwrite, stays as it was
    kept.write_bytes(b"the user's own file")
    assert cli.main(["recover", str(tmp_path / "header_only.mcap"), str(kept),
                     "--overwrite"]) == 2
    assert kept.read_bytes() == b"the user's own file"


def _mixed_file(path):
    """A run file with good, unknown-type and short (undecodable) messages: (topic, bytes)."""
    good, short = serialize_message(Float64(data=2.5)), b"\x00\x01\x00\x00\x07"
    sent = [("/good", good)] * 3 + [("/custom", good)] * 2 + [("/bad", short)] * 4
    with RunLog(path, {"n": len(sent)}) as log:
        log.add_topic("/good", Float64, QOS)
        log.add_topic("/bad", Float64, QOS)
        log.add_channel("/custom", "no_such/msg/Type", lambda: "float64 data", {})
        for i, (topic, data) in enumerate(sent):
            log.write_serialized(topic, data, T0 + i * DT)
    return sent


def test_recover_keeps_and_counts_unknown_types_and_undecodable_payloads(tmp_path, capsys):
    src, out = tmp_path / "mixed.mcap", tmp_path / "mixed_fixed.mcap"
    sent = _mixed_file(src)
    assert cli.main(["recover", str(src), str(out)]) == 1  # done, but not a clean file
    text = capsys.readouterr().out
    assert "9 messages" in text
    assert "kept 2 messages of types not installed here: no_such/msg/Type (2)" in text
    assert "kept 4 messages whose payload does not decode as its type: /bad (4)" in text
    assert cli.main(["recover", str(src), str(out), "--json", "--overwrite"]) == 1
    info = json.loads(capsys.readouterr().out)
    assert (info["messages"], info["ok"], info["damage"]) == (9, False, [])
    assert info["unknown_type_messages"] == 2 and info["unknown_types"] == {
        "no_such/msg/Type": 2}
    assert info["undecodable_messages"] == 4 and info["undecodable_topics"] == {"/bad": 4}
    with open(out, "rb") as f:  # every message kept, byte for byte, in both readers
        reader = make_reader(f)
        assert [(c.topic, m.data) for _, c, m in reader.iter_messages()] == sent
        assert reader.get_summary().statistics.message_count == 9
    with AnyReader([out]) as reader:
        assert [(c.topic, raw) for c, _, raw in reader.messages()] == sent
    assert read_run_metadata(out) == {"n": "9"}


def test_recover_of_a_clean_file_is_ok(tmp_path):
    _log_file(tmp_path / "clean.mcap", 5)
    info = recover(tmp_path / "clean.mcap")
    assert info["ok"] and info["messages"] == 5
    assert info["unknown_type_messages"] == info["undecodable_messages"] == 0


def test_recover_copies_any_mcap_layout(tmp_path):
    """A foreign file: no schema, one topic on channels of two types, non-UTF-8 schema text."""
    src = tmp_path / "foreign.mcap"
    data = serialize_message(Float64(data=1.0))
    with open(src, "wb") as f:
        w = Writer(f)
        w.start("ros2", "test")
        bare = w.register_channel("/x", "cdr", 0)
        text = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        as_text = w.register_channel("/y", "cdr", text)
        number = w.register_schema("std_msgs/msg/Float64", "ros2msg", b"float64 data \xff")
        as_number = w.register_channel("/y", "cdr", number)
        for i, channel in enumerate((bare, as_text, as_number)):
            w.add_message(channel, T0 + i, data, T0 + i)
        w.finish()
    info = recover(src)
    assert info["messages"] == 3 and info["channels"] == 3
    assert info["unknown_types"] == {"(no schema)": 1}
    with open(info["out"], "rb") as f:
        got = [(c.topic, s.name if s else None, m.data)
               for s, c, m in make_reader(f).iter_messages()]
    assert got == [("/x", None, data), ("/y", "std_msgs/msg/String", data),
                   ("/y", "std_msgs/msg/Float64", data)]


def test_memory_per_written_message_is_flat(tmp_path):
    data = serialize_message(Float64(data=1.0))
    log = RunLog(tmp_path / "mem.mcap", {}, flush_period_s=1e9)
    log.add_topic("/x", Float64, QOS)
    log.add_topic("/y", Float64, QOS)

    def write(n, start):
        for i in range(start, start + n):
            log.write_serialized("/x" if i % 2 else "/y", data, T0 + i * DT)
        log.flush()

    write(50_000, 0)  # warm-up: caches, first chunks
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        write(400_000, 50_000)
        growth_b = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    log.close()
    assert growth_b / 400_000 < 0.05, growth_b  # bytes per message (a 56-byte row per chunk)


def test_memory_per_chunk_is_one_small_row(tmp_path):
    data = serialize_message(Float64(data=1.0))
    log = RunLog(tmp_path / "rows.mcap", {}, flush_period_s=0.0)  # a chunk per message
    log.add_topic("/x", Float64, QOS)
    for i in range(2_000):
        log.write_serialized("/x", data, T0 + i * DT)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for i in range(2_000, 22_000):
            log.write_serialized("/x", data, T0 + i * DT)
        growth_b = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    log.close()
    assert growth_b / 20_000 < 100, growth_b  # bytes per chunk


def test_split_by_size_gives_complete_files(tmp_path):
    log = _log_file(tmp_path / "big.mcap", 600, max_bytes=20_000)
    assert len(log.paths) > 3
    assert [p.name for p in log.paths[:3]] == ["big.mcap", "big_1.mcap", "big_2.mcap"]
    values = []
    for path in log.paths:
        assert read_run_metadata(path) == {"n": "600"}
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        assert summary.statistics.message_count == len(_rosbags_times(path))
        assert set(c.topic for c in summary.channels.values()) == {"/x"}
        assert path.stat().st_size < 2 * 20_000  # data to the limit + one chunk, summary
        values += [deserialize_message(m.data, Float64).data for _, _, m in read_messages(path)]
    assert values == [float(i) for i in range(600)]


def test_a_run_that_ends_on_a_split_leaves_no_empty_part(tmp_path):
    """Every chunk splits (max_bytes 1): three messages, three parts, and no fourth on disk."""
    log = _log_file(tmp_path / "each.mcap", 3, max_bytes=1)
    assert [p.name for p in log.paths] == ["each.mcap", "each_1.mcap", "each_2.mcap"]
    assert sorted(p.name for p in tmp_path.glob("each*.mcap")) == [p.name for p in log.paths]
    for path in log.paths:
        with open(path, "rb") as f:
            assert make_reader(f).get_summary().statistics.message_count == 1


def test_split_by_duration(tmp_path):
    log = _log_file(tmp_path / "long.mcap", 500, max_duration_s=1.0)  # 5 s of log time
    spans = [(_mcap_times(p)[-1] - _mcap_times(p)[0]) * 1e-9 for p in log.paths]
    assert len(log.paths) == 5 and max(spans) <= 1.0


def test_sim_clock_plant_records_clock_and_splits(tmp_path):
    record = tmp_path / "sim.mcap"
    proc = start(tmp_path, "sim", "vce_plant", SPLIT_DOMAIN_ID,
                 params=("solver:=nr", "clock:=sim", "real_time_factor:=5.0",
                         "publish_rate:=50.0", "record_max_bytes:=150000.0",
                         f"record:={record}"))
    second = tmp_path / "sim_1.mcap"
    try:
        _wait_for(proc, second.exists, 90.0)
        time.sleep(2.0)  # > 10 s of model time into the second file
    finally:
        stop(proc, signal.SIGINT)
    assert proc.returncode == 0, proc.log_path.read_text()[-3000:]
    for path in (record, second):
        clocks = [(deserialize_message(m.data, Clock), m.log_time)
                  for _, c, m in read_messages(path) if c.topic == "/clock"]
        assert len(clocks) > 10
        origin = int(read_run_metadata(path)["log_time_origin_ns"])  # the run's start, UTC
        for msg, t_ns in clocks:
            assert origin + msg.clock.sec * 1_000_000_000 + msg.clock.nanosec == t_ns
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics.message_count > 0
        assert read_run_metadata(path)["clock"] == "sim"
    assert record.stat().st_size < 150_000 + 800_000


def test_ctrl_c_while_the_plant_splits_leaves_every_file_whole(tmp_path):
    """A SIGINT at any moment, here while the run file splits at every chunk, breaks nothing.

    The plant's Python signal handler only notes the signal (``node_main``): no
    KeyboardInterrupt lands half-way through a chunk or a split. Exit 0, no traceback, and
    every part is a complete MCAP with its summary.
    """
    for i, delay_s in enumerate((0.0, 0.07, 0.19, 0.31, 0.43, 0.61)):
        record = tmp_path / f"run{i}" / "split.mcap"
        proc = start(tmp_path, f"split{i}", "vce_plant", SPLIT_DOMAIN_ID, params=(
            "solver:=nr", "clock:=sim", "real_time_factor:=0.0", "publish_rate:=100.0",
            "record_max_bytes:=100000.0", f"record:={record}"))
        try:
            _wait_for(proc, (record.parent / "split_2.mcap").exists, 90.0)
            time.sleep(delay_s)
        finally:
            stop(proc, signal.SIGINT)
        log = proc.log_path.read_text()
        assert proc.returncode == 0 and "Traceback" not in log, log[-3000:]
        for path in sorted(record.parent.glob("split*.mcap")):
            with open(path, "rb") as f:
                summary = make_reader(f).get_summary()
            assert summary is not None and summary.statistics.message_count > 0, path
