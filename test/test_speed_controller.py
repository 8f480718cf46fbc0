"""vce_speed_controller closes the loop with vce_plant over DDS (two processes, sim clock).

The plant runs the improved model on a simulated /clock at 2x real time and records its run;
the controller runs on that clock (use_sim_time). A 10 % of design nL demand step (7200 ->
8000 rpm) must settle within 2 % (of the step) in under 5 s of model time, without
overshooting the Tt4 limit. The figures are taken from the plant's own run file.

The controller reads the plant's sensed/ topics by default and the true ones with
``inputs:=truth``: with a speed pick-up quantised to 500 rpm, the nL it closes the loop at is a
multiple of 500 rpm only when it reads the sensed topic.
"""
from __future__ import annotations

import re
import time
import signal

import pytest
from geometry_msgs.msg import Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, Temperature
from std_msgs.msg import Float64, String, UInt64MultiArray

from ros_helpers import Listener, bag_series, domain, start, stop
from vce_ros.control.law import ControlConfig, step_metrics

DOMAIN_ID = domain(72)
INPUTS_DOMAIN = domain(73)
REPEAT_DOMAIN = domain(75)  # 74 is test_replay's
SPEED_QUANTUM_RPM = 500.0
NS = "/vce"
RTF = 2.0
START_RPM, TARGET_RPM = 7200.0, 8000.0


@pytest.fixture
def loop(tmp_path):
    record = tmp_path / "closed_loop.mcap"
    plant = start(tmp_path, "plant", "vce_plant", DOMAIN_ID, params=(
        "solver:=improved", "clock:=sim", f"real_time_factor:={RTF}", "publish_rate:=40.0",
        "initial_fuel_flow:=1.3365", 'published_stations:=["4"]', f"record:={record}"))
    ctl = start(tmp_path, "controller", "vce_speed_controller", DOMAIN_ID, params=(
        "use_sim_time:=true", f"nl_demand_rpm:={START_RPM}", "rate_hz:=100.0"))
    lis = Listener(DOMAIN_ID, {"/clock": Clock, f"{NS}/rotor/low_speed": JointState,
                               f"{NS}/controller/active": String},
                   publish={f"{NS}/cmd/nl_demand": Float64})
    try:
        yield plant, ctl, lis, record
    finally:
        lis.close()
        stop(ctl)
        stop(plant)


def test_closed_loop_follows_10_percent_nl_step(loop):
    plant, ctl, lis, record = loop
    procs = (plant, ctl)
    pub = lis.pubs[f"{NS}/cmd/nl_demand"]
    lis.spin_until(lambda: lis.clock_s() > 0 and pub.get_subscription_count() > 0, 60.0,
                   "plant clock and controller", procs)
    lis.spin_until(lambda: "closing the loop" in ctl.log_path.read_text(), 30.0,
                   "controller start", procs)
    t_hold = lis.clock_s() + 2.0
    lis.spin_until(lambda: lis.clock_s() >= t_hold, 30.0, "2 s at the start demand", procs)
    t_step = lis.clock_s()  # the demand reaches the controller at or after this model time
    pub.publish(Float64(data=TARGET_RPM))
    lis.spin_until(lambda: lis.clock_s() >= t_step + 6.0, 30.0, "6 s after the step", procs)
    stop(ctl)
    stop(plant, signal.SIGINT)
    assert plant.returncode == 0, plant.log_path.read_text()[-2000:]
    for p in procs:
        assert "Traceback" not in p.log_path.read_text(), p.log_path.read_text()[-3000:]

    s = bag_series(record, ("rotor/low_speed", "stations/s4/total_temperature",
                            "cmd/fuel_flow"))
    t_nl, nl = s["rotor/low_speed"]
    assert len(s["cmd/fuel_flow"][0]) > 100  # the controller drove the plant
    before = [v for t, v in zip(t_nl, nl) if t_step - 1.0 <= t < t_step]
    assert all(abs(v - START_RPM) < 0.02 * (TARGET_RPM - START_RPM) for v in before), \
        "not settled at the start demand"
    after = [(t - t_step, v) for t, v in zip(t_nl, nl) if t >= t_step]
    m = step_metrics([a for a, _ in after], [b for _, b in after], START_RPM, TARGET_RPM)
    t_tt, tt4 = s["stations/s4/total_temperature"]
    tt4_max = max(v for t, v in zip(t_tt, tt4) if t >= t_step - 1.0)
    print(f"closed loop over DDS: overshoot {m['overshoot_pct']:.2f} %, 2 % settling "
          f"{m['settling_time_s']:.3f} s, max Tt4 {tt4_max:.1f} K")
    assert m["settling_time_s"] < 5.0, m
    assert m["overshoot_pct"] < 5.0, m
    assert tt4_max < ControlConfig().tt4_limit_k
    assert after[-1][0] > 5.0


def _closing_nl_rpm(tmp_path, name, params, procs):
    """Start a controller, wait for its "closing the loop at nL X rpm" line, stop it; X."""
    ctl = start(tmp_path, name, "vce_speed_controller", INPUTS_DOMAIN,
                params=("use_sim_time:=true", *params))
    lis = Listener(INPUTS_DOMAIN, {"/clock": Clock})
    try:
        lis.spin_until(lambda: "closing the loop" in ctl.log_path.read_text(), 60.0,
                       f"{name}: closing the loop", (*procs, ctl))
    finally:
        lis.close()
        stop(ctl)
    text = ctl.log_path.read_text()
    assert ctl.returncode == 0, text[-2000:]
    return float(re.search(r"closing the loop at nL ([0-9.]+) rpm", text).group(1)), text


def test_controller_reads_sensed_topics_unless_told_truth(tmp_path):
    devices = tmp_path / "devices.yaml"
    devices.write_text(f"sensors:\n  speed:\n    quantum: {SPEED_QUANTUM_RPM}\n")
    plant = start(tmp_path, "plant", "vce_plant", INPUTS_DOMAIN, params=(
        "solver:=improved", "clock:=sim", "real_time_factor:=1.0",
        "initial_fuel_flow:=1.3365", 'published_stations:=["4"]', f"devices_file:={devices}"))
    try:
        sensed, text = _closing_nl_rpm(tmp_path, "sensed", (), (plant,))
        true, _ = _closing_nl_rpm(tmp_path, "true", ("inputs:=truth",), (plant,))
    finally:
        stop(plant)
    assert "/vce/sensed/rotor/low_speed" in text
    assert sensed % SPEED_QUANTUM_RPM == 0.0, sensed
    assert true % SPEED_QUANTUM_RPM > 1.0 and abs(true - sensed) <= SPEED_QUANTUM_RPM, true


def test_unknown_inputs_value_is_refused(tmp_path):
    ctl = start(tmp_path, "bad", "vce_speed_controller", INPUTS_DOMAIN, params=("inputs:=raw",))
    try:
        code = ctl.wait(timeout=60)
    finally:
        stop(ctl)
    text = ctl.log_path.read_text()
    assert code == 2, text[-2000:]
    assert "inputs 'raw' unknown; allowed: sensed, truth" in text and "Traceback" not in text


@pytest.mark.parametrize("executor", ["events", "single"])
def test_an_idle_lockstep_controller_ends_on_the_first_sigterm(tmp_path, executor):
    """No timer and no plant: nothing wakes its executor but the signal (it used to hang)."""
    for i in range(4):
        ctl = start(tmp_path, f"idle_{executor}_{i}", "vce_speed_controller", INPUTS_DOMAIN,
                    params=("sync:=lockstep", f"executor:={executor}"))
        try:
            deadline = time.monotonic() + 60.0
            while "speed controller at" not in ctl.log_path.read_text():
                assert ctl.poll() is None and time.monotonic() < deadline, \
                    ctl.log_path.read_text()
                time.sleep(0.05)
            time.sleep(0.1 * i)
            ctl.send_signal(signal.SIGTERM)
            assert ctl.wait(timeout=10.0) == 0, ctl.log_path.read_text()
        finally:
            stop(ctl)


SENSED_INPUTS = {f"{NS}/sensed/rotor/low_speed": JointState,
                 f"{NS}/sensed/stations/s4/total_temperature": Temperature,
                 f"{NS}/sensed/fuel_flow": Vector3Stamped}


def _sample(lis, t_ns):
    """Publish a plant sample of the controller's three inputs stamped t_ns."""
    for topic, kind in SENSED_INPUTS.items():
        msg = kind()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        if kind is JointState:
            msg.name, msg.velocity = ["low_shaft"], [800.0]  # rad/s, about 7640 rpm
        elif kind is Temperature:
            msg.temperature = 1100.0
        else:
            msg.vector.x = 1.3
        lis.pubs[topic].publish(msg)


def test_a_lockstep_controller_answers_a_sample_sent_again(tmp_path):
    """A sample sent again is answered again with the same command and ack; an older one not.

    The plant sends a sample again when it has no whole answer (its subscriptions matched
    the controller's publishers after the answer went out).
    """
    ctl = start(tmp_path, "repeat", "vce_speed_controller", REPEAT_DOMAIN,
                params=("sync:=lockstep", "nl_demand_rpm:=8000.0"))
    acks, cmds = f"{NS}/lockstep/ack", f"{NS}/cmd/fuel_flow"
    lis = Listener(REPEAT_DOMAIN, {acks: UInt64MultiArray, cmds: Float64},
                   publish=SENSED_INPUTS, keep=(acks, cmds))
    try:
        lis.spin_until(lambda: all(p.get_subscription_count() for p in lis.pubs.values())
                       and lis.node.count_publishers(acks) and lis.node.count_publishers(cmds),
                       60.0, "the controller's topics", (ctl,))
        answers = []
        for t_ns in (0, 0, 10_000_000, 10_000_000):
            _sample(lis, t_ns)
            n = len(lis.all[acks]) + 1
            lis.spin_until(lambda: len(lis.all[acks]) >= n, 20.0, f"the ack of {t_ns}", (ctl,))
            answers.append(list(lis.all[acks][-1].data))
        assert answers == [[0, 0], [0, 0], [10_000_000, 1], [10_000_000, 1]]
        lis.spin_until(lambda: len(lis.all[cmds]) >= 2, 5.0, "two commands", (ctl,))
        first, again = (m.data for m in lis.all[cmds])
        assert again == first and 0.0 < first < 10.0  # the same command, not a second period
        _sample(lis, 0)  # older than the last answered: no answer
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            lis.exe.spin_once(timeout_sec=0.05)
        assert len(lis.all[acks]) == 4 and len(lis.all[cmds]) == 2
    finally:
        lis.close()
        stop(ctl)
    assert "answering it again" in ctl.log_path.read_text()
