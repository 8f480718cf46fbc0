"""Direct CDR (XCDR1, little-endian) encoding of the plant's stamped output messages.

rclpy's ``serialize_message`` costs about 12 us a message from Python; the plant publishes
about forty messages a tick, so it encodes them here with ``struct`` (about 1 us each).
Layouts (alignment counted from the end of the 4-byte encapsulation header): a
``std_msgs/Header`` (int32 sec, uint32 nanosec, string frame_id) followed by float64 fields
for FluidPressure, Temperature, Vector3Stamped and WrenchStamped; JointState adds its
string[] name and the float64[] position (empty), velocity and effort (empty); String is
one string; Clock is the stamp alone. ``test/test_cdr.py`` checks every layout against
rclpy's own serializer.
"""
import struct

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE
_STAMP = struct.Struct("<iI")


def _string(text: str, offset: int) -> tuple[bytes, int]:
    """CDR string at an offset (4-aligned already): length incl. NUL, bytes, NUL."""
    raw = text.encode("utf-8") + b"\0"
    return struct.pack("<I", len(raw)) + raw, offset + 4 + len(raw)


def _pad(offset: int, align: int) -> tuple[bytes, int]:
    n = (-offset) % align
    return b"\0" * n, offset + n


class StampedEncoder:
    """Encoder of one stamped message type with a fixed frame_id and float64 payload.

    ``prefix`` is everything between the stamp and the float64 values (frame_id, any fixed
    fields, alignment); ``encode(stamp, *values)`` returns the whole serialized message.
    """

    def __init__(self, frame_id: str, n_values: int, names: tuple = ()):
        body, off = _string(frame_id, 8)
        if names:  # JointState: string[] name, float64[] position (empty), float64[] velocity
            pad, off = _pad(off, 4)
            body += pad + struct.pack("<I", len(names))
            off += 4
            for name in names:
                pad, off = _pad(off, 4)
                raw, off = _string(name, off)
                body += pad + raw
            pad, off = _pad(off, 4)
            body += pad + struct.pack("<II", 0, n_values)  # position count, velocity count
            off += 8
        pad, off = _pad(off, 8)
        self.prefix = body + pad
        self.values = struct.Struct(f"<{n_values}d")
        self.suffix = b""
        if names:
            end = off + 8 * n_values
            pad, _ = _pad(end, 4)
            self.suffix = pad + struct.pack("<I", 0)  # effort count

    def encode(self, stamp: bytes, *values: float) -> bytes:
        """Serialized message for a packed stamp (``stamp_bytes``) and the float64 values."""
        return ENCAPSULATION + stamp + self.prefix + self.values.pack(*values) + self.suffix

    def template(self) -> tuple[bytes, int]:
        """(the message with a zero stamp and zero values, byte offset of its first value)."""
        zeros = (0.0,) * (self.values.size // 8)
        return self.encode(stamp_bytes(0, 0), *zeros), len(ENCAPSULATION) + 8 + len(self.prefix)


def stamp_bytes(sec: int, nanosec: int) -> bytes:
    """The 8 bytes of a builtin_interfaces/Time."""
    return _STAMP.pack(sec, nanosec)


def encode_clock(sec: int, nanosec: int) -> bytes:
    """Serialized rosgraph_msgs/Clock (a builtin_interfaces/Time)."""
    return ENCAPSULATION + _STAMP.pack(sec, nanosec)


def encode_string(text: str) -> bytes:
    """Serialized std_msgs/String."""
    return ENCAPSULATION + _string(text, 0)[0]


def encode_diagnostics(sec: int, nanosec: int, frame_id: str, statuses) -> bytes:
    """Serialized diagnostic_msgs/DiagnosticArray stamped (sec, nanosec), zero padding.

    ``statuses``: [(name, level 0..3, message, hardware_id, [(key, value), ...])], each value
    written as its ``str``; no message object is built. rclpy's serializer leaves the
    alignment bytes after each status's ``level`` (and before the next string) as they were
    in memory, so the same message gives different bytes from run to run; a lockstep run
    file must not.
    """
    parts = [_STAMP.pack(sec, nanosec)]
    raw, off = _string(frame_id, 8)
    parts.append(raw)

    def put(data: bytes, align: int = 4) -> None:
        nonlocal off
        pad, off = _pad(off, align)
        parts.append(pad + data)
        off += len(data)

    put(struct.pack("<I", len(statuses)))
    for name, level, message, hardware_id, values in statuses:
        put(bytes((level,)), 1)
        for text in (name, message, hardware_id):
            put(_string(text, 0)[0])
        put(struct.pack("<I", len(values)))
        for key, value in values:
            put(_string(key, 0)[0])
            put(_string(str(value), 0)[0])
    return ENCAPSULATION + b"".join(parts)


def encode_float64_multiarray(msg) -> bytes:
    """Serialized std_msgs/Float64MultiArray with zero padding (as ``encode_diagnostics``).

    rclpy leaves the alignment bytes before the float64 data as they were in memory.
    """
    parts, off = [], 0

    def put(data: bytes, align: int = 4) -> None:
        nonlocal off
        pad, off = _pad(off, align)
        parts.append(pad + data)
        off += len(data)

    put(struct.pack("<I", len(msg.layout.dim)))
    for dim in msg.layout.dim:
        put(_string(dim.label, 0)[0])
        put(struct.pack("<II", dim.size, dim.stride))
    put(struct.pack("<II", msg.layout.data_offset, len(msg.data)))
    put(struct.pack(f"<{len(msg.data)}d", *msg.data), 8)
    return ENCAPSULATION + b"".join(parts)


_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")
_F64X2 = struct.Struct("<2d")
_ACK = struct.Struct("<III4xQQ")  # layout.dim count, data_offset, data count, pad, data[2]


def encode_float64(value: float) -> bytes:
    """Serialized std_msgs/Float64."""
    return ENCAPSULATION + _F64.pack(value)


def encode_ack(t_ns: int, commands: int) -> bytes:
    """Serialized std_msgs/UInt64MultiArray ``[t_ns, commands]`` (no layout): a lockstep ack."""
    return ENCAPSULATION + _ACK.pack(0, 0, 2, t_ns, commands)


def is_little_endian_cdr(data: bytes) -> bool:
    """Whether ``data`` is little-endian CDR (the encoding the decoders here read)."""
    return len(data) >= 4 and data[1] == 1


def _check_le(data: bytes) -> None:
    """ValueError unless ``data`` is little-endian CDR (``is_little_endian_cdr``)."""
    if not is_little_endian_cdr(data):
        raise ValueError("the encapsulation is not little-endian CDR")


def decode_stamp_ns(data: bytes) -> int:
    """Header stamp (ns) of a serialized stamped message (little-endian CDR).

    ValueError when the encapsulation is not little-endian CDR.
    """
    _check_le(data)
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


def decode_float64(data: bytes) -> float:
    """The value of a serialized std_msgs/Float64 (ValueError or struct.error if it is not)."""
    _check_le(data)
    return _F64.unpack_from(data, 4)[0]


def decode_string(data: bytes) -> str:
    """The text of a serialized std_msgs/String (ValueError or struct.error if it is not)."""
    _check_le(data)
    n = _U32.unpack_from(data, 4)[0]
    if n < 1 or len(data) < 8 + n or data[7 + n] != 0:
        raise ValueError(f"a string of {n} bytes does not fit the {len(data)}-byte message")
    return data[8:7 + n].decode("utf-8")


def decode_uint64_array(data: bytes) -> list[int]:
    """The ``data`` of a serialized std_msgs/UInt64MultiArray (its layout skipped).

    ValueError or struct.error if it is not one.
    """
    _check_le(data)
    pos = 4
    (dims,) = _U32.unpack_from(data, pos)
    pos += 4
    for _ in range(dims):  # label (string), size, stride
        pos = _align(pos, 4)
        pos += 4 + _U32.unpack_from(data, pos)[0]
        pos = _align(pos, 4) + 8
    pos = _align(pos, 4) + 4  # data_offset
    (n,) = _U32.unpack_from(data, pos)
    start = _align(pos + 4, 8) if n else pos + 4
    return list(struct.unpack_from(f"<{n}Q", data, start))


def _after_frame_id(data: bytes) -> int:
    """Offset just past a serialized Header's frame_id."""
    return 16 + _U32.unpack_from(data, 12)[0]


def _align(pos: int, n: int) -> int:
    """``pos`` aligned to n bytes (alignment counts from the end of the encapsulation)."""
    return 4 + (pos - 4 + n - 1) // n * n


def decode_first_double(data: bytes) -> float:
    """The first float64 after the Header: FluidPressure, Temperature, Vector3Stamped .x."""
    return _F64.unpack_from(data, _align(_after_frame_id(data), 8))[0]


def decode_first_two_doubles(data: bytes) -> tuple[float, float]:
    """The first two float64 after the Header: a Vector3Stamped's ``(x, y)``."""
    return _F64X2.unpack_from(data, _align(_after_frame_id(data), 8))


def _joint_arrays(data: bytes) -> list[tuple[int, int]]:
    """(count, offset of the first float64) of JointState's position, velocity, effort."""
    pos = _align(_after_frame_id(data), 4)
    names = _U32.unpack_from(data, pos)[0]
    pos += 4
    for _ in range(names):
        pos = _align(pos, 4)
        pos += 4 + _U32.unpack_from(data, pos)[0]
    out = []
    for _ in range(3):
        pos = _align(pos, 4)
        n = _U32.unpack_from(data, pos)[0]
        start = _align(pos + 4, 8) if n else pos + 4
        out.append((n, start))
        pos = start + 8 * n
    return out


def joint_state_end(data: bytes) -> int:
    """Byte length of a serialized sensor_msgs/JointState without trailing padding."""
    n, start = _joint_arrays(data)[-1]
    return start + 8 * n


def decode_joint_velocity(data: bytes) -> float | None:
    """``velocity[0]`` of a serialized sensor_msgs/JointState, None if it has no velocity."""
    n, start = _joint_arrays(data)[1]
    return _F64.unpack_from(data, start)[0] if n else None
