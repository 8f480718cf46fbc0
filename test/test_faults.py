"""Fault injection without ROS: the fault lines, their states and effects, and the devices.

Each kind against its closed form (a bias adds, a drift grows at its rate from the onset,
a stuck channel holds the value at its onset, a dropout removes the channel, a stuck
actuator holds its position, a slow one moves at its rate limit times the factor), starts
and ends on whole model steps, and every bad line refused with one line naming the value.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.flowpath import U_MSV
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.plant import param_table
from vce_ros.engine.vocabulary import WARN
from vce_ros.devices.faults import FaultSet, parse_fault, parse_faults
from vce_ros.plant.start import ConfigError, start_model

SENSED = {"rotor/low_speed": "speed", "stations/s4/total_temperature": "temperature",
          "fuel_flow": "fuel_flow"}
ACTUATORS = {"fuel_flow": ("stuck", "slow"), "nozzle_area": ("stuck",), "lpt_guide_area": ()}
ENGINE = load_engine()
SPECS = param_table.param_specs(ENGINE)
DEFAULTS = {n: s.default for n, s in SPECS.items()}


def _set(lines, now_s=0.0):
    faults = FaultSet()
    faults.replace(parse_faults(lines, SENSED, ACTUATORS), now_s)
    return faults


@pytest.mark.parametrize("line, words", [
    ("bias sensed/rotor/low_speed", ["bias needs a value"]),
    ("bias sensed/rotor/low_sped 3", ["'sensed/rotor/low_sped'", "'sensed/rotor/low_speed'"]),
    ("bias rotor/low_speed 3", ["'rotor/low_speed'", "sensed/<topic> or actuators/<command>"]),
    ("bias sensed/rotor/low_speed abc", ["'abc' is not a number", "-30000..30000 rpm"]),
    ("bias sensed/rotor/low_speed 1e9", ["'1e9'", "-30000..30000 rpm"]),
    ("drift sensed/stations/s4/total_temperature inf", ["'inf'", "-3000..3000 K/s"]),
    ("stuck sensed/fuel_flow -1", ["'-1'", "0..10 kg/s"]),
    ("slow actuators/fuel_flow 0", ["factor '0'", "0.001..1"]),
    ("slow actuators/nozzle_area 0.5", ["rate limit", "actuators/nozzle_area has none"]),
    ("stuck actuators/lpt_guide_area", ["needs a modelled actuator"]),
    ("stuck actuators/fuel_flow 3", ["takes no value", "'3'"]),
    ("dropout sensed/rotor/low_speed 3", ["takes no value", "'3'"]),
    ("slow sensed/rotor/low_speed 0.5", ["'slow' unknown for a sensor", "dropout"]),
    ("bias actuators/fuel_flow 1", ["'bias' unknown for an actuator", "stuck, slow"]),
    ("wobble sensed/rotor/low_speed", ["'wobble' unknown", "bias, drift, stuck, dropout, slow"]),
    ("bias sensed/rotor/low_speed 1 start_s=3 end_s=2", ["end_s 2 s must be after start_s 3"]),
    ("bias sensed/rotor/low_speed 1 start_s=-1", ["start_s '-1'", "0..1e+07 s"]),
    ("bias sensed/rotor/low_speed 1 after=2", ["option 'after' unknown", "start_s, end_s"]),
    ("bias sensed/rotor/low_speed 1 2", ["one value only"]),
    ("bias", ["syntax: KIND TARGET [VALUE] [start_s=T] [end_s=T]"]),
    (5, ["5 is not a text"]),
])
def test_a_bad_fault_line_is_refused_in_one_line_naming_the_value(line, words):
    with pytest.raises(InputError) as err:
        parse_fault(line, SENSED, ACTUATORS)
    text = str(err.value)
    assert "\n" not in text and all(w in text for w in words), text


def test_a_kind_twice_on_one_target_is_refused_and_a_list_must_be_a_list():
    with pytest.raises(InputError, match="bias on sensed/fuel_flow is given twice"):
        parse_faults(["bias sensed/fuel_flow 0.1", "bias sensed/fuel_flow 0.2"], SENSED,
                     ACTUATORS)
    with pytest.raises(InputError, match="not a list of texts"):
        parse_faults("bias sensed/fuel_flow 0.1", SENSED, ACTUATORS)


def test_bias_adds_drift_grows_from_the_onset_and_both_end_on_time():
    faults = _set(["bias sensed/rotor/low_speed 50 start_s=1 end_s=3",
                   "drift sensed/rotor/low_speed -2 start_s=2"])
    sensed = {"rotor/low_speed": 7000.0, "fuel_flow": 1.2}
    assert faults.next_change_s == 1.0 and not faults.update(0.5, sensed)
    assert faults.apply_sensed(sensed, 0.5) == sensed
    assert faults.update(1.0, sensed) and faults.next_change_s == 2.0
    assert faults.apply_sensed(sensed, 1.5)["rotor/low_speed"] == 7050.0
    faults.update(2.0, sensed)
    assert faults.apply_sensed(sensed, 2.5) == {"rotor/low_speed": 7049.0, "fuel_flow": 1.2}
    faults.update(3.0, sensed)
    assert faults.apply_sensed(sensed, 4.0)["rotor/low_speed"] == pytest.approx(7000.0 - 4.0)
    assert [f.kind for f in faults.active] == ["drift"] and faults.next_change_s == math.inf


def test_stuck_holds_the_value_at_its_onset_or_the_given_one_and_dropout_removes():
    faults = _set(["stuck sensed/rotor/low_speed start_s=1", "stuck sensed/fuel_flow 0.5",
                   "dropout sensed/stations/s4/total_temperature start_s=1 end_s=2"])
    faults.update(0.0, {"rotor/low_speed": 7000.0, "fuel_flow": 1.2})
    faults.update(1.0, {"rotor/low_speed": 7100.0, "fuel_flow": 1.3})
    later = {"rotor/low_speed": 7900.0, "fuel_flow": 1.6, "stations/s4/total_temperature": 1700}
    assert faults.apply_sensed(later, 1.5) == {"rotor/low_speed": 7100.0, "fuel_flow": 0.5}
    faults.update(2.0, later)
    assert faults.apply_sensed(later, 2.5)["stations/s4/total_temperature"] == 1700


def test_a_fault_given_again_keeps_its_onset_and_a_late_start_starts_now():
    faults = _set(["drift sensed/fuel_flow 0.01"], now_s=5.0)
    faults.update(5.0, {"fuel_flow": 1.0})
    faults.replace(parse_faults(["drift sensed/fuel_flow 0.01", "bias sensed/fuel_flow 0.1"],
                                SENSED, ACTUATORS), 7.0)
    faults.update(7.0, {"fuel_flow": 1.0})
    assert faults.apply_sensed({"fuel_flow": 1.0}, 9.0)["fuel_flow"] == pytest.approx(1.14)
    faults.replace([], 9.0)
    assert faults.active == [] and faults.status()[0] == 0


def test_status_lists_each_fault_with_its_state_warn_while_one_is_active():
    faults = _set(["bias sensed/rotor/low_speed 50 start_s=1", "slow actuators/fuel_flow 0.25"])
    faults.update(0.0, {})
    level, msg, kv = faults.status()
    kv = dict(kv)
    assert level == WARN and "1 injected fault(s) active: slow actuators/fuel_flow" in msg
    assert kv["faults_active"] == "1"
    assert kv["bias sensed/rotor/low_speed"] == "pending from 1.000 s: +50 rpm bias"
    assert kv["slow actuators/fuel_flow"] == "active since 0.000 s: rate limit x 0.25"
    assert faults.actuator("fuel_flow") == (False, 0.25)
    record = json.loads(faults.record(0.5))
    assert record["model_time_s"] == 0.5 and [f["active"] for f in record["faults"]] == [
        False, True]


def _started(faults, **values):
    return start_model(ENGINE, dict(DEFAULTS, faults=faults, **values), SPECS)


def test_devices_stuck_and_slow_actuators_start_on_their_step():
    low, high, _ = command_limits(ENGINE)["nozzle_area"]
    started = _started(["stuck actuators/nozzle_area start_s=0.1",
                        "slow actuators/lpt_guide_area 0.25 start_s=0.1"])
    dev, sim = started.devices, started.sim
    a8, alt = float(sim.cond.u[1]), float(sim.cond.u[2])
    dev.command("nozzle_area", 0.9 * a8)
    dev.command("lpt_guide_area", 0.95 * alt)
    dev.advance(100, 0.0)  # 0.1 s: A8 moved at its rate, then froze at step 100
    frozen = float(sim.cond.u[1])
    assert frozen == pytest.approx(a8 - 0.1 * (high - low) / 2.0, rel=1e-9)
    alt_low, alt_high, _ = command_limits(ENGINE)["lpt_guide_area"]
    alt_before = float(sim.cond.u[2])
    dev.advance(20, 0.0)
    assert float(sim.cond.u[1]) == frozen and dev.actuator_states()["nozzle_area"] == (
        frozen, pytest.approx(0.9 * a8))
    rate = (alt_before - float(sim.cond.u[2])) / 0.02
    assert rate == pytest.approx(0.25 * (alt_high - alt_low) / 1.0, rel=1e-9)
    dev.set_faults([])
    dev.advance(2000, 0.0)
    assert float(sim.cond.u[1]) == pytest.approx(0.9 * a8)


def test_devices_sensed_values_carry_the_faults_and_bad_ones_stop_the_start():
    started = _started(["bias sensed/rotor/low_speed 50", "dropout sensed/fuel_flow"],
                       sensors="ideal")
    sensed = started.devices.sensed()
    rec = started.recovery.record
    assert sensed["rotor/low_speed"] == rec["nl_rpm"] + 50.0 and "fuel_flow" not in sensed
    with pytest.raises(ConfigError, match="no sensed channel 'sensed/stations/s5"):
        _started(["bias sensed/stations/s5/total_pressure 10"])
    with pytest.raises(ConfigError, match="stuck needs a modelled actuator"):
        _started(["stuck actuators/fuel_flow"], actuators="ideal")
    assert np.isfinite(started.sim.cond.u[:U_MSV + 1]).all()  # the geometry: NaN, scheduled


def test_a_scenario_plays_its_fault_lines_untimed_and_its_health_every_tenth_second():
    from vce_ros.engine.scenario import Scenario
    from vce_ros.plant.scenario_params import ParameterSchedule
    doc = {"duration_s": 2.0, "commands": {"fuel_flow": [[0.0, 1.4]]},
           "health": {"fan": {"efficiency": [[0.0, 0.0], [1.0, -0.02]]}},
           "faults": ["bias sensed/rotor/low_speed 20 start_s=0.5 end_s=1.5",
                      "stuck actuators/nozzle_area start_s=1"]}
    schedule = ParameterSchedule(Scenario(doc, engine=ENGINE))
    assert schedule.due(0.0) == {"faults": [], "health.fan.efficiency": 0.0}
    assert schedule.due(0.05) == {}  # health at most every 0.1 s, nothing else changed
    assert schedule.due(0.5) == {"faults": ["bias sensed/rotor/low_speed 20"],
                                 "health.fan.efficiency": pytest.approx(-0.01)}
    assert schedule.due(1.2)["faults"] == ["bias sensed/rotor/low_speed 20",
                                           "stuck actuators/nozzle_area"]
    assert schedule.due(1.5) == {"faults": ["stuck actuators/nozzle_area"]}  # health held
    with pytest.raises(InputError, match="faults is a text of"):
        Scenario(dict(doc, faults="bias"), engine=ENGINE)
    with pytest.raises(InputError, match="kind 'wobble' unknown"):
        ParameterSchedule(Scenario(dict(doc, faults=["wobble sensed/fuel_flow"]),
                                   engine=ENGINE))
