"""The plant's ROS-free model-time pieces, without a ROS graph.

The publish grid, the lockstep gate, the sample join, the WARN that clears, the trim solve
and the zero-padded /diagnostics encoding.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from hypothesis import given
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.runs.cdr import encode_diagnostics
from vce_ros.plant.lockstep import LockstepGate, PublishGrid, RecentWarn, SampleJoin
from vce_ros.runs.outputs import diagnostic_array
from vce_ros.plant.trim import steady_value, trim_fuel_flow


@pytest.mark.parametrize("step, period, first", [
    (0.001, 0.01, [10, 20, 30, 40]),          # 100 Hz at 1 ms: every 10th step
    (0.001, 1 / 300, [4, 7, 10, 14, 17, 20]),  # not a whole number of steps: the step after
    (0.025, 0.01, [1, 2, 3, 4]),               # NR at 25 ms, 100 Hz: every step
])
def test_publish_grid_boundaries(step, period, first):
    grid = PublishGrid(step, period)
    steps, out = 0, []
    for _ in first:
        steps = grid.next_after(steps)
        out.append(steps)
    assert out == first


@given(st.integers(1, 10_000), st.integers(0, 100_000))
def test_grid_stays_on_whole_periods_without_drift(period_steps, start):
    grid = PublishGrid(0.001, period_steps * 0.001)
    nxt = grid.next_after(start)
    assert nxt % period_steps == 0 and start < nxt <= start + period_steps
    assert grid.steps_to_next(start) == nxt - start


def test_gate_waits_for_the_ack_and_its_commands():
    gate = LockstepGate()
    gate.published(0)
    assert not gate.take()
    gate.command()  # a command may come before its ack (another DDS topic)
    assert gate.ack(0, 2) and not gate.take()  # announced two, one in
    gate.command()
    assert gate.take() and gate.exchanges == 1
    gate.published(10_000_000)
    assert not gate.ack(0, 0) and gate.stale_acks == 1  # an ack of an old sample
    assert gate.ack(10_000_000, 0) and not gate.ack(10_000_000, 0)  # a second one is stale
    assert gate.take() and not gate.take()


def test_gate_step_requests_go_without_an_ack():
    gate = LockstepGate()
    gate.published(0)
    gate.step()
    gate.step()
    assert gate.take() and gate.take() and not gate.take()
    assert gate.exchanges == 2 and "the ack of t = 0.000 s" in gate.waiting_for()


def test_sample_join_returns_each_common_stamp_once():
    join = SampleJoin(("nl", "tt4"))
    join.put("nl", 10)
    assert join.ready() is None
    join.put("tt4", 10)
    assert join.ready() == 10 and join.ready() is None
    join.put("tt4", 20)
    assert join.ready() is None  # nl still at 10
    join.put("nl", 20)
    assert join.ready() == 20 and join.repeats == 0
    join.put("nl", 20)  # the plant sends the sample again (its answer was lost)
    assert join.ready() is None
    join.put("tt4", 20)
    assert join.ready() == 20 and join.repeats == 1


def test_sample_join_without_a_dropped_input():
    """A controller that stops reading an input is ready without it (and keeps its count)."""
    join = SampleJoin(("nl", "tt4", "wf"))
    join.put("nl", 0)
    join.put("tt4", 0)
    assert join.ready() is None  # wf missing
    join.put("wf", 0)
    assert join.ready() == 0
    join.drop("wf")
    join.put("nl", 10)
    join.put("tt4", 10)
    assert join.ready() == 10
    join.put("nl", 10)
    join.put("tt4", 10)
    assert join.ready() == 10 and join.repeats == 1


def test_warn_clears_after_a_clean_period():
    warn = RecentWarn(clear_s=10.0)
    assert not warn.update(0, 0.0)
    assert warn.update(1, 5.0) and warn.update(1, 14.9)
    assert not warn.update(1, 15.0)  # 10 s of model time without a new one
    assert warn.update(3, 20.0)


@pytest.fixture(scope="module")
def engine():
    return load_engine()


@pytest.mark.parametrize("target, value", [("thrust", 50_000.0), ("nl", 7_000.0)])
def test_trim_reaches_its_target(engine, target, value):
    cond = Conditions(engine, engine.design_fuel_flow)
    before = copy.deepcopy(cond.u)
    fuel, reason = trim_fuel_flow(engine, cond, target, value)
    assert reason == "" and fuel is not None
    assert np.array_equal(cond.u, before, equal_nan=True)  # the held commands are not touched
    assert steady_value(engine, cond, target, fuel) == pytest.approx(value, rel=1e-6)
    cond.set("fuel_flow", fuel)
    rec = Simulation(engine, "nr", None, cond).record()
    got = rec["thrust_n"] if target == "thrust" else rec["nl_rpm"]
    assert got == pytest.approx(value, rel=1e-6)


@pytest.mark.parametrize("target, value, words", [
    ("thrust", 500_000.0, "no steady state with thrust 500000 N"),
    ("fuel_flow", 50.0, "outside the command range"),
])
def test_trim_out_of_reach_is_refused(engine, target, value, words):
    fuel, reason = trim_fuel_flow(engine, Conditions(engine, 1.2), target, value)
    assert fuel is None and words in reason


def test_diagnostics_encoding_is_rclpys_with_zero_padding():
    statuses = (("vce_plant: loop", 1, "m", [("k", "v"), ("key", "vv")]), ("b", 0, "", []))
    msg = diagnostic_array(3, 5, statuses, hardware_id="left/vce_plant")
    data = encode_diagnostics(3, 5, msg.header.frame_id, [
        (name, level, text, "left/vce_plant", kv) for name, level, text, kv in statuses])
    assert deserialize_message(data, DiagnosticArray) == msg
    assert len(data) == len(serialize_message(msg))
    level_at = data.index(b"vce_plant: loop") - 4 - 4  # level byte, 3 padding, length
    assert data[level_at:level_at + 4] == b"\x01\x00\x00\x00"
