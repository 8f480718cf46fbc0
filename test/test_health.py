"""Engine health deltas: gas-path signs, the three solvers at steady state, tables, the node.

Expected signs of a 2 % fan efficiency loss at fixed fuel flow (gas-path analysis, e.g.
Saravanamuttoo et al., Gas Turbine Theory, ch. 9 off-design, and Volponi's fault signatures):
the fan needs more work for its pressure ratio, so the LP turbine, at nearly the same
expansion, drives the LP spool slower (nL down); less air passes (W2 down) and the same fuel
heats less air (Tt4 up); the nozzle gets less momentum, so thrust falls and SFC rises.
"""
import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from geometry_msgs.msg import WrenchStamped
from std_msgs.msg import Float64MultiArray

from ros_helpers import Listener, bag_series, domain, start, stop
from vce_ros.engine.definition import load_engine
from vce_ros.engine.health import (HEALTH_KEYS, health_from_doc, health_table,
                                   new_engine_health, with_health)
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import (SOLVERS, Simulation, run_scenario, settle,
                                               steady_record)
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.runs.runfile import run_to_file

DOMAIN_ID = domain(59)  # 80 + n: the README blocks (test_readme)
NS = "/vce"
KEYS = ("nl_rpm", "nh_rpm", "w2_kg_s", "thrust_n", "sfc_kg_per_n_h")


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def _health(**deltas):
    """(5, 2) table with the named cells (``fan_efficiency=-0.02``) set."""
    h = new_engine_health()
    for key, value in deltas.items():
        h.flat[HEALTH_KEYS.index(key.replace("_", "."))] = value
    return h


def _tt4(rec):
    return rec["stations"]["4"]["tt_k"]


def test_fan_efficiency_loss_at_design_fuel_has_the_gas_path_signs(engine):
    cond = Conditions(engine, engine.design_fuel_flow)
    new = steady_record(engine, "nr", cond)
    worn = steady_record(with_health(engine, _health(fan_efficiency=-0.02)), "nr", cond)
    assert new["converged"] and worn["converged"]
    assert worn["health"]["fan.efficiency"] == -0.02
    assert 1.001 < _tt4(worn) / _tt4(new) < 1.03
    assert 0.97 < worn["nl_rpm"] / new["nl_rpm"] < 0.999
    assert worn["w2_kg_s"] < new["w2_kg_s"]
    assert worn["thrust_n"] < new["thrust_n"]
    assert 1.001 < worn["sfc_kg_per_n_h"] / new["sfc_kg_per_n_h"] < 1.03


@pytest.mark.parametrize("solver", SOLVERS)
def test_health_set_while_running_settles_where_nr_trims_the_worn_engine(engine, solver):
    health = _health(fan_efficiency=-0.02, hpc_flow=-0.01, hpt_efficiency=-0.01)
    cond = Conditions(engine, 0.9 * engine.design_fuel_flow)
    ref = steady_record(with_health(engine, health), "nr", cond)
    sim = Simulation(engine, solver, None, Conditions(engine, 0.9 * engine.design_fuel_flow))
    before = sim.record()
    sim.set_health(health)
    settled, _ = settle(sim)
    sim.advance(1)
    rec = sim.record()
    assert settled and rec["converged"]
    assert before["thrust_n"] / rec["thrust_n"] > 1.005  # it moved ...
    worst = max(abs(rec[k] / ref[k] - 1.0) for k in KEYS)
    assert max(worst, abs(_tt4(rec) / _tt4(ref) - 1.0)) <= 1e-6  # ... to NR's point
    assert not np.array_equal(engine.scales, sim.engine.scales)  # the caller's engine kept
    assert np.array_equal(engine.scales, engine.new_scales)


def test_health_deltas_are_checked_with_one_line_naming_value_and_range():
    with pytest.raises(InputError, match=r"engine.yaml: health.fan.efficiency 0.1 is outside "
                                         r"the allowed -0.2..0.05"):
        health_from_doc({"fan": {"efficiency": 0.1}}, "engine.yaml: health")
    with pytest.raises(InputError, match="health.fam unknown; allowed: fan, cdfs"):
        health_from_doc({"fam": {"flow": 0.0}}, "health")
    with pytest.raises(InputError, match="health.hpt.area unknown; allowed: efficiency, flow"):
        health_from_doc({"hpt": {"area": 0.0}}, "health")
    with pytest.raises(InputError, match=r"a \(5, 2\) table"):
        health_table([0.0, 0.0])
    assert health_from_doc({"lpt": {"flow": -0.03}}, "h")[4, 1] == -0.03


def test_engine_yaml_health_rescales_the_maps(engine, tmp_path_factory):
    doc = yaml.safe_load(open(engine.path).read())
    doc["maps"] = {c: os.path.join(os.path.dirname(engine.path), m)
                   for c, m in doc["maps"].items()}
    doc["health"] = {"hpc": {"efficiency": -0.03, "flow": 0.02}}
    # a short folder: messages clip a path to 80 characters (inputs.clip), and a worker's
    # tmp_path (.../popen-gw0/test_engine_yaml_health_rescal0) would cut the file name
    path = tmp_path_factory.mktemp("worn") / "worn.yaml"
    path.write_text(yaml.safe_dump(doc))
    worn = load_engine(str(path))
    assert np.array_equal(worn.new_scales, engine.new_scales)
    assert worn.scales[2, 2] == engine.scales[2, 2] * 0.97
    assert worn.scales[2, 0] == engine.scales[2, 0] * 1.02
    assert worn.health[2].tolist() == [-0.03, 0.02] and not worn.health[[0, 1, 3, 4]].any()
    doc["health"]["hpc"]["flow"] = 0.06
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(InputError, match=r"worn.yaml: health.hpc.flow 0.06 is outside"):
        load_engine(str(path))


def test_scenario_health_table_degrades_a_run(engine):
    doc = {"duration_s": 2.0, "commands": {"fuel_flow": [[0.0, 1.588]]},
           "health": {"fan": {"efficiency": [[0.0, 0.0], [1.0, -0.03]]}}}
    scen = Scenario(doc, engine=engine)
    assert scen.health_at(0.5, engine)[0, 0] == pytest.approx(-0.015)
    result = run_scenario(engine, scen, "nr")
    final, failures = result.final, result.failed_steps
    assert failures == 0 and final["health"]["fan.efficiency"] == -0.03
    ref = steady_record(with_health(engine, _health(fan_efficiency=-0.03)), "nr",
                        Conditions(engine, 1.588))
    assert final["thrust_n"] == pytest.approx(ref["thrust_n"], rel=2e-3)
    bad = dict(doc, health={"fan": {"efficiency": [[0.0, -0.5]]}})
    with pytest.raises(InputError, match=r"health.fan.efficiency at t = 0 s: -0.5 is outside"):
        Scenario(bad, "s.yaml", engine)


def _set_double(listener, name, value):
    client = listener.node.create_client(SetParameters, f"{NS}/vce_plant/set_parameters")
    assert client.wait_for_service(timeout_sec=20.0)
    fut = client.call_async(SetParameters.Request(parameters=[ParameterMsg(
        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                        double_value=value))]))
    listener.spin_until(fut.done, 10.0, f"set {name}")
    return fut.result().results[0]


def test_node_health_parameter_changes_the_health_topic_and_thrust(tmp_path):
    record = tmp_path / "health.mcap"
    plant = start(tmp_path, "plant", "vce_plant", DOMAIN_ID, (),
                  ("solver:=nr", "clock:=sim", "real_time_factor:=5.0", "publish_rate:=20.0",
                   f"record:={record}"))
    listener = Listener(DOMAIN_ID, {f"{NS}/health": Float64MultiArray,
                                    f"{NS}/thrust": WrenchStamped})
    try:
        listener.spin_until(lambda: len(listener.last) == 2, 60.0, "health and thrust",
                            (plant,))
        first = listener.last[f"{NS}/health"]
        assert list(first.data) == [0.0] * 10
        assert first.layout.dim[0].label.startswith("component:fan,cdfs")
        thrust_new = listener.last[f"{NS}/thrust"].wrench.force.x
        refused = _set_double(listener, "health.fan.efficiency", -0.5)
        assert not refused.successful and "Min: -0.2, Max: 0.05" in refused.reason
        assert _set_double(listener, "health.fan.efficiency", -0.04).successful
        listener.spin_until(lambda: listener.last[f"{NS}/health"].data[0] == -0.04, 20.0,
                            "health on the topic", (plant,))
        listener.spin_until(lambda: listener.last[f"{NS}/thrust"].wrench.force.x
                            < 0.99 * thrust_new, 30.0, "thrust drop", (plant,))
    finally:
        listener.close()
        stop(plant)
    recorded = bag_series(record, ("/health",))["/health"][1]
    assert recorded[0][0] == 0.0 and recorded[-1][0] == -0.04


def _script(name):
    path = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_degradation_unit_runs_to_failure_the_same_from_its_seed():
    dataset = _script("degradation_dataset")
    rows = dataset.unit_history((3, 5))
    assert rows == dataset.unit_history((3, 5))
    assert [r["cycle"] for r in rows] == list(range(1, len(rows) + 1))
    assert rows[-1]["RUL"] == 0 and rows[0]["RUL"] == len(rows) - 1 > 50
    assert rows[-1]["hpc_efficiency_delta"] > dataset.FAILURE_DELTA
    assert rows[-1]["T5_residual"] > rows[0]["T5_residual"] + 0.01  # a hotter, worn engine


def test_run_file_records_the_scenario_health_profile(engine, tmp_path):
    scen = Scenario({"duration_s": 1.0, "commands": {"fuel_flow": [[0.0, 1.588]]},
                     "health": {"hpt": {"flow": [[0.0, 0.0], [1.0, -0.02]]}}}, engine=engine)
    path = tmp_path / "worn.mcap"
    run_to_file(engine, scen, str(path), "nr", publish_rate=10.0)
    recorded = bag_series(path, ("/health",))["/health"][1]
    hpt_flow = [row[HEALTH_KEYS.index("hpt.flow")] for row in recorded]
    # held from each publish instant to the next: the last interval (0.9..1 s) ran at 0.9 s's
    assert hpt_flow[0] == 0.0 and hpt_flow[-1] == pytest.approx(-0.018, abs=1e-12)
    assert all(b <= a for a, b in zip(hpt_flow, hpt_flow[1:]))
