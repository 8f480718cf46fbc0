"""The plant's devices without ROS: actuators, sensors, the watchdog, saturation, the config.

The actuator and sensor responses are checked against their closed forms (a ramp at the
rate limit, the exponential of a lag); with every device ideal, stepping through ``Devices``
gives the very records that stepping the simulation directly gives.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.plant import command_intake, param_table
from vce_ros.devices.actuators import ActuatorConfig, Actuators
from vce_ros.devices.device_set import ideal, load_config
from vce_ros.devices.sensors import SensorConfig, Sensors, channels, state_values
from vce_ros.plant.start import start_model
from vce_ros.devices.watchdog import CommandWatchdog

ENGINE = load_engine()
SPECS = param_table.param_specs(ENGINE)
DEFAULTS = {n: s.default for n, s in SPECS.items()}
DT = 0.001
U = np.array([1.0, 0.2, 1.0, 1.0])  # fuel kg/s, A8 m^2, ALT m^2, MSV target


def _one(name, config, position, command_range):
    acts = {n: ActuatorConfig(False) for n in ("fuel_flow", "nozzle_area", "lpt_guide_area")}
    acts[name] = config
    held = {"fuel_flow": 1.0, "nozzle_area": 0.2, "lpt_guide_area": 1.0, name: position}
    ranges = {n: (0.0, 10.0) for n in acts}
    ranges[name] = command_range
    return Actuators(acts, held, ranges)


def test_rate_limit_ramps_at_the_travel_per_full_travel_time():
    acts = _one("nozzle_area", ActuatorConfig(True, 0.0, 2.0), 0.16, (0.14, 0.18))
    acts.command("nozzle_area", 0.18)
    rows = acts.inputs(U, 1500, DT)
    a8 = rows[:, 1]
    rate = 0.04 / 2.0  # m^2/s
    assert np.allclose(np.diff(a8[:1000]), rate * DT, rtol=1e-9, atol=0)
    assert a8[0] == pytest.approx(0.16 + rate * DT, rel=1e-12)
    assert a8[998] < 0.18 and a8[999] == 0.18 and np.all(a8[999:] == 0.18)
    assert np.all(rows[:, [0, 2, 3]] == U[[0, 2, 3]])  # the other columns hold
    assert acts.inputs(U, 10, DT) is None  # settled: the model steps at constant commands


def test_place_settles_an_actuator_at_once_mid_travel():
    """A reset or trim places the actuator: no travel left from the old demand."""
    acts = _one("nozzle_area", ActuatorConfig(True, 0.0, 2.0), 0.14, (0.14, 0.18))
    acts.command("nozzle_area", 0.18)
    assert acts.inputs(U, 10, DT)[-1, 1] < 0.18  # moving
    acts.place("nozzle_area", 0.15)
    assert acts.inputs(U, 10, DT) is None and acts.items["nozzle_area"].position == 0.15
    assert acts.place("mode", 0.0) == 0.0  # no actuator: the command itself


def test_place_leaves_a_stuck_actuator_where_it_is_and_moves_its_demand():
    """A reset or trim does not free a stuck actuator (the fault is the truth)."""
    acts = _one("nozzle_area", ActuatorConfig(True, 0.0, 2.0), 0.16, (0.14, 0.18))
    acts.set_faults(lambda name: (True, 1.0))
    assert acts.place("nozzle_area", 0.15) == 0.16
    act = acts.items["nozzle_area"]
    assert act.position == 0.16 and act.demand == 0.15 and acts.inputs(U, 10, DT) is None
    acts.set_faults(lambda name: (False, 1.0))  # the fault ends: it travels to the demand
    assert acts.inputs(U, 10, DT)[-1, 1] < 0.16


def test_first_order_lag_follows_its_exponential():
    tau = 0.03
    acts = _one("fuel_flow", ActuatorConfig(True, tau, 0.0), 1.0, (0.3, 1.8))
    acts.command("fuel_flow", 1.5)
    wf = acts.inputs(U, 200, DT)[:, 0]
    k = np.arange(1, 201)
    assert np.allclose(wf, 1.5 - 0.5 * np.exp(-k * DT / tau), rtol=0, atol=1e-12)


def test_lag_with_rate_limit_is_slower_than_either():
    lag_only = _one("fuel_flow", ActuatorConfig(True, 0.03, 0.0), 0.3, (0.3, 1.8))
    both = _one("fuel_flow", ActuatorConfig(True, 0.03, 0.2), 0.3, (0.3, 1.8))
    for acts in (lag_only, both):
        acts.command("fuel_flow", 1.8)
    a, b = lag_only.inputs(U, 100, DT)[:, 0], both.inputs(U, 100, DT)[:, 0]
    assert np.all(b <= a) and np.max(np.diff(b)) <= 1.5 / 0.2 * DT * (1 + 1e-12)


def test_an_ideal_actuator_is_not_there_and_the_travel_clamps():
    acts = _one("fuel_flow", ActuatorConfig(False), 1.0, (0.3, 1.8))
    assert not acts.command("fuel_flow", 1.2) and acts.inputs(U, 5, DT) is None
    acts = _one("lpt_guide_area", ActuatorConfig(True, 0.0, 0.0, (0.95, 1.05)), 1.0, (0.9, 1.1))
    acts.command("lpt_guide_area", 1.1)
    assert acts.inputs(U, 1, DT)[0, 2] == 1.05  # no lag, no rate limit: at once, clamped
    acts.set_range("lpt_guide_area", (0.9, 1.0))  # an explicit travel does not follow
    assert acts.items["lpt_guide_area"].high == 1.05


def _values():
    sim = start_model(ENGINE, DEFAULTS, SPECS).sim
    return state_values(sim.st, sim.ax, U), sim.record()


def _sensors(kinds, stations=("4",), period=0.01, seed=1):
    """Sensors of ``stations``, the model values they read, topic -> index, the record."""
    sensors = Sensors(kinds, period, seed, DT)
    values, rec = _values()
    sensors.set_channels(stations, values)
    index = {topic: i for topic, _, i in channels(stations)}
    return sensors, values, index, rec


def _kinds(**on):
    return {k: on.get(k, SensorConfig(False))
            for k in ("temperature", "pressure", "speed", "fuel_flow", "position")}


def test_channels_read_the_true_topics_values():
    sensors, values, index, rec = _sensors(_kinds())
    assert values[index["stations/s4/total_temperature"]] == rec["stations"]["4"]["tt_k"]
    assert values[index["stations/s4/total_pressure"]] == rec["stations"]["4"]["pt_pa"]
    assert values[index["rotor/high_speed"]] == rec["nh_rpm"]
    assert values[index["fuel_flow"]] == rec["fuel_flow_kg_s"]
    assert values[index["actuators/nozzle_area"]] == U[1]
    assert sensors.sensed(values) == {t: values[i] for t, i in index.items()}  # all ideal


def test_thermocouple_lag_is_the_sampled_exponential():
    sensors, values, index, rec = _sensors(_kinds(temperature=SensorConfig(True, 1.0, 0.0, 0.0)))
    tt0 = rec["stations"]["4"]["tt_k"]
    values[index["stations/s4/total_temperature"]] = tt0 + 100.0
    seen = []
    for _ in range(100):  # 1 s of 10 ms samples
        sensors.sample(values)
        seen.append(sensors.sensed(values)["stations/s4/total_temperature"])
    k = np.arange(1, 101)
    assert np.allclose(seen, tt0 + 100.0 * (1 - np.exp(-k * 0.01 / 1.0)), rtol=0, atol=1e-9)
    assert seen[-1] - tt0 == pytest.approx(100 * (1 - math.exp(-1)), abs=1e-9)
    # an ideal kind passes the true value at once
    assert sensors.sensed(values)["rotor/low_speed"] == rec["nl_rpm"]


def test_noise_is_seeded_gaussian_and_quantised():
    conf = _kinds(pressure=SensorConfig(True, 0.0, 200.0, 50.0))
    a, values, _, rec = _sensors(conf, seed=7)
    b, c = _sensors(conf, seed=7)[0], _sensors(conf, seed=8)[0]
    topic = "stations/s4/total_pressure"
    runs = {id(s): [] for s in (a, b, c)}
    for _ in range(4000):
        for s in (a, b, c):
            s.sample(values)
            runs[id(s)].append(s.sensed(values)[topic])
    ra, rb, rc = (np.array(runs[id(s)]) for s in (a, b, c))
    assert np.array_equal(ra, rb) and not np.array_equal(ra, rc)
    assert np.allclose(ra / 50.0, np.round(ra / 50.0), atol=1e-9)
    true = rec["stations"]["4"]["pt_pa"]
    assert abs(ra.mean() - true) < 15.0  # 200 Pa / sqrt(4000) = 3.2 Pa standard error
    assert ra.std() == pytest.approx(math.hypot(200.0, 50.0 / math.sqrt(12)), rel=0.05)


def test_samples_fall_on_whole_model_steps_and_skip_non_finite():
    sensors, values, index, _ = _sensors(_kinds(speed=SensorConfig(True, 0.005, 0.0, 0.0)),
                                         period=0.0104)
    assert sensors.every == 10 and sensors.next_sample_step(25) == 30 and sensors.due(30)
    values[index["rotor/low_speed"]] = math.nan
    sensors.sample(values)
    assert sensors.skipped == 1 and math.isfinite(sensors.sensed(values)["rotor/low_speed"])


def test_watchdog_trips_once_holds_or_goes_safe_and_clears():
    dog = CommandWatchdog(0.5, "safe_fuel", 0.4)
    assert dog.deadline_s == math.inf and not dog.check(100.0)  # unarmed until a command
    dog.fed(1.0)
    assert dog.deadline_s == 1.5 and not dog.check(1.499)
    text = dog.check(1.5)
    assert "tripped at t = 1.500 s" in text and "safe fuel flow 0.4 kg/s" in text
    assert dog.tripped and dog.deadline_s == math.inf and not dog.check(9.0)
    assert "cleared" in dog.fed(2.0) and not dog.tripped and dog.trips == 1
    assert CommandWatchdog(0.0).deadline_s == math.inf  # 0 = off
    dog.timeout_s = 0.0
    dog.timeout_s = 0.5  # switched on again: waits for the next command to arm
    assert dog.deadline_s == math.inf and "off" not in dog.diagnostics()[0][1]


def test_saturate_clamps_and_counts_reject_keeps_the_last_good_value():
    held = {"fuel_flow": 1.0, "nozzle_area": 0.2, "lpt_guide_area": 1.0, "mode": "double_bypass"}
    limits = {"fuel_flow": (0.3, 1.8), "nozzle_area": (0.1, 0.3), "lpt_guide_area": (0.9, 1.1)}
    sat = command_intake.CommandIntake(limits=dict(limits), held=dict(held), policy="saturate")
    rej = command_intake.CommandIntake(limits=dict(limits), held=dict(held))
    ok, reason, warn = sat.offer("fuel_flow", 5.0, 0.0)
    assert ok and warn and "clamped to 1.8 kg/s" in reason and sat.held["fuel_flow"] == 1.8
    assert sat.offer("fuel_flow", -1.0, 0.1)[0] and sat.take_pending()["fuel_flow"] == 0.3
    assert not sat.offer("fuel_flow", math.nan, 0.2)[0]  # not a number: rejected either way
    assert sat.saturated["fuel_flow"] == 2 and sat.rejected["fuel_flow"] == 1
    assert not rej.offer("fuel_flow", 5.0, 0.0)[0] and rej.held["fuel_flow"] == 1.0
    assert rej.saturated["fuel_flow"] == 0 and rej.rejected["fuel_flow"] == 1


def _run(values, commands, steps=400):
    """Records after each 20-step chunk of a started plant given ``commands`` at step 0."""
    started = start_model(ENGINE, values, SPECS)
    for name, value in commands.items():
        started.devices.command(name, value)
    out = []
    for _ in range(steps // 20):
        started.devices.advance(20, 0.0)
        out.append(started.recovery.end_tick(0.0).record)
    return started, out


def test_all_ideal_steps_exactly_as_the_simulation_alone():
    values = dict(DEFAULTS, actuators="ideal", sensors="ideal")
    started, recs = _run(values, {"fuel_flow": 1.3, "nozzle_area": 0.17})
    plain = start_model(ENGINE, DEFAULTS, SPECS).sim
    plain.set_command("fuel_flow", 1.3)
    plain.set_command("nozzle_area", 0.17)
    for rec in recs:
        assert plain.advance(20) == 0
        assert plain.record() == rec


def test_modelled_actuators_delay_the_engine_and_watchdog_goes_safe_at_its_step():
    values = dict(DEFAULTS, command_timeout_s=0.25, watchdog_action="safe_fuel",
                  safe_fuel_flow=1.2)
    started, recs = _run(values, {"fuel_flow": 1.5}, steps=800)
    devices = started.devices
    wf = [r["fuel_flow_kg_s"] for r in recs]
    assert 1.5 < wf[0] < 1.588 and min(wf) < 1.5  # a lag towards 1.5 ...
    assert devices.watchdog.trips == 1 and devices.watchdog.tripped_at_s == pytest.approx(0.25)
    assert devices.held["fuel_flow"] == 1.2 and wf[-1] == pytest.approx(1.2, abs=1e-6)
    assert [level for level, _ in devices.take_messages()] == ["warning"]
    assert devices.sensors.samples == 80  # every 10 steps of 800


def test_devices_file_errors_name_the_key_and_a_partial_file_keeps_defaults(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("actuators:\n  nozzle_area:\n    full_travel_s: 4.0\nsensors:\n  seed: 3\n")
    config = load_config(str(good))
    assert config.actuators["nozzle_area"].full_travel_s == 4.0 and config.seed == 3
    assert config.actuators["fuel_flow"] == load_config().actuators["fuel_flow"]
    off = ideal(config, True, False)
    assert not any(a.enabled for a in off.actuators.values()) and off.sensors == config.sensors
    for text, words in (("sensors:\n  temprature: {}\n", "'sensors.temperature'"),
                        ("sensors:\n  pressure:\n    noise_std: -1\n", "sensors.pressure.noise_std"),
                        ("actuators:\n  fuel_flow:\n    enabled: 1\n", "not true or false"),
                        ("actuators:\n  fuel_flow:\n    travel: [1.0, 0.5]\n", "lowest"),
                        ("sensors:\n  seed: 1.5\n", "whole number")):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(InputError) as err:
            load_config(str(bad))
        assert words in str(err.value) and "\n" not in str(err.value), str(err.value)
