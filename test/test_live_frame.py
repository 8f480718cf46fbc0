"""``~/live_frame``: a sample's messages in one UInt8MultiArray, split back into the same bytes.

Read back with rclpy's own deserializer (an independent reader of the CDR), and the payloads
decoded as the messages the plant publishes.
"""
import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8MultiArray

from vce_ros.runs import live_frame
from vce_ros.runs.sample_frame import RECORD_HEAD, SampleFrame


def _messages():
    thrust = WrenchStamped()
    thrust.header.stamp.sec, thrust.header.stamp.nanosec = 3, 250_000_000
    thrust.wrench.force.x = 71_234.5
    speed = JointState(name=["low_spool"], velocity=[912.25])
    speed.header.stamp.sec = 3
    return {"/vce/thrust": thrust, "/vce/rotor/low_speed": speed}


def _frame_bytes(messages):
    """A frame buffer as the plant's: each payload after a record head's room."""
    buffer, starts, ends = b"", [], []
    for msg in messages.values():
        buffer += bytes(RECORD_HEAD)
        starts.append(len(buffer))
        buffer += serialize_message(msg)
        ends.append(len(buffer))
    return buffer, starts, ends


def test_a_frame_splits_into_the_payloads_it_carries():
    messages = _messages()
    buffer, starts, ends = _frame_bytes(messages)
    data = live_frame.encode(live_frame.layout_header(list(messages), starts, ends), buffer)
    array = deserialize_message(data, UInt8MultiArray)  # rclpy reads it as the type it says
    assert array.layout.dim == [] and array.layout.data_offset == 0
    assert bytes(array.data).endswith(buffer)
    reader = live_frame.FrameReader()
    for _ in range(2):  # the second time from the reader's cache of layouts
        split = reader.messages(data)
        assert [t for t, _ in split] == list(messages)
        thrust = deserialize_message(bytes(split[0][1]), WrenchStamped)
        speed = deserialize_message(bytes(split[1][1]), JointState)
        assert thrust.wrench.force.x == 71_234.5 and thrust.header.stamp.nanosec == 250_000_000
        assert speed.velocity.tolist() == [912.25] and speed.name == ["low_spool"]


def test_a_sample_frame_of_the_plant_round_trips():
    template = serialize_message(_messages()["/vce/thrust"])
    frame = SampleFrame([("thrust", template, [], True), ("again", template, [], True)])
    frame.fill(np.array([], dtype=float), 7, 5)
    data = live_frame.encode(live_frame.layout_header(["/a", "/b"], frame.starts, frame.ends),
                             frame.buffer.tobytes())
    split = live_frame.FrameReader().messages(data)
    assert [bytes(p) for _, p in split] == [frame.payload(0), frame.payload(1)]
    stamp = deserialize_message(bytes(split[1][1]), WrenchStamped).header.stamp
    assert (stamp.sec, stamp.nanosec) == (7, 5)


@pytest.mark.parametrize("data", [b"", b"\x00\x00\x00\x00" + bytes(20), b"\x00\x01\x00\x00"
                                  + bytes(8) + b"\x10\x00\x00\x00"])
def test_a_malformed_frame_is_refused(data):
    with pytest.raises(ValueError):
        live_frame.FrameReader().messages(data)


@pytest.mark.parametrize("header", [b"[1]", b'[["/a", 4, 2]]', b'{"a": 1}', b"[[1, 2]]"])
def test_a_header_that_is_no_layout_is_refused(header):
    data = live_frame.encode(len(header).to_bytes(4, "little") + header, bytes(8))
    with pytest.raises(ValueError, match="header"):
        live_frame.FrameReader().messages(data)


def test_a_frame_shorter_than_its_layout_is_refused():
    messages = _messages()
    buffer, starts, ends = _frame_bytes(messages)
    data = live_frame.encode(live_frame.layout_header(list(messages), starts, ends), buffer)
    with pytest.raises(ValueError, match="shorter"):
        live_frame.FrameReader().messages(data[:-3])
