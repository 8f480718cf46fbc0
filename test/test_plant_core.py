"""Unit tests of the ROS-free plant logic: step timing, command intake, parameter table, model status."""
import math
import pathlib

import pytest
import yaml

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers import flowpath
from vce_ros.engine.solvers.point import OperatingPoint
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine import vocabulary
from vce_ros.plant import command_intake, limits, param_table, step_timing


# ---------------------------------------------------------------- scheduler

def test_scheduler_on_time_ticks_follow_clock():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01)
    assert s.due(5.0) == 0  # first tick anchors model time 0
    for k in range(1, 101):
        assert s.due(5.0 + k * 0.01) == 10
    assert s.steps == 1000
    assert s.overruns == 0


def test_scheduler_late_tick_catches_up_and_counts_overrun():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01, startup_s=0.0)
    s.due(0.0)
    s.due(0.01)
    assert s.due(0.04) == 30  # three periods late: all due steps integrated
    assert s.late_ticks == 1 and s.overruns == 1 and s.capped_ticks == 0
    assert s.due(0.05) == 10
    assert s.steps == 50


def test_scheduler_counts_ticks_at_real_time_factor_0():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01)
    s.fast_tick(700)
    s.fast_tick(300)
    assert (s.ticks, s.steps, s.max_due, s.overruns) == (2, 1000, 700, 0)


def test_scheduler_cap_drops_backlog_instead_of_spiralling():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01, max_catchup_periods=5)
    assert s.cap == 50
    s.due(0.0)
    assert s.due(1.0) == 50  # 1000 due, capped
    assert s.capped_ticks == 1 and s.slipped_steps == 950 and s.overruns == 1
    # after the slip the model is re-anchored: the next tick is a normal one
    assert s.due(1.01) == 10
    assert s.overruns == 1


def test_scheduler_no_drift_over_10000_ticks_with_jitter():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01)
    s.due(0.0)
    t = 0.0
    for k in range(1, 10001):
        t = k * 0.01 + (0.004 if k % 7 == 0 else 0.0) + (0.003 if k % 13 == 0 else 0.0)
        s.due(t)
    # model time is floor(clock/step) whatever the jitter: no accumulated rounding
    assert s.steps == math.floor(t / 0.001 + 1e-6)
    assert abs(s.model_time_s - 100.0) < 0.0075
    assert s.overruns == 0
    # exactly periodic: exact
    s2 = step_timing.StepScheduler(step_s=0.001, period_s=0.01)
    for k in range(10001):
        s2.due(k * 0.01)
    assert s2.steps == 100000


def test_scheduler_rtf_and_rtf_change_keep_model_time_continuous():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01, rtf=10.0)
    s.due(0.0)
    assert s.due(0.01) == 100
    s.set_rtf(2.0, 0.01)
    assert s.due(0.02) == 20
    assert s.steps == 120
    assert s.clock_of_model(s.model_time_s) == pytest.approx(0.02)


def test_scheduler_startup_overruns_counted_separately():
    s = step_timing.StepScheduler(step_s=0.001, period_s=0.01, startup_s=2.0)
    s.due(0.0)
    s.due(0.5)  # late during start-up
    s.due(0.51)
    s.due(3.0)  # late after start-up
    assert s.overruns == 2 and s.startup_overruns == 1


def test_fast_chunker_and_rate_meter():
    c = step_timing.FastChunker(fraction=0.5, initial_cost_s=1e-5)
    assert c.chunk(0.01) == 500
    c.observe(100, 1e-2)
    assert c.cost_s > 1e-5
    m = step_timing.RateMeter()
    assert math.isnan(m.sample(0.0, 0.0))
    assert m.sample(1.0, 2.0) == pytest.approx(2.0)
    m.sample(2.0, 3.0)
    assert m.window == pytest.approx(1.0) and m.overall == pytest.approx(1.5)


# ---------------------------------------------------------------- commands

@pytest.mark.parametrize("value, word", [
    (float("nan"), "not finite"), (float("inf"), "not finite"), (-1.0, "negative"),
    (9.0, "outside the allowed 0.05..4 kg/s"), ("abc", "not a number"), (True, "not a number"),
])
def test_check_command_rejections_say_what_is_allowed(value, word):
    reason = command_intake.check_command("fuel_flow", value, 0.05, 4.0)
    assert word in reason and "0.05..4 kg/s" in reason


def test_check_command_accepts_good_values_and_modes():
    assert command_intake.check_command("fuel_flow", 1.0, 0.05, 4.0) == ""
    assert command_intake.check_command("mode", "single_bypass") == ""
    assert "allowed: double_bypass, single_bypass" in command_intake.check_command("mode", "triple")


def test_intake_sample_and_hold_and_counts():
    intake = command_intake.CommandIntake(limits={"fuel_flow": (0.05, 4.0)},
                                held={"fuel_flow": 1.588, "nozzle_area": 0.17,
                                      "lpt_guide_area": 1.0, "mode": "double_bypass"})
    assert intake.offer("fuel_flow", 1.0, 0.0)[0]
    assert intake.offer("fuel_flow", 1.2, 0.0)[0]
    ok, reason, warn = intake.offer("fuel_flow", float("nan"), 0.0)
    assert not ok and warn and "not finite" in reason
    assert intake.take_pending() == {"fuel_flow": 1.2}  # latest accepted only
    assert intake.take_pending() == {}
    assert intake.held["fuel_flow"] == 1.2
    assert intake.rejected["fuel_flow"] == 1 and intake.received["fuel_flow"] == 3
    assert not intake.offer("mode", "bogus", 0.0)[0]
    assert intake.total_rejected() == 2


def test_burst_warns_once_and_ends_after_one_quiet_second():
    intake = command_intake.CommandIntake(limits={}, held={c: 0 for c in vocabulary.COMMANDS})
    warns = [intake.offer("fuel_flow", -1.0, 0.0001 * i)[2] for i in range(5000)]
    assert warns.count(True) == 1 and warns[0]
    assert intake.ended_bursts(0.9) == {}
    assert intake.ended_bursts(1.6) == {"fuel_flow": 5000}
    assert intake.ended_bursts(1.7) == {}
    assert intake.offer("fuel_flow", -1.0, 1.8)[2]  # new burst: warn again
    g = command_intake.BurstGate(1.0)
    assert g.event(0.0) and not g.event(0.9) and not g.event(1.8) and g.event(2.9)


# ---------------------------------------------------------------- parameters

def _values(**over):
    specs = param_table.param_specs()
    values = {n: s.default for n, s in specs.items()}
    values.update(over)
    return specs, values


def test_defaults_are_valid_and_step_follows_solver():
    specs, values = _values()
    assert param_table.validate_config(values, specs) == []
    assert param_table.param_specs(solver="nr")["step"].default == 0.025
    assert specs["step"].default == 0.001
    assert list(specs["published_stations"].default) == list(param_table.DEFAULT_STATIONS)


def test_plant_yaml_holds_the_nodes_defaults():
    """config/plant.yaml, presented as the defaults, is the node's defaults, value for value."""
    config = pathlib.Path(__file__).resolve().parents[1] / "config"
    base = yaml.safe_load((config / "plant.yaml").read_text())["/**"]["ros__parameters"]
    specs = param_table.param_specs()
    assert set(base) <= set(specs), set(base) - set(specs)
    differ = {n: (v, specs[n].default) for n, v in base.items()
              if (list(v) if isinstance(v, list) else v)
              != (list(specs[n].default) if isinstance(v, list) else specs[n].default)}
    assert differ == {}, differ


def test_nr_plant_yaml_holds_what_differs_and_layers_over_plant_yaml():
    """config/nr_plant.yaml after config/plant.yaml: the NR node, all else plant.yaml's."""
    config = pathlib.Path(__file__).resolve().parents[1] / "config"
    base, nr = (yaml.safe_load((config / f).read_text())["/**"]["ros__parameters"]
                for f in ("plant.yaml", "nr_plant.yaml"))
    assert nr == {"solver": "nr", "step": vocabulary.DEFAULT_STEP["nr"]}
    assert base["solver"] == "improved" and set(nr) < set(base)
    specs = param_table.param_specs(solver="nr")
    values = dict({n: s.default for n, s in specs.items()}, **base)
    values.update(nr)
    assert param_table.validate_config(values, specs) == []


def test_adaptive_volumes_refuse_explicit_volumes():
    size = param_table.param_specs()["volumes"].size  # the solver's volume count
    specs, values = _values(volumes_mode="adaptive", volumes=[1.0] * size)
    assert any("leave the volumes parameter empty" in e
               for e in param_table.validate_config(values, specs))
    specs, values = _values(volumes_mode="adaptive")
    assert param_table.validate_config(values, specs) == []


@pytest.mark.parametrize("name, value, words", [
    ("solver", "rk4", ["'improved', 'conventional', 'nr'"]),
    ("step", 0.5, ["0.0001..0.1 s"]),
    ("publish_rate", 0.0, ["1..1000 Hz"]),
    ("clock", "gps", ["'wall', 'sim'"]),
    ("published_stations", ["2", "99"], ["99", "allowed labels"]),
    ("volumes", [1.0, 2.0], ["3 sizes of"]),  # the improved solver's II, III, V
    ("volumes", [1.0, 1.0, -1.0], ["3 sizes of"]),
    ("fuel_flow_max", 0.01, ["fuel_flow_min", "must be below"]),
    ("initial_fuel_flow", 5.0, ["outside the command range"]),
    ("engine", "/nonexistent/engine.yaml", ["no such file"]),
    ("real_time_factor", float("nan"), ["0..10000"]),
])
def test_bad_parameters_are_refused_with_what_is_allowed(name, value, words):
    specs, values = _values(**{name: value})
    errors = param_table.validate_config(values, specs)
    assert errors, (name, value)
    for w in words:
        assert any(w in e for e in errors), (w, errors)


def test_runtime_changes():
    specs, values = _values()
    held = {"fuel_flow": 1.588, "nozzle_area": 0.17, "lpt_guide_area": 1.0, "mode": "x"}
    assert "restart" in param_table.runtime_change_error("solver", "nr", values, specs, held)
    assert "restart" in param_table.runtime_change_error("step", 0.002, values, specs, held)
    assert "restart" in param_table.runtime_change_error("engine", "", values, specs, held)
    assert "cmd/fuel_flow" in param_table.runtime_change_error("initial_fuel_flow", 1.0, values,
                                                        specs, held)
    assert param_table.runtime_change_error("publish_rate", 50.0, values, specs, held) is None
    assert param_table.runtime_change_error("real_time_factor", 5.0, values, specs, held) is None
    assert param_table.runtime_change_error("published_stations", ["2"], values, specs, held) is None
    assert param_table.runtime_change_error("fuel_flow_max", 3.0, values, specs, held) is None
    assert "held fuel_flow" in param_table.runtime_change_error("fuel_flow_max", 1.0, values, specs,
                                                         held)
    assert "1..1000 Hz" in param_table.runtime_change_error("publish_rate", 5000.0, values, specs,
                                                     held)
    assert param_table.runtime_change_error("use_sim_time", True, values, specs, held) is None


def test_station_tokens_are_valid_ros_names():
    assert vocabulary.station_token("2") == "s2"
    assert all(vocabulary.station_token(s)[0].isalpha() for s in param_table.STATION_LABELS)


# ---------------------------------------------------------------- diagnostics

def _record(**over):
    rec = {"residual": 0.0, "nl_rpm": 8000.0, "nh_rpm": 13500.0, "thrust_n": 1.0,
           "sfc_kg_per_n_h": 0.08, "w2_kg_s": 88.0, "fuel_flow_kg_s": 1.588,
           "surge_margins": {"fan": 0.2, "cdfs": 0.2, "hpc": 0.2}, "off_map": [],
           "nozzle_choked": True, "stations": {"4": {"tt_k": 1700.0, "pt_pa": 1.0}}}
    rec.update(over)
    return rec


def test_model_status_levels():
    level, msg, kv = limits.model_status(_record(), True, "", 1900.0, (8000.0, 13500.0))
    assert level == vocabulary.OK and dict(kv)["limit_exceedances"] == "none"
    assert dict(kv)["converged"] == "True" and dict(kv)["overspeed"] == "none"
    hot = _record(stations={"4": {"tt_k": 1950.0}}, nl_rpm=8600.0)
    level, msg, kv = limits.model_status(hot, True, "", 1900.0, (8000.0, 13500.0))
    assert level == vocabulary.WARN and "Tt4" in msg and "nL" in msg
    kv = dict(kv)
    assert kv["converged"] == "False"  # overspeed: never converged
    assert kv["overspeed"] == "nL 8600 rpm = 107.5 % of design, above 105 %"
    assert kv["over_temperature"] == "Tt4 1950 K above the limit 1900 K"
    level, msg, kv = limits.model_status(_record(stations={"4": {"tt_k": 1950.0}}), True, "",
                                       1900.0, (8000.0, 13500.0))
    assert level == vocabulary.WARN and dict(kv)["converged"] == "True"  # hot but a real point
    level, msg, kv = limits.model_status(_record(off_map=["fan"]), True, "", 1900.0,
                                       (8000.0, 13500.0))
    assert level == vocabulary.WARN and dict(kv)["converged"] == "False" and "off map: fan" in msg
    level, msg, _ = limits.model_status(_record(surge_margins={"fan": 0.01}), True, "", 1900.0,
                                      (8000.0, 13500.0))
    assert level == vocabulary.WARN and "fan surge margin" in msg
    level, msg, kv = limits.model_status(_record(), False, "singular Jacobian", 1900.0,
                                       (8000.0, 13500.0))
    assert level == vocabulary.ERROR and "singular Jacobian" in msg
    assert dict(kv)["converged"] == "False"


def _point_with(**cells):
    """The design point's OperatingPoint with station cells (label, column) or aux set."""
    sim = Simulation(load_engine(), "nr")
    st, ax = sim.st.copy(), sim.ax.copy()
    for name, value in cells.items():
        if name in flowpath.AUX:
            ax[flowpath.AUX.index(name)] = value
        else:
            label, col = name.split("_")
            st[flowpath.STATIONS.index(label), "pt tt w far ps".split().index(col)] = value
    return OperatingPoint("nr", True, 0.0, "", st, ax, (8000.0, 13500.0), sim.health)


def test_operating_point_is_finite_only_when_every_published_number_is():
    assert _point_with().finite
    assert not _point_with(thrust_net=math.nan).finite
    assert not _point_with(**{"4_tt": -math.inf}).finite
    assert not _point_with(**{"13_ps": math.nan}).finite  # a static pressure published
    assert _point_with(**{"4_ps": math.nan}).finite  # station 4 publishes no Ps
    assert _point_with(thrust_net=1e308, nl=1e308).finite
    # a fan inlet at a negative temperature: no corrected flow (NaN), never an exception
    bad = _point_with(**{"2_tt": -10.0})
    assert math.isnan(bad.component_values[0, 0]) and not bad.finite  # the fan's row first
    assert math.isnan(bad.record["components"]["fan"]["wc_kg_s"])
    # the lazily built record holds what the arrays hold
    point = _point_with()
    assert point.record["thrust_n"] == point.ax[flowpath.A_FN]
    assert point.record["stations"]["4"]["tt_k"] == point.st[flowpath.S4, flowpath.TT]
