"""Run files and their comparison: ``vce_sim run --out``, ``vce_sim compare``, ``bags/``.

Real run files everywhere: offline runs written by ``vce_sim run --out`` (and by
``vce_ros.runs.runfile`` for a time-shifted scenario), the reference bags in ``bags/``, a short
live ``vce_plant`` recording (its own ROS_DOMAIN_ID, localhost discovery) for the layout check,
and a live run with its ``commands_from`` re-run, which must compare as identical (J = 5 to
1e-6, RMSE 0) on the model times both files sampled.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader

from ros_helpers import Listener, domain, start, stop, wait_exit
from rosgraph_msgs.msg import Clock
from vce_ros.tools.compare import (LINE_SIGNALS, SIGNALS, RunFile, common_times,
                                   compare, format_text, legend_labels, plot, signal_value)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.resources import CONFIG_DIR
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import solver_volume_labels
from vce_ros.runs import mcap_records
from vce_ros.plant.param_table import param_specs
from vce_ros.engine.vocabulary import AMBIENT_COMMANDS, GEOMETRY_COMMANDS, REHEAT_COMMANDS
from vce_ros.runs.outputs import COMMAND_TOPICS, device_topics, output_topics
from vce_ros.runs.runfile import run_to_file
from vce_ros.runs.runlog import (RunFileError, message_class, read_messages,
                                  read_run_metadata)

ROOT = Path(__file__).resolve().parents[1]
BAGS = ROOT / "bags"
E2 = Path(CONFIG_DIR) / "scenarios" / "e2_fuel_cut.yaml"
CLI = [sys.executable, "-m", "vce_ros.tools.cli"]
DOMAIN_ID = domain(44)
RERUN_DOMAIN_ID = domain(45)
START_S = 180.0  # a plant's start, with a cold numba cache a compile of the NR kernels
NS = "/vce"


def vce_sim(*args, timeout=300):
    proc = subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return json.loads(proc.stdout)


def msgtype(cls):
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def expected_topics():
    out = {f"{NS}/{t}": msgtype(c) for t, c in output_topics().items()}
    out.update({f"{NS}/{t}": msgtype(c) for t, c in COMMAND_TOPICS.items()
                if t[4:] not in AMBIENT_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS})
    out["/diagnostics"] = "diagnostic_msgs/msg/DiagnosticArray"
    return out


@pytest.fixture(scope="module")
def offline(tmp_path_factory):
    """E2 by improved at 2 ms written with ``vce_sim run --out`` (2 s of model time)."""
    d = tmp_path_factory.mktemp("offline")
    scen = d / "e2_short.yaml"
    scen.write_text("name: E2_short\nduration_s: 2.0\nmode: double_bypass\ncommands:\n"
                    "  fuel_flow: [[0.0, 1.588], [0.5, 1.588], [0.525, 0.988], [2.0, 0.988]]\n")
    path = d / "e2_improved.mcap"
    out = vce_sim("run", scen, "--solver", "improved", "--step", "0.002", "--out", path,
                  "--json")
    assert out["out"]["path"] == str(path) and out["failed_steps"] == 0
    return {"path": path, "scenario": scen, "dir": d, "json": out}


def test_compare_identical_is_zero(offline):
    out = vce_sim("compare", offline["path"], offline["path"], "--json")
    assert set(out["signals"]) == set(SIGNALS)
    for name, s in out["signals"].items():
        assert s["rmse_pct"] == 0.0 and s["max_rel_pct"] == 0.0, name
        assert s["samples"] == 201, name  # 2 s at 100 Hz, both ends
        assert s["times"] == "shared", name
    # every co-operating line is published: identical files give cos 1 each, J = 5
    for c in ("fan", "cdfs", "hpc", "hpt", "lpt"):
        assert out["J"][c] == pytest.approx(1.0, abs=1e-12), c
    assert out["J"]["total"] == pytest.approx(5.0, abs=1e-11)
    a, b = out["mixer_ps_change_pct"]["A"], out["mixer_ps_change_pct"]["B"]
    assert a == b and a["front"] >= 0 and a["rear"] >= 0


def test_time_shift_shows(offline):
    engine = load_engine()
    shifted = Scenario({"name": "E2_short_shifted", "duration_s": 2.0,
                        "commands": {"fuel_flow": [[0.0, 1.588], [0.7, 1.588], [0.725, 0.988],
                                                   [2.0, 0.988]]}})
    path = offline["dir"] / "e2_shifted.mcap"
    run_to_file(engine, shifted, path, "improved", 0.002)
    res, a, b = compare(offline["path"], path)
    fn = res["signals"]["thrust_n"]
    assert fn["rmse_pct"] > 2.0 and fn["max_rel_pct"] > 10.0
    assert res["signals"]["fuel_flow_kg_s"]["max_rel_pct"] > 30.0
    # both start at the same steady point: before the first fuel cut they agree exactly ...
    t, fa = a.series["thrust_n"]
    early = t < 0.5
    assert early.sum() == 50 and np.array_equal(fa[early], b.at("thrust_n", t[early]))
    # ... and when both have settled again (the last 0.2 s) they agree closely
    assert res["signals"]["thrust_n"]["settled_max_rel_pct"] > 0.0
    res2, _, _ = compare(offline["path"], path, settled_s=0.1)
    assert res2["signals"]["thrust_n"]["settled_max_rel_pct"] < fn["max_rel_pct"] / 4
    assert res["J"]["fan"] < 1.0


def test_offline_file_layout(offline):
    meta = read_run_metadata(offline["path"])
    for key in ("solver", "step_s", "volumes_m3", "engine_path", "engine_sha256",
                "package_version", "publish_rate_hz", "scenario_sha256"):
        assert key in meta, key
    assert meta["solver"] == "improved" and float(meta["step_s"]) == 0.002
    assert len(json.loads(meta["volumes_m3"])) == len(solver_volume_labels("improved"))
    assert len(meta["engine_sha256"]) == 64
    with AnyReader([offline["path"]]) as reader:
        topics = {t: i.msgtype for t, i in reader.topics.items()}
        assert topics == expected_topics()
        assert reader.topics[f"{NS}/thrust"].msgcount == 201
        assert reader.topics[f"{NS}/cmd/fuel_flow"].msgcount == 201
        conn = next(c for c in reader.connections if c.topic == f"{NS}/thrust")
        stamps = [t for _, t, _ in reader.messages(connections=[conn])]
        assert stamps[0] == 0 and stamps[-1] == 2_000_000_000
        assert all(b - a == 10_000_000 for a, b in zip(stamps, stamps[1:]))
        diag = next(c for c in reader.connections if c.topic == "/diagnostics")
        _, _, raw = next(reader.messages(connections=[diag]))
        model = next(s for s in reader.deserialize(raw, diag.msgtype).status
                     if s.name.endswith(": model"))
    with open(offline["path"], "rb") as f:  # a chunk every 0.5 s of model time, not of wall
        starts = [c.message_start_time for c in make_reader(f).get_summary().chunk_indexes]
    assert starts == [0, 500_000_000, 1_000_000_000, 1_500_000_000, 2_000_000_000]
    # the offline run's diagnostics apply the live plant's default Tt4 limit
    tt4_limit = {kv.key: kv.value for kv in model.values}["tt4_limit_k"]
    assert float(tt4_limit) == param_specs()["tt4_limit_k"].default


def test_run_file_is_read_once(offline, monkeypatch):
    opened = []
    real = mcap_records.records
    monkeypatch.setattr(mcap_records, "records",
                        lambda path, *a, **k: opened.append(path) or real(path, *a, **k))
    run = RunFile(offline["path"], state_time=True)
    assert opened == [offline["path"]]
    assert run.metadata["solver"] == "improved" and run.lag_s == 0.002


def test_signals_read_from_their_bytes_are_what_rclpy_deserializes(offline):
    fields = {f"{NS}/{topic}": field for topic, field in
              [*SIGNALS.values(), *LINE_SIGNALS.values()]}
    checked = set()
    for schema, channel, message in read_messages(offline["path"]):
        field = fields.get(channel.topic)
        if field is None:
            continue
        assert schema.name == field.type_name
        reference = field.of_message(deserialize_message(message.data,
                                                          message_class(schema.name)))
        assert field.of_cdr(message.data) == reference
        checked.add(channel.topic)
    assert checked == set(fields)


def test_a_cut_or_incomplete_signal_payload_is_refused_naming_it(offline):
    schema, channel, message = next(
        m for m in read_messages(offline["path"]) if m[1].topic == f"{NS}/thrust")
    field = SIGNALS["thrust_n"][1]
    with pytest.raises(RunFileError, match=r"/thrust at log time \d+ ns: a payload of 24 bytes "
                       "is not a valid geometry_msgs/msg/WrenchStamped message"):
        signal_value("f.mcap", channel.topic, message.log_time, schema, field, message.data[:24])
    speed = SIGNALS["nl_rpm"][1]  # a JointState without velocity
    bare = next(m for m in read_messages(offline["path"]) if m[1].topic == f"{NS}/rotor/low_speed")
    msg = deserialize_message(bare[2].data, message_class(bare[0].name))
    msg.velocity = []
    with pytest.raises(RunFileError, match="a sensor_msgs/msg/JointState without the field"):
        signal_value("f.mcap", bare[1].topic, 0, bare[0], speed, serialize_message(msg))
    assert signal_value("f.mcap", channel.topic, 0, schema, field, message.data) > 0.0


@pytest.mark.parametrize("name,solver,step", [("e2_nr.mcap", "nr", 0.025),
                                              ("e2_improved.mcap", "improved", 0.001)])
def test_reference_bags_read_back(name, solver, step):
    path = BAGS / name
    assert path.is_file(), f"{path} missing (see bags/README.md)"
    assert path.stat().st_size < 5_000_000
    with AnyReader([path]) as reader:
        topics = {t: i.msgtype for t, i in reader.topics.items()}
        assert topics == expected_topics()
        for topic, info in reader.topics.items():
            want = 7 if topic == "/diagnostics" else 601  # 6 s at 100 Hz; diagnostics 1 Hz
            assert info.msgcount == want, topic
        conn = next(c for c in reader.connections if c.topic == f"{NS}/rotor/low_speed")
        last = None
        for _, t_ns, raw in reader.messages(connections=[conn]):
            msg = reader.deserialize(raw, conn.msgtype)
            last = (t_ns, msg.velocity[0] * 30 / math.pi)
        assert last[0] == 6_000_000_000 and 5000 < last[1] < 7000
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_header().profile == "ros2"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}["vce_ros_run"]
    assert meta["solver"] == solver and float(meta["step_s"]) == step
    assert meta["scenario"] == "E2_fuel_cut" and float(meta["publish_rate_hz"]) == 100.0


def test_reference_improved_against_nr():
    out = vce_sim("compare", BAGS / "e2_improved.mcap", BAGS / "e2_nr.mcap", "--json")
    assert out["a"]["solver"] == "improved" and out["b"]["solver"] == "nr"
    assert out["common_interval_s"] == [0.0, 6.0]
    for name, s in out["signals"].items():
        assert math.isfinite(s["rmse_pct"]) and math.isfinite(s["max_rel_pct"]), name
        assert s["settled_max_rel_pct"] < 0.1, name  # 1e-3 relative over the last second
    # the transient differs (NR at 25 ms is coarser): not zero, but not wild either
    assert 0.0 < out["signals"]["thrust_n"]["rmse_pct"] < 5.0
    assert 0.5 < out["J"]["fan"] <= 1.0
    # NR's 25 ms co-operating lines turn where the 1 ms ones are smooth: below 5, not far
    # (J on the common model times: NR's 25 ms samples)
    assert out["signals"]["thrust_n"]["times"] == "B"
    assert 4.0 < out["J"]["total"] < 4.99


def test_plots(tmp_path, offline):
    out = vce_sim("compare", BAGS / "e2_improved.mcap", BAGS / "e2_nr.mcap", "--plots",
                  tmp_path / "plots", "--json")
    names = {os.path.basename(p) for p in out["plots"]}
    assert names == {"fig10_time_histories.png", "mixer_ratios.png",
                     "fan_cooperating_line.png"}
    for p in out["plots"]:
        with open(p, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        assert os.path.getsize(p) > 20_000


def test_live_recording_has_the_same_layout(tmp_path, offline):
    """vce_plant (clock sim, 10x) records for a few seconds; topics and types as offline."""
    bag = tmp_path / "live.mcap"
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    log = open(tmp_path / "plant.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args",
                             "-p", "clock:=sim", "-p", "real_time_factor:=10.0",
                             "-p", "publish_rate:=2.0", "-p", f"record:={bag}"],
                            stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (bag.exists() and bag.stat().st_size > 20_000):
            assert proc.poll() is None, (tmp_path / "plant.log").read_text()
            time.sleep(0.2)
        time.sleep(2.0)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
        log.close()
    with AnyReader([bag]) as live, AnyReader([offline["path"]]) as off:
        live_topics = {t: i.msgtype for t, i in live.topics.items()}
        off_topics = {t: i.msgtype for t, i in off.topics.items()}
    assert live_topics.pop("/clock") == "rosgraph_msgs/msg/Clock"  # a sim-clock plant only
    for topic, cls in device_topics().items():  # the live plant's actuators and sensors
        assert live_topics.pop(f"{NS}/{topic}") == msgtype(cls)
    # subscribed live; offline only in a flight profile's, a reheat scenario's file, or where
    # the scenario has the geometry's tables
    for name in AMBIENT_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS:
        assert live_topics.pop(f"{NS}/cmd/{name}") == "std_msgs/msg/Float64"
    assert live_topics == off_topics == expected_topics()
    # compare reads a live file too (no commands: its origin is its first message)
    res, a, _ = compare(bag, offline["path"])
    assert a.origin == "first message" and res["a"]["solver"] == "improved"
    for name, s in res["signals"].items():
        assert s["rmse_pct"] is not None and math.isfinite(s["rmse_pct"]), name


# --------------------------------------------------------------------------- common model times

def test_common_times_prefers_shared_samples():
    a = np.arange(0, 1_000_001, 1000)  # us: every ms
    b = np.arange(0, 1_000_001, 50_000)[[i for i in range(21) if i != 7]]  # one missing
    keys, basis = common_times(a, b)
    assert basis == "shared" and np.array_equal(keys, b)
    keys, basis = common_times(a, b + 500)  # B's samples fall between A's
    assert basis == "B" and np.array_equal(keys, b + 500)
    keys, basis = common_times(b + 500, a)
    assert basis == "A" and np.array_equal(keys, b + 500)


def test_sample_is_exact_at_own_samples_and_interpolates_between(offline):
    run = RunFile(offline["path"])
    t, v = run.series["thrust_n"]
    keys = np.round(t * 1e6).astype(np.int64)
    assert np.array_equal(run.sample("thrust_n", keys), v)
    mid = (keys[:-1] + keys[1:]) // 2
    assert np.allclose(run.sample("thrust_n", mid), 0.5 * (v[:-1] + v[1:]), rtol=1e-12)


def test_legend_names_what_differs():
    a, b = RunFile(BAGS / "e2_improved.mcap"), RunFile(BAGS / "e2_nr.mcap")
    la, lb = legend_labels(a, b)
    assert la.startswith("A: ") and "solver improved" in la and "step_s 0.001" in la
    assert lb.startswith("B: ") and "solver nr" in lb and "step_s 0.025" in lb
    same = legend_labels(a, a)
    assert same[0] == "A: e2_improved.mcap (same configuration)"


def test_plain_axes_have_no_offset():
    from vce_ros.tools import plots  # matplotlib: imported by the tests that draw

    fig, ax = plots.plt.subplots()
    ax.plot([0.0, 1.0], [1.0, 1.0 + 1e-10])
    plots.plain_axes(ax)
    fig.canvas.draw()
    assert ax.yaxis.get_major_formatter().get_offset() == ""
    plots.plt.close(fig)


def _rerun_pair(tmp):
    """A live NR run and its commands_from re-run.

    The original publishes twice per model step (25 ms at 80 Hz on a 1 x sim clock), so it
    holds every step and the re-run's samples are all among its samples.
    """
    scenario = tmp / "cut.yaml"
    scenario.write_text("name: cut\nduration_s: 2.0\nmode: double_bypass\ncommands:\n"
                        "  fuel_flow: [[0.0, 1.588], [0.5, 1.588], [0.55, 1.2], [2.0, 1.2]]\n")
    original, rerun = tmp / "original.mcap", tmp / "rerun.mcap"
    common = ("solver:=nr", "step:=0.025", "clock:=sim")
    lis = Listener(RERUN_DOMAIN_ID, {"/clock": Clock})
    procs = []
    try:
        procs.append(start(tmp, "original", "vce_plant", RERUN_DOMAIN_ID, params=common + (
            "real_time_factor:=1.0", "publish_rate:=80.0", f"record:={original}")))
        lis.spin_until(lambda: lis.clock_s() > 0, START_S, "original plant", procs)
        procs.append(start(tmp, "scenario", "vce_scenario", RERUN_DOMAIN_ID,
                           args=(str(scenario),), params=("use_sim_time:=true",)))
        assert wait_exit(procs[-1], 60.0) == 0, procs[-1].log_path.read_text()
        fresh = time.monotonic() + 0.5  # the listener did not spin while the player ran
        lis.spin_until(lambda: time.monotonic() > fresh, 5.0, "fresh clock", procs[:1])
        end = lis.clock_s() + 0.2
        lis.spin_until(lambda: lis.clock_s() > end, 30.0, "end of the original", procs[:1])
        stop(procs[0])
        drained = time.monotonic() + 0.5  # the original's last /clock messages come in
        lis.spin_until(lambda: time.monotonic() > drained, 5.0, "the original's last clock")
        last_original = lis.clock_s()
        procs.append(start(tmp, "rerun", "vce_plant", RERUN_DOMAIN_ID, params=common + (
            "real_time_factor:=2.0", "publish_rate:=10.0", f"commands_from:={original}",
            f"record:={rerun}")))
        # any other clock is the re-run's (discovery may take longer than its first second)
        lis.spin_until(lambda: lis.clock_s() != last_original, START_S, "re-run's clock",
                       procs[-1:])
        lis.spin_until(lambda: lis.clock_s() > end + 0.3, 60.0, "re-run", procs[-1:])
    finally:
        for proc in procs:
            stop(proc)
        lis.close()
    assert all(p.returncode == 0 for p in procs), [p.log_path.read_text() for p in procs]
    return original, rerun


def test_run_and_its_commands_from_rerun_compare_as_identical(tmp_path):
    original, rerun = _rerun_pair(tmp_path)
    res, a, b = compare(original, rerun)
    assert res["J"]["total"] == pytest.approx(5.0, abs=1e-6)
    for name, s in res["signals"].items():
        assert s["times"] == "shared" and s["samples"] >= 10, (name, s)
        assert s["rmse_pct"] == 0.0 and s["max_rel_pct"] == 0.0, (name, s)
    # the files were sampled at different instants: most of A's samples are not in B
    assert len(a.series["thrust_n"][0]) > 2 * len(b.series["thrust_n"][0])
    text = format_text(res)
    assert "model times both files sampled (recorded values, no interpolation)" in text
    assert len(plot(a, b, tmp_path / "plots")) == 3
