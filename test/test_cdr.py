"""The plant's direct CDR encoding against rclpy's serializer, message by message."""
import math
import struct

import numpy as np
import pytest
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from std_msgs.msg import Float64, String, UInt64MultiArray

from rosgraph_msgs.msg import Clock

from vce_ros.runs.cdr import (StampedEncoder, decode_first_double, decode_float64,
                               decode_joint_velocity, decode_stamp_ns, decode_string,
                               decode_uint64_array, encode_ack, encode_clock, encode_float64,
                               encode_string, joint_state_end, stamp_bytes)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.runs.cdr import encode_float64_multiarray
from vce_ros.devices.device_set import DeviceValues
from vce_ros.runs.outputs import OutputMessages, health_message
from vce_ros.runs.runlog import message_class

SEC, NSEC = 1234, 567_890_123


def _stamped(kind, frame="vce"):
    m = kind()
    m.header.stamp.sec, m.header.stamp.nanosec = SEC, NSEC
    m.header.frame_id = frame
    return m


def _same_layout(ours, ref_msg):
    """Same length as rclpy's bytes and decodes (with rclpy) to the same message.

    rclpy leaves its alignment padding uninitialised, so bytes are not compared one to one.
    """
    ref = serialize_message(ref_msg)
    assert len(ours) == len(ref)
    assert deserialize_message(ours, type(ref_msg)) == ref_msg


@pytest.mark.parametrize("frame", ["vce", "", "a_longer_frame", "abcde"])
def test_scalar_and_vector_layouts_match_rclpy(frame):
    stamp = stamp_bytes(SEC, NSEC)
    m = _stamped(FluidPressure, frame)
    m.fluid_pressure = 101325.5
    _same_layout(StampedEncoder(frame, 2).encode(stamp, 101325.5, 0.0), m)
    t = _stamped(Temperature, frame)
    t.temperature = -12.25
    _same_layout(StampedEncoder(frame, 2).encode(stamp, -12.25, 0.0), t)
    v = _stamped(Vector3Stamped, frame)
    v.vector.x, v.vector.y, v.vector.z = 1.5, -2.0, 3e5
    _same_layout(StampedEncoder(frame, 3).encode(stamp, 1.5, -2.0, 3e5), v)
    w = _stamped(WrenchStamped, frame)
    w.wrench.force.x = 7.0e4
    _same_layout(StampedEncoder(frame, 6).encode(stamp, 7.0e4, 0, 0, 0, 0, 0), w)
    assert encode_string("double_bypass") == serialize_message(String(data="double_bypass"))
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = SEC, NSEC
    assert encode_clock(SEC, NSEC) == serialize_message(clock)


def test_joint_state_decodes_to_the_same_message():
    data = StampedEncoder("vce", 1, ("low_shaft",)).encode(stamp_bytes(SEC, NSEC), 837.758)
    assert joint_state_end(data) == len(data)  # nothing past its fields
    msg = deserialize_message(data, JointState)
    assert msg.header.stamp.sec == SEC and msg.header.stamp.nanosec == NSEC
    assert msg.header.frame_id == "vce" and list(msg.name) == ["low_shaft"]
    assert list(msg.velocity) == [837.758] and len(msg.position) == 0 and len(msg.effort) == 0
    ref = _stamped(JointState)
    ref.name, ref.velocity = ["low_shaft"], [837.758]
    assert msg == ref
    # rclpy appends padding after empty sequences (which strict readers reject); ours ends
    # with the last field: header 16, name 4+4+10 (+2), position 4, velocity 4 (+4) + 8,
    # effort 4
    assert len(data) == 4 + 60


SCALAR_KEYS = {"sfc": "sfc_kg_per_n_h", "fuel_flow": "fuel_flow_kg_s", "air_flow": "w2_kg_s"}


def test_every_output_of_a_record_decodes_to_its_value():
    engine = load_engine()
    point = Simulation(engine, "nr").point()
    rec = point.record  # built by operating_point_record, apart from the encoder's reads
    out = OutputMessages()
    types = out.topics()
    for topic, data in out.frame(point, SEC, NSEC, "double_bypass").messages():
        kind = types[topic]
        msg = deserialize_message(data, message_class(
            f"{kind.__module__.split('.')[0]}/msg/{kind.__name__}"))
        label = topic.split("/")[1][1:] if topic.startswith("stations/") else None
        if topic.endswith("total_pressure"):
            assert msg.fluid_pressure == rec["stations"][label]["pt_pa"]
        elif topic.endswith("static_pressure"):
            assert msg.fluid_pressure == rec["stations"][label]["ps_pa"]
        elif topic.endswith("total_temperature"):
            assert msg.temperature == pytest.approx(rec["stations"][label]["tt_k"] - 273.15,
                                                    rel=1e-15)
        elif topic.startswith("rotor/"):
            key = "nl_rpm" if topic == "rotor/low_speed" else "nh_rpm"
            assert msg.velocity[0] == pytest.approx(rec[key] * math.pi / 30.0, rel=1e-15)
        elif topic == "thrust":
            assert msg.wrench.force.x == rec["thrust_n"]
        elif topic in SCALAR_KEYS:
            assert msg.vector.x == rec[SCALAR_KEYS[topic]]
        elif topic.startswith("components/"):
            p = rec["components"][topic.split("/")[1]]
            assert (msg.vector.x, msg.vector.y, msg.vector.z) == (p["wc_kg_s"], p["pr"],
                                                                  p["nc_rpm"])
        elif topic == "mode":
            assert msg.data == "double_bypass"
        else:
            assert topic == "health" and list(msg.data) == list(rec["health"].values())


def test_a_frame_follows_health_and_sensed_values_and_dropouts_change_its_layout():
    """A frame is filled in place while its layout holds.

    The health deltas and the sensed values written are the ones given; a sensed topic left
    out (a dropout) is a new layout.
    """
    engine = load_engine()
    sim = Simulation(engine, "nr")
    out = OutputMessages(["4"])
    sensed = ("stations/s4/total_temperature", "rotor/low_speed")

    def devices(tt4_k, nl_rpm):
        return DeviceValues(("fuel_flow",), np.array([1.3, 1.4]), sensed,
                            np.array([tt4_k, nl_rpm]))

    frames = []
    for k, delta in enumerate((-0.01, -0.02)):
        health = engine.health.copy()
        health[0, 0] = delta
        sim.set_health(health)
        frame = out.frame(sim.point(), SEC, NSEC, "double_bypass",
                          devices(1500.0 + k, 8000.0 + k))
        frames.append(frame)
        got = dict(frame.messages())
        assert got["health"] == encode_float64_multiarray(health_message(health.flat))
        temp = deserialize_message(got["sensed/stations/s4/total_temperature"], Temperature)
        assert temp.temperature == pytest.approx(1500.0 + k - 273.15, rel=1e-15)
        speed = deserialize_message(got["sensed/rotor/low_speed"], JointState)
        assert speed.velocity[0] == pytest.approx((8000.0 + k) * math.pi / 30.0, rel=1e-15)
        assert deserialize_message(got["actuators/fuel_flow"], Vector3Stamped).vector.y == 1.4
    assert frames[0] is frames[1]  # the same layout, written again
    dropped = out.frame(sim.point(), SEC, NSEC, "double_bypass",
                        DeviceValues(("fuel_flow",), np.array([1.3, 1.4]),
                                     ("rotor/low_speed",), np.array([8000.0])))
    assert dropped is not frames[0]
    assert "sensed/stations/s4/total_temperature" not in dropped.topics


def test_health_array_decodes_to_the_same_message_with_zero_padding():
    from std_msgs.msg import Float64MultiArray
    from vce_ros.runs.cdr import encode_float64_multiarray
    from vce_ros.runs.outputs import health_message
    msg = health_message([-0.01 * i for i in range(10)])
    data = encode_float64_multiarray(msg)
    back = deserialize_message(data, Float64MultiArray)
    assert list(back.data) == list(msg.data) and back.layout == msg.layout
    assert len(data) == len(serialize_message(msg))
    # the 4 alignment bytes before the float64 data are zero
    assert data[-8 * len(msg.data) - 4:-8 * len(msg.data)] == b"\0" * 4


@pytest.mark.parametrize("frame", ["vce", "", "abcde"])
@pytest.mark.parametrize("names", [(), ("low_shaft",), ("a", "bc", "def")])
@pytest.mark.parametrize("positions", [(), (1.5,), (1.5, -2.0, 3.0)])
def test_controller_decoders_read_rclpy_messages(frame, names, positions):
    joint = _stamped(JointState, frame)
    joint.name, joint.position = list(names), list(positions)
    joint.velocity = [837.758, 1.0][:len(names) or 1]
    data = serialize_message(joint)
    assert decode_stamp_ns(data) == SEC * 1_000_000_000 + NSEC
    assert decode_joint_velocity(data) == 837.758
    end = joint_state_end(data)  # past the last field: rclpy may leave unused bytes after it
    assert end <= len(data) and end % 4 == 0
    assert deserialize_message(data[:end], JointState) == joint
    joint.velocity = []
    assert decode_joint_velocity(serialize_message(joint)) is None
    t = _stamped(Temperature, frame)
    t.temperature, t.variance = -12.25, 3.0
    assert decode_first_double(serialize_message(t)) == -12.25
    v = _stamped(Vector3Stamped, frame)
    v.vector.x, v.vector.y = 1.3365, 9.0
    assert decode_first_double(serialize_message(v)) == 1.3365


def test_controller_encoders_decode_with_rclpy():
    assert deserialize_message(encode_float64(1.3365), Float64).data == 1.3365
    ack = deserialize_message(encode_ack(2**63 + 5, 1), UInt64MultiArray)
    assert list(ack.data) == [2**63 + 5, 1] and len(ack.layout.dim) == 0
    assert ack.layout.data_offset == 0


def test_controller_decoders_refuse_what_they_cannot_read():
    """A big-endian encapsulation or a cut message is an error, never a wrong value."""
    data = bytearray(serialize_message(_stamped(Temperature, "vce")))
    with pytest.raises(ValueError, match="little-endian"):
        decode_stamp_ns(bytes([0, 0]) + bytes(data[2:]))
    with pytest.raises(ValueError, match="little-endian"):
        decode_stamp_ns(b"\0\1")
    with pytest.raises(struct.error):
        decode_first_double(bytes(data[:20]))


@pytest.mark.parametrize("value", [0.0, -1.5, 1e300, math.inf, math.nan])
def test_float64_reads_what_rclpy_writes(value):
    got = decode_float64(serialize_message(Float64(data=value)))
    assert got == value or (math.isnan(got) and math.isnan(value))


@pytest.mark.parametrize("text", ["", "double_bypass", "Tt4 \u00b0C \u2264 1900"])
def test_string_reads_what_rclpy_writes(text):
    assert decode_string(serialize_message(String(data=text))) == text


def test_uint64_array_reads_what_rclpy_writes_with_or_without_a_layout():
    from std_msgs.msg import MultiArrayDimension
    plain = UInt64MultiArray(data=[7, 2**64 - 1])
    assert decode_uint64_array(serialize_message(plain)) == [7, 2**64 - 1]
    assert decode_uint64_array(encode_ack(123_000_000, 1)) == [123_000_000, 1]
    laid = UInt64MultiArray(data=[5, 6, 7])
    laid.layout.dim = [MultiArrayDimension(label="abc", size=3, stride=3),
                       MultiArrayDimension(label="", size=1, stride=1)]
    laid.layout.data_offset = 2
    assert decode_uint64_array(serialize_message(laid)) == [5, 6, 7]
    assert decode_uint64_array(serialize_message(UInt64MultiArray())) == []


@pytest.mark.parametrize("decode, data", [
    (decode_float64, b"\x00\x00\x00\x00" + bytes(8)),  # big-endian CDR
    (decode_float64, b"\x00\x01\x00\x00\x01"),  # truncated
    (decode_string, b"\x00\x01\x00\x00" + struct.pack("<I", 50) + b"abc\x00"),
    (decode_string, b""),
    (decode_uint64_array, b"\x00\x01\x00\x00" + struct.pack("<III", 0, 0, 9)),
])
def test_what_is_not_such_a_message_raises_a_decode_error(decode, data):
    with pytest.raises((ValueError, struct.error)):
        decode(data)
