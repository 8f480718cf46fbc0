"""CLM_V and CLM_ImV against CLM_NR and physics.

Steady agreement, E2 smoothness, E3 mixer balance, conservation, mode switch while
running, stability guard, memory of a long run.
"""
import tracemalloc

import numpy as np
import pytest

from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.thermo import gas
from vce_ros.engine.solvers import nr, status
from vce_ros.engine.components.combustor import heat_release
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.flowpath import FAR, S2, S24, S25, S27, S3, S41, S43, S44, S13, S224
from vce_ros.engine.solvers.flowpath import S5, S6, S65, S8, TT, W
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import (SETTLE_STEP_S, TRACE, Simulation, run_scenario,
                                               settle_at)
from vce_ros.engine.solvers.steady import Conditions, command_limits
from vce_ros.engine.vocabulary import DEFAULT_STEP
from vce_ros.engine.tuning.fidelity import first_change_time, t63
from vce_ros.tools.transients import event_scenario

VOLUMETRIC = ("conventional", "improved")
KEYS = ("nl_rpm", "nh_rpm", "w2_kg_s", "thrust_n")


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def _max_rel_diff(a, b):
    d = max(abs(a[k] / b[k] - 1.0) for k in KEYS)
    d = max(d, abs(a["stations"]["4"]["tt_k"] / b["stations"]["4"]["tt_k"] - 1.0))
    return max(d, abs(a["stations"]["6"]["pt_pa"] / b["stations"]["6"]["pt_pa"] - 1.0))


@pytest.mark.parametrize("solver", VOLUMETRIC)
def test_e1_steady_agreement_with_nr(engine, solver):
    worst = 0.0
    for frac in np.arange(0.30, 1.0001, 0.05):
        cond = Conditions(engine, frac * engine.design_fuel_flow)
        ref = steady_record(engine, "nr", cond)
        rec = steady_record(engine, solver, cond)
        assert ref["converged"] and rec["converged"], (frac, rec["reason"])
        worst = max(worst, _max_rel_diff(rec, ref))
    assert worst <= 5e-6


@pytest.mark.parametrize("solver", VOLUMETRIC)
def test_a_steady_state_is_the_same_at_the_settle_step_and_at_the_solver_s_own(engine, solver):
    """At rest a step changes no state, so the coarse default settle finds the fine step's state.

    The default (no step) is the settle at ``SETTLE_STEP_S``, not its fallback.
    """
    for wf, mode in ((0.6, "double_bypass"), (1.5, "single_bypass")):
        cond = Conditions(engine, wf, mode=mode)
        default = steady_record(engine, solver, cond)
        coarse = steady_record(engine, solver, cond, SETTLE_STEP_S[solver])
        fine = steady_record(engine, solver, cond, DEFAULT_STEP[solver])
        assert default["converged"] and fine["converged"], (wf, mode)
        assert all(default[k] == coarse[k] for k in KEYS)
        assert SETTLE_STEP_S[solver] > DEFAULT_STEP[solver]
        assert max(abs(coarse[k] / fine[k] - 1.0) for k in KEYS) <= 1e-9, (wf, mode)


def _settled(engine, solver, wf, mode="double_bypass"):
    sim = Simulation(engine, solver, None, Conditions(engine, engine.design_fuel_flow,
                                                      mode=mode))
    cond = Conditions(engine, wf, mode=mode)
    settled, _ = settle_at(sim, cond)
    assert settled
    sim.advance(1)
    return sim


@pytest.mark.parametrize("solver", VOLUMETRIC)
def test_steady_state_conserves_mass_and_energy_in_every_volume(engine, solver):
    sim = _settled(engine, solver, 1.2)
    st, wf = sim.st, sim.cond.u[0]
    w13, w224, w6 = st[S13, W], st[S224, W], st[S6, W]
    prm = engine.prm
    # combustor and NGV cooling air into II: W3 less the bleed, rotor and LPT cooling
    air_ii = st[S25, W] * (1.0 - prm.f_bleed - prm.f_rotor - prm.f_lpt_cool)
    pairs = [(st[S2, W], st[S24, W] + w13),          # I,s
             (st[S27, W], w224),                     # I,d
             (air_ii + wf, st[S41, W]),              # II
             (st[S43, W], st[S44, W]),               # III
             (st[S5, W], w6),                        # IV
             (st[S65, W], st[S8, W])]                # V
    for w_in, w_out in pairs:
        assert abs(w_in - w_out) <= 1e-9 * w_in
    # combustor volume energy: air enthalpy plus fuel energy leaves at the volume state
    e_in = air_ii * gas.h(st[S3, TT], 0.0) + heat_release(wf, prm.eta_c, prm.t_fuel)
    e_out = st[S41, W] * gas.h(st[S41, TT], st[S41, FAR])
    assert abs(e_in - e_out) <= 1e-9 * e_in


def _second_difference(rows, stride, signal):
    y = rows[::stride, TRACE.index(signal)]
    return float(np.max(np.abs(np.diff(y, 2))) / abs(y[0]))


def test_e2_conventional_response_is_smoother_than_nr(engine):
    """The paper's Fig. 10 claim, for CLM_V with its large virtual volumes.

    CLM_ImV with geometric volumes tracks NR instead (test_improved).
    """
    scen = Scenario.load("config/scenarios/e2_fuel_cut.yaml")
    ref_rows = run_scenario(engine, scen, "nr", 0.025).rows
    result = run_scenario(engine, scen, "conventional", 0.001)
    rows, final, failures = result.rows, result.final, result.failed_steps
    assert failures == 0 and final["converged"]
    for signal in ("pt3_pa", "pt6_pa", "thrust_n"):
        # on the NR's 25 ms grid: sharp turns show as large second differences
        assert _second_difference(rows, 25, signal) < 0.6 * _second_difference(ref_rows, 1,
                                                                               signal)
    # both settle at the same final state
    ref_final = run_scenario(engine, scen, "nr", 0.025).final
    assert abs(final["nl_rpm"] / ref_final["nl_rpm"] - 1) < 1e-4


@pytest.mark.parametrize("solver", VOLUMETRIC + ("nr",))
def test_mode_switch_double_single_double(engine, solver):
    sim = Simulation(engine, solver, None, Conditions(engine, 1.3))
    ref_single = steady_record(engine, "nr", Conditions(engine, 1.3, mode="single_bypass"))
    ref_double = steady_record(engine, "nr", Conditions(engine, 1.3))
    for mode, ref in (("single_bypass", ref_single), ("double_bypass", ref_double)):
        sim.set_command("mode", mode)
        n = int(round(0.1 / sim.step_s))
        for _ in range(60):                       # 6 s: the MSV travels in 2 s
            assert sim.advance(n) == nr.OK, sim.reason()
            rec = sim.record()
            assert np.isfinite(rec["thrust_n"]) and np.isfinite(rec["nl_rpm"])
        cond = Conditions(engine, 1.3, mode=mode)
        if solver != "nr":
            assert settle_at(sim, cond)[0]
        else:
            sim.advance(400)
        sim.advance(1)
        rec = sim.record()
        assert rec["msv_opening"] == (0.0 if mode == "single_bypass" else 1.0)
        assert _max_rel_diff(rec, ref) < 1e-6
    assert ref_single["w2_kg_s"] < ref_double["w2_kg_s"]


def test_stability_guard_fires_for_absurd_volumes_not_for_default(engine):
    scen = Scenario.load("config/scenarios/e2_fuel_cut.yaml")
    vols = engine.conventional_volumes / 50
    result = run_scenario(engine, scen, "conventional", 0.002, vols)
    rows, final, failures = result.rows, result.final, result.failed_steps
    assert failures > 0 and final["failed_steps"] == failures
    assert "step 0.002 s" in final["first_failure"] and "volumes" in final["first_failure"]
    assert np.all(np.isfinite(rows[:, TRACE.index("thrust_n")]))
    assert run_scenario(engine, scen, "conventional").failed_steps == 0


def test_volume_list_is_validated(engine):
    with pytest.raises(ValueError, match="3 sizes of 1e-06..1000 m"):
        Simulation(engine, "improved", None, None, [1.0, 2.0])


def test_ten_second_run_keeping_every_output_stays_small(engine):
    scen = Scenario.load("config/scenarios/e4_deceleration.yaml")
    run_scenario(engine, scen, "improved", 0.001)          # compiled already, warm
    tracemalloc.start()
    rows = run_scenario(engine, scen, "improved", 0.001).rows
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert rows.shape == (10000, len(TRACE))
    assert peak < 50e6


def test_states_stay_physical_through_e4(engine):
    scen = Scenario.load("config/scenarios/e4_deceleration.yaml")
    rows = run_scenario(engine, scen, "improved", 0.001).rows
    assert np.all(rows[:, TRACE.index("status")] == status.OK)
    assert np.all(np.isfinite(rows))


def _event(engine, solver, step, command, value, fuel, volumes=None):
    doc = event_scenario("event", engine, command, value=value, fuel=fuel,
                         mode="double_bypass", duration=2.0)
    result = run_scenario(engine, Scenario(doc), solver, step, volumes)
    return result.rows, result.final


def test_no_row_marked_good_carries_a_nan(engine):
    """CLM_V at 2 ms with a fifth of its volumes, nozzle to its minimum: deep surge, it breaks.

    (As at 5 ms with its own volumes, a step it no longer takes; with half of them it now
    goes through, its steps in surge taken in 1 ms sub-steps.)

    The step before the first failure went through with the state finite but the rear
    bypass static pressure NaN; that step is now failed too (NON_FINITE), so every row
    marked good is finite.
    """
    lo = command_limits(engine)["nozzle_area"][0]
    rows, rec = _event(engine, "conventional", 0.002, "nozzle_area", lo, engine.design_fuel_flow,
                       engine.conventional_volumes / 5)
    good = rows[:, TRACE.index("status")] == status.OK
    assert rec["failed_steps"] > 0 and good.sum() > 100
    assert np.isfinite(rows[good, 1:TRACE.index("status")]).all()



def test_a_mode_switch_in_deep_surge_at_2_ms_goes_in_1_ms_sub_steps(engine):
    """CLM_V's mode switch at design fuel: at 2 ms no failed step, nL's t63 the 1 ms run's.

    The switch surges the fan for seconds; at 2 ms it rang and failed a step. Its steps in
    surge now go in 1 ms sub-steps.
    """
    doc = event_scenario("switch", engine, "mode", fuel=engine.design_fuel_flow,
                         mode="double_bypass", duration=4.0)
    runs = {dt: run_scenario(engine, Scenario(doc), "conventional", dt) for dt in (0.001, 0.002)}
    fine, coarse = runs[0.001], runs[0.002]
    assert fine.final["failed_steps"] == coarse.final["failed_steps"] == 0
    assert fine.final["split_steps"] == 0 < coarse.final["split_steps"]
    t0 = first_change_time(fine.rows)
    assert t63(coarse.rows, "nl_rpm", t0) == pytest.approx(t63(fine.rows, "nl_rpm", t0), rel=0.01)


def test_conventional_model_refuses_steps_above_its_stable_range(engine):
    with pytest.raises(ValueError, match=r"step 0\.005 s outside the allowed 0\.0001\.\.0\.002 s "
                                         r"of the conventional solver"):
        Simulation(engine, "conventional", 0.005)
    assert Simulation(engine, "improved", 0.005).step_s == 0.005
