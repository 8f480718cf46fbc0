"""vce_plant's actuators, sensors, command policy and watchdog, as a real process over DDS.

One improved plant on clock sim at 2x real time, publishing at 100 Hz, with the default devices, except that the
thermocouples are noise-free and unquantised (a ``devices_file`` of two lines) so that
their lag reads off the topics; it records, and a ``commands_from`` re-run of the record
must give the same sensed values (seeded noise included) wherever both sampled.
"""
from __future__ import annotations

import math
import re

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Temperature
from std_msgs.msg import Float64

from ros_helpers import Listener, bag_series, domain, running_plant, start, stop
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.steady import command_limits

DOMAIN_ID = domain(46)
NS = "/vce"
NODE = f"{NS}/vce_plant"
ENGINE = load_engine()
A8 = ENGINE.prm.a8_design
A8_LOW, A8_HIGH, _ = command_limits(ENGINE)["nozzle_area"]
WF = ENGINE.design_fuel_flow
TT4, TT4_SENSED = f"{NS}/stations/s4/total_temperature", f"{NS}/sensed/stations/s4/total_temperature"
ACT_A8, ACT_WF = f"{NS}/actuators/nozzle_area", f"{NS}/actuators/fuel_flow"
KEEP = (TT4, TT4_SENSED, ACT_A8, ACT_WF)
SAMPLE_S = 0.01  # the packaged sensor sample period
COMMON = ("solver:=improved", "clock:=sim", 'published_stations:=["4", "6"]')
MARKS = {}  # model times shared by the tests (the end of the re-run's comparison window)


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("devices")
    devices = tmp / "devices.yaml"
    devices.write_text("sensors:\n  temperature:\n    noise_std: 0.0\n    quantum: 0.0\n")
    record = tmp / "devices.mcap"
    proc = start(tmp, "plant", "vce_plant", DOMAIN_ID, params=COMMON + (
        "real_time_factor:=2.0", "publish_rate:=100.0", "diagnostics_period:=0.2",
        f"devices_file:={devices}", f"record:={record}"))
    lis = Listener(DOMAIN_ID, {"/clock": Clock, "/diagnostics": DiagnosticArray,
                               TT4: Temperature, TT4_SENSED: Temperature,
                               ACT_A8: Vector3Stamped, ACT_WF: Vector3Stamped},
                   publish={f"{NS}/cmd/fuel_flow": Float64, f"{NS}/cmd/nozzle_area": Float64},
                   name="devices_probe", keep=KEEP)
    proc.record, proc.devices, proc.lis, proc.tmp = record, devices, lis, tmp
    with running_plant(proc, lis):
        yield proc


def _send(plant, cmd, value):
    plant.lis.pubs[f"{NS}/cmd/{cmd}"].publish(Float64(data=float(value)))


def _wait(plant, dt, what="model time"):
    plant.lis.wait_model_s(dt, (plant,), what)


def _commands(plant):
    msg = plant.lis.last["/diagnostics"]
    status = next(s for s in msg.status if s.name.endswith(": commands"))
    return status.level[0] if isinstance(status.level, bytes) else status.level, {
        kv.key: kv.value for kv in status.values}


def _actuator_after(plant, dt):
    """The fuel actuator's first sample stamped dt s of model time after the latest /diagnostics.

    From the plant's own stamps: a test process starved of the CPU reads the kept samples in
    turn, so its latest one can be older than its newest /clock.
    """
    lis = plant.lis
    due_s = _stamp(lis.last["/diagnostics"]) + dt
    lis.spin_until(lambda: _stamp(lis.last[ACT_WF]) >= due_s, 60.0,
                   f"a fuel actuator sample {dt:g} s after the diagnostics", (plant,))
    return lis.last[ACT_WF]


def _wait_commands(plant, pred, what):
    plant.lis.spin_until(lambda: "/diagnostics" in plant.lis.last and pred(_commands(plant)[1]),
                         30.0, what, (plant,))


def test_actuator_rate_limit_and_thermocouple_lag_seen_on_the_topics(plant):
    lis = plant.lis
    _wait(plant, 0.5)
    for kept in lis.all.values():
        kept.clear()
    _send(plant, "nozzle_area", 0.9 * A8)
    _send(plant, "fuel_flow", 1.3)
    _wait(plant, 5.0, "5 s after the commands")
    a8 = [(_stamp(m), m.vector.x, m.vector.y) for m in lis.all[ACT_A8]]
    moving = [(t, x) for t, x, d in a8 if d == pytest.approx(0.9 * A8) and 0.9 * A8 < x < A8]
    assert len(moving) >= 5
    rate = (A8_HIGH - A8_LOW) / 2.0  # m^2/s: the whole range in full_travel_s 2 s
    for (t0, x0), (t1, x1) in zip(moving, moving[1:]):
        assert (x0 - x1) / (t1 - t0) == pytest.approx(rate, rel=1e-6)
    assert a8[-1][1] == pytest.approx(0.9 * A8, rel=1e-12)  # settled on the demand
    # thermocouple: once the true Tt4 has settled the sensed error decays as exp(-t / 1 s)
    t_cmd = next(_stamp(m) for m in lis.all[ACT_WF] if m.vector.y == pytest.approx(1.3))
    true = {_stamp(m): m.temperature for m in lis.all[TT4]}
    sensed = {_stamp(m): m.temperature for m in lis.all[TT4_SENSED]}
    shared = sorted(set(true) & set(sensed))
    t2 = min(shared, key=lambda t: abs(t - (t_cmd + 2.5)))
    t3 = min(shared, key=lambda t: abs(t - (t2 + 1.0)))
    ratio = (sensed[t3] - true[t3]) / (sensed[t2] - true[t2])
    assert sensed[t2] - true[t2] > 2.0  # still above: the lag is seen
    assert ratio == pytest.approx(math.exp(-(t3 - t2)), rel=0.15)
    _send(plant, "nozzle_area", A8)
    _send(plant, "fuel_flow", WF)
    _wait(plant, 3.0)
    MARKS["end_s"] = lis.clock_s()  # commands after this are saturated, watchdog-made


def test_saturate_clamps_and_counts_reject_refuses(plant):
    lis = plant.lis
    assert lis.set_parameter(NODE, "command_policy", "saturate").successful
    _send(plant, "fuel_flow", 99.0)
    _wait_commands(plant, lambda kv: kv["fuel_flow_saturated"] == "1", "a saturation")
    level, kv = _commands(plant)
    high = command_limits(ENGINE)["fuel_flow"][1]
    assert kv["fuel_flow_held"] == f"{high}" and kv["fuel_flow_rejected"] == "0"
    assert "clamped to 1.8 kg/s" in kv["fuel_flow_last_saturation"] and level == 1
    assert _actuator_after(plant, 0.5).vector.y == high
    assert lis.set_parameter(NODE, "command_policy", "reject").successful
    _send(plant, "fuel_flow", 99.0)
    _wait_commands(plant, lambda kv: kv["fuel_flow_rejected"] == "1", "a rejection")
    kv = _commands(plant)[1]
    assert kv["fuel_flow_held"] == f"{high}" and kv["fuel_flow_saturated"] == "1"
    assert kv["command_policy"] == "reject"
    _send(plant, "fuel_flow", WF)
    _wait(plant, 2.0)


def test_an_undeclared_parameter_is_refused_by_name_with_the_nearest(plant):
    """Not rclpy's "Invalid access to undeclared parameter(s): []": the name and a guess."""
    result = plant.lis.set_parameter(NODE, "comand_policy", "saturate")
    assert not result.successful
    assert "'comand_policy'" in result.reason and "'command_policy'" in result.reason, result.reason
    assert _commands(plant)[1]["command_policy"] == "reject"  # nothing changed


def test_watchdog_goes_to_safe_fuel_reports_once_and_clears(plant):
    lis = plant.lis
    for name, value in (("safe_fuel_flow", 1.2), ("watchdog_action", "safe_fuel"),
                        ("command_timeout_s", 0.5)):
        assert lis.set_parameter(NODE, name, value).successful, name
    _send(plant, "fuel_flow", WF)  # arms it
    _wait_commands(plant, lambda kv: kv["watchdog"].startswith("tripped"), "the trip")
    level, kv = _commands(plant)
    assert level == 1 and kv["watchdog_trips"] == "1" and kv["fuel_flow_held"] == "1.2"
    actuator = _actuator_after(plant, 1.0)
    assert actuator.vector.y == 1.2 and actuator.vector.x == pytest.approx(1.2)
    # a longer timeout keeps the trip (only switching it on or off resets the watchdog) and
    # leaves the cleared watchdog armed for 5 s of model time, not 0.5 s: a starved test
    # process then still sees it armed before it switches it off, and it cannot trip again
    assert lis.set_parameter(NODE, "command_timeout_s", 5.0).successful
    assert _commands(plant)[1]["watchdog"].startswith("tripped")
    _send(plant, "fuel_flow", WF)
    _wait_commands(plant, lambda kv: kv["watchdog"] == "armed", "the clearing")
    assert lis.set_parameter(NODE, "command_timeout_s", 0.0).successful
    _wait_commands(plant, lambda kv: kv["watchdog"] == "off", "the watchdog off")
    log = plant.log_path.read_text()
    assert log.count("command watchdog tripped") == 1 and log.count("watchdog cleared") == 1
    assert re.search(r"no fuel command for 0\.5 s; commanding the safe fuel flow 1\.2", log)


def test_commands_from_rerun_gives_the_same_sensed_values(plant):
    stop(plant)
    assert plant.returncode == 0 and "Traceback" not in plant.log_path.read_text()
    end_s = MARKS["end_s"]
    rerun = plant.tmp / "rerun.mcap"
    proc = start(plant.tmp, "rerun", "vce_plant", DOMAIN_ID, params=COMMON + (
        "real_time_factor:=0.0", "publish_rate:=1000.0", f"commands_from:={plant.record}",
        f"devices_file:={plant.devices}", f"record:={rerun}"))
    lis = plant.lis
    lis.forget()
    try:
        lis.spin_until(lambda: lis.clock_s() > end_s, 120.0, "the re-run", (proc,))
    finally:
        stop(proc)
    topics = ("sensed/stations/s6/total_pressure", "sensed/stations/s6/total_temperature",
              "sensed/rotor/low_speed", "sensed/fuel_flow", "sensed/actuators/nozzle_area",
              "rotor/high_speed")
    a, b = bag_series(plant.record, topics), bag_series(rerun, topics)
    for topic in topics:
        # a sensed value holds from one sample to the next: compare within sample periods
        by_sample = {int(t / SAMPLE_S + 1e-6): v for t, v in zip(*a[topic]) if t <= end_s}
        same = [(v, by_sample[int(t / SAMPLE_S + 1e-6)]) for t, v in zip(*b[topic])
                if int(t / SAMPLE_S + 1e-6) in by_sample and topic.startswith("sensed/")]
        if topic.startswith("sensed/"):
            assert len(same) >= 20, topic
            assert all(x == y for x, y in same), (topic, same[:5])
    # the true values at the stamps both files have
    ta = dict(zip(*a["rotor/high_speed"]))
    both = [(v, ta[t]) for t, v in zip(*b["rotor/high_speed"]) if t in ta and t <= end_s]
    assert all(x == y for x, y in both)
