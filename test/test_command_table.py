"""Command tables from run files: CDR decoding, sample-and-hold, the step cursor (no ROS graph)."""
from __future__ import annotations

import pytest
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64, String

from vce_ros.runs.command_table import CommandTable, StepCursor, command_of_topic, decode_cdr


def test_decode_cdr_matches_rclpy_serialization():
    assert decode_cdr("std_msgs/msg/Float64", serialize_message(Float64(data=1.234))) == 1.234
    raw = serialize_message(String(data="single_bypass"))
    assert decode_cdr("std_msgs/msg/String", raw) == "single_bypass"
    with pytest.raises(ValueError):
        decode_cdr("std_msgs/msg/Int8", raw)


def test_command_of_topic():
    assert command_of_topic("/vce/cmd/fuel_flow") == "fuel_flow"
    assert command_of_topic("/vce/cmd/mode", "/vce") == "mode"
    assert command_of_topic("/other/cmd/mode", "/vce") is None
    assert command_of_topic("/vce/cmd/nl_demand") is None
    assert command_of_topic("/vce/fuel_flow") is None


def _table():
    return CommandTable(times={"fuel_flow": [0.0, 1.0, 1.0105], "mode": [0.5]},
                        values={"fuel_flow": [1.5, 1.2, 1.0], "mode": ["single_bypass"]})


def test_sample_and_hold():
    t = _table()
    assert t.value_at("fuel_flow", -1.0, "x") == "x"
    assert t.value_at("fuel_flow", 0.99) == 1.5
    assert t.value_at("fuel_flow", 1.0) == 1.2
    assert t.value_at("fuel_flow", 5.0) == 1.0
    assert t.value_at("nozzle_area", 5.0) is None
    assert t.commands == ("fuel_flow", "mode") and t.duration_s == 1.0105


def test_step_cursor_applies_each_command_from_the_step_at_or_after_its_time():
    cur = StepCursor(_table(), 0.001)
    assert [(n, v) for n, v, _ in cur.due(0)] == [("fuel_flow", 1.5)]
    assert cur.next_step() == 500
    assert cur.due(499) == []
    assert [n for n, _, _ in cur.due(500)] == ["mode"]
    assert [v for _, v, _ in cur.due(1000)] == [1.2]
    assert cur.next_step() == 1011  # 1.0105 s is not on a step: the next step
    assert [v for _, v, _ in cur.due(5000)] == [1.0] and cur.finished
    assert cur.next_step() is None
