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
    Channel per topic            message_encoding "cdr", metadata {"offered_qos_profiles": YAML
                                 (Jazzy / metadata v9 form: policies as strings, durations
                                 as {sec, nsec}), "topic_type_hash": "RIHS01_<sha256>"}
    Chunk (zstd) + MessageIndex  ...repeated; messages are serialize_message() payloads with
                                 log_time == publish_time == the caller's time_ns and a
                                 per-channel sequence counting from 1
    Metadata "rosbag2"           {"serialized_metadata": BagMetadata YAML} (runs.rosbag2_meta)
    DataEnd, summary (schemas, channels, statistics, chunk indexes, metadata indexes),
    summary offsets, Footer, magic                                      -- written by close()

Schemas, channels and metadata sit in the data section outside chunks, before any message that
uses them, so the file can be read linearly without its summary.

Why not ``mcap.writer.Writer``: its per-message path costs ~4-5 us of Python on top of
``serialize_message`` (3-7 us). Here a message is one ``struct.pack`` of the record header plus
two list appends; ``write_batch`` takes several in one pass. The plant's sample (its
seventy-odd outputs of one stamp) comes as a ``runs.sample_frame.SampleFrame`` whose buffer
already holds the records: ``write_frame`` sets their sequence numbers and times
(``sample_frame.scatter``) and appends the buffer whole; the samples' message index entries
are written from one array when the chunk ends. The non-hot records are encoded with
``mcap.records``.

Crash safety: the file on disk is a complete MCAP after every write. Each write (the
header and metadata, a new schema/channel, a finished chunk with its message indexes) goes
where the previous tail began and ends in a new 50-byte tail: DataEnd, a Footer with
summary_start 0 (no summary) and the magic, all in one ``pwrite``. A write ends the chunk
whenever ``flush_period_s`` has passed (checked on each call, after a batch's last message;
no timer thread) or the chunk exceeds ``CHUNK_SIZE``; after a SIGKILL the last
``flush_period_s`` of messages is lost and the file opens as it is in ``rosbags`` (linear
scan) and ``mcap``'s ``make_reader`` (no summary: it falls back to reading the data
section). ``close()`` writes the summary.
A kill inside the one ``pwrite`` can leave a torn tail: ``vce_sim recover`` mends that.
A lockstep plant's run log (``background``) compresses and writes a chunk it ends on model
time in its writer thread, so a kill then loses that chunk too.

Memory: per finished chunk one fixed-size row (7 integers) is kept for the summary's chunk
index; the message index offsets are read back from the file on ``close()``.

Length: the run-file writer with its file-layout and crash-safety docstring (one
MCAP/rosbag2 layout); the reader side is in ``mcap_records``.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import re
import struct
import sys
import time
import zlib
from concurrent.futures import ThreadPoolExecutor
from array import array
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any, Self

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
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
from rclpy.serialization import deserialize_message, serialize_message

from vce_ros import __version__
from vce_ros.engine.inputs import InputError, shown_path
from vce_ros.engine.output_files import OVERWRITE_OPTION, output_fd
from vce_ros.runs.cdr import joint_state_end
from vce_ros.runs.rosbag2_meta import ROSBAG2_METADATA, TopicCount, rosbag2_record_metadata
from vce_ros.runs.sample_frame import MESSAGE_HEAD, RECORD_HEAD, SampleFrame, scatter
from vce_ros.runs.mcap_records import (  # noqa: F401 - the reader side, re-exported
    METADATA_NAME, RunFileError, message_class, read_messages, read_run_metadata)

try:
    import zstandard
except ImportError:  # pragma: no cover - a dependency of mcap
    zstandard = None

FLUSH_PERIOD_S = 0.5  # s between chunk ends by default (the loss of a SIGKILL at most)
CHUNK_SIZE = 768 * 1024  # uncompressed bytes (rosbag2_storage_mcap's default); a chunk also
# ends on every periodic flush
_MAGIC = b"\x89MCAP0\r\n"
# parts of a Message record head (sample_frame.MESSAGE_HEAD): the constant part (opcode,
# record length, channel id), log_time and publish_time; the record length counts the head
# from the channel id on
_HEAD_FIXED = struct.Struct("<BQH")
_TIME = struct.Struct("<QQ")
_RECORD_REST = RECORD_HEAD - struct.calcsize("<BQ")
MAX_FRAMES = 32  # sample frames bound at once (one per sample layout); more: start again
_DELIMITER = "=" * 80 + "\n"
_INDEX_HEAD = struct.Struct("<BQH")  # MessageIndex: opcode, record length, channel id


# Fast-CDR (rclpy's ``serialize_message``) sizes the buffer as if every *empty* float64
# sequence were followed by alignment to 8 bytes, so a JointState with ``position = []`` or
# ``effort = []`` ends in up to 4 unused bytes per empty sequence; strict readers
# (``rosbags``) reject a payload longer than its fields plus 3. ``RunLog`` drops those bytes;
# rclpy and rosbags both read the trimmed payload.
# type name -> function giving the unpadded payload length (little-endian CDR only)
_CDR_END = {"sensor_msgs/msg/JointState": joint_state_end}


def _trimmed(data: bytes, cdr_end) -> bytes:
    """``data`` without the unused bytes past its fields (``_CDR_END``)."""
    try:
        n = cdr_end(data)
    except struct.error:
        return data
    return data[:n] if n < len(data) else data
# rosbag2's MSG_FIELD_TYPE_REGEX: the type token at the start of each field line.
_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    ("bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16")
    + ("int32", "uint32", "int64", "uint64", "string", "wstring")
)


def type_name(msg_type: Any) -> str:
    """Return the ROS 2 type name of a message class, e.g. ``'std_msgs/msg/Float64'``."""
    package = msg_type.__module__.split(".", 1)[0]
    return f"{package}/msg/{msg_type.__name__}"


def decode_message(data: bytes, cls: Any, where: str) -> Any:
    """A CDR payload of a run file as a ``cls`` message; RunFileError (naming ``where``) if not."""
    try:
        return deserialize_message(data, cls)
    except RuntimeError:  # rclpy's RMWError: the bytes are not a CDR message of that type
        raise RunFileError(f"{where}: a payload of {len(data)} bytes is not a valid "
                           f"{type_name(cls)} message") from None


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


def _interface_text(full_name: str, kind: str = "msg") -> str:
    """The ``.msg`` (or ``.srv``) text of ``pkg/Type`` or ``pkg/<kind>/Type`` from its share."""
    parts = full_name.split("/")
    package, name = parts[0], parts[-1]
    for share in _share_dirs(package):
        path = share / kind / f"{name}.{kind}"
        if path.is_file():
            return path.read_text()
    raise FileNotFoundError(f"no .{kind} definition found for {full_name}")


@cache
def type_hash(full_name: str) -> str:
    """The RIHS01 type hash of ``pkg/msg/Type`` (its type description file), '' if none."""
    package, name = full_name.split("/")[0], full_name.split("/")[-1]
    for share in _share_dirs(package):
        path = share / "msg" / f"{name}.json"
        if path.is_file():
            hashes = json.loads(path.read_text())["type_hashes"]
            return next(h["hash_string"] for h in hashes if h["type_name"] == full_name)
    return ""


def _dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a ``.msg`` text as sorted ``pkg/Type`` names."""
    deps = set()
    for token in _FIELD_TYPE_RE.findall(text):
        if token in _PRIMITIVES:
            continue
        deps.add(token if "/" in token else f"{package}/{token}")
    return sorted(deps)


def _expanded(text: str, package: str) -> str:
    """A definition text followed by every dependency not yet seen (rosbag2's order)."""
    seen: set[str] = set()

    def expand(text: str, package: str) -> str:
        result = text
        for dep in _dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + _DELIMITER + f"MSG: {dep}\n" + expand(
                    _interface_text(dep), dep.split("/")[0])
        return result

    return expand(text, package)


@cache
def message_definition(msg_type: Any) -> str:
    """Full ``ros2msg`` definition of a message class: its text, then every dependency.

    Mirrors rosbag2's concatenation: after the root text, each not-yet-seen dependency (sorted,
    depth first) is appended as ``"\\n" + "="*80 + "\\nMSG: pkg/Type\\n" + text``.
    The .msg files are read from the packages' share directories; results are cached.
    """
    name = type_name(msg_type)
    return _expanded(_interface_text(name), name.split("/")[0])


@cache
def service_definitions(full_name: str) -> tuple[str, str]:
    """``ros2msg`` definitions of a service's request and response (``pkg/srv/Type``).

    The two halves of its ``.srv`` file, each with its dependencies as ``message_definition``.
    """
    package = full_name.split("/")[0]
    request, response = re.split(r"^---\s*$", _interface_text(full_name, "srv"), maxsplit=1,
                                 flags=re.M)
    return _expanded(request.strip("\n"), package), _expanded(response.strip("\n"), package)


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


# what ends the file between writes: DataEnd, a footer without summary, the magic (50 bytes)
_TAIL = _encode(DataEnd(data_section_crc=0)) + _encode(
    Footer(summary_start=0, summary_offset_start=0, summary_crc=0)) + _MAGIC

class _FrameBinding:
    """A ``SampleFrame`` bound to a log's channels (on its first ``RunLog.write_frame``).

    ``offsets``: each record's offset in the frame; ``seq_at`` / ``time_at``: byte positions
    of the heads' sequence numbers and times; while it is the frame being written, ``seqs``
    its channels' last sequence numbers and ``times`` / ``starts`` its samples' times and
    offsets in the open chunk (not yet in the channels' indexes).
    """

    __slots__ = ("channels", "members", "offsets", "seq_at", "seqs", "starts", "time_at",
                 "times")

    def __init__(self, channels: list, frame: SampleFrame):
        self.channels, self.members = channels, set(channels)
        self.offsets = frame.heads.tolist()
        self.seq_at = frame.heads + _HEAD_FIXED.size
        self.time_at = self.seq_at + 4
        self.seqs = np.zeros(len(channels), dtype=np.uint32)
        self.times: list[int] = []
        self.starts: list[int] = []


class _Channel:
    """Per-topic state: id, last sequence, and the current chunk's message index."""

    __slots__ = ("cdr_end", "id", "index", "record", "seq", "type_name")

    def __init__(self, record: Channel, type_name: str):
        self.record = record
        self.id = record.id
        self.type_name = type_name
        self.cdr_end = _CDR_END.get(type_name)  # payload-length function, or None
        self.seq = 0
        self.index: list[int] = []  # flat [log_time, offset_in_chunk, ...] of the open chunk


class _McapFile:
    """One MCAP file on disk, a complete MCAP after every write (module docstring).

    Each write puts the new records plus the 50-byte tail (DataEnd, a footer without summary,
    the magic) at the old tail's place, in one ``pwrite``. Per chunk only a fixed-size row
    (``_ROW``) stays in memory; the summary's chunk indexes are rebuilt from those rows and
    the message indexes read back from the file when it is closed.
    """

    _ROW = 7  # chunk offset, chunk length, message index length, start, end, sizes (2)

    def __init__(self, path: Path, head: bytes, overwrite: bool, option: str):
        self.path = path
        self._fd = output_fd(path, "run file", overwrite, option, os.O_RDWR)
        self._end = 0  # where the tail starts
        self._rows = array("Q")
        self.counts: dict[int, int] = {}  # channel id -> messages in this file
        self.message_count = 0
        self.t_first = self.t_last = None
        self.append(head)

    @property
    def size_bytes(self) -> int:
        """Bytes on disk now (with the tail)."""
        return self._end + len(_TAIL)

    @property
    def span_ns(self) -> int:
        """Log-time span of this file's messages."""
        return 0 if self.t_first is None else self.t_last - self.t_first

    def append(self, data: bytes) -> None:
        """Write ``data`` where the tail was, followed by a new tail.

        A write that fails (a full disk, a file size limit) leaves the file as it was before
        it, a complete MCAP, and raises its OSError.
        """
        try:
            _pwrite_all(self._fd, data + _TAIL, self._end)
        except OSError:
            self._restore_tail()
            raise
        self._end += len(data)

    def _restore_tail(self) -> None:
        """The file back to its last whole state: the part written cut, the old tail again.

        Cut to the old tail's end first, so that rewriting the tail needs no new disk space.
        """
        try:
            os.ftruncate(self._fd, self._end + len(_TAIL))
            _pwrite_all(self._fd, _TAIL, self._end)
        except OSError:
            return  # the disk refuses even this: the reader and recover handle a torn tail

    def add_chunk(self, chunk: bytes, indexes: bytes, row: tuple, counts: dict) -> None:
        """Append a chunk record and its message indexes; ``row`` = (start, end, sizes)."""
        offset = self._end
        self.append(chunk + indexes)  # first: a chunk that failed to go out is not indexed
        self._rows.extend((offset, len(chunk), len(indexes)) + row)
        for channel_id, n in counts.items():
            self.counts[channel_id] = self.counts.get(channel_id, 0) + n
            self.message_count += n
        self.t_first = row[0] if self.t_first is None else min(self.t_first, row[0])
        self.t_last = row[1] if self.t_last is None else max(self.t_last, row[1])

    def _chunk_indexes(self, compression: str) -> Iterator[ChunkIndex]:
        rows = self._rows
        for i in range(0, len(rows), self._ROW):
            offset, length, index_length, start, end, compressed, size = rows[i:i + self._ROW]
            indexes = os.pread(self._fd, index_length, offset + length)
            yield ChunkIndex(
                chunk_length=length, chunk_start_offset=offset, compression=compression,
                compressed_size=compressed, message_end_time=end,
                message_index_length=index_length,
                message_index_offsets=_index_offsets(indexes, offset + length),
                message_start_time=start, uncompressed_size=size)

    def close(self, schemas: list, channels: list, metadata_index, compression: str,
              closing: Metadata) -> None:
        """Write ``closing`` (the rosbag2 record), DataEnd, the summary and footer; close."""
        try:
            last = _encode(closing)
            indexes = [metadata_index, MetadataIndex(offset=self._end, length=len(last),
                                                     name=closing.name)]
            statistics = Statistics(
                attachment_count=0, channel_count=len(channels),
                channel_message_counts={c.id: self.counts.get(c.id, 0) for c in channels},
                chunk_count=len(self._rows) // self._ROW, message_count=self.message_count,
                message_end_time=self.t_last or 0, message_start_time=self.t_first or 0,
                metadata_count=len(indexes), schema_count=len(schemas))
            groups = [(Opcode.SCHEMA, schemas), (Opcode.CHANNEL, channels),
                      (Opcode.STATISTICS, [statistics]),
                      (Opcode.CHUNK_INDEX, list(self._chunk_indexes(compression))),
                      (Opcode.METADATA_INDEX, indexes)]
            last += _encode(DataEnd(data_section_crc=0))
            _pwrite_all(self._fd, last + _summary(groups, self._end + len(last)), self._end)
        except OSError:
            self._restore_tail()  # no room for the summary: the file stays whole without it
            raise
        finally:
            os.close(self._fd)


def _pwrite_all(fd: int, data: bytes, pos: int) -> None:
    view = memoryview(data)
    while view:
        n = os.pwrite(fd, view, pos)
        view = view[n:]
        pos += n


def _index_offsets(indexes: bytes, base: int) -> dict[int, int]:
    """Channel id -> file offset of each MessageIndex record in ``indexes`` (at ``base``)."""
    offsets = {}
    pos = 0
    while pos + 11 <= len(indexes):
        _, length, channel_id = _INDEX_HEAD.unpack_from(indexes, pos)
        offsets[channel_id] = base + pos
        pos += 9 + length
    return offsets


def _summary(groups: list, summary_start: int) -> bytes:
    """Summary section, summary offsets, footer and closing magic, starting at the offset."""
    summary = bytearray()
    offsets = bytearray()
    for opcode, records in groups:
        if records:
            group = b"".join(_encode(r) for r in records)
            offsets += _encode(SummaryOffset(group_opcode=opcode,
                                             group_start=summary_start + len(summary),
                                             group_length=len(group)))
            summary += group
    offsets_start = summary_start + len(summary)
    summary += offsets
    footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offsets_start)
    crc = zlib.crc32(footer_head, zlib.crc32(summary))
    return bytes(summary) + footer_head + struct.pack("<I", crc) + _MAGIC


class RunLog:
    """Writes a run file (and its split parts); see the module docstring for the layout.

    ``max_bytes`` / ``max_duration_s`` (0 = off) split the run like rosbag2's max bag size
    and duration: when a finished chunk takes the file to that size or log-time span, the file
    is closed (summary, footer) and ``NAME_1.mcap``, ``NAME_2.mcap``, ... follow, each with the
    same metadata record, every schema and channel, and its own index.

    Not thread-safe: call from one thread (the plant's tick or the simulator loop); with
    ``background`` its own writer thread compresses and writes the chunks ``flush(wait=False)``
    ends, one at a time, and every other write to the file waits for it.
    """

    def __init__(self, path: str | os.PathLike, metadata: dict,
                 flush_period_s: float = FLUSH_PERIOD_S,
                 max_bytes: int = 0, max_duration_s: float = 0.0, background: bool = False,
                 log_time_offset_ns: int = 0, overwrite: bool = False,
                 option: str = OVERWRITE_OPTION):
        """Create ``path``; write the header and the ``vce_ros_run`` metadata.

        ``path`` (and a split part) is created as ``engine.output_files`` creates outputs:
        an existing file is refused unless ``overwrite`` (``option`` names how to ask for
        it in the refusal, an ``InputError``), a symbolic link always, and only its own
        folder is made.

        ``log_time_offset_ns`` is added to every time given (a sim-clock plant's model time
        becomes a date: its start's UTC time plus model time; header stamps are not touched).

        ``background``: ``flush(wait=False)`` hands the chunk to a writer thread (zstd and
        the write release the GIL), so that a lockstep plant's exchange does not wait for it.
        """
        self._base = Path(path)
        self._offset_ns = int(log_time_offset_ns)
        self._flush_period_s = float(flush_period_s)
        self._max_bytes = int(max_bytes)
        self._max_duration_ns = int(round(float(max_duration_s) * 1e9))
        self._compressor = zstandard.ZstdCompressor(level=1) if zstandard else None
        self._compression = "zstd" if self._compressor else ""
        self._metadata = _encode(Metadata(name=METADATA_NAME, metadata=_stringify(metadata)))
        self._schemas: dict[str, Schema] = {}  # type name -> schema
        self._channels: dict[str, _Channel] = {}  # topic -> channel state
        self._frames: dict[SampleFrame, _FrameBinding] = {}
        self._active: _FrameBinding | None = None  # the frame written last (``write_frame``)
        self._closed = False
        self._writer = ThreadPoolExecutor(1, "runlog") if background else None
        self._pending = None  # the chunk the writer thread is writing (a Future)
        self._pending_messages = 0  # its messages
        self.message_count = 0  # over all files
        self.paths: list[Path] = []
        self.error = ""  # why writing stopped (a full disk ...): the files are whole up to it
        self.dropped = 0  # messages not written since
        self._overwrite, self._option = overwrite, option
        if (max_bytes or max_duration_s) and not overwrite:
            self._refuse_old_parts()
        self._reset_chunk()
        self._open_file()
        self._last_flush = time.monotonic()

    @property
    def path(self) -> Path:
        """Path of the (first) MCAP file: the name asked for."""
        return self._base

    @property
    def closed(self) -> bool:
        """True once ``close()`` has been called."""
        return self._closed

    def _part_path(self, n: int) -> Path:
        """Path of split part ``n`` (0: the name asked for)."""
        return self._base.with_name(f"{self._base.stem}_{n}{self._base.suffix}") if n \
            else self._base

    def _refuse_old_parts(self) -> None:
        """InputError when a split part of an earlier run is there (it would stop the run)."""
        old = next(self._base.parent.glob(f"{glob.escape(self._base.stem)}_[0-9]*"
                                          f"{glob.escape(self._base.suffix)}"), None)
        if old is not None:
            raise InputError(f"run file part {shown_path(old)} of an earlier run exists; give "
                             f"{self._option} to replace the parts, or another path")

    def _open_file(self) -> None:
        """Start the next file: header, metadata, every schema and channel so far."""
        path = self._part_path(len(self.paths))
        header = _MAGIC + _encode(Header(profile="ros2", library=f"vce_ros {__version__}"))
        self._metadata_index = MetadataIndex(offset=len(header), length=len(self._metadata),
                                             name=METADATA_NAME)
        known = [*self._schemas.values(), *(c.record for c in self._channels.values())]
        self._out = _McapFile(path, header + self._metadata
                              + b"".join(_encode(r) for r in known), self._overwrite,
                              self._option)
        self.paths.append(path)

    def add_topic(self, topic: str, msg_type: Any, qos: QoSProfile) -> None:
        """Register ``topic`` with message class ``msg_type`` and its offered QoS.

        Repeating the call for a topic is a no-op; a different type raises ``ValueError``.
        """
        name = type_name(msg_type)
        self.add_channel(topic, name, lambda: message_definition(msg_type),
                         {"offered_qos_profiles": qos_yaml(qos),
                          "topic_type_hash": type_hash(name)})

    def add_channel(self, topic: str, name: str, definition, metadata: dict[str, str]) -> None:
        """Register ``topic`` of type ``name`` (``definition()`` gives its ros2msg text)."""
        self._check_open()
        if topic in self._channels:
            if self._channels[topic].type_name != name:
                raise ValueError(
                    f"topic {topic!r} is already registered as "
                    f"{self._channels[topic].type_name}, not {name}"
                )
            return
        new = b""
        schema = self._schemas.get(name)
        if schema is None:
            schema = Schema(id=len(self._schemas) + 1, data=definition().encode(),
                            encoding="ros2msg", name=name)
            self._schemas[name] = schema
            new = _encode(schema)
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding="cdr",
                          metadata=dict(metadata), schema_id=schema.id)
        self._channels[topic] = _Channel(channel, name)
        self._wait()
        with self._writing():
            self._out.append(new + _encode(channel))

    def write(self, topic: str, msg: Any, time_ns: int) -> None:
        """Serialize ``msg`` and append it to ``topic`` with log/publish time ``time_ns``."""
        self.write_serialized(topic, serialize_message(msg), time_ns)

    def write_serialized(self, topic: str, data: bytes, time_ns: int) -> None:
        """Append an already CDR-serialized message (e.g. the bytes just published)."""
        self.write_batch(((topic, data),), time_ns)

    def write_batch(self, messages, time_ns: int) -> None:
        """Append ``[(topic, CDR-serialized message)]``, all with log/publish time ``time_ns``.

        One pass over a sample's messages (the plant's outputs of one stamp): the chunk-size
        and flush checks run once, after the last; a sample is never split between chunks.
        """
        if self._closed:
            raise RuntimeError(f"RunLog {self._base} is closed; cannot write "
                               f"{len(messages)} message(s)")
        if self.error:
            self.dropped += len(messages)
            return
        time_ns += self._offset_ns
        channels, parts, size = self._channels, self._parts, self._chunk_size
        head, opcode = MESSAGE_HEAD.pack, Opcode.MESSAGE
        for topic, data in messages:
            channel = channels.get(topic)
            if channel is None:
                raise KeyError(f"topic {topic!r} is not registered; call add_topic()")
            if self._active is not None and channel in self._active.members:
                self._settle()
            if channel.cdr_end is not None and data[1:2] == b"\x01":
                data = _trimmed(data, channel.cdr_end)
            channel.seq = seq = (channel.seq + 1) & 0xFFFFFFFF
            channel.index += (time_ns, size)
            parts += (head(opcode, _RECORD_REST + len(data), channel.id, seq, time_ns, time_ns),
                      data)
            size += RECORD_HEAD + len(data)
        self._appended(len(messages), size, time_ns)

    def write_frame(self, frame: SampleFrame, time_ns: int, full_name) -> None:
        """Append a filled ``SampleFrame`` at ``time_ns``.

        ``full_name(topic)``: the registered topic of a frame's relative topic, asked when
        the frame is first written (its record heads then get their opcode, length and
        channel id). Each write sets the heads' sequence numbers and times and appends the
        buffer whole. While one frame is written sample after sample its channels' sequence
        numbers are kept in its binding and its message index entries are written at the
        chunk's end (``_frame_index``); another writer of those channels settles them first
        (``_settle``, which spreads the entries over the channels' lists).
        """
        if self._closed:
            raise RuntimeError(f"RunLog {self._base} is closed; cannot write a sample")
        if self.error:
            self.dropped += len(frame.topics)
            return
        time_ns += self._offset_ns
        bound = self._frames.get(frame) or self._bind(frame, full_name)
        if bound is not self._active:
            self._settle()
            bound.seqs = np.array([c.seq for c in bound.channels], dtype=np.uint32)
            self._active = bound
        bound.seqs += np.uint32(1)  # wraps at 2**32 like a channel's
        buffer = frame.buffer
        scatter(buffer, bound.seq_at, bound.seqs.view(np.uint8), 4)
        scatter(buffer, bound.time_at, np.frombuffer(_TIME.pack(time_ns, time_ns),
                                                     dtype=np.uint8), 16)
        size = self._chunk_size
        bound.times.append(time_ns)
        bound.starts.append(size)
        data = buffer.tobytes()
        self._parts.append(data)
        self._appended(len(bound.channels), size + len(data), time_ns)

    def _bind(self, frame: SampleFrame, full_name) -> _FrameBinding:
        """Bind ``frame``'s messages to the registered topics ``full_name(topic)``."""
        channels = []
        for topic in map(full_name, frame.topics):
            channel = self._channels.get(topic)
            if channel is None:
                raise KeyError(f"topic {topic!r} is not registered; call add_topic()")
            channels.append(channel)
        buffer = frame.buffer
        for channel, head, start, end in zip(channels, frame.heads.tolist(), frame.starts,
                                             frame.ends):
            _HEAD_FIXED.pack_into(buffer, head, Opcode.MESSAGE, _RECORD_REST + end - start,
                                  channel.id)
        if len(self._frames) >= MAX_FRAMES:
            self._settle()
            self._frames.clear()
        bound = self._frames[frame] = _FrameBinding(channels, frame)
        return bound

    def _frame_index(self) -> dict:
        """The frame being written: its message index entries since they were last taken.

        Channel -> flat (log time, offset in the chunk, ...) as little-endian u64; taken now.
        """
        bound = self._active
        if bound is None or not bound.times:
            return {}
        entries = np.empty((len(bound.channels), len(bound.times), 2), dtype="<u8")
        entries[:, :, 0] = bound.times
        entries[:, :, 1] = np.add.outer(bound.offsets, bound.starts)
        bound.times, bound.starts = [], []
        return dict(zip(bound.channels, entries.reshape(len(bound.channels), -1)))

    def _spread_index(self) -> None:
        """The message index entries of the frame being written, onto its channels."""
        for channel, entries in self._frame_index().items():
            channel.index += entries.tolist()

    def _settle(self) -> None:
        """The frame being written hands its channels' sequence numbers and index back."""
        bound = self._active
        if bound is None:
            return
        self._spread_index()
        for channel, seq in zip(bound.channels, bound.seqs.tolist()):
            channel.seq = seq
        self._active = None

    def _appended(self, messages: int, size: int, time_ns: int) -> None:
        """Messages at ``time_ns`` went into the open chunk, now ``size`` bytes: end it if due."""
        self._chunk_size = size
        self._chunk_start = min(self._chunk_start, time_ns)
        self._chunk_end = max(self._chunk_end, time_ns)
        self.message_count += messages
        if size >= CHUNK_SIZE:
            self._end_chunk(wait=False)
        if time.monotonic() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self, wait: bool = True) -> None:
        """End the open chunk: the file on disk then holds every message so far (no fsync).

        ``wait=False`` with ``background`` on: the chunk goes to the writer thread, on disk
        a compression later (the next write to the file waits for it).
        """
        self._check_open()
        self._end_chunk(wait=wait)
        self._last_flush = time.monotonic()

    def close(self) -> None:
        """Finish the file (last chunk, summary, footer) and close it; idempotent.

        A split part that got no message (the run ended right after a split) is removed.
        """
        if self._closed:
            return
        self._closed = True
        try:
            self._end_chunk(split=False)
        finally:
            try:
                self._wait()
            finally:
                with self._writing():
                    self._close_file()
                if self._writer is not None:
                    self._writer.shutdown()
        if self._out.message_count == 0 and len(self.paths) > 1:
            self.paths.pop().unlink()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError(f"RunLog {self._base} is closed")

    def _close_file(self) -> None:
        out = self._out
        topics = [TopicCount(c.record.topic, c.type_name,
                             c.record.metadata.get("offered_qos_profiles", "[]"),
                             c.record.metadata.get("topic_type_hash", ""),
                             out.counts.get(c.id, 0)) for c in self._channels.values()]
        closing = Metadata(name=ROSBAG2_METADATA, metadata=rosbag2_record_metadata(
            out.path.name, topics, out.t_first or 0, out.t_last or 0))
        out.close(list(self._schemas.values()), [c.record for c in self._channels.values()],
                  self._metadata_index, self._compression, closing)

    def _reset_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._chunk_size = 0
        self._chunk_start = 1 << 64
        self._chunk_end = -1

    def _end_chunk(self, split: bool = True, wait: bool = True) -> None:
        """Write the open chunk and its message indexes; split the file if it is full.

        With ``background`` on and no split limit, ``wait=False`` leaves the compressing
        and writing to the writer thread.
        """
        if not self._parts:
            return
        framed = self._frame_index()
        indexes = bytearray()
        counts: dict[int, int] = {}
        for channel in self._channels.values():
            entries = framed.get(channel)
            if channel.index or entries is not None:
                data = struct.pack(f"<{len(channel.index)}Q", *channel.index)
                if entries is not None:
                    data += entries.tobytes()
                n = len(data) // 8
                indexes += struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + 8 * n, channel.id,
                                       8 * n) + data
                counts[channel.id] = n // 2
                channel.index = []
        chunk = (self._parts, self._chunk_start, self._chunk_end, bytes(indexes), counts)
        self._reset_chunk()
        self._wait()
        if self.error:  # the chunk before this one failed (the writer thread's)
            self.message_count -= sum(counts.values())
            self.dropped += sum(counts.values())
            return
        limits = self._max_bytes or self._max_duration_ns
        with self._writing(sum(counts.values())):
            if wait or limits or self._writer is None:
                self._write_chunk(*chunk)
            else:
                self._pending = self._writer.submit(self._write_chunk, *chunk)
                self._pending_messages = sum(counts.values())
        out = self._out
        if split and not self.error and (
                (self._max_bytes and out.size_bytes >= self._max_bytes)
                or (self._max_duration_ns and out.span_ns >= self._max_duration_ns)):
            with self._writing():
                self._close_file()
                self._open_file()

    def _write_chunk(self, parts, start_ns, end_ns, indexes, counts) -> None:
        """Compress a chunk's records and append the chunk and its message indexes."""
        data = b"".join(parts)
        compressed = self._compressor.compress(data) if self._compressor else data
        chunk = _encode(Chunk(compression=self._compression, data=compressed,
                              message_start_time=start_ns, message_end_time=end_ns,
                              uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data)))
        self._out.add_chunk(chunk, indexes, (start_ns, end_ns, len(compressed), len(data)),
                            counts)

    def _wait(self) -> None:
        """Wait for the chunk the writer thread has (a write error stops the recording)."""
        pending, self._pending = self._pending, None
        if pending is not None:
            with self._writing(self._pending_messages):
                pending.result()

    @contextlib.contextmanager
    def _writing(self, messages: int = 0):
        """A write to the file; one that fails (a full disk, a size limit) stops the recording.

        ``error`` then says why; the file keeps every chunk written before, whole, and the
        ``messages`` of the write that failed count as dropped.
        """
        try:
            yield
        except (OSError, InputError) as exc:  # InputError: a split part cannot be created
            if not self.error:
                self.error = f"{getattr(exc, 'strerror', None) or exc} ({self._out.path.name})"
            self.message_count -= messages
            self.dropped += messages
