"""Checked reading of MCAP records (no ROS import; used by the run log, replay, compare, recover).

``records(path)`` yields the records of a file in file order with every chunk opened and its
CRC checked. What it does with damage:

* a chunk whose data does not decompress or whose CRC does not match raises
  ``DamagedChunkError`` naming the file and the chunk's byte offset;
* a record cut off or unparsable (a length past the end, an unknown opcode) raises
  ``RunFileError`` when the file ends with the MCAP magic (its end is known, so the cut is
  damage); in a file without its end magic (a writer killed in the middle of a write) it is
  the end of the file, and reading stops there silently.

With ``on_damage`` set (``vce_sim recover``), those errors are handed to it instead of raised:
a damaged chunk is skipped, a damaged record ends the reading.
"""
from __future__ import annotations

import functools
import importlib
import io
import os
import re
import stat
import struct
from collections.abc import Callable, Iterator
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema
from mcap.stream_reader import get_chunk_data_stream

from vce_ros.engine.inputs import MAX_MESSAGE, InputError, clip, shown

METADATA_NAME = "vce_ros_run"
MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")  # a record's opcode and length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # a message's channel id, sequence, log and publish time
_PARSED = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
           Opcode.MESSAGE: Message, Opcode.CHUNK: Chunk, Opcode.METADATA: Metadata}
_LAST_OPCODE = 0x0F
# what a damaged chunk raises while being decompressed or split into records
_CHUNK_ERRORS: tuple[type[Exception], ...] = (ValueError, struct.error, EOFError, KeyError,
                                               McapError, OverflowError)
try:  # a dependency of mcap
    import zstandard
    _CHUNK_ERRORS += (zstandard.ZstdError,)
except ImportError:  # pragma: no cover
    pass


class RunFileError(InputError):
    """A run file that cannot be read or used as it is (``vce_sim recover`` may rescue some)."""


class DamagedChunkError(RunFileError):
    """A chunk whose data fails its CRC or does not decompress."""

    def __init__(self, path: str | os.PathLike, offset: int, why: str):
        self.offset = offset
        super().__init__(f"{path}: damaged chunk at byte {offset} ({why}); "
                         "'vce_sim recover' rewrites the file without it")


def _parse(opcode: int, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    if opcode == Opcode.MESSAGE:
        return Message.read(stream, len(body))
    return _PARSED[opcode].read(stream)


def _raw(f, path, size: int, strict: bool, on_damage) -> Iterator[tuple[int, int, bytes]]:
    """``(offset, opcode, body)`` of each top-level record up to DataEnd/Footer."""
    pos = len(MAGIC)
    while pos < size:
        head = f.read(_HEAD.size)
        bad = len(head) < _HEAD.size
        opcode, length = (0, 0) if bad else _HEAD.unpack(head)
        if bad or not 0 < opcode <= _LAST_OPCODE or length > size - pos - _HEAD.size:
            if strict:
                _damage(on_damage, RunFileError(
                    f"{path}: damaged or cut-off record at byte {pos}; 'vce_sim recover' "
                    "rewrites the file from the complete chunks before it"))
            return
        body = f.read(length)
        yield pos, opcode, body
        if opcode in (Opcode.DATA_END, Opcode.FOOTER):
            return
        pos += _HEAD.size + length


def _damage(on_damage: Callable | None, error: RunFileError) -> None:
    if on_damage is None:
        raise error
    on_damage(error)


def _split_chunk(chunk: Chunk) -> list[Any]:
    """The Channel, Schema and Message records of a chunk, in order, its CRC checked.

    mcap's ``breakup_chunk`` reads each field through a stream object (about 14 us a message);
    here a message's header is one ``struct`` unpack (about 1.5 us), the rarer channels and
    schemas are parsed by mcap. A record cut off or shorter than its header raises
    ``struct.error``.
    """
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    data = stream.read(size)
    found, pos = [], 0
    while pos < size:
        opcode, length = _HEAD.unpack_from(data, pos)
        start, pos = pos + _HEAD.size, pos + _HEAD.size + length
        if pos > size:
            raise struct.error(f"a record of {length} bytes past the end of its chunk")
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise struct.error(f"a message record of {length} bytes")
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, start)
            found.append(Message(channel_id, log_time, data[start + _MESSAGE_HEAD.size:pos],
                                 publish_time, sequence))
        elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
            found.append(_parse(opcode, data[start:pos]))
    return found


def _chunk_records(chunk: Chunk, path, offset: int, on_damage) -> list[Any]:
    """The records of a chunk, its CRC checked; [] (after ``on_damage``) if it is damaged."""
    try:
        return _split_chunk(chunk)
    except _CHUNK_ERRORS as exc:
        why = "CRC mismatch" if "crc" in str(exc).lower() else clip(f"{type(exc).__name__}: {exc}")
        _damage(on_damage, DamagedChunkError(path, offset, why))
        return []


def records(path: str | os.PathLike, emit_chunks: bool = False,
            on_damage: Callable[[RunFileError], None] | None = None) -> Iterator[Any]:
    """Yield the records of an MCAP file in file order (see the module docstring).

    ``emit_chunks`` yields Chunk records unopened (no CRC check; for a quick metadata look-up).
    Raises ``RunFileError`` if the file is not MCAP at all or cannot be read.
    """
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):  # a FIFO would block the read for ever
            raise RunFileError(f"run file {shown(str(path))} is not a regular file")
        f = open(path, "rb")
    except OSError as exc:
        raise RunFileError(f"run file {shown(str(path))} cannot be read: "
                           f"{exc.strerror or exc}") from None
    with f:
        start = f.read(len(MAGIC))
        if start != MAGIC:
            if MAGIC.startswith(start):  # killed before the header was written
                return
            raise RunFileError(f"{path}: not an MCAP file (no MCAP magic at the start)")
        size = os.fstat(f.fileno()).st_size
        f.seek(size - len(MAGIC))
        strict = size >= 2 * len(MAGIC) and f.read(len(MAGIC)) == MAGIC
        f.seek(len(MAGIC))
        for offset, opcode, body in _raw(f, path, size, strict, on_damage):
            if opcode not in _PARSED:
                continue
            try:
                record = _parse(opcode, body)
            except _CHUNK_ERRORS:
                _damage(on_damage, RunFileError(f"{path}: damaged record at byte {offset}"))
                return
            if isinstance(record, Chunk) and not emit_chunks:
                yield from _chunk_records(record, path, offset, on_damage)
            else:
                yield record


@functools.lru_cache(maxsize=256)
def _installed_class(type_name: str | None):
    """The generated message class of a ros2 type name, None if there is none here.

    Only a ROS interface package is imported (its name ends in ``_msgs`` or ``_interfaces``,
    as every one of ROS 2's does): a run file's schema name never makes Python import any
    other installed module (``this/msg/Zen`` would import the standard library's ``this``).
    """
    if not re.fullmatch(r"[a-z][a-z0-9_]*(_msgs|_interfaces)/msg/[A-Z][A-Za-z0-9]*",
                        type_name or ""):
        return None
    package, kind, name = type_name.split("/")
    try:
        cls = getattr(importlib.import_module(f"{package}.{kind}"), name, None)
    except ImportError:
        return None
    return cls if hasattr(type(cls), "__import_type_support__") else None


def message_class(type_name: str, where: str = "run file"):
    """Message class of a ros2 type name such as ``std_msgs/msg/Float64`` (looked up once).

    RunFileError (naming ``where``) unless it names a message type installed here.
    """
    cls = _installed_class(type_name)
    if cls is None:
        raise RunFileError(f"{clip(where, MAX_MESSAGE // 2)}: message type {shown(type_name)} "
                           "is unknown here; "
                           "allowed: a ROS 2 message type installed here (pkg/msg/Name)")
    return cls


def read_messages(path: str | os.PathLike, metadata: dict | None = None
                  ) -> Iterator[tuple[Schema | None, Channel, Message]]:
    """Yield ``(schema, channel, message)`` in file order; tolerates a crashed (truncated) file.

    The shared reader of run files. Metadata records found on the way are put into
    ``metadata`` (name -> dict). RunFileError for a message on a channel never defined.
    """
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in records(path):
        if isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise RunFileError(f"{clip(path)}: a message on channel {record.channel_id}, "
                                   "which the file does not define before it")
            yield schemas.get(channel.schema_id), channel, record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Metadata) and metadata is not None:
            metadata[record.name] = dict(record.metadata)


def read_run_metadata(path: str | os.PathLike) -> dict[str, str]:
    """Return the ``vce_ros_run`` metadata record (string values, as stored).

    Works on finished and on crashed files (the record sits right after the header).
    Raises ``KeyError`` if the file has no such record.
    """
    for record in records(path, emit_chunks=True):
        if isinstance(record, Metadata) and record.name == METADATA_NAME:
            return dict(record.metadata)
    raise KeyError(f"no {METADATA_NAME!r} metadata record in {path}")
