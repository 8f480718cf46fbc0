"""rosbag2's own record of a run file, as rosbag2_storage_mcap on Jazzy writes it.

When rosbag2 closes an MCAP file it writes a ``rosbag2`` metadata record whose only key,
``serialized_metadata``, holds the YAML of rosbag2_storage's ``BagMetadata`` (version 9;
``ros2 bag info`` and ``reindex`` read it): the storage, the file's time span and message
count, each topic with its type, serialization format, offered QoS profiles, type hash and
message count, the compression, the files and the ROS distribution. ``bag_metadata`` builds
it with the fields in the order rosbag2_storage's ``yaml.hpp`` encodes them
(``BAG_METADATA_FIELDS``); the per-channel ``topic_type_hash`` is the other rosbag2 entry of
a run file (``runs.runlog``). The YAML is written in its flow form, which is JSON
(``json.dumps``): every YAML reader (rosbag2's yaml-cpp, PyYAML) reads it as the block form
rosbag2 writes, and PyYAML's representer took 60-130 ms of every run file's close to build
the block form of a plant's eighty topics.
"""
from __future__ import annotations

import functools
import json
from typing import NamedTuple

import yaml

ROSBAG2_METADATA = "rosbag2"  # the record's name
ROS_DISTRO = "jazzy"
BAG_METADATA_VERSION = 9
# rosbag2_storage/yaml.hpp (jazzy): convert<BagMetadata>, <TopicInformation>,
# <TopicMetadata> and <FileInformation>, in their encode order
BAG_METADATA_FIELDS = ("version", "storage_identifier", "duration", "starting_time",
                       "message_count", "topics_with_message_count", "compression_format",
                       "compression_mode", "relative_file_paths", "files", "custom_data",
                       "ros_distro")
TOPIC_INFORMATION_FIELDS = ("topic_metadata", "message_count")
TOPIC_METADATA_FIELDS = ("name", "type", "serialization_format", "offered_qos_profiles",
                         "type_description_hash")
FILE_INFORMATION_FIELDS = ("path", "starting_time", "duration", "message_count")

class TopicCount(NamedTuple):
    """One channel of a file as the rosbag2 record lists it."""

    name: str
    type: str
    qos_yaml: str  # the channel's offered_qos_profiles text (runs.runlog.qos_yaml)
    type_hash: str  # RIHS01_...
    message_count: int


@functools.lru_cache(maxsize=16)
def _qos_profiles(qos_yaml: str):
    """The offered QoS profiles of a channel's YAML text, parsed once a text.

    A run has two or three such texts; the topics of one text share the parsed object (JSON,
    which the record is written in, has no aliases), which nobody changes.
    """
    return yaml.safe_load(qos_yaml)


def bag_metadata(file_name: str, topics: list[TopicCount], start_ns: int,
                 end_ns: int) -> dict:
    """The BagMetadata of one file (``file_name`` relative to its folder), as a dict."""
    count = sum(t.message_count for t in topics)
    duration = {"nanoseconds": end_ns - start_ns}
    start = {"nanoseconds_since_epoch": start_ns}
    return {
        "version": BAG_METADATA_VERSION, "storage_identifier": "mcap", "duration": duration,
        "starting_time": start, "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type, "serialization_format": "cdr",
                                "offered_qos_profiles": _qos_profiles(t.qos_yaml),
                                "type_description_hash": t.type_hash},
             "message_count": t.message_count} for t in topics],
        # MCAP's own chunk compression: rosbag2's file and message compression are off
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": start, "duration": duration,
                   "message_count": count}],
        "custom_data": {}, "ros_distro": ROS_DISTRO}


def rosbag2_record_metadata(file_name: str, topics: list[TopicCount], start_ns: int,
                            end_ns: int) -> dict[str, str]:
    """The ``rosbag2`` record's key/values: ``serialized_metadata``, the BagMetadata YAML.

    In YAML's flow form (JSON, one level of indent a line): see the module docstring.
    """
    text = json.dumps(bag_metadata(file_name, topics, start_ns, end_ns), indent=1)
    return {"serialized_metadata": text + "\n"}
