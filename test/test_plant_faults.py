"""Injected faults on a live vce_plant, as a real process over DDS.

One improved plant on clock sim at real time, 50 Hz, with ideal sensors (a sensed topic is then
its true topic exactly, so each fault reads off as a number), modelled actuators, faults
given at start-up (the sensor kinds) and while running (the actuator kinds; a stuck one stays
stuck through ``~/reset`` and ``~/trim``), then a
scenario played by ``vce_scenario`` with a health table and a fault table. Each fault is
seen on its topic and on ``/diagnostics`` (``vce_plant: faults``), bad lines are refused
(at start-up exit code 2, while running the parameter change), and the run file records
the faults.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from std_msgs.msg import Float64, Float64MultiArray, String
from std_srvs.srv import Trigger

from ros_helpers import RAD_S_TO_RPM, Listener, child_env, domain, running_plant, start, stop
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.steady import command_limits
from rclpy.serialization import deserialize_message

from vce_ros.runs.mcap_records import read_run_metadata
from vce_ros.runs.runlog import read_messages

DOMAIN_ID = domain(102)
NS = "/vce"
NODE = f"{NS}/vce_plant"
ENGINE = load_engine()
A8, ALT = ENGINE.prm.a8_design, ENGINE.prm.alt_design
ALT_LOW, ALT_HIGH, _ = command_limits(ENGINE)["lpt_guide_area"]
NL, NH = f"{NS}/rotor/low_speed", f"{NS}/rotor/high_speed"
TT4, PT6 = f"{NS}/stations/s4/total_temperature", f"{NS}/stations/s6/total_pressure"
SENSED = {t: f"{NS}/sensed/{t[len(NS) + 1:]}" for t in (NL, NH, TT4, PT6)}
ACT_A8, ACT_ALT = f"{NS}/actuators/nozzle_area", f"{NS}/actuators/lpt_guide_area"
ACT_WF = f"{NS}/actuators/fuel_flow"
FAULTS = f"{NS}/faults"
ONSET_S, DROPOUT_END_S = 4.0, 5.0  # s: after the listener surely hears the plant
START_FAULTS = [f"bias sensed/rotor/low_speed 50 start_s={ONSET_S}",
                f"drift sensed/stations/s4/total_temperature 10 start_s={ONSET_S}",
                f"stuck sensed/rotor/high_speed start_s={ONSET_S}",
                f"dropout sensed/stations/s6/total_pressure start_s={ONSET_S} "
                f"end_s={DROPOUT_END_S}"]
COMMON = ("solver:=improved", "clock:=sim", 'published_stations:=["4", "6"]', "sensors:=ideal")
TYPES = {NL: JointState, NH: JointState, TT4: Temperature, PT6: FluidPressure}
KEEP = (*TYPES, *SENSED.values(), ACT_A8, ACT_ALT, FAULTS)


def _stamp(msg):
    return round(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, 6)


def _value(msg):
    if isinstance(msg, JointState):
        return msg.velocity[0] * RAD_S_TO_RPM
    if isinstance(msg, Temperature):
        return msg.temperature
    return msg.fluid_pressure


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("faults")
    record = tmp / "faults.mcap"
    faults = "faults:=[" + ", ".join(f'"{line}"' for line in START_FAULTS) + "]"
    proc = start(tmp, "plant", "vce_plant", DOMAIN_ID, params=COMMON + (
        "real_time_factor:=1.0", "publish_rate:=50.0", "diagnostics_period:=0.2",
        f"record:={record}", faults))
    topics = {"/clock": Clock, "/diagnostics": DiagnosticArray, ACT_A8: Vector3Stamped,
              ACT_ALT: Vector3Stamped, ACT_WF: Vector3Stamped, FAULTS: String, f"{NS}/health": Float64MultiArray}
    topics.update(TYPES)
    topics.update({SENSED[t]: c for t, c in TYPES.items()})
    lis = Listener(DOMAIN_ID, topics, name="faults_probe", keep=KEEP,
                   publish={f"{NS}/cmd/{c}": Float64 for c in ("fuel_flow", "nozzle_area",
                                                               "lpt_guide_area")})
    proc.record, proc.lis, proc.tmp = record, lis, tmp
    with running_plant(proc, lis):
        yield proc


def _send(plant, cmd, value):
    plant.lis.pubs[f"{NS}/cmd/{cmd}"].publish(Float64(data=float(value)))


def _faults_status(plant):
    msg = plant.lis.last["/diagnostics"]
    status = next(s for s in msg.status if s.name.endswith(": faults"))
    level = status.level[0] if isinstance(status.level, bytes) else status.level
    return level, status.message, {kv.key: kv.value for kv in status.values}


def _series(plant, topic):
    return {_stamp(m): _value(m) for m in plant.lis.all[topic]}


def test_sensor_faults_are_seen_on_their_topics_and_in_diagnostics(plant):
    lis = plant.lis
    lis.spin_until(lambda: lis.clock_s() >= ONSET_S + 0.2, 60.0, "the onset", (plant,))
    _send(plant, "fuel_flow", 1.3)  # the true speeds move: a stuck channel does not
    lis.spin_until(lambda: lis.clock_s() >= DROPOUT_END_S + 1.0, 60.0, "the dropout's end",
                   (plant,))
    true_nl, nl = _series(plant, NL), _series(plant, SENSED[NL])
    shared = sorted(set(true_nl) & set(nl))
    assert len([t for t in shared if t < ONSET_S]) > 20
    for t in shared:  # ideal sensors: the sensed value is the true one plus the bias
        assert nl[t] - true_nl[t] == pytest.approx(50.0 if t >= ONSET_S else 0.0, abs=1e-6), t
    true_tt4, tt4 = _series(plant, TT4), _series(plant, SENSED[TT4])
    after = [t for t in sorted(set(true_tt4) & set(tt4)) if t >= ONSET_S]
    assert len(after) > 30
    for t in after:  # degrees C differences: the drift's 10 K/s since the onset
        assert tt4[t] - true_tt4[t] == pytest.approx(10.0 * (t - ONSET_S), abs=1e-6), t
    true_nh, nh = _series(plant, NH), _series(plant, SENSED[NH])
    held = {v for t, v in nh.items() if t >= ONSET_S}
    moved = [v for t, v in true_nh.items() if t >= ONSET_S]
    at_onset = true_nh[max(t for t in true_nh if t <= ONSET_S)]  # steady until the command
    assert len(held) == 1 and held.pop() == pytest.approx(at_onset, rel=1e-9)
    assert max(moved) - min(moved) > 50.0
    true_pt6, pt6 = _series(plant, PT6), _series(plant, SENSED[PT6])
    gap = [t for t in true_pt6 if ONSET_S <= t < DROPOUT_END_S]
    assert len(gap) > 25 and not [t for t in pt6 if ONSET_S <= t < DROPOUT_END_S]
    assert [t for t in pt6 if t >= DROPOUT_END_S]  # back (the edges: in the run file)
    level, message, kv = _faults_status(plant)
    assert level == 1 and "3 injected fault(s) active" in message
    assert kv["bias sensed/rotor/low_speed"] == "active since 4.000 s: +50 rpm bias"
    assert kv["drift sensed/stations/s4/total_temperature"] == (
        "active since 4.000 s: +10 K/s drift")
    assert kv["stuck sensed/rotor/high_speed"].startswith("active since 4.000 s: held")
    assert kv["dropout sensed/stations/s6/total_pressure"] == "ended at 5.000 s: not published"


def test_actuator_faults_set_while_running_freeze_and_slow(plant):
    lis = plant.lis
    results = lis.set_parameters(NODE, {"faults": ["stuck actuators/nozzle_area",
                                                   "slow actuators/lpt_guide_area 0.25"]},
                                 procs=(plant,))
    assert results[0].successful, results[0].reason
    lis.spin_until(lambda: _faults_status(plant)[2].get("faults_active") == "2", 30.0,
                   "the actuator faults on /diagnostics", (plant,))
    for kept in lis.all.values():
        kept.clear()
    _send(plant, "nozzle_area", 0.9 * A8)
    _send(plant, "lpt_guide_area", 0.95 * ALT)
    t0 = lis.clock_s()
    lis.spin_until(lambda: lis.clock_s() >= t0 + 1.0, 60.0, "1 s of model time", (plant,))
    a8 = [(m.vector.x, m.vector.y) for m in lis.all[ACT_A8]]
    assert a8[-1][1] == pytest.approx(0.9 * A8) and {x for x, _ in a8} == {a8[0][0]}
    alt = [(_stamp(m), m.vector.x) for m in lis.all[ACT_ALT]
           if m.vector.y == pytest.approx(0.95 * ALT)]
    moving = [(t, x) for t, x in alt if 0.95 * ALT < x < ALT]
    assert len(moving) >= 5
    for (ta, xa), (tb, xb) in zip(moving, moving[1:]):  # a quarter of the full rate
        assert (xa - xb) / (tb - ta) == pytest.approx(0.25 * (ALT_HIGH - ALT_LOW), rel=1e-6)
    level, message, kv = _faults_status(plant)
    assert level == 1 and kv["stuck actuators/nozzle_area"].endswith("position frozen")
    assert kv["slow actuators/lpt_guide_area"].endswith("rate limit x 0.25")
    assert "bias sensed/rotor/low_speed" not in kv  # the list given replaces the old one


@pytest.mark.parametrize("line, words", [
    ("bias sensed/rotor/low_speed abc", ["'abc' is not a number", "-30000..30000 rpm"]),
    ("bias sensed/stations/s5/total_pressure 10", ["no sensed channel"]),
    ("slow actuators/fuel_flow 2", ["factor '2'", "0.001..1"]),
])
def test_a_bad_fault_is_refused_and_the_faults_in_force_stay(plant, line, words):
    result = plant.lis.set_parameters(NODE, {"faults": [line]}, procs=(plant,))[0]
    assert not result.successful and all(w in result.reason for w in words), result.reason
    assert _faults_status(plant)[2]["faults_active"] == "2"


def _settled(plant, topic, position, demand):
    def there():
        msg = plant.lis.last.get(topic)
        return msg is not None and msg.vector.x == pytest.approx(position, rel=1e-9) and \
            msg.vector.y == pytest.approx(demand, rel=1e-9)
    plant.lis.spin_until(there, 30.0, f"{topic} at {position:g} for {demand:g}", (plant,))


def test_reset_and_trim_leave_a_stuck_actuator_stuck(plant):
    """The fault is the truth: a reset or trim moves the demands, not a stuck position."""
    lis = plant.lis
    assert lis.set_parameters(NODE, {"faults": []}, procs=(plant,))[0].successful
    _send(plant, "nozzle_area", 0.9 * A8)
    _send(plant, "fuel_flow", 1.3)
    _settled(plant, ACT_A8, 0.9 * A8, 0.9 * A8)
    _settled(plant, ACT_WF, 1.3, 1.3)
    stuck = ["stuck actuators/nozzle_area", "stuck actuators/fuel_flow"]
    assert lis.set_parameters(NODE, {"faults": stuck}, procs=(plant,))[0].successful
    lis.spin_until(lambda: _faults_status(plant)[2].get("faults_active") == "2", 30.0,
                   "the stuck actuators on /diagnostics", (plant,))
    reply = lis.call(Trigger, f"{NODE}/reset", Trigger.Request(), procs=(plant,))
    assert reply.success, reply.message
    assert "nozzle_area actuator stuck at" in reply.message
    assert "fuel_flow actuator stuck at 1.3 " in reply.message
    _settled(plant, ACT_A8, 0.9 * A8, A8)  # the reset's A8 is the demand only
    _settled(plant, ACT_WF, 1.3, ENGINE.design_fuel_flow)
    reply = lis.call(Trigger, f"{NODE}/trim", Trigger.Request(), procs=(plant,))
    assert reply.success and "fuel_flow actuator stuck at 1.3 " in reply.message
    t0 = lis.clock_s()
    lis.spin_until(lambda: lis.clock_s() >= t0 + 0.5, 30.0, "0.5 s of model time", (plant,))
    _settled(plant, ACT_WF, 1.3, ENGINE.design_fuel_flow)
    _settled(plant, ACT_A8, 0.9 * A8, A8)
    assert lis.set_parameters(NODE, {"faults": []}, procs=(plant,))[0].successful
    _settled(plant, ACT_A8, A8, A8)  # freed, it travels to the demand


def test_a_bad_fault_at_start_up_is_exit_code_2_and_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args", "-p",
         'faults:=["drift sensed/rotor/low_speed"]'], capture_output=True, text=True,
        timeout=120, env=child_env(DOMAIN_ID + 1 if DOMAIN_ID < 232 else DOMAIN_ID))
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert "drift needs a value" in lines[0] and "Traceback" not in proc.stderr


def test_a_scenario_plays_its_health_and_fault_tables_through_the_parameters(plant):
    scenario = plant.tmp / "wear_and_faults.yaml"
    scenario.write_text(
        "name: wear_and_faults\nduration_s: 2.0\ncommands:\n  fuel_flow: [[0.0, 1.4]]\n"
        "health:\n  fan:\n    efficiency: [[0.0, 0.0], [1.0, -0.02]]\n"
        "faults:\n  - bias sensed/rotor/low_speed 20 start_s=0.5 end_s=1.5\n")
    lis = plant.lis
    for kept in lis.all.values():
        kept.clear()
    player = start(plant.tmp, "player", "vce_scenario", DOMAIN_ID,
                   args=(str(scenario),), params=("use_sim_time:=true",))
    try:  # spinning meanwhile: the samples of the scenario's faults are kept
        lis.spin_until(lambda: player.poll() is not None, 120.0, "the player's end", (plant,))
        assert player.returncode == 0, player.log_path.read_text()[-3000:]
    finally:
        stop(player)
    lis.spin_until(lambda: lis.last[f"{NS}/health"].data[0] == pytest.approx(-0.02), 30.0,
                   "the fan efficiency delta on health", (plant,))


    def given_and_taken_away():  # the bias given at 0.5 s, the list empty from 1.5 s
        records = [json.loads(m.data) for m in lis.all[FAULTS]]
        return records and records[-1]["faults"] == [] and any(
            [f["text"] for f in r["faults"] if f["active"]] == ["bias sensed/rotor/low_speed 20"]
            for r in records)
    lis.spin_until(given_and_taken_away, 30.0, "the fault table on faults", (plant,))
    lis.wait_model_s(0.5, (plant,))  # the samples queued meanwhile
    true_nl, nl = _series(plant, NL), _series(plant, SENSED[NL])
    diffs = {round(nl[t] - true_nl[t], 6) for t in set(nl) & set(true_nl)}
    assert diffs == {0.0, 20.0}
    log = player.log_path.read_text()
    assert "faults ['bias sensed/rotor/low_speed 20']" in log and "faults []" in log


def test_the_run_file_records_the_faults(plant):
    stop(plant)
    assert plant.returncode == 0 and "Traceback" not in plant.log_path.read_text()
    meta = read_run_metadata(plant.record)
    assert json.loads(meta["parameters"])["faults"] == START_FAULTS
    records = [json.loads(deserialize_message(m.data, String).data) for _, c, m in
               read_messages(plant.record) if c.topic == FAULTS]
    first_active = next(r for r in records if any(f["active"] for f in r["faults"]))
    sensed_pt6 = [_stamp(deserialize_message(m.data, FluidPressure)) for _, c, m in
                  read_messages(plant.record) if c.topic == SENSED[PT6]]  # all it published
    last = max(t for t in sensed_pt6 if t < ONSET_S)
    back = min(t for t in sensed_pt6 if t >= ONSET_S)
    assert ONSET_S - 0.03 < last and DROPOUT_END_S <= back < DROPOUT_END_S + 0.03, (last, back)
    assert first_active["model_time_s"] == pytest.approx(ONSET_S, abs=0.02)
    assert {f["kind"] for f in first_active["faults"]} == {"bias", "drift", "stuck", "dropout"}
    assert any(f["target"] == "actuators/nozzle_area" for r in records for f in r["faults"])
