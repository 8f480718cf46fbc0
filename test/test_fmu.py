"""The FMU of ``vce_sim fmu``: its model description, E2 through fmpy, refusals.

fmpy runs the FMU in a separate host process (``fmu_host.py``). E2 at a 10 ms communication
step, the scenario's fuel table as the input signal, is compared output by output with
``vce_sim run e2_fuel_cut`` at the same solver and model step whose commands are held between
10 ms instants (``--devices ideal --publish-rate 100``: what the FMU gets from its host), read
back from its run file with rosbags and from its CSV trace.
"""
import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu, validate_model_description
from rosbags.highlevel import AnyReader

HERE = Path(__file__).resolve().parent
E2 = HERE.parent / "config" / "scenarios" / "e2_fuel_cut.yaml"
REL = 1e-9
STATIONS = ("2", "21", "13", "224", "3", "4", "6", "163", "65", "7", "8")


def _vce_sim(*args):
    out = subprocess.run([sys.executable, "-m", "vce_ros.tools.cli", *args, "--json"],
                         capture_output=True, text=True, timeout=600)
    return out.returncode, json.loads(out.stdout)


def _host(fmu, tmp_path, *args):
    """Run fmu_host.py; its JSON (``result``, ``log``, ``error``) and its exit code."""
    out = tmp_path / f"host{len(list(tmp_path.glob('host*.json')))}.json"
    proc = subprocess.run([sys.executable, str(HERE / "fmu_host.py"), str(fmu), str(out),
                           *args], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    path = tmp_path_factory.mktemp("fmu") / "engine.fmu"
    code, out = _vce_sim("fmu", str(path), "--solver", "improved", "--step", "0.001")
    assert code == 0, out
    assert out["fmu"] == str(path) and path.stat().st_size == out["bytes"]
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """vce_sim run e2_fuel_cut with the commands held between 10 ms instants."""
    folder = tmp_path_factory.mktemp("ref")
    code, out = _vce_sim("run", str(E2), "--solver", "improved", "--step", "0.001",
                         "--devices", "ideal", "--publish-rate", "100",
                         "--out", str(folder / "e2.mcap"), "--csv", str(folder / "e2.csv"))
    assert code == 0, out
    topics = {}
    with AnyReader([folder / "e2.mcap"]) as reader:
        for conn, t_ns, raw in reader.messages():
            topics.setdefault(conn.topic, []).append(
                (round(t_ns / 1e7), reader.deserialize(raw, conn.msgtype)))
    with open(folder / "e2.csv") as fh:
        rows = list(csv.DictReader(fh))
    return topics, rows, out["final"]


def _topic_values(topics, topic, value):
    """(instant index at 100 Hz, value) of every message on ``topic``."""
    return np.array([(j, value(m)) for j, m in topics[topic]])


def test_model_description_validates_with_units(fmu):
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert validate_model_description(md, validate_variable_names=True,
                                      validate_model_structure=True) == []
    units = {u.name for u in md.unitDefinitions}
    by_name = {v.name: v for v in md.modelVariables}
    expected = {"fuel_flow": "kg/s", "nozzle_area": "m2", "altitude_m": "m",
                "rotor.low_speed": "rad/s", "thrust.net": "N", "thrust.gross": "N",
                "sfc": "kg/(N.h)", "stations.s4.total_temperature": "K",
                "stations.s3.total_pressure": "Pa", "step_s": "s"}
    for name, unit in expected.items():
        assert by_name[name].unit == unit and unit in units
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    causes = {c: sorted(v.name for v in md.modelVariables if v.causality == c)
              for c in ("parameter", "input", "output")}
    assert {"solver", "step_s", "engine_file", "health.fan.efficiency"} <= set(
        causes["parameter"])
    assert {"fuel_flow", "nozzle_area", "lpt_guide_area", "mode", "afterburner_fuel_flow",
            "nozzle_exit_ratio", "cdfs_igv_angle", "fvabi_area", "rvabi_area", "altitude_m",
            "mach", "isa_deviation_k"} <= set(causes["input"])
    assert len(causes["output"]) == 5 + 2 * len(STATIONS) + 3 + 1


def test_e2_at_10_ms_equals_vce_sim_run(fmu, reference, tmp_path):
    topics, rows, final = reference
    run = _host(fmu, tmp_path, "--step", "0.01", "--stop", "6.0", "--scenario", str(E2))
    assert run["error"] == "", run["log"]
    res = {k: np.array(v) for k, v in run["result"].items()}
    assert len(res["time"]) == 601 and np.allclose(res["time"], np.arange(601) * 0.01)
    kelvin = 273.15
    pairs = {"rotor.low_speed": ("rotor/low_speed", lambda m: m.velocity[0]),
             "rotor.high_speed": ("rotor/high_speed", lambda m: m.velocity[0]),
             "thrust.net": ("thrust", lambda m: m.wrench.force.x),
             "sfc": ("sfc", lambda m: m.vector.x)}
    for label in STATIONS:
        pairs[f"stations.s{label}.total_pressure"] = (
            f"stations/s{label}/total_pressure", lambda m: m.fluid_pressure)
        pairs[f"stations.s{label}.total_temperature"] = (
            f"stations/s{label}/total_temperature", lambda m: m.temperature + kelvin)
    for name, (topic, value) in pairs.items():
        ref = _topic_values(topics, "/vce/" + topic, value)
        assert len(ref) == 601, name
        got = res[name][ref[:, 0].astype(int)]
        np.testing.assert_allclose(got, ref[:, 1], rtol=REL, atol=0, err_msg=name)
    # the trace row of the last step before instant j is the state published at j
    trace = {c: np.array([float(r[c]) for r in rows]) for c in rows[0]}
    for comp in ("fan", "cdfs", "hpc"):
        np.testing.assert_allclose(res[f"surge_margin.{comp}"][1:], trace[f"sm_{comp}"][9::10],
                                   rtol=REL, atol=0, err_msg=comp)
    assert np.all(trace["status"] == 0) and np.all(res["status"] == 0)
    assert res["thrust.gross"][-1] == pytest.approx(final["gross_thrust_n"], rel=REL)
    assert res["thrust.net"][-1] < 0.7 * res["thrust.net"][0]  # the fuel cut took effect


def test_bad_parameters_refused_at_initialization(fmu, tmp_path):
    for start, text in ((["step_s=0"], "step 0.0 s outside the allowed 0.0001..0.1 s"),
                        (["solver=foo"], "solver 'foo' unknown; allowed: improved, "
                         "conventional, nr")):
        run = _host(fmu, tmp_path, "--stop", "0.1", "--start", *start)
        assert run["result"] is None and "fmi2ExitInitializationMode" in run["error"]
        assert [3, f"the engine cannot start: {text}"] in run["log"], run["log"]


def test_communication_step_must_be_whole_model_steps(fmu, tmp_path):
    run = _host(fmu, tmp_path, "--step", "0.0015", "--stop", "0.03")
    # fmi2Discard: fmpy ends the simulation at the last time the FMU reached, t = 0
    assert run["error"] == "" and max(run["result"]["time"]) == 0.0
    assert any(status == 3 and "communication step 0.0015 s is not a whole number of model "
               "steps of 0.001 s" in text for status, text in run["log"]), run["log"]
    run = _host(fmu, tmp_path, "--step", "0.005", "--stop", "0.03")  # 5 model steps: taken
    assert run["error"] == "" and len(run["result"]["time"]) == 7


def test_out_of_range_input_holds_and_reports_limit(fmu, tmp_path):
    run = _host(fmu, tmp_path, "--step", "0.01", "--stop", "0.2",
                "--input", "fuel_flow=1.588,0.05:9.0")
    assert run["error"] == ""
    res = {k: np.array(v) for k, v in run["result"].items()}
    assert np.all(res["status"][:6] == 0) and np.all(res["status"][6:] == 2)  # 9 refused
    speed = res["rotor.high_speed"]
    assert np.ptp(speed) < 1e-6 * speed[0]  # the trimmed engine holds its fuel flow
    warnings = [text for status, text in run["log"] if status == 1]
    assert len(warnings) == 1 and "fuel flow" in warnings[0] and "9" in warnings[0]
