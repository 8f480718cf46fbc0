"""A run file's rosbag2 records, field by field against what rosbag2_storage_mcap (Jazzy) writes.

rosbag2 closes an MCAP with a ``rosbag2`` metadata record, ``serialized_metadata`` the YAML
of ``BagMetadata`` version 9 (rosbag2_storage/yaml.hpp encodes the fields in the order of
``JAZZY`` below), and gives every channel ``offered_qos_profiles`` and ``topic_type_hash``
(mcap_storage.cpp ``create_topic``). The file is read back with ``mcap``; the hashes are
checked against the type description files that rosidl installs.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import yaml
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from std_msgs.msg import Float64

from vce_ros.runs.qos import QOS
from vce_ros.runs.runfile import recover
from vce_ros.runs.runlog import RunLog

# rosbag2_storage/include/rosbag2_storage/yaml.hpp (jazzy), the encode() of each struct
JAZZY = {
    "BagMetadata": ["version", "storage_identifier", "duration", "starting_time",
                    "message_count", "topics_with_message_count", "compression_format",
                    "compression_mode", "relative_file_paths", "files", "custom_data",
                    "ros_distro"],
    "TopicInformation": ["topic_metadata", "message_count"],
    "TopicMetadata": ["name", "type", "serialization_format", "offered_qos_profiles",
                      "type_description_hash"],
    "FileInformation": ["path", "starting_time", "duration", "message_count"],
    "QoS": ["history", "depth", "reliability", "durability", "deadline", "lifespan",
            "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"],
}
T0 = 1_700_000_000_000_000_000


def _write(path, n):
    log = RunLog(path, {"case": "rosbag2"}, max_duration_s=1.0)
    log.add_topic("/vce/thrust", WrenchStamped, QOS)
    log.add_topic("/vce/cmd/fuel_flow", Float64, QOS)
    for i in range(n):
        t = T0 + i * 100_000_000  # 10 Hz
        log.write("/vce/thrust", WrenchStamped(), t)
        if i % 2 == 0:
            log.write("/vce/cmd/fuel_flow", Float64(data=float(i)), t)
        log.flush()
    log.close()
    return log.paths


def _installed_hash(type_name):
    """The hash of the type description file rosidl installed (the wheels' share folder)."""
    package, _, name = type_name.split("/")
    data = json.loads((Path(sys.prefix) / "share" / package / "msg" / f"{name}.json").read_text())
    return next(h["hash_string"] for h in data["type_hashes"] if h["type_name"] == type_name)


def test_each_file_ends_with_rosbag2s_record_and_its_channels_carry_the_type_hash(tmp_path):
    paths = _write(tmp_path / "run.mcap", 25)  # 2.5 s at 10 Hz: split every 1 s
    assert len(paths) >= 2
    for path in paths:
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            records = {m.name: m.metadata for m in reader.iter_metadata()}
        assert list(records) == ["vce_ros_run", "rosbag2"]
        assert list(records["rosbag2"]) == ["serialized_metadata"]
        bag = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
        assert list(bag) == JAZZY["BagMetadata"]
        assert bag["version"] == 9 and bag["storage_identifier"] == "mcap"
        assert bag["ros_distro"] == "jazzy"
        assert bag["relative_file_paths"] == [path.name]
        stats = summary.statistics
        assert bag["message_count"] == stats.message_count
        assert bag["starting_time"] == {"nanoseconds_since_epoch": stats.message_start_time}
        assert bag["duration"] == {"nanoseconds": stats.message_end_time
                                   - stats.message_start_time}
        [file_info] = bag["files"]
        assert list(file_info) == JAZZY["FileInformation"]
        assert file_info["path"] == path.name and file_info["message_count"] == stats.message_count
        by_topic = {c.topic: c for c in summary.channels.values()}
        assert [t["topic_metadata"]["name"] for t in bag["topics_with_message_count"]] == \
            list(by_topic)
        for topic in bag["topics_with_message_count"]:
            assert list(topic) == JAZZY["TopicInformation"]
            meta = topic["topic_metadata"]
            assert list(meta) == JAZZY["TopicMetadata"]
            channel = by_topic[meta["name"]]
            assert meta["type"] == summary.schemas[channel.schema_id].name
            assert meta["serialization_format"] == channel.message_encoding == "cdr"
            assert topic["message_count"] == stats.channel_message_counts[channel.id]
            assert meta["offered_qos_profiles"] == yaml.safe_load(
                channel.metadata["offered_qos_profiles"])
            assert list(meta["offered_qos_profiles"][0]) == JAZZY["QoS"]
            assert list(channel.metadata) == ["offered_qos_profiles", "topic_type_hash"]
            assert channel.metadata["topic_type_hash"] == meta["type_description_hash"] == \
                _installed_hash(meta["type"])
            assert re.fullmatch(r"RIHS01_[0-9a-f]{64}", meta["type_description_hash"])


def test_a_recovered_file_gets_its_own_rosbag2_record(tmp_path):
    [path] = _write(tmp_path / "one.mcap", 8)  # under 1 s: one file
    info = recover(path, tmp_path / "fixed.mcap")
    with open(info["out"], "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    assert list(records) == ["vce_ros_run", "rosbag2"]
    bag = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert bag["relative_file_paths"] == ["fixed.mcap"] and list(bag) == JAZZY["BagMetadata"]
    assert bag["message_count"] == summary.statistics.message_count == info["messages"] == 12
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in bag["topics_with_message_count"]}
    assert counts == {"/vce/thrust": 8, "/vce/cmd/fuel_flow": 4}
