"""A sample's messages as one DDS message: how ``vce_live_view`` follows a plant cheaply.

While somebody subscribes it, the plant publishes ``~/live_frame`` at every sample: one
``std_msgs/msg/UInt8MultiArray`` that carries every output, actuator and sensed topic of the
sample, so that a viewer that follows them all costs the plant one publish a sample instead
of one a topic (about 30 us each with a subscriber). It is a transport, not a record: the
run file has the topics themselves, never this one.

``data`` is a u32 header length, the header (UTF-8 JSON: ``[[full topic name, start, end],
...]``, byte ranges of each message's serialized payload in the buffer) and the buffer of
the sample (``runs.sample_frame.SampleFrame.buffer``: the payloads, each after the head of
its run-file record, which a reader skips).
"""
from __future__ import annotations

import json
import struct

TOPIC = "~/live_frame"
TYPE_NAME = "std_msgs/msg/UInt8MultiArray"
# CDR of a UInt8MultiArray: little-endian encapsulation, layout (no dimensions, data_offset 0),
# then the data's length
_ENCAPSULATION = b"\x00\x01\x00\x00"
_LAYOUT = struct.pack("<II", 0, 0)
_U32 = struct.Struct("<I")


def layout_header(names, starts, ends) -> bytes:
    """The header of a frame whose messages ``names`` lie at ``starts[i]:ends[i]``."""
    text = json.dumps([[n, int(s), int(e)] for n, s, e in zip(names, starts, ends)])
    return _U32.pack(len(text)) + text.encode()


def encode(header: bytes, buffer) -> bytes:
    """The serialized ``~/live_frame`` message of a sample (``header`` from ``layout_header``).

    ``buffer``: the sample frame's bytes (any bytes-like object: it is copied once, here).
    """
    return b"".join((_ENCAPSULATION, _LAYOUT, _U32.pack(len(header) + len(buffer)), header,
                     buffer))


class FrameReader:
    """Splits serialized ``~/live_frame`` messages into their topics' payloads."""

    DATA_AT = len(_ENCAPSULATION) + len(_LAYOUT) + _U32.size  # the data's first byte

    def __init__(self):
        self._layouts = {}  # header bytes -> [(topic, start, end)]

    def messages(self, data: bytes):
        """[(full topic name, serialized payload)] of one message; ValueError if malformed."""
        at = self.DATA_AT
        if len(data) < at + _U32.size or data[:4] != _ENCAPSULATION:
            raise ValueError("not a little-endian CDR UInt8MultiArray live frame")
        (size,) = _U32.unpack_from(data, at)
        header = bytes(data[at:at + _U32.size + size])
        layout = self._layouts.get(header) or self._layout(header)
        base = at + _U32.size + size
        view = memoryview(data)
        if base + max((e for _, _, e in layout), default=0) > len(data):
            raise ValueError("live frame shorter than its layout")
        return [(topic, view[base + start:base + end]) for topic, start, end in layout]

    def _layout(self, header: bytes):
        """[(topic, start, end)] of a header (kept); ValueError unless it is one."""
        try:
            layout = [(str(t), int(a), int(b)) for t, a, b in json.loads(header[4:])]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"live frame header is not a layout ({exc})") from None
        if any(not 0 <= a <= b for _, a, b in layout):
            raise ValueError("live frame header has a byte range out of order")
        if len(self._layouts) > 64:  # layouts change seldom: a bounded cache
            self._layouts.clear()
        self._layouts[header] = layout
        return layout
