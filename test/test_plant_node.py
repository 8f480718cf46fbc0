"""vce_plant as a real process over DDS (own domain id, localhost discovery).

One plant per solver (improved, nr) runs with clock sim at 10x real time, publishing at 20 Hz
(this process must keep up with ~40 topics), and records to MCAP;
the tests talk to it from this process with rclpy. A separate nr plant is SIGKILLed while
recording. Bounded waits everywhere; children are always killed in teardown.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from mcap.reader import make_reader
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from std_msgs.msg import Float64, Float64MultiArray, String

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.vocabulary import AMBIENT_COMMANDS, REHEAT_COMMANDS
from vce_ros.engine.solvers.steady import MIXER_INLETS
from vce_ros.engine.vocabulary import station_token
from vce_ros.plant.param_table import DEFAULT_STATIONS, param_specs
from vce_ros.runs.outputs import device_topics
from vce_ros.runs.runlog import read_messages, read_run_metadata
from ros_helpers import domain, held_value

DOMAIN_ID = domain(41)
NS = "/vce"
RTF = 10.0
PLANT = [sys.executable, "-m", "vce_ros.nodes.plant_node"]
QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
# the probe keeps only the newest sample per topic so that "last" never lags behind the plant
LATEST = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)
RPM = 2 * math.pi / 60

OUTPUTS = {"rotor/low_speed": JointState, "rotor/high_speed": JointState,
           "thrust": WrenchStamped, "sfc": Vector3Stamped, "fuel_flow": Vector3Stamped,
           "air_flow": Vector3Stamped, "mode": String, "health": Float64MultiArray}
for _c in ("fan", "cdfs", "hpc", "hpt", "lpt"):
    OUTPUTS[f"components/{_c}/operating_point"] = Vector3Stamped
for _label in DEFAULT_STATIONS:
    OUTPUTS[f"stations/{station_token(_label)}/total_pressure"] = FluidPressure
    OUTPUTS[f"stations/{station_token(_label)}/total_temperature"] = Temperature
    if _label in MIXER_INLETS:
        OUTPUTS[f"stations/{station_token(_label)}/static_pressure"] = FluidPressure
OUTPUT_TOPICS = {f"{NS}/{k}": v for k, v in OUTPUTS.items()}
COMMAND_TOPICS = {f"{NS}/cmd/fuel_flow": Float64, f"{NS}/cmd/nozzle_area": Float64,
                  f"{NS}/cmd/lpt_guide_area": Float64, f"{NS}/cmd/mode": String,
                  f"{NS}/cmd/cdfs_igv_angle": Float64, f"{NS}/cmd/fvabi_area": Float64,
                  f"{NS}/cmd/rvabi_area": Float64}


def child_env():
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    return env


def start_plant(tmp_path, name, *params):
    out = open(tmp_path / f"{name}.log", "w")
    args = PLANT + ["--ros-args"] + [x for p in params for x in ("-p", p)]
    proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=child_env())
    proc.log_path = tmp_path / f"{name}.log"
    proc.log_file = out
    return proc


def stop(proc, sig=signal.SIGKILL):
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    proc.log_file.close()


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class Probe:
    """Test-process ROS node on its own context: latest message per topic, command publishers."""

    def __init__(self):
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=DOMAIN_ID)
        self.node = Node("plant_probe", context=self.ctx)
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)
        self.last, self.count, self.stamps = {}, {}, {}
        self.worst = {}  # status name suffix -> highest level seen since cleared
        topics = dict(OUTPUT_TOPICS, **{"/diagnostics": DiagnosticArray, "/clock": Clock})
        for topic, msg_type in topics.items():
            self.node.create_subscription(msg_type, topic,
                                          lambda m, t=topic: self._store(t, m), LATEST)
        self.pubs = {t: self.node.create_publisher(c, t, QOS) for t, c in COMMAND_TOPICS.items()}
        self.params = self.node.create_client(SetParameters, f"{NS}/vce_plant/set_parameters")

    def _store(self, topic, msg):
        self.last[topic] = msg
        self.count[topic] = self.count.get(topic, 0) + 1
        if topic == "/diagnostics":
            for name, (level, _, _) in self.diag().items():
                self.worst[name] = max(self.worst.get(name, 0), level)
        if hasattr(msg, "header"):
            self.stamps.setdefault(topic, []).append(stamp_ns(msg))

    def spin_until(self, pred, timeout, what="condition"):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.02)
            if pred():
                return
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.02)

    def model_s(self):
        msg = self.last.get(f"{NS}/rotor/low_speed")
        return -1.0 if msg is None else stamp_ns(msg) * 1e-9

    def wait_model(self, dt, timeout=20.0):
        target = self.model_s() + dt
        self.spin_until(lambda: self.model_s() >= target, timeout, f"model time +{dt} s")

    def value(self, key):
        msgs = {"nl": ("rotor/low_speed", lambda m: m.velocity[0] / RPM),
                "nh": ("rotor/high_speed", lambda m: m.velocity[0] / RPM),
                "thrust": ("thrust", lambda m: m.wrench.force.x),
                "sfc": ("sfc", lambda m: m.vector.x), "wf": ("fuel_flow", lambda m: m.vector.x),
                "w2": ("air_flow", lambda m: m.vector.x),
                "pt3": ("stations/s3/total_pressure", lambda m: m.fluid_pressure),
                "tt4": ("stations/s4/total_temperature", lambda m: m.temperature + 273.15),
                "ps13": ("stations/s13/static_pressure", lambda m: m.fluid_pressure),
                "hpc_wc": ("components/hpc/operating_point", lambda m: m.vector.x),
                "hpc_pr": ("components/hpc/operating_point", lambda m: m.vector.y)}
        topic, get = msgs[key]
        return get(self.last[f"{NS}/{topic}"])

    def snapshot(self):
        return {k: self.value(k) for k in ("nl", "nh", "thrust", "sfc", "wf", "w2", "pt3",
                                           "tt4", "ps13", "hpc_wc", "hpc_pr")}

    def send(self, cmd, value):
        topic = f"{NS}/cmd/{cmd}"
        msg = String(data=value) if cmd == "mode" else Float64(data=float(value))
        self.pubs[topic].publish(msg)

    def send_held(self, cmd, value, timeout=20.0):
        """Send a numeric command until the plant's commands status holds it.

        A reliable writer's first message can be lost while the plant's reader has not yet
        matched it (discovery under load); the status on /diagnostics says what is held.
        """
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.send(cmd, value)
            try:
                self.spin_until(lambda: held_value(self.last.get("/diagnostics"), cmd)
                                == pytest.approx(float(value)), 1.0, f"{cmd} held at {value}")
                return
            except AssertionError:
                continue
        raise AssertionError(f"the plant did not take {cmd} {value} in {timeout} s")

    def diag(self):
        """Latest /diagnostics as {status-suffix: (level, message, {key: value})}."""
        msg = self.last.get("/diagnostics")
        if msg is None:
            return {}
        return {s.name.split(": ")[-1]: (s.level[0] if isinstance(s.level, bytes) else s.level,
                                         s.message, {kv.key: kv.value for kv in s.values})
                for s in msg.status}

    def wait_diag(self, pred, timeout=10.0, what="diagnostics"):
        self.spin_until(lambda: bool(self.diag()) and pred(self.diag()), timeout, what)

    def set_param(self, name, value):
        if isinstance(value, float):
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
        assert self.params.wait_for_service(timeout_sec=10.0)
        fut = self.params.call_async(SetParameters.Request(
            parameters=[ParameterMsg(name=name, value=pv)]))
        self.spin_until(fut.done, 10.0, f"set {name}")
        return fut.result().results[0]

    def close(self):
        self.node.destroy_node()
        self.exe.shutdown()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture(scope="module")
def probe():
    p = Probe()
    yield p
    p.close()


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def steady(engine, **commands):
    """NR steady record at the given commands (the reference of vce_sim steady)."""
    cond = Conditions(engine, commands.pop("fuel_flow", engine.design_fuel_flow), **commands)
    return Simulation(engine, "nr", None, cond).record()


@pytest.fixture(scope="module", params=["nr", "improved"])
def plant(request, tmp_path_factory, probe):
    solver = request.param
    tmp = tmp_path_factory.mktemp(solver)
    record = tmp / f"{solver}.mcap"
    proc = start_plant(tmp, solver, f"solver:={solver}", "clock:=sim",
                       f"real_time_factor:={RTF}", "publish_rate:=2.0",
                       "diagnostics_period:=2.0", f"record:={record}")
    proc.solver, proc.record = solver, record
    probe.last.clear()
    probe.count.clear()
    probe.stamps.clear()
    try:
        probe.spin_until(lambda: all(t in probe.last for t in OUTPUT_TOPICS)
                         and "/diagnostics" in probe.last and "/clock" in probe.last, 60.0,
                         f"all {solver} plant topics")
        probe.spin_until(lambda: all(p.get_subscription_count() > 0
                                     for p in probe.pubs.values()), 10.0, "command subscribers")
        probe.spin_for(0.3)  # drop anything still in flight from a previous plant
        probe.stamps.clear()
        # a /diagnostics of the previous plant delivered late can still be the latest one
        probe.wait_diag(lambda d: d.get("loop", (0, "", {}))[2].get("solver") == solver,
                        20.0, f"/diagnostics of the {solver} plant")
        yield proc
    finally:
        stop(proc)


def test_every_topic_arrives_typed_with_advancing_stamps(plant, probe):
    types = dict(probe.node.get_topic_names_and_types())
    for topic, msg_type in OUTPUT_TOPICS.items():
        assert types[topic] == [f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"]
        assert isinstance(probe.last[topic], msg_type)
    for topic, msg_type in COMMAND_TOPICS.items():
        assert msg_type.__name__ in types[topic][0]
    assert types["/diagnostics"] == ["diagnostic_msgs/msg/DiagnosticArray"]
    assert types["/clock"] == ["rosgraph_msgs/msg/Clock"]
    stamped = [t for t in OUTPUT_TOPICS if not t.endswith(("/mode", "/health"))]  # no header
    probe.spin_until(lambda: all(len(probe.stamps.get(t, [])) >= 3 for t in stamped), 20.0,
                     "three messages on every topic")
    for topic in stamped:
        stamps = probe.stamps[topic]
        assert len(stamps) >= 3 and all(b > a for a, b in zip(stamps, stamps[1:])), topic
        assert probe.last[topic].header.frame_id == "vce"
    js = probe.last[f"{NS}/rotor/low_speed"]
    assert js.name == ["low_shaft"] and len(js.velocity) == 1
    # /clock and the outputs are separate topics, delivered in no set order: a starved probe
    # may hold a sample's outputs before its /clock, so the clock is given 10 s to catch up
    def clock_s():
        clock = probe.last["/clock"].clock
        return clock.sec + clock.nanosec * 1e-9

    probe.spin_until(lambda: abs(clock_s() - probe.model_s()) < 1.0, 10.0,
                     "/clock within 1 s of the outputs' model time")
    # the first /diagnostics has no window behind it yet (real_time_factor nan): the second
    probe.wait_diag(lambda d: math.isfinite(float(d["loop"][2]["real_time_factor"])), 30.0,
                    "a real-time factor over a window")
    d = probe.diag()
    assert set(d) == {"loop", "model", "commands", "faults"}
    assert d["faults"][0] == 0 and d["faults"][2] == {"faults_active": "0"}
    assert d["loop"][2]["solver"] == plant.solver and d["loop"][2]["clock"] == "sim"
    assert float(d["loop"][2]["real_time_factor"]) == pytest.approx(RTF, rel=0.1)
    for key in ("surge_margin_fan", "surge_margin_hpc", "limit_exceedances", "off_map",
                "converged"):
        assert key in d["model"][2]
    assert "fuel_flow_rejected" in d["commands"][2]


def _rel(a, b):
    return abs(a - b) / max(abs(b), 1e-12)


def assert_matches(snap, ref, tol=1e-3):
    pairs = {"nl": ref["nl_rpm"], "nh": ref["nh_rpm"], "thrust": ref["thrust_n"],
             "w2": ref["w2_kg_s"], "wf": ref["fuel_flow_kg_s"], "sfc": ref["sfc_kg_per_n_h"],
             "pt3": ref["stations"]["3"]["pt_pa"], "tt4": ref["stations"]["4"]["tt_k"],
             "ps13": ref["stations"]["13"]["ps_pa"],
             "hpc_wc": ref["components"]["hpc"]["wc_kg_s"],
             "hpc_pr": ref["components"]["hpc"]["pr"]}
    bad = {k: (snap[k], v) for k, v in pairs.items() if _rel(snap[k], v) > tol}
    assert not bad, f"published vs steady NR (rel tol {tol}): {bad}"


def test_settled_values_match_steady_model(plant, probe, engine):
    probe.wait_model(4.0)
    assert_matches(probe.snapshot(), steady(engine))


def test_fuel_step_raises_thrust_and_speeds(plant, probe, engine):
    probe.send_held("fuel_flow", 1.3)
    try:
        probe.wait_model(5.0)
        low = probe.snapshot()
        assert_matches(low, steady(engine, fuel_flow=1.3))
    finally:
        probe.send_held("fuel_flow", 1.588)
        probe.wait_model(5.0)
    high = probe.snapshot()
    assert high["thrust"] > low["thrust"] and high["nl"] > low["nl"] and high["nh"] > low["nh"]
    assert high["wf"] == pytest.approx(1.588)


@pytest.mark.parametrize("cmd, factor", [("nozzle_area", 1.02), ("lpt_guide_area", 1.1),
                                         ("cdfs_igv_angle", 1.3), ("rvabi_area", 1.2)])
def test_area_commands_move_operating_point_like_steady_model(plant, probe, engine, cmd,
                                                              factor):
    """A8, ALT and the variable geometry (its design value is the double-bypass default)."""
    prm = engine.prm
    base_area = {"nozzle_area": prm.a8_design, "lpt_guide_area": prm.alt_design,
                 "cdfs_igv_angle": prm.igv_design, "rvabi_area": prm.a163}[cmd]
    base = steady(engine)
    ref = steady(engine, **{cmd: base_area * factor})
    before = probe.snapshot()
    probe.send_held(cmd, base_area * factor)
    try:
        probe.wait_model(5.0)
        after = probe.snapshot()
    finally:
        probe.send_held(cmd, base_area)
    for key, rkey in (("nl", "nl_rpm"), ("nh", "nh_rpm"), ("thrust", "thrust_n")):
        assert math.copysign(1, after[key] - before[key]) == math.copysign(
            1, ref[rkey] - base[rkey]), key
    assert_matches(after, ref)
    probe.wait_model(5.0)


def test_an_fvabi_command_beyond_the_open_second_bypass_is_held_there_and_said(plant, probe,
                                                                               engine):
    """Double-bypass: an FVABI area above ``a15 - a13`` is held at that, WARN until taken back."""
    cap = engine.prm.a15 - engine.prm.a13
    probe.send_held("fvabi_area", 1.2 * cap)
    try:
        probe.wait_diag(lambda d: "fvabi_area_in_effect" in d["commands"][2], 10.0,
                        "the capped FVABI said")
        level, msg, kv = probe.diag()["commands"]
        assert level >= 1 and float(kv["fvabi_area_in_effect"]) == pytest.approx(cap, rel=1e-5)
        assert f"cmd/fvabi_area {1.2 * cap:g} held at" in msg
    finally:
        probe.send_held("fvabi_area", cap)
    probe.wait_diag(lambda d: "fvabi_area_in_effect" not in d["commands"][2], 10.0,
                    "the capped FVABI no longer said")


def test_bad_inputs_are_rejected_counted_and_change_nothing(plant, probe):
    probe.wait_model(2.0)
    before = probe.snapshot()
    d0 = probe.diag()["commands"][2]
    rej0 = {c: int(d0[f"{c}_rejected"]) for c in ("fuel_flow", "nozzle_area", "mode")}
    probe.worst.clear()
    for value in (float("nan"), float("inf"), -1.0, 99.0):
        probe.send("fuel_flow", value)
    probe.send("nozzle_area", -0.2)
    probe.send("nozzle_area", 5.0)
    probe.send("mode", "triple_bypass")
    probe.send("mode", "")
    for _ in range(5000):
        probe.pubs[f"{NS}/cmd/fuel_flow"].publish(Float64(data=float("nan")))
    # keep-last 10 on both sides: of the singles and the flood, DDS guarantees only the last
    # ten (a flood can overrun the plant's shared-memory port; what the writer no longer holds
    # is not repaired); seen: 10 when the flood overran it, about a thousand when not
    probe.wait_diag(lambda d: int(d["commands"][2]["fuel_flow_rejected"]) >= rej0["fuel_flow"] + 10
                    and int(d["commands"][2]["nozzle_area_rejected"]) == rej0["nozzle_area"] + 2
                    and int(d["commands"][2]["mode_rejected"]) == rej0["mode"] + 2, 60.0,
                    "rejection counts")
    probe.wait_model(1.0)
    assert plant.poll() is None
    after = probe.snapshot()
    for k, v in before.items():
        assert _rel(after[k], v) < 1e-5, (k, v, after[k])
    d = probe.diag()
    assert probe.worst["commands"] == 1  # WARN while the burst lasts
    assert d["commands"][2]["fuel_flow_held"] == "1.588"
    assert "not finite" in d["commands"][2].get("fuel_flow_last_rejection", "")
    assert d["model"][2]["converged"] == "True"
    log = plant.log_path.read_text()
    # warned once per burst: a burst ends (and is said to) after BURST_GAP_S without a
    # rejection, which a loaded machine can leave inside this one; one may still be open
    warned, ended = log.count("rejected cmd/fuel_flow"), log.count("cmd/fuel_flow: a burst of")
    assert 1 <= warned and ended <= warned <= ended + 1, (warned, ended)
    assert "Traceback" not in log


def test_a_command_that_is_not_cdr_of_its_type_is_rejected_with_its_reason(plant, probe):
    """Raw bytes on a command topic (rclpy publishes them as they are): read, refused, counted."""
    probe.wait_model(1.0)
    d0 = probe.diag()["commands"][2]
    rej0 = {c: int(d0[f"{c}_rejected"]) for c in ("fuel_flow", "mode")}
    probe.pubs[f"{NS}/cmd/fuel_flow"].publish(b"\x00\x01\x00\x00\x01")  # 1 of 8 bytes
    probe.pubs[f"{NS}/cmd/mode"].publish(b"\x00\x01\x00\x00" + b"\x50\x00\x00\x00ab")
    # an earlier test's flood of rejected commands may still be draining: wait for the reasons
    probe.wait_diag(lambda d: "not a CDR Float64" in d["commands"][2].get("fuel_flow_last_rejection", "")
                    and "not a CDR String" in d["commands"][2].get("mode_last_rejection", ""), 30.0,
                    "the rejections of the unreadable commands")
    d = probe.diag()["commands"][2]
    assert int(d["fuel_flow_rejected"]) > rej0["fuel_flow"]
    assert int(d["mode_rejected"]) == rej0["mode"] + 1
    assert d["fuel_flow_held"] == "1.588" and plant.poll() is None
    assert "Traceback" not in plant.log_path.read_text()


def test_runtime_parameter_changes(plant, probe):
    result = probe.set_param("solver", "conventional")
    assert not result.successful and "read-only parameter: solver" in result.reason
    result = probe.set_param("step", 0.002)
    assert not result.successful and "read-only parameter: step" in result.reason
    result = probe.set_param("publish_rate", 5000.0)
    assert not result.successful and "out of range" in result.reason and "1000" in result.reason
    assert probe.set_param("real_time_factor", 20.0).successful
    probe.wait_diag(lambda d: d["loop"][2]["real_time_factor_target"] == "20", 10.0, "rtf 20")
    probe.wait_diag(lambda d: abs(float(d["loop"][2]["real_time_factor"]) - 20) < 3, 10.0,
                    "rtf near 20")
    assert probe.set_param("real_time_factor", RTF).successful
    assert probe.set_param("publish_rate", 2.0).successful


def test_descriptors_say_read_only_for_what_no_runtime_change_reaches(plant, probe):
    """``ros2 param describe``: restart-only and initial-value parameters are read_only."""
    specs = param_specs(load_engine(), plant.solver)
    client = probe.node.create_client(DescribeParameters, f"{NS}/vce_plant/describe_parameters")
    try:
        assert client.wait_for_service(timeout_sec=10.0)
        fut = client.call_async(DescribeParameters.Request(names=list(specs)))
        probe.spin_until(fut.done, 10.0, "describe_parameters")
    finally:
        probe.node.destroy_client(client)
    described = {d.name: d for d in fut.result().descriptors}
    assert set(described) == set(specs)
    for name, spec in specs.items():
        assert described[name].read_only == (spec.runtime != "apply"), name
    assert described["record"].read_only and not described["publish_rate"].read_only
    assert "Needs a restart" in described["solver"].description


def test_real_time_factor_0_counts_ticks_and_has_no_overruns(plant, probe):
    assert probe.set_param("real_time_factor", 0.0).successful
    probe.wait_diag(lambda d: d["loop"][2]["real_time_factor_target"] == "max", 10.0, "rtf 0")
    ticks = int(probe.diag()["loop"][2]["ticks"])
    probe.wait_diag(lambda d: int(d["loop"][2]["ticks"]) > ticks + 2, 10.0, "ticks at rtf 0")
    level, msg, kv = probe.diag()["loop"]
    assert "as fast as possible" in msg
    for key in ("overruns", "startup_overruns", "late_ticks", "capped_ticks", "slipped_steps"):
        assert kv[key].startswith("n/a: real_time_factor 0"), (key, kv[key])
    assert int(kv["max_steps_per_tick"]) > 0
    assert probe.set_param("real_time_factor", RTF).successful
    probe.wait_diag(lambda d: d["loop"][2]["real_time_factor_target"] == f"{RTF:g}", 10.0,
                    f"rtf {RTF:g}")
    assert probe.diag()["loop"][2]["overruns"].isdigit()


def test_mode_switch_completes(plant, probe):
    probe.send("mode", "single_bypass")
    probe.spin_until(lambda: probe.last[f"{NS}/mode"].data == "single_bypass", 10.0, "mode")
    probe.wait_model(4.0)
    snap = probe.snapshot()
    assert all(math.isfinite(v) for v in snap.values())
    probe.wait_diag(lambda d: float(d["model"][2]["msv_opening"]) < 0.05, 10.0, "MSV closed")
    probe.send("mode", "double_bypass")
    probe.spin_until(lambda: probe.last[f"{NS}/mode"].data == "double_bypass", 10.0, "mode")
    probe.wait_model(4.0)
    assert all(math.isfinite(v) for v in probe.snapshot().values())


def test_recorded_mcap_reads_back_after_sigterm(plant, probe):
    probe.wait_model(0.5)
    stop(plant, signal.SIGTERM)
    assert plant.returncode == 0
    log = plant.log_path.read_text()
    assert "Traceback" not in log and "run recorded to" in log
    path = plant.record
    expected = {t: c for t, c in OUTPUT_TOPICS.items()}
    expected.update({f"{NS}/{t}": c for t, c in device_topics().items()})
    expected.update(COMMAND_TOPICS)
    expected.update({f"{NS}/cmd/{c}": Float64 for c in AMBIENT_COMMANDS + REHEAT_COMMANDS})
    expected["/diagnostics"] = DiagnosticArray
    expected["/clock"] = Clock  # the plants run on clock sim
    with AnyReader([path]) as reader:
        assert set(reader.topics) == set(expected)
        for topic, info in reader.topics.items():
            cls = expected[topic]
            assert info.msgtype == f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
        n_out = reader.topics[f"{NS}/thrust"].msgcount
        assert n_out > 100
        assert reader.topics[f"{NS}/stations/s3/total_pressure"].msgcount == n_out
        assert reader.topics[f"{NS}/cmd/fuel_flow"].msgcount >= 16
        assert reader.topics[f"{NS}/cmd/mode"].msgcount >= 4
        conn = next(c for c in reader.connections if c.topic == f"{NS}/thrust")
        last = None
        origin = int(read_run_metadata(path)["log_time_origin_ns"])  # the start, UTC
        for _, t_ns, raw in reader.messages(connections=[conn]):
            msg = reader.deserialize(raw, conn.msgtype)
            assert origin + stamp_ns(msg) == t_ns and (last is None or t_ns > last)
            last = t_ns
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(summary.statistics
                                                       .channel_message_counts.values())
        assert all(c.message_encoding == "cdr" and "offered_qos_profiles" in c.metadata
                   for c in summary.channels.values())
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    run = meta["vce_ros_run"]
    assert run["solver"] == plant.solver
    for key in ("step_s", "volumes_m3", "engine_path", "engine_sha256", "package_version",
                "parameters"):
        assert key in run
    assert read_run_metadata(path)["engine_sha256"] == load_engine().sha256


def test_a_tick_without_a_model_step_publishes_nothing_new(tmp_path):
    """Clock sim at real_time_factor 0.05 and a sample every model step (1000 Hz).

    The ticks between steps used to publish the outputs again with the same stamp (as a
    tick at real_time_factor 0 does that a heavy load leaves no time for a step); every
    output message now carries a stamp of its own, one per model step at most.
    """
    record = tmp_path / "slow.mcap"
    proc = start_plant(tmp_path, "slow", "clock:=sim", "real_time_factor:=0.05",
                       "publish_rate:=1000.0", f"record:={record}")
    try:
        end = time.monotonic() + 60  # start-up first (slow on a loaded machine), then 8 s
        while time.monotonic() < end and not record.exists():
            assert proc.poll() is None, proc.log_path.read_text()
            time.sleep(0.2)
        time.sleep(8.0)
        assert proc.poll() is None, proc.log_path.read_text()
    finally:
        stop(proc, signal.SIGTERM)
    with AnyReader([record]) as reader:
        conn = next(c for c in reader.connections if c.topic == f"{NS}/thrust")
        stamps = [t for _, t, _ in reader.messages(connections=[conn])]
    assert len(stamps) > 50
    assert np.all(np.diff(stamps) > 0)
    assert np.all(np.diff(stamps) >= 1_000_000)  # at least one 1 ms model step apart


def test_sigkilled_recording_reads_back(tmp_path):
    record = tmp_path / "killed.mcap"
    proc = start_plant(tmp_path, "killed", "solver:=nr", "clock:=sim",
                       "real_time_factor:=5.0", f"record:={record}")
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (
                record.exists() and record.stat().st_size > 200_000):
            assert proc.poll() is None, proc.log_path.read_text()
            time.sleep(0.2)
        time.sleep(1.5)
    finally:
        stop(proc, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    topics = {}
    for schema, channel, message in read_messages(record):
        topics[channel.topic] = topics.get(channel.topic, 0) + 1
    assert set(OUTPUT_TOPICS) <= set(topics)
    assert topics[f"{NS}/thrust"] > 50
    assert read_run_metadata(record)["solver"] == "nr"


@pytest.mark.parametrize("param, words", [
    ("solver:=rk4", "allowed one of 'improved', 'conventional', 'nr'"),
    ("step:=0.5", "out of range"),
    ("volumes_mode:=weird", "allowed one of 'reference', 'adaptive'"),
])
def test_bad_start_parameter_exits_with_reason(tmp_path, param, words):
    proc = subprocess.run(PLANT + ["--ros-args", "-p", param], env=child_env(),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    assert words in proc.stderr and "Traceback" not in proc.stderr


def _thread_nices(pid):
    """{thread id: (name, nice)} of a process's threads (Linux /proc)."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                comm = f.read().strip()
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                out[int(tid)] = (comm, int(f.read().rsplit(")", 1)[1].split()[16]))
        except OSError:  # the thread ended meanwhile
            continue
    return out


def test_dds_event_threads_run_at_a_low_priority(tmp_path):
    """Fast DDS's timed-event threads at nice 19 (VCE_DDS_EVENT_NICE), the node's own at 0."""
    proc = start_plant(tmp_path, "nice")
    try:
        end, events = time.monotonic() + 60, []
        while time.monotonic() < end:
            assert proc.poll() is None, proc.log_path.read_text()
            threads = _thread_nices(proc.pid)
            events = [nice for name, nice in threads.values() if name.startswith("dds.ev")]
            if events and set(events) == {19}:
                break
            time.sleep(0.2)
        assert events and set(events) == {19}, threads
        assert threads[proc.pid][1] == 0  # the main thread: the node's
    finally:
        stop(proc)


def test_a_bad_dds_event_nice_exits_with_reason():
    env = dict(child_env(), VCE_DDS_EVENT_NICE="fast")
    proc = subprocess.run(PLANT, env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0, proc.stderr
    assert "VCE_DDS_EVENT_NICE 'fast'" in proc.stderr and "0 ... 19" in proc.stderr


def test_adaptive_volumes_take_the_tuned_row_for_the_step(tmp_path):
    from vce_ros.engine.tuning.adaptive import adaptive_lookup
    record = tmp_path / "adaptive.mcap"
    proc = start_plant(tmp_path, "adaptive", "step:=0.005", "volumes_mode:=adaptive",
                       "clock:=sim", "real_time_factor:=5.0", f"record:={record}")
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (record.exists() and record.stat().st_size > 1000):
            assert proc.poll() is None, proc.log_path.read_text()
            time.sleep(0.2)
    finally:
        stop(proc, signal.SIGTERM)
    meta = read_run_metadata(record)
    assert meta["volumes_mode"] == "adaptive"
    expected, note = adaptive_lookup(0.005)
    assert note == ""
    np.testing.assert_allclose(json.loads(meta["volumes_m3"]), expected, rtol=1e-12)
