"""Reheat and the C-D nozzle against the isentropic ideal, in all three solvers.

The afterburner's limits, reheat steady states in all three solvers, a light-off and cancel,
bad commands.

The nozzle references are computed here from the Mach-number forms of the isentropic,
area-Mach and normal-shock relations (scipy root finding), independently of the model's
lambda forms; both at the constant k of the nozzle's total state.
"""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from scipy.optimize import brentq
from std_msgs.msg import Float64

from ros_helpers import (Listener, bag_series, command_progress, domain, held_command,
                         start, stop, wait_exit)

from vce_ros.engine import envelope, reheat
from vce_ros.engine.components.afterburner import (FAR_AB_BLOWOUT, FAR_AB_LIGHT,
                                                   PT_AB_BLOWOUT_PA, PT_AB_LIGHT_PA,
                                                   TT7_LIMIT_K, flame_factor)
from vce_ros.engine.components.nozzle import cd_nozzle, convergent_nozzle, ideal_velocity
from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import TRACE
from vce_ros.engine.solvers.simulation import run_scenario, steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.thermo import gas

ENGINE = load_engine()
COMPARED = ("thrust_n", "sfc_kg_per_n_h", "nl_rpm", "nh_rpm", "w2_kg_s", "tt7_k")
PT, TT, FAR, A8 = 400e3, 2000.0, 0.06, 0.25  # a reheated nozzle inlet (Pa, K, -, m^2)
K, R = gas.gamma(TT, FAR), gas.gas_constant(FAR)
NS = "/vce"


def _area_ratio(m):
    """A / A* at Mach m."""
    return (2.0 / (K + 1.0) * (1.0 + 0.5 * (K - 1.0) * m * m)) ** (
        0.5 * (K + 1.0) / (K - 1.0)) / m


def _p_over_pt(m):
    return (1.0 + 0.5 * (K - 1.0) * m * m) ** (-K / (K - 1.0))


def _mach_of_area(ratio, supersonic):
    return brentq(lambda m: _area_ratio(m) - ratio, *((1.0, 20.0) if supersonic else
                                                       (1e-9, 1.0)), xtol=1e-15, rtol=1e-15)


def _velocity(m):
    t = TT / (1.0 + 0.5 * (K - 1.0) * m * m)
    return m * math.sqrt(K * R * t)


def _choked_flow():
    return PT * A8 * math.sqrt(K / (R * TT)) * (2.0 / (K + 1.0)) ** (0.5 * (K + 1.0) / (K - 1.0))


def _shock_exit(ratio, p0):
    """Exit Mach and total pressure (Pa) with the normal shock inside that gives p9 = p0."""
    def exit_state(m1):
        pt_ratio = ((K + 1.0) * m1 * m1 / ((K - 1.0) * m1 * m1 + 2.0)) ** (K / (K - 1.0)) * (
            (K + 1.0) / (2.0 * K * m1 * m1 - (K - 1.0))) ** (1.0 / (K - 1.0))
        m9 = _mach_of_area(ratio * pt_ratio, False)  # A9 / A*2, A*2 = A8 / pt_ratio
        return m9, PT * pt_ratio
    m1 = brentq(lambda m: exit_state(m)[1] * _p_over_pt(exit_state(m)[0]) - p0, 1.0 + 1e-9,
                _mach_of_area(ratio, True), xtol=1e-15, rtol=1e-15)
    return exit_state(m1)


def test_area_ratio_one_is_the_convergent_nozzle():
    for p0 in (101325.0, 300e3, 390e3):
        assert cd_nozzle(PT, TT, FAR, A8, 1.0, p0, 0.99, 0.985) == convergent_nozzle(
            PT, TT, FAR, A8, p0, 0.99, 0.985)


def test_ideal_expansion_gives_cfg_one():
    p0 = 101325.0
    ratio = reheat.ideal_area_ratio(PT, TT, FAR, p0)
    w, fg, p9, choked = cd_nozzle(PT, TT, FAR, A8, ratio, p0, 1.0, 1.0)
    assert choked == 1.0 and p9 == pytest.approx(p0, rel=1e-10)
    assert fg / (w * ideal_velocity(PT, TT, FAR, p0)) == pytest.approx(1.0, abs=1e-10)
    m9 = _mach_of_area(ratio, True)
    assert PT * _p_over_pt(m9) == pytest.approx(p0, rel=1e-10)


@pytest.mark.parametrize("ratio, p0, kind", [(1.1, 101325.0, "under"), (1.6, 101325.0, "over"),
                                              (2.0, 30e3, "under")])
def test_supersonic_exit_thrust_is_m_v9_plus_pressure_thrust(ratio, p0, kind):
    w, fg, p9, choked = cd_nozzle(PT, TT, FAR, A8, ratio, p0, 1.0, 1.0)
    m9 = _mach_of_area(ratio, True)
    p9_ref, w_ref = PT * _p_over_pt(m9), _choked_flow()
    assert (p9_ref > p0) == (kind == "under")
    assert choked == 1.0 and w == pytest.approx(w_ref, rel=1e-12)
    assert p9 == pytest.approx(p9_ref, rel=1e-10)
    assert fg == pytest.approx(w_ref * _velocity(m9) + ratio * A8 * (p9_ref - p0), rel=1e-10)
    # the ideal expansion is the best: a mismatched area ratio loses thrust
    best = reheat.ideal_area_ratio(PT, TT, FAR, p0)
    assert fg < cd_nozzle(PT, TT, FAR, A8, best, p0, 1.0, 1.0)[1]


def test_shock_inside_the_divergent_part_and_unchoked_flow():
    ratio, p0 = 2.4, 300e3  # deeply over-expanded: the shock stands inside
    w, fg, p9, choked = cd_nozzle(PT, TT, FAR, A8, ratio, p0, 1.0, 1.0)
    m9, _ = _shock_exit(ratio, p0)
    assert choked == 1.0 and p9 == p0
    assert fg == pytest.approx(_choked_flow() * _velocity(m9), rel=1e-9)
    ratio, p0 = 1.5, 380e3  # subsonic throughout: the exit area sets the flow
    w, fg, p9, choked = cd_nozzle(PT, TT, FAR, A8, ratio, p0, 1.0, 1.0)
    m9 = math.sqrt(2.0 / (K - 1.0) * ((PT / p0) ** ((K - 1.0) / K) - 1.0))
    t9 = TT / (1.0 + 0.5 * (K - 1.0) * m9 * m9)
    w_ref = p0 / (R * t9) * _velocity(m9) * ratio * A8
    assert choked == 0.0 and w == pytest.approx(w_ref, rel=1e-10)
    assert fg == pytest.approx(w_ref * _velocity(m9), rel=1e-10)


def test_flame_blows_out_below_its_fuel_air_ratio_and_pressure():
    assert flame_factor(0.9 * FAR_AB_BLOWOUT, 100e3) == 0.0
    assert flame_factor(FAR_AB_LIGHT, 100e3) == 1.0
    assert 0.0 < flame_factor(0.5 * (FAR_AB_BLOWOUT + FAR_AB_LIGHT), 100e3) < 1.0
    assert flame_factor(0.02, 0.9 * PT_AB_BLOWOUT_PA) == 0.0
    assert flame_factor(0.02, PT_AB_LIGHT_PA) == 1.0
    dry = steady_record(ENGINE, "nr", Conditions(ENGINE, ENGINE.design_fuel_flow))
    out = steady_record(ENGINE, "nr", Conditions(ENGINE, ENGINE.design_fuel_flow,
                                                 afterburner_fuel_flow=0.1))
    assert out["converged"] and not out["reheat_lit"]  # 0.1 kg/s in 88 kg/s of air
    assert out["tt7_k"] < dry["tt7_k"] and out["thrust_n"] == pytest.approx(dry["thrust_n"],
                                                                           rel=2e-3)


def test_max_reheat_thrust_ratio_and_total_fuel_sfc():
    dry = steady_record(ENGINE, "nr", Conditions(ENGINE, ENGINE.design_fuel_flow))
    cond, rec = reheat.max_reheat(ENGINE, Conditions(ENGINE, ENGINE.design_fuel_flow))
    assert rec["converged"] and rec["reheat_lit"] and not rec["tt7_limit"]
    assert rec["tt7_k"] == pytest.approx(TT7_LIMIT_K, rel=1e-9)
    assert 1.4 <= rec["thrust_n"] / dry["thrust_n"] <= 1.7  # issue 12's target
    # the throat schedule holds the fan's operating point
    assert rec["pressure_ratios"]["fan"] == pytest.approx(dry["pressure_ratios"]["fan"], rel=1e-9)
    assert rec["nozzle_throat_m2"] > 1.4 * dry["nozzle_throat_m2"]
    fuel = rec["fuel_flow_kg_s"] + rec["afterburner_fuel_flow_kg_s"]
    assert rec["sfc_kg_per_n_h"] == pytest.approx(3600.0 * fuel / rec["thrust_n"], rel=1e-12)
    assert rec["gross_thrust_coefficient"] == pytest.approx(ENGINE.prm.cv8, rel=1e-9)


@pytest.mark.parametrize("altitude_m, mach", [(0.0, 0.0), (11000.0, 0.9), (16000.0, 1.75)])
def test_max_reheat_steady_states_agree_across_solvers(altitude_m, mach):
    cond, _ = envelope.trim_tt4(ENGINE, altitude_m, mach)
    cond, ref = reheat.max_reheat(ENGINE, cond)
    assert ref["converged"], ref["reason"]
    for solver in ("improved", "conventional"):
        rec = steady_record(ENGINE, solver, cond)
        assert rec["converged"], rec["reason"]
        assert max(abs(rec[k] / ref[k] - 1.0) for k in COMPARED) < 1e-6, solver


def test_reheat_light_off_and_cancel():
    sc = Scenario.load("e7_reheat", ENGINE)
    i = {k: j for j, k in enumerate(TRACE)}
    _, ref = reheat.max_reheat(ENGINE, Conditions(ENGINE, ENGINE.design_fuel_flow))
    for solver in ("improved", "nr", "conventional"):
        result = run_scenario(ENGINE, sc, solver)
        rows, failures = result.rows, result.failed_steps
        t, thrust = rows[:, i["t_s"]], rows[:, i["thrust_n"]]
        assert failures == 0 and np.all(np.isfinite(rows)), solver
        assert thrust[t > 4.4][0] == pytest.approx(ref["thrust_n"], rel=1e-4)  # max reheat
        assert thrust[-1] == pytest.approx(thrust[0], rel=1e-4)  # cancelled: dry again
        assert np.all(rows[:, i["tt7_k"]] < 1.002 * TT7_LIMIT_K)
        assert np.min(rows[:, i["sm_fan"]]) > 0.1  # the fan's match holds through light-off
        pr = rows[:, i["pr_fan"]]
        assert np.max(np.abs(pr / pr[0] - 1.0)) < 0.08, solver
        scheduled = rows[:, i["nozzle_throat_m2"]] != rows[:, i["nozzle_area_m2"]]
        assert np.all(scheduled == (rows[:, i["afterburner_fuel_kg_s"]] > 0.0))  # dry: exact


@pytest.mark.parametrize("name, value, match", [
    ("afterburner_fuel_flow", -0.1, "afterburner fuel flow -0.1 .*0..4"),
    ("nozzle_exit_ratio", 0.5, "nozzle area ratio A9/A8 0.5 .*1..2.5"),
    ("nozzle_exit_ratio", "wide", "nozzle area ratio A9/A8")])
def test_bad_reheat_commands_are_refused(name, value, match):
    cond = Conditions(ENGINE, ENGINE.design_fuel_flow)
    with pytest.raises(InputError, match=match):
        cond.set(name, value)
    doc = {"duration_s": 1.0, "commands": {"fuel_flow": [[0.0, 1.5]], name: [[0.0, value]]}}
    with pytest.raises(InputError, match=f"commands.{name}"):
        Scenario(doc, engine=ENGINE)


def _status(lis, part):
    """{key: value} of the latest /diagnostics status whose name ends in ``part``."""
    status = next(s for s in lis.last["/diagnostics"].status if s.name.endswith(part))
    return {kv.key: kv.value for kv in status.values}


def test_live_plant_plays_a_reheat_cycle_from_vce_scenario(tmp_path):
    """vce_scenario plays E7 reheat into vce_plant (CLM_ImV): finite, smooth, no recovery."""
    dom, record = domain(35), tmp_path / "reheat.mcap"
    plant = start(tmp_path, "plant", "vce_plant", dom, params=(
        "clock:=sim", "real_time_factor:=2.0", "publish_rate:=20.0", "actuators:=ideal",
        f"record:={record}"))
    lis = Listener(dom, {"/clock": Clock, "/diagnostics": DiagnosticArray},
                   publish={f"{NS}/cmd/afterburner_fuel_flow": Float64})
    try:
        lis.wait_for_plant((plant,))
        player = start(tmp_path, "scenario", "vce_scenario", dom, args=("e7_reheat",),
                       params=("use_sim_time:=true",))
        lis.spin_until(lambda: player.poll() is not None, 120.0, "the cycle played", (plant,))
        assert wait_exit(player, 5.0) == 0, player.log_path.read_text()
        lis.pubs[f"{NS}/cmd/afterburner_fuel_flow"].publish(Float64(data=9.0))  # refused
        lis.spin_until(lambda: _status(lis, ": commands").get(
            "afterburner_fuel_flow_rejected") == "1", 30.0, "the rejection", (plant,))
        loop = {k: v for part in (": loop", ": model") for k, v in _status(lis, part).items()}
    finally:
        lis.close()
        stop(plant)
    series = bag_series(record, ("thrust", "cmd/afterburner_fuel_flow"))
    times, thrust = (np.array(x) for x in series["thrust"])
    top = Scenario.load("e7_reheat", ENGINE).tables["afterburner_fuel_flow"][:, 1].max()
    cmd_t, cmd_wf = (np.array(x) for x in series["cmd/afterburner_fuel_flow"])
    played = cmd_wf <= top  # not the refused 9 kg/s at the end
    held = held_command(cmd_t[played], cmd_wf[played], times)
    _, ref = reheat.max_reheat(ENGINE, Conditions(ENGINE, ENGINE.design_fuel_flow))
    assert loop["failure_episodes"] == "0" and loop["status"] == "ok", loop
    assert np.all(np.isfinite(thrust))
    # max reheat held 0.5 s of model time: NR's steady max reheat (the player may be starved
    # and step the ramp, so the peak on the way may overshoot a little)
    full = times[held == top]
    plateau = thrust[(held == top) & (times >= full[0] + 0.5)]
    assert len(plateau) >= 5 and full[-1] - full[0] > 1.0, (len(plateau), full)
    assert plateau == pytest.approx(ref["thrust_n"], rel=1e-3)
    assert np.max(thrust) < 1.01 * ref["thrust_n"]
    assert thrust[-1] == pytest.approx(thrust[0], rel=1e-4)  # cancelled: dry again
    # smooth: no thrust step beyond what the commanded reheat fuel explains between two samples
    gain = ref["thrust_n"] - thrust[0]
    allowed = 3.0 * gain * command_progress(held, top) + 0.002 * thrust[0]
    steps = np.abs(np.diff(thrust))
    assert np.all(steps[1:] <= allowed) and steps[0] <= allowed[0], (steps.max(), allowed.min())
    assert "Traceback" not in plant.log_path.read_text()
