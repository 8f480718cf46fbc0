"""In-process writer of ROS 2 run files (MCAP, laid out as rosbag2_storage_mcap writes them).

Used by the live plant node and by the offline simulator; no ROS graph is needed, only
``rclpy.serialization`` and the generated message classes. The files open in
``ros2 bag info/play`` (rosbag2_storage_mcap), Foxglove and ``rosbags``.

File layout (MCAP ``ros2`` profile, as rosbag2 on Jazzy writes it)::

    magic, Header(profile="ros2", library="vce_ros <version>")
    Metadata "vce_ros_run"       run configuration, dict[str, str] (non-str values as JSON)
    Schema  per message type     name "pkg/msg/Type", encoding "ros2msg", data = the .msg text,
                                 then for each dependency "\n" + "="*80 + "\nMSG: pkg/Type\n"
                                 + its text (rosbag2's concatenation: sorted, depth first, once)
    Channel per topic            message_encoding "cdr", metadata {"offered_qos_profiles": YAML}
                                 (Jazzy / metadata v9 form: policies as strings, durations
                                 as {sec, nsec})
    Chunk (zstd) + MessageIndex  ...repeated; messages are serialize_message() payloads with
                                 log_time == publish_time == the caller's time_ns and a
                                 per-channel sequence counting from 1
    DataEnd, summary (schemas, channels, statistics, chunk indexes, metadata index),
    summary offsets, Footer, magic                                      -- written by close()

Schemas, channels and metadata sit in the data section outside chunks, before any message that
uses them, so the file can be read linearly without its summary.

Why not ``mcap.writer.Writer``: its per-message path costs ~4-5 us of Python on top of
``serialize_message`` (3-7 us). Here a message is one ``struct.pack`` of the record header plus
two list appends; the non-hot records are encoded with ``mcap.records``.

Crash robustness: ``write()`` ends the current chunk and flushes the file to the OS whenever
``flush_period_s`` has passed since the last flush (checked on each call, no timer thread) or
the chunk exceeds ``CHUNK_SIZE``; after a SIGKILL only the last ``flush_period_s`` of messages is
lost. Such a file has no summary/footer: ``read_messages()`` and ``read_run_metadata()`` read it
with ``mcap.stream_reader.StreamReader`` and stop at the first truncated record.

Length: the run-file writer and its reader side by side (one MCAP/rosbag2 layout), with
the 35-line docstring describing that layout.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import struct
import sys
import time
import zlib
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any, Self

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Header,
    McapRecord,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from rclpy.qos import (
    QoSDurabilityPolicy,
    QoSHistoryPolicy,
    QoSLivelinessPolicy,
    QoSProfile,
    QoSReliabilityPolicy,
)
from rclpy.serialization import serialize_message

from vce_ros import __version__
from vce_ros.plant.mcap_records import records as mcap_records

try:
    import zstandard
except ImportError:  # pragma: no cover - a dependency of mcap
    zstandard = None

METADATA_NAME = "vce_ros_run"
CHUNK_SIZE = 128 * 1024  # uncompressed bytes; a chunk also ends on every periodic flush
_MAGIC = b"\x89MCAP0\r\n"
# Message record: opcode, record length, channel_id, sequence, log_time, publish_time
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_DELIMITER = "=" * 80 + "\n"
_U32 = struct.Struct("<I")


def _joint_state_cdr_end(data: bytes) -> int:
    """Byte length of a little-endian ``sensor_msgs/msg/JointState`` CDR payload, no padding.

    Fast-CDR (rclpy's ``serialize_message``) sizes the buffer as if every *empty* float64
    sequence were followed by alignment to 8 bytes, so a JointState with ``position = []`` or
    ``effort = []`` ends in up to 4 unused bytes per empty sequence; strict readers
    (``rosbags``) reject a payload longer than its fields plus 3. ``RunLog`` drops those bytes;
    rclpy and rosbags both read the trimmed payload.
    """
    pos = 4 + 8  # encapsulation header, stamp

    def align(p, n):
        return 4 + (p - 4 + n - 1) // n * n

    pos += 4 + _U32.unpack_from(data, pos)[0]  # frame_id
    pos = align(pos, 4)
    names = _U32.unpack_from(data, pos)[0]
    pos += 4
    for _ in range(names):
        pos = align(pos, 4)
        pos += 4 + _U32.unpack_from(data, pos)[0]
    for _ in range(3):  # position, velocity, effort: float64[]
        pos = align(pos, 4)
        n = _U32.unpack_from(data, pos)[0]
        pos += 4
        if n:
            pos = align(pos, 8) + 8 * n
    return pos


# type name -> function giving the unpadded payload length (little-endian CDR only)
_CDR_END = {"sensor_msgs/msg/JointState": _joint_state_cdr_end}
# rosbag2's MSG_FIELD_TYPE_REGEX: the type token at the start of each field line.
_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    ("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16")
    + ("int32", "uint32", "int64", "uint64", "string", "wstring")
)
# Exceptions that mean "the file ends in the middle of a record".


def type_name(msg_type: Any) -> str:
    """Return the ROS 2 type name of a message class, e.g. ``'std_msgs/msg/Float64'``."""
    package = msg_type.__module__.split(".", 1)[0]
    return f"{package}/msg/{msg_type.__name__}"


def _share_dirs(package: str) -> Iterator[Path]:
    """Candidate ``share/<package>`` directories: ament index, venv prefix, module location."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = get_package_share_directory(package)
    except (ImportError, LookupError, OSError, ValueError):  # e.g. AMENT_PREFIX_PATH unset
        share = None
    if share:
        yield Path(share)
    yield Path(sys.prefix) / "share" / package
    module = sys.modules.get(package) or __import__(package)
    # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py -> <prefix>/share/<package>
    for parent in Path(module.__file__).resolve().parents:
        yield parent / "share" / package


def _msg_text(full_name: str) -> str:
    """Read the ``.msg`` text of ``pkg/Type`` or ``pkg/msg/Type`` from its share directory."""
    parts = full_name.split("/")
    package, name = parts[0], parts[-1]
    for share in _share_dirs(package):
        path = share / "msg" / f"{name}.msg"
        if path.is_file():
            return path.read_text()
    raise FileNotFoundError(f"no .msg definition found for {full_name}")


def _dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a ``.msg`` text as sorted ``pkg/Type`` names."""
    deps = set()
    for token in _FIELD_TYPE_RE.findall(text):
        if token in _PRIMITIVES:
            continue
        deps.add(token if "/" in token else f"{package}/{token}")
    return sorted(deps)


@cache
def message_definition(msg_type: Any) -> str:
    """Full ``ros2msg`` definition of a message class: its text, then every dependency.

    Mirrors rosbag2's concatenation: after the root text, each not-yet-seen dependency (sorted,
    depth first) is appended as ``"\\n" + "="*80 + "\\nMSG: pkg/Type\\n" + text``.
    The .msg files are read from the packages' share directories; results are cached.
    """
    seen: set[str] = set()

    def expand(name: str) -> str:
        text = _msg_text(name)
        result = text
        for dep in _dependencies(text, name.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + _DELIMITER + f"MSG: {dep}\n" + expand(dep)
        return result

    return expand(type_name(msg_type))


def _duration_yaml(duration: Any, indent: str) -> str:
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return f"\n{indent}  sec: {sec}\n{indent}  nsec: {nsec}"


def qos_yaml(qos: QoSProfile) -> str:
    """Serialize one QoS profile as rosbag2 (Jazzy) writes ``offered_qos_profiles``."""
    return (
        f"- history: {QoSHistoryPolicy(qos.history).name.lower()}\n"
        f"  depth: {int(qos.depth)}\n"
        f"  reliability: {QoSReliabilityPolicy(qos.reliability).name.lower()}\n"
        f"  durability: {QoSDurabilityPolicy(qos.durability).name.lower()}\n"
        f"  deadline:{_duration_yaml(qos.deadline, '  ')}\n"
        f"  lifespan:{_duration_yaml(qos.lifespan, '  ')}\n"
        f"  liveliness: {QoSLivelinessPolicy(qos.liveliness).name.lower()}\n"
        f"  liveliness_lease_duration:{_duration_yaml(qos.liveliness_lease_duration, '  ')}\n"
        f"  avoid_ros_namespace_conventions: "
        f"{'true' if qos.avoid_ros_namespace_conventions else 'false'}"
    )


def _stringify(metadata: dict) -> dict[str, str]:
    """Metadata values as strings: str unchanged, everything else JSON (dict/list/numbers)."""
    return {
        str(k): v if isinstance(v, str) else json.dumps(v, default=str)
        for k, v in metadata.items()
    }


def _encode(record: McapRecord) -> bytes:
    """Bytes of one MCAP record (opcode, length, body)."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


class _Channel:
    """Per-topic state: id, last sequence, and the current chunk's message index."""

    __slots__ = ("count", "id", "index", "record", "seq", "type_name")

    def __init__(self, record: Channel, type_name: str):
        self.record = record
        self.id = record.id
        self.type_name = type_name
        self.seq = 0
        self.count = 0  # messages in finished chunks
        self.index: list[int] = []  # flat [log_time, offset_in_chunk, ...] of the open chunk


class RunLog:
    """Writes one MCAP run file; see the module docstring for the layout.

    Not thread-safe: call from one thread (the plant's tick or the simulator loop).
    """

    def __init__(self, path: str | os.PathLike, metadata: dict, flush_period_s: float = 1.0):
        """Create ``path`` (and parents); write the header and the ``vce_ros_run`` metadata."""
        self._path = Path(path)
        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self._path, "wb")  # noqa: SIM115 - closed in close()
        self._flush_period_s = float(flush_period_s)
        self._compressor = zstandard.ZstdCompressor(level=1) if zstandard else None
        self._schemas: dict[str, Schema] = {}  # type name -> schema
        self._channels: dict[str, _Channel] = {}  # topic -> channel state
        self._chunk_indexes: list[ChunkIndex] = []
        self._closed = False
        self.message_count = 0
        self._t_first = self._t_last = None  # over finished chunks
        self._reset_chunk()
        self._file.write(
            _MAGIC + _encode(Header(profile="ros2", library=f"vce_ros {__version__}"))
        )
        record = _encode(Metadata(name=METADATA_NAME, metadata=_stringify(metadata)))
        self._metadata_index = MetadataIndex(
            offset=self._file.tell(), length=len(record), name=METADATA_NAME
        )
        self._file.write(record)
        self._file.flush()
        self._last_flush = time.monotonic()

    @property
    def path(self) -> Path:
        """Path of the MCAP file."""
        return self._path

    @property
    def closed(self) -> bool:
        """True once ``close()`` has been called."""
        return self._closed

    def add_topic(self, topic: str, msg_type: Any, qos: QoSProfile) -> None:
        """Register ``topic`` with message class ``msg_type`` and its offered QoS.

        Repeating the call for a topic is a no-op; a different type raises ``ValueError``.
        """
        self._check_open()
        name = type_name(msg_type)
        if topic in self._channels:
            if self._channels[topic].type_name != name:
                raise ValueError(
                    f"topic {topic!r} is already registered as "
                    f"{self._channels[topic].type_name}, not {name}"
                )
            return
        schema = self._schemas.get(name)
        if schema is None:
            data = message_definition(msg_type).encode()
            schema = Schema(id=len(self._schemas) + 1, data=data, encoding="ros2msg", name=name)
            self._schemas[name] = schema
            self._file.write(_encode(schema))
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding="cdr",
            metadata={"offered_qos_profiles": qos_yaml(qos)},
            schema_id=schema.id,
        )
        self._channels[topic] = _Channel(channel, name)
        self._file.write(_encode(channel))

    def write(self, topic: str, msg: Any, time_ns: int) -> None:
        """Serialize ``msg`` and append it to ``topic`` with log/publish time ``time_ns``."""
        self.write_serialized(topic, serialize_message(msg), time_ns)

    def write_serialized(self, topic: str, data: bytes, time_ns: int) -> None:
        """Append an already CDR-serialized message (e.g. the bytes just published)."""
        if self._closed:
            raise RuntimeError(f"RunLog {self._path} is closed; cannot write to {topic!r}")
        try:
            channel = self._channels[topic]
        except KeyError:
            raise KeyError(f"topic {topic!r} is not registered; call add_topic()") from None
        end = _CDR_END.get(channel.type_name)
        if end is not None and data[1:2] == b"\x01":
            try:
                n = end(data)
            except struct.error:
                n = len(data)
            if n < len(data):
                data = data[:n]
        channel.seq = seq = (channel.seq + 1) & 0xFFFFFFFF
        channel.index += (time_ns, self._chunk_size)
        self._parts += (
            _MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel.id, seq, time_ns, time_ns),
            data,
        )
        self._chunk_size += 31 + len(data)
        self._chunk_start = min(self._chunk_start, time_ns)
        self._chunk_end = max(self._chunk_end, time_ns)
        self.message_count += 1
        if self._chunk_size >= CHUNK_SIZE:
            self._end_chunk()
        if time.monotonic() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self) -> None:
        """End the open chunk and hand everything written so far to the OS (no fsync)."""
        self._check_open()
        self._end_chunk()
        self._file.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Finish the file (last chunk, summary, footer) and close it; idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._end_chunk()
            self._write_summary()
        finally:
            self._file.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"RunLog {self._path} is closed")

    def _reset_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._chunk_size = 0
        self._chunk_start = 1 << 64
        self._chunk_end = -1

    def _end_chunk(self) -> None:
        """Write the open chunk and its message indexes; record a chunk index."""
        if not self._parts:
            return
        data = b"".join(self._parts)
        compressed = self._compressor.compress(data) if self._compressor else data
        compression = "zstd" if self._compressor else ""
        chunk = _encode(
            Chunk(
                compression=compression,
                data=compressed,
                message_start_time=self._chunk_start,
                message_end_time=self._chunk_end,
                uncompressed_crc=zlib.crc32(data),
                uncompressed_size=len(data),
            )
        )
        chunk_offset = self._file.tell()
        index_offset = chunk_offset + len(chunk)
        indexes = bytearray()
        offsets: dict[int, int] = {}
        for channel in self._channels.values():
            if channel.index:
                n = len(channel.index)
                offsets[channel.id] = index_offset + len(indexes)
                indexes += struct.pack(
                    f"<BQHI{n}Q",
                    Opcode.MESSAGE_INDEX,
                    6 + 8 * n,
                    channel.id,
                    8 * n,
                    *channel.index,
                )
                channel.count += n // 2
                channel.index = []
        self._file.write(chunk + indexes)
        self._chunk_indexes.append(
            ChunkIndex(
                chunk_length=len(chunk),
                chunk_start_offset=chunk_offset,
                compression=compression,
                compressed_size=len(compressed),
                message_end_time=self._chunk_end,
                message_index_length=len(indexes),
                message_index_offsets=offsets,
                message_start_time=self._chunk_start,
                uncompressed_size=len(data),
            )
        )
        if self._t_first is None or self._chunk_start < self._t_first:
            self._t_first = self._chunk_start
        if self._t_last is None or self._chunk_end > self._t_last:
            self._t_last = self._chunk_end
        self._reset_chunk()

    def _write_summary(self) -> None:
        """Write DataEnd, the summary section, summary offsets, footer and closing magic."""
        self._file.write(_encode(DataEnd(data_section_crc=0)))
        summary_start = self._file.tell()
        statistics = Statistics(
            attachment_count=0,
            channel_count=len(self._channels),
            channel_message_counts={c.id: c.count for c in self._channels.values()},
            chunk_count=len(self._chunk_indexes),
            message_count=self.message_count,
            message_end_time=self._t_last or 0,
            message_start_time=self._t_first or 0,
            metadata_count=1,
            schema_count=len(self._schemas),
        )
        groups = [
            (Opcode.SCHEMA, list(self._schemas.values())),
            (Opcode.CHANNEL, [c.record for c in self._channels.values()]),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.METADATA_INDEX, [self._metadata_index]),
        ]
        summary = bytearray()
        offsets = bytearray()
        for opcode, records in groups:
            if records:
                group = b"".join(_encode(r) for r in records)
                offsets += _encode(
                    SummaryOffset(
                        group_opcode=opcode,
                        group_start=summary_start + len(summary),
                        group_length=len(group),
                    )
                )
                summary += group
        offsets_start = summary_start + len(summary)
        summary += offsets
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offsets_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._file.write(bytes(summary) + footer_head + struct.pack("<I", crc) + _MAGIC)





def message_class(type_name: str):
    """Message class of a ros2 type name such as ``std_msgs/msg/Float64``."""
    package, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def read_messages(path: str | os.PathLike) -> Iterator[tuple[Schema, Channel, Message]]:
    """Yield ``(schema, channel, message)`` in file order; tolerates a crashed (truncated) file."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in mcap_records(path):
        if isinstance(record, Message):
            channel = channels[record.channel_id]
            yield schemas.get(channel.schema_id), channel, record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Schema):
            schemas[record.id] = record


def read_run_metadata(path: str | os.PathLike) -> dict[str, str]:
    """Return the ``vce_ros_run`` metadata record (string values, as stored).

    Works on finished and on crashed files (the record sits right after the header).
    Raises ``KeyError`` if the file has no such record.
    """
    for record in mcap_records(path, emit_chunks=True):
        if isinstance(record, Metadata) and record.name == METADATA_NAME:
            return dict(record.metadata)
    raise KeyError(f"no {METADATA_NAME!r} metadata record in {path}")
