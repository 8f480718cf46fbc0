"""A sample's messages in one buffer, written in place: the plant's per-sample hot path.

While the published stations, the mode, the health deltas and the sensed topics a dropout
leaves out stay the same, every message of a sample has a fixed layout: a Header stamp and
float64 values at fixed offsets of a template (``cdr.StampedEncoder.template``). A
``SampleFrame`` lays the templates end to end, each after room for the head of an MCAP
Message record (``RECORD_HEAD`` bytes, ``runlog.RunLog.write_frame`` fills them), and
``fill`` writes a sample's stamp and values into all of them (``scatter``, compiled).
``payload(i)`` is message i's serialized bytes (for DDS), ``buffer`` the whole sample's
records (for the run file): no message is built one by one.
"""
from __future__ import annotations

import struct

import numpy as np

from vce_ros.engine.jit import njit
from vce_ros.runs.cdr import stamp_bytes

# MCAP Message record head: opcode u8, record length u64, channel id u16, sequence u32,
# log_time u64, publish_time u64; the record length counts from the channel id on
MESSAGE_HEAD = struct.Struct("<BQHIQQ")
RECORD_HEAD = MESSAGE_HEAD.size
STAMP_AT = 4  # a stamped payload's Header stamp follows the 4-byte encapsulation


@njit(cache=True)
def scatter(buffer, starts, data, width):
    """Write ``width`` bytes at each of ``starts`` in ``buffer`` (uint8 arrays).

    From ``data``: one ``width``-byte field per start (``len(data) == width * len(starts)``),
    or the same ``width`` bytes at every start (``len(data) == width``).
    """
    each = len(data) != width
    for k in range(len(starts)):
        src = k * width if each else 0
        for j in range(width):
            buffer[starts[k] + j] = data[src + j]


class SampleFrame:
    """The messages of one sample layout, end to end in ``buffer``, each after a record head.

    ``messages``: [(relative topic, payload template, byte offsets of its variable float64
    values in it, stamped)]. ``fill(values, sec, nanosec)`` takes the variable values of all
    messages in that order (``n_values``).
    """

    def __init__(self, messages):
        self.topics = [topic for topic, _, _, _ in messages]
        parts, starts, ends, value_at, stamp_at = [], [], [], [], []
        pos = 0
        for _, template, offsets, stamped in messages:
            pos += RECORD_HEAD
            parts += (bytes(RECORD_HEAD), template)
            starts.append(pos)
            value_at += [pos + off for off in offsets]
            if stamped:
                stamp_at.append(pos + STAMP_AT)
            pos += len(template)
            ends.append(pos)
        self.starts, self.ends = starts, ends
        self.heads = np.array(starts, dtype=np.intp) - RECORD_HEAD  # each record's offset
        self.buffer = np.frombuffer(bytearray(b"".join(parts)), dtype=np.uint8)
        self._view = memoryview(self.buffer)
        self._value_at = np.array(value_at, dtype=np.intp)
        self._stamp_at = np.array(stamp_at, dtype=np.intp)
        self.n_values = len(value_at)

    def fill(self, values: np.ndarray, sec: int, nanosec: int) -> None:
        """Write a sample: ``values`` (``n_values`` float64) and the stamp (sec, nanosec)."""
        scatter(self.buffer, self._value_at, np.asarray(values, dtype="<f8").view(np.uint8), 8)
        scatter(self.buffer, self._stamp_at,
                np.frombuffer(stamp_bytes(sec, nanosec), dtype=np.uint8), 8)

    def payload(self, i: int) -> bytes:
        """Message i's serialized bytes (as last filled)."""
        return bytes(self._view[self.starts[i]:self.ends[i]])

    def messages(self) -> list[tuple[str, bytes]]:
        """[(relative topic, serialized message)] of the sample as last filled."""
        return [(topic, self.payload(i)) for i, topic in enumerate(self.topics)]
