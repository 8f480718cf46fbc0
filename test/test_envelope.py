"""The flight envelope: inlet recovery, Reynolds index, Tt4 trims in all solvers, ambient commands.

The envelope grid runs reduced here (``scripts/envelope.py --reduced``'s points); the whole
grid is ``scripts/envelope.py docs/envelope`` (README figures). The live-plant test starts
``vce_plant`` as its own process and commands its flight condition over DDS.
"""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

import yaml

from ros_helpers import (Listener, bag_series, command_progress, domain, held_command,
                         running_plant, start, stop, wait_exit)
from vce_ros.engine import envelope
from vce_ros.engine.definition import load_engine
from vce_ros.engine.flight import (RNI_CRITICAL, RNI_EXPONENT, ambient_array,
                                   component_indices, design_efficiencies, reynolds_factors)
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import TRACE
from vce_ros.engine.solvers.simulation import Simulation, run_scenario, settle, steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.thermo.atmosphere import flight_condition, ram_recovery

ENGINE = load_engine()
REDUCED = ((0.0, 0.5), (11000.0, 0.9), (16000.0, 1.75))  # scripts/envelope.py REDUCED
COMPARED = ("thrust_n", "sfc_kg_per_n_h", "nl_rpm", "nh_rpm", "w2_kg_s")
NS = "/vce"


def _largest_difference(rec, ref):
    return max(abs(rec[k] / ref[k] - 1.0) for k in COMPARED)


def test_inlet_recovery_is_mil_e_5008b_and_enters_the_ambient_array():
    assert ram_recovery(0.0) == ram_recovery(1.0) == 1.0
    assert ram_recovery(2.0) == pytest.approx(0.925, abs=1e-12)
    assert ram_recovery(1.5) == pytest.approx(1.0 - 0.075 * 0.5 ** 1.35, abs=1e-12)
    free = flight_condition(9000.0, 1.8)
    amb = ambient_array(9000.0, 1.8)
    assert amb[2] == pytest.approx(free[2] * ram_recovery(1.8), rel=1e-14)
    assert np.array_equal(ambient_array(0.0, 0.9), np.array(flight_condition(0.0, 0.9)))


@pytest.mark.parametrize("altitude_m, isa", [(0.0, -60.0), (0.0, 0.0), (0.0, 60.0),
                                             (-500.0, 60.0)])
def test_reynolds_factors_are_exactly_one_at_sea_level(altitude_m, isa):
    amb = ambient_array(altitude_m, 0.0, isa)
    assert np.all(component_indices(ENGINE, amb) > RNI_CRITICAL)
    assert np.array_equal(reynolds_factors(ENGINE, amb), np.ones_like(ENGINE.new_scales))


def test_reynolds_loss_follows_its_law_at_altitude():
    amb = ambient_array(18000.0, 0.8)
    rni = component_indices(ENGINE, amb)
    fac = reynolds_factors(ENGINE, amb)
    eta = design_efficiencies(ENGINE)[0]
    expected = (1.0 - (1.0 - eta) * (RNI_CRITICAL / rni[0]) ** RNI_EXPONENT) / eta
    assert rni[0] < RNI_CRITICAL and fac[0, 2] == pytest.approx(expected, rel=1e-14)
    assert 0.9 < fac[0, 2] < 1.0 and fac[0, 0] == pytest.approx(1.0 - 0.5 * (1.0 - expected))
    assert fac[3, 0] == 1.0  # a turbine keeps its flow capacity
    assert np.all(fac[:, [1, 3, 4]] == 1.0)


def test_fuel_range_widens_with_the_condition_and_stays_at_sea_level():
    sls = Conditions(ENGINE, 1.0)
    assert sls.limits["fuel_flow"][:2] == tuple(ENGINE.limits["fuel_flow_kg_s"])
    high = Conditions(ENGINE, 0.2, altitude_m=15000.0, mach=0.9)
    assert high.limits["fuel_flow"][0] < 0.2
    with pytest.raises(InputError, match="fuel flow"):
        Conditions(ENGINE, 0.2)
    high.set("altitude_m", 0.0)
    high.set("mach", 0.0)
    assert high.limits["fuel_flow"][:2] == sls.limits["fuel_flow"][:2]
    with pytest.raises(InputError, match="altitude"):
        high.set("altitude_m", 25000.0)


def test_envelope_boundary():
    assert envelope.inside(0.0, 0.0) and envelope.inside(18000.0, 2.0)
    assert not envelope.inside(0.0, 1.5)          # above the dynamic pressure limit
    assert not envelope.inside(18000.0, 0.5)      # below the lowest flying speed
    low, high = envelope.mach_range(0.0)
    assert low == 0.0 and envelope.dynamic_pressure(0.0, high) == pytest.approx(envelope.Q_MAX_PA)
    assert len(envelope.grid(np.arange(0.0, 18001.0, 3000.0),
                             np.round(np.arange(0.0, 2.01, 0.25), 2))) >= 40


@pytest.mark.parametrize("altitude_m, mach", REDUCED)
def test_envelope_grid_agrees_across_solvers(altitude_m, mach):
    cond, ref = envelope.trim_tt4(ENGINE, altitude_m, mach)
    tt4 = envelope.tt4_schedule(ENGINE, altitude_m, mach)
    assert ref["converged"] and not ref["off_map"], ref["reason"]
    assert ref["stations"]["4"]["tt_k"] == pytest.approx(tt4, rel=1e-8)
    for solver in ("improved", "conventional"):
        rec = steady_record(ENGINE, solver, cond)
        assert rec["converged"], rec["reason"]
        assert _largest_difference(rec, ref) < 1e-6, solver


def test_thrust_lapse_and_sfc_trends_of_a_low_bypass_mixed_turbofan():
    sls = envelope.trim_tt4(ENGINE, 0.0, 0.0)[1]
    climb = [envelope.trim_tt4(ENGINE, h, 0.9)[1] for h in (6000.0, 9000.0, 12000.0, 15000.0)]
    fast = [envelope.trim_tt4(ENGINE, 12000.0, m)[1] for m in (0.6, 1.2, 1.8)]
    thrusts = [r["thrust_n"] for r in climb]
    assert all(b < a for a, b in zip(thrusts, thrusts[1:]))  # lapse with altitude
    sfcs = [r["sfc_kg_per_n_h"] for r in fast]
    assert all(b > a for a, b in zip(sfcs, sfcs[1:]))  # SFC rises with Mach
    # below the throttle ratio the lapse is Mattingly's delta0 within the ram drag's share
    for h, rec in zip((6000.0, 9000.0, 12000.0, 15000.0), climb):
        ratio = rec["thrust_n"] / sls["thrust_n"] / envelope.mattingly_lapse(h, 0.9)
        assert 0.6 < ratio < 0.85, (h, ratio)


def test_ambient_command_moves_a_running_simulation_to_the_new_steady_state():
    sim = Simulation(ENGINE, "improved", None, Conditions(ENGINE, 1.3))
    before = sim.record()["thrust_n"]
    sim.set_command("altitude_m", 3000.0)
    sim.set_command("mach", 0.4)
    assert sim.advance(200) == 0, sim.reason()
    assert settle(sim)[0]
    sim.advance(1)
    rec = sim.record()
    ref = steady_record(ENGINE, "nr", Conditions(ENGINE, 1.3, altitude_m=3000.0, mach=0.4))
    assert rec["thrust_n"] < 0.85 * before
    assert _largest_difference(rec, ref) < 1e-6


def test_scenario_ambient_tables(tmp_path):
    doc = {"duration_s": 2.0, "ambient": {"altitude_m": [[0.0, 0.0], [2.0, 400.0]],
                                          "mach": 0.3},
           "commands": {"fuel_flow": [[0.0, 1.2]]}}
    sc = Scenario(doc, engine=ENGINE)
    assert sc.ambient_changes and sc.ambient_at(1.0) == {"altitude_m": 200.0, "mach": 0.3,
                                                         "isa_deviation_k": 0.0}
    bad = dict(doc, ambient={"altitude_m": [[0.0, 0.0], [1.0, 30000.0]]})
    with pytest.raises(InputError, match="ambient.altitude_m at t = 1 s"):
        Scenario(bad, engine=ENGINE)


def test_climb_and_acceleration_scenario_runs_smoothly():
    sc = Scenario.load("e7_climb_acceleration", ENGINE)
    result = run_scenario(ENGINE, sc, "improved")
    rows, rec, failures = result.rows, result.final, result.failed_steps
    i = {k: j for j, k in enumerate(TRACE)}
    assert failures == 0 and rec["split_steps"] == 0
    assert np.all(np.isfinite(rows[:, :i["status"]]))
    thrust = rows[:, i["thrust_n"]]
    assert np.max(np.abs(np.diff(thrust))) < 1e-3 * thrust[0]  # no step from the ambient holds
    assert rows[-1, i["msv_opening"]] == 0.0  # switched to single-bypass


def _status(lis, part):
    """({key: value}, level) of the latest /diagnostics status whose name ends in ``part``."""
    status = next(s for s in lis.last["/diagnostics"].status if s.name.endswith(part))
    return {kv.key: kv.value for kv in status.values}, ord(status.level)


def test_live_plant_takes_flight_condition_commands(tmp_path):
    dom = domain(31)
    proc = start(tmp_path, "plant", "vce_plant", dom, params=(
        "solver:=nr", "clock:=sim", "real_time_factor:=20.0", "publish_rate:=10.0",
        "diagnostics_period:=1.0", "actuators:=ideal", "sensors:=ideal"))
    lis = Listener(dom, {"/clock": Clock, "/diagnostics": DiagnosticArray,
                         f"{NS}/thrust": WrenchStamped},
                   publish={f"{NS}/cmd/{c}": Float64 for c in ("altitude_m", "fuel_flow")})
    thrust_topic = f"{NS}/thrust"
    with running_plant(proc, lis):
        # the plant publishes a topic once it sees a subscriber, and takes commands once it
        # has matched their publisher: wait for both
        lis.wait_for_plant((proc,))
        lis.spin_until(lambda: thrust_topic in lis.last, 60.0, "thrust", (proc,))
        lis.wait_model_s(1.0, (proc,))
        sls = lis.last[thrust_topic].wrench.force.x
        lis.pubs[f"{NS}/cmd/altitude_m"].publish(Float64(data=6000.0))
        lis.wait_model_s(2.0, (proc,))
        lis.pubs[f"{NS}/cmd/fuel_flow"].publish(Float64(data=0.25))  # below the SLS range
        lis.wait_model_s(20.0, (proc,))
        lis.spin_until(lambda: _status(lis, ": commands")[0]["fuel_flow_held"] == "0.25",
                       30.0, "the fuel command held", (proc,))
        thrust = lis.last[f"{NS}/thrust"].wrench.force.x
        commands, _ = _status(lis, ": commands")
        model, level = _status(lis, ": model")
    assert commands["altitude_m_held"] == "6000.0" and commands["fuel_flow_rejected"] == "0"
    assert math.isfinite(thrust) and thrust < 0.3 * sls, (sls, thrust)
    assert level < 2 and model["status"] == "ok", model
    assert "Traceback" not in proc.log_path.read_text()


PROFILE = {"name": "short_climb", "duration_s": 6.0,
           "ambient": {"altitude_m": [[0.0, 0.0], [1.0, 0.0], [6.0, 1500.0]],
                       "mach": [[0.0, 0.3], [1.0, 0.3], [6.0, 0.5]]},
           "commands": {"fuel_flow": [[0.0, 1.4]]}}


def test_live_plant_flies_a_profile_from_vce_scenario(tmp_path):
    """vce_scenario plays a climb into vce_plant (CLM_ImV): finite, smooth, no recovery."""
    dom, record = domain(32), tmp_path / "profile.mcap"
    (tmp_path / "profile.yaml").write_text(yaml.safe_dump(PROFILE))
    plant = start(tmp_path, "plant", "vce_plant", dom, params=(
        "clock:=sim", "real_time_factor:=2.0", "publish_rate:=20.0", "mach:=0.3",
        "initial_fuel_flow:=1.4", "actuators:=ideal", f"record:={record}"))
    lis = Listener(dom, {"/clock": Clock, "/diagnostics": DiagnosticArray},
                   publish={f"{NS}/cmd/fuel_flow": Float64})
    try:
        lis.wait_for_plant((plant,))
        player = start(tmp_path, "scenario", "vce_scenario", dom,
                       args=(str(tmp_path / "profile.yaml"),), params=("use_sim_time:=true",))
        lis.spin_until(lambda: player.poll() is not None, 120.0, "the profile played",
                       (plant,))
        assert wait_exit(player, 5.0) == 0, player.log_path.read_text()
        lis.wait_model_s(1.5, (plant,))
        loop = {k: v for part in (": loop", ": model") for k, v in _status(lis, part)[0].items()}
    finally:
        lis.close()
        stop(plant)
    series = bag_series(record, ("thrust", "cmd/altitude_m"))
    times, thrust = (np.array(x) for x in series["thrust"])
    assert loop["failure_episodes"] == "0" and loop["status"] == "ok", loop
    start_ = steady_record(ENGINE, "nr", Conditions(ENGINE, 1.4, altitude_m=0.0, mach=0.3))
    end = steady_record(ENGINE, "nr", Conditions(ENGINE, 1.4, altitude_m=1500.0, mach=0.5))
    assert np.all(np.isfinite(thrust)) and thrust[-1] == pytest.approx(end["thrust_n"], rel=1e-4)
    # smooth: no thrust step beyond what the commanded climb explains between two samples (the
    # player may be starved on a loaded machine and jump the profile on; altitude and Mach move
    # together, so the commanded altitude's share of the climb measures the profile's progress)
    progress = command_progress(held_command(*series["cmd/altitude_m"], times), 1500.0)
    allowed = 3.0 * abs(end["thrust_n"] - start_["thrust_n"]) * progress + 0.002 * thrust[0]
    steps = np.abs(np.diff(thrust))
    assert np.all(steps[1:] <= allowed) and steps[0] <= allowed[0], (steps.max(), allowed.min())


def test_a_study_holds_one_ambient_factor_of_a_profile():
    sc = Scenario.load("e7_climb_acceleration", ENGINE)
    sc.hold_ambient("isa_deviation_k", 15.0)
    assert sc.isa_deviation_k == 15.0 and isinstance(sc.isa_deviation_k, float)
    assert sc.ambient_at(60.0) == {"altitude_m": 9000.0, "mach": 0.9, "isa_deviation_k": 15.0}
