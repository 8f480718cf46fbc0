"""CLM_ImV: the collaborative update, honest mixer measures, fidelity, failures, robustness.

The back-solve is checked against a direct solution of the paper's Eqs. 13-15; mixer
statics on every solver against each stream's own state; ImV against CLM_NR.
"""
import json
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml

import gasdyn_reference as ref

from vce_ros.engine.components.mixer import mix_back_solve
from vce_ros.engine.components.shaft import speed_after, speed_rate
from vce_ros.engine.definition import load_engine
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import (FAR, PS, PT, S13, S15, S163, S224, S44, S5, S6,
                                             TRACE, TT, W, A_PRLPT, fvabi_areas,
                                             rear_mixer_areas, shaft_powers)
from vce_ros.engine.solvers import improved_run, nr, volumetric
from vce_ros.engine.solvers.front_mixer import exit_total
from vce_ros.engine.solvers.simulation import (Simulation, mixer_deviation_pct, run_scenario)
from vce_ros.engine.solvers.status import OK, STATUS_TEXT
from vce_ros.engine.solvers.steady import Conditions, command_limits
from vce_ros.engine.thermo import gas
from vce_ros.engine.thermo.gasdyn import choked_total
from vce_ros.engine.tuning.fidelity import fidelity, meets_targets, ringing_steps
from vce_ros.engine.tuning.settings import PAPER
from vce_ros.engine.vocabulary import SOLVERS
from vce_ros.tools.paper_fidelity import loop_gain
from vce_ros.tools.transients import (EVENT_TIME_S, event_scenario, robustness_cases,
                                      run_robustness, summarise_robustness)



@pytest.fixture(scope="module")
def engine():
    return load_engine()


# ---- an independent solution of Eqs. 13-15 (gasdyn_reference: plain Python) ----------

def _pt_of_impulse(imp, w, tt, a, k, r):
    """Total pressure of flow w in area a carrying impulse imp = pt a f(lambda) (subsonic)."""
    c = w * math.sqrt(tt) / (ref.flow_constant(k, r) * a)      # pt q(lambda) = c
    lam = ref.bisect(lambda lam: c / ref.q(lam, k) * a * ref.f(lam, k) - imp, 1e-9, 1.0)
    return c / ref.q(lam, k)


def _paper_rear_mixer(w_out, pt65, tt65, k65, a6, a163, w6, tt6, k6, w163, tt163, k163, r6,
                      r163, r65):
    """The paper's reverse calculation of the rear mixer: (Pt6, Pt163).

    Trial Pt6 -> Pt163 by momentum (Eq. 13) -> Ps6, Ps163 (Eqs. 14-15) -> bisection on
    Pt6 until the statics are equal.
    """
    lam65 = ref.lam_of_flow(w_out, pt65, tt65, a6 + a163, k65, r65)
    imp65 = pt65 * (a6 + a163) * ref.f(lam65, k65)

    def pt163_of(pt6):
        imp6 = pt6 * a6 * ref.f(ref.lam_of_flow(w6, pt6, tt6, a6, k6, r6), k6)
        return _pt_of_impulse(imp65 - imp6, w163, tt163, a163, k163, r163)

    def ps_gap(pt6):
        pt163 = pt163_of(pt6)
        ps6 = pt6 * ref.pi(ref.lam_of_flow(w6, pt6, tt6, a6, k6, r6), k6)
        ps163 = pt163 * ref.pi(ref.lam_of_flow(w163, pt163, tt163, a163, k163, r163), k163)
        return ps6 - ps163

    pt6 = ref.bisect(ps_gap, 0.85 * pt65, 1.15 * pt65)
    return pt6, pt163_of(pt6)


def test_back_solve_matches_the_papers_reverse_calculation(engine):
    prm = engine.prm
    sim = Simulation(engine, "nr", 0.001, Conditions(engine, 1.2))
    st = sim.st
    w163, tt163 = st[S163, W], st[S163, TT]
    w6, tt6, far6 = st[S6, W], st[S6, TT], st[S6, FAR]
    w_out = w163 + w6
    h65 = (w163 * gas.h(tt163, 0.0) + w6 * gas.h(tt6, far6)) / w_out
    far65 = gas.far_of_mixture(w163, 0.0, w6, far6)
    tt65 = gas.t_from_h(h65, far65, tt6)
    for scale in (0.97, 1.0, 1.03):        # off the steady state too
        pt65 = scale * st[S6, PT]
        pt163, pt6, _, ok = mix_back_solve(w163, tt163, 0.0, prm.a163, w6, tt6, far6, prm.a6,
                                           pt65, prm.a65, 0.9 * pt65)
        ref6, ref163 = _paper_rear_mixer(
            w_out, pt65, tt65, gas.gamma(tt65, far65), prm.a6, prm.a163, w6, tt6,
            gas.gamma(tt6, far6), w163, tt163, gas.gamma(tt163, 0.0), gas.gas_constant(far6),
            gas.gas_constant(0.0), gas.gas_constant(far65))
        assert ok == 1.0
        assert abs(pt6 / ref6 - 1.0) < 1e-9 and abs(pt163 / ref163 - 1.0) < 1e-9


# ---- honest mixer measures ---------------------------------------------------------------

def _own_static(w, pt, tt, far, a):
    """Static pressure from the stream's own state (independent bisection)."""
    if w <= 0.0 or a <= 0.0:
        return pt
    k, r = gas.gamma(tt, far), gas.gas_constant(far)
    return pt * ref.pi(ref.lam_of_flow(w, pt, tt, a, k, r), k)


@pytest.mark.parametrize("solver", SOLVERS)
def test_reported_mixer_statics_are_each_streams_own(engine, solver):
    sim = Simulation(engine, solver, 0.001, Conditions(engine, 1.2))
    sim.set_command("fuel_flow", 1.588)      # mid-transient: the statics need not agree
    sim.advance(150)
    st, prm = sim.st, engine.prm
    a13, a224 = fvabi_areas(prm, sim.record()["msv_opening"], sim.ax)
    a163, a6 = rear_mixer_areas(prm, sim.ax)
    for i, a in ((S13, a13), (S224, a224), (S6, a6), (S163, a163)):
        own = _own_static(st[i, W], st[i, PT], st[i, TT], st[i, FAR], a)
        assert abs(st[i, PS] / own - 1.0) < 1e-9, i


def test_improved_pt6_is_the_pressure_that_sets_the_lpt_ratio(engine):
    sim = Simulation(engine, "improved", 0.001, Conditions(engine, 1.2))
    sim.set_command("fuel_flow", 1.588)
    sim.advance(150)
    st, prm = sim.st, engine.prm
    assert abs(st[S6, PT] / (st[S5, PT] * prm.sigma_4) - 1.0) < 1e-12
    assert abs(st[S44, PT] / st[S5, PT] / sim.ax[A_PRLPT] - 1.0) < 1e-12
    # the loop holds the static-pressure balance it was solved for
    assert abs(st[S13, PS] / st[S224, PS] - 1.0) < 1e-7
    assert abs(st[S163, PS] / st[S6, PS] - 1.0) < 1e-7


def test_e3_mixer_static_pressure_change_honestly_measured(engine):
    scen = Scenario.load("config/scenarios/e3_fuel_ramp.yaml")
    dev = {s: mixer_deviation_pct(run_scenario(engine, scen, s, 0.001).rows) for s in SOLVERS}
    for side in ("front", "rear"):
        assert dev["improved"][side] <= 0.10          # the paper: 0.08 / 0.10 %
        assert dev["nr"][side] <= 0.10
        assert dev["conventional"][side] > 2.0 * dev["improved"][side]
    assert dev["conventional"]["front"] > 0.1          # nothing holds its statics equal


def test_direct_iteration_of_the_loop_would_diverge(engine):
    """The direct form's loop gain is above one at design, hence the Newton solve.

    The fixed point is Pt <- Pt_back-solved(Pt).
    """
    assert loop_gain(engine) > 1.0


# ---- fidelity to NR ---------------------------------------------------------------------

def test_improved_e2_against_nr(engine):
    scen = Scenario.load("config/scenarios/e2_fuel_cut.yaml")
    result = run_scenario(engine, scen, "nr", 0.001)
    ref, ref_rec = result.rows, result.final
    result = run_scenario(engine, scen, "improved", 0.001)
    rows, rec = result.rows, result.final
    assert rec["failed_steps"] == 0 and ref_rec["failed_steps"] == 0
    fid = fidelity(rows, ref)
    assert meets_targets(fid) == []
    assert fid["rmse_pct"]["nl_rpm"] > 1e-4          # not the same trace: volumes do act


# ---- failed steps ------------------------------------------------------------------------

# volumes of 1e-4 m^3, a hundred times below the combustor's, fail a slam from idle at
# 10 ms within a few steps (and in sub-steps): the known failure of these tests
TINY_VOLUMES = [1e-4, 1e-4, 1e-4]


def test_failed_step_keeps_the_last_good_state_and_time_goes_on(engine):
    sim = Simulation(engine, "improved", 0.01, Conditions(engine, 0.3), TINY_VOLUMES)
    sim.set_command("fuel_flow", command_limits(engine)["fuel_flow"][1])
    for n in range(1, 200):
        before = sim.state_vector()
        if sim.advance(1) != 0:
            break
    assert sim.failures == 1 and abs(sim.time_s - 0.01 * n) < 1e-12
    assert np.array_equal(sim.state_vector(), before)
    causes = [text for status, text in STATUS_TEXT.items() if status != OK]
    assert any(c in sim.reason() for c in causes) and "last good state" in sim.reason()
    assert np.isfinite(sim.record()["thrust_n"])


@pytest.mark.parametrize("solver", ["improved", "conventional", "nr"])
def test_command_arrays_of_any_layout_step_the_same(engine, solver):
    """Strided command and trace arrays step as C-contiguous ones do, and compile nothing.

    The stepper's direct kernel entry (kept after the first call) is for C-contiguous arrays;
    strided ones are stepped as C-contiguous copies, so that numba does not compile the
    solver's loop again for their layout (about a minute).
    """
    kernel = {"improved": improved_run.run_inputs, "conventional": volumetric.run_inputs,
              "nr": nr.run_inputs}[solver]

    def run(layout):
        sim = Simulation(engine, solver, 0.001)
        wf = sim.cond.u[0]
        for k in range(3):  # the first call keeps the entry, the others may use it
            inputs = np.repeat(sim.cond.u[np.newaxis], 10, axis=0)
            inputs[:, 0] = wf * (1.0 + 0.01 * (k + 1))
            rows = np.zeros((10, len(TRACE)))
            if layout == "strided" and k > 0:
                inputs = np.repeat(inputs, 2, axis=0)[::2]
                rows = np.zeros((20, len(TRACE)))[::2]
            sim.run_inputs(inputs, rows)
        return sim.state_vector(), rows.copy()

    x_plain, rows_plain = run("plain")
    compiled = set(kernel.overloads)
    x_strided, rows_strided = run("strided")
    assert set(kernel.overloads) == compiled  # no signature for the strided arrays
    assert np.array_equal(x_plain, x_strided) and np.array_equal(rows_plain, rows_strided)
    assert not np.array_equal(x_plain, Simulation(engine, solver, 0.001).state_vector())


def test_vce_sim_run_exits_nonzero_when_steps_failed(tmp_path):
    scen = {"name": "slam", "duration_s": 1.0,
            "commands": {"fuel_flow": [[0.0, 0.3], [0.1, 0.3], [0.1, 1.8], [1.0, 1.8]]}}
    path = tmp_path / "slam.yaml"
    path.write_text(yaml.safe_dump(scen))
    cmd = [sys.executable, "-m", "vce_ros.tools.cli", "run", str(path), "--solver", "improved",
           "--step", "0.01", "--json"]
    tiny = ["--volumes"] + [str(v) for v in TINY_VOLUMES]
    out = subprocess.run(cmd + tiny, capture_output=True, text=True, timeout=300)
    assert out.returncode == 1, out.stderr
    doc = json.loads(out.stdout)
    assert doc["failed_steps"] > 0 and not doc["ok"] and "step failed" in doc["first_failure"]
    ok = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0 and json.loads(ok.stdout)["failed_steps"] == 0


# ---- surge -------------------------------------------------------------------------------

def test_past_the_surge_line_is_reported_not_converged(engine):
    for solver in SOLVERS:
        sim = Simulation(engine, solver, 0.001)
        sim.set_command("nozzle_area", engine.prm.a8_design * 0.8)
        sim.advance(3000)
        rec = sim.record()
        assert "fan" in rec["surge"] and not rec["converged"], solver
        assert "surge line of fan" in rec["reason"] and np.isfinite(rec["nl_rpm"])


# ---- past choke, the coupled volume update ---------------------------------------------

def _event_rows(engine, solver, step, command, value, fuel, mode, geometry=None):
    """A 3 s event run; ``geometry``: variable-geometry commands held throughout."""
    doc = event_scenario("event", engine, command, value=value, fuel=fuel, mode=mode,
                         duration=3.0)
    doc["commands"].update({k: [[0.0, v]] for k, v in (geometry or {}).items()})
    result = run_scenario(engine, Scenario(doc), solver, step)
    rows, rec = result.rows, result.final
    return rows, rec


def test_cdfs_throttles_below_a_ratio_of_one_in_a_single_bypass_fuel_cut(engine):
    """HP spool slows faster than the fan: the CDFS is driven past choke (ratio < 1).

    With the geometry held where no schedule keeps the CDFS on its map (guide vane at its
    design angle, the whole front-mixer area to the first bypass, RVABI at design). All
    three solvers run it through (the map's choke end continued, NR's CDFS floor below 1),
    and they agree on the path and on the end state.
    """
    prm = engine.prm
    held = {"cdfs_igv_angle": prm.igv_design, "fvabi_area": prm.a15, "rvabi_area": prm.a163}
    runs = {s: _event_rows(engine, s, 0.001, "fuel_flow", 0.3 * engine.design_fuel_flow,
                           engine.design_fuel_flow, "single_bypass", held) for s in SOLVERS}
    col = {k: TRACE.index(k) for k in ("pr_cdfs", "nl_rpm", "nh_rpm")}
    for s, (rows, rec) in runs.items():
        assert rec["failed_steps"] == 0, (s, rec["first_failure"])
    assert runs["improved"][0][:, col["pr_cdfs"]].min() < 0.99   # past choke, below 1
    assert runs["nr"][0][:, col["pr_cdfs"]].min() < 0.99
    ref = runs["nr"][0]
    for k in ("nl_rpm", "nh_rpm"):
        dev = np.abs(runs["improved"][0][:, col[k]] / ref[:, col[k]] - 1.0).max()
        assert dev < 0.01, (k, dev)
        assert abs(runs["improved"][0][-1, col[k]] / ref[-1, col[k]] - 1.0) < 1e-3


def test_coupled_volume_update_does_not_ring_at_large_steps(engine):
    """Idle, LPT guide area step to +10 %, 20 ms steps with the geometric volumes.

    Each volume relaxed alone (its own choked-outflow rate) rang here between surge and
    choke every other step; the linearly implicit update with the loop-coupled Jacobian
    does not, and follows the 1 ms run (within 1 %: the speeds are integrated explicitly
    with the power at the start of the step, which the step after the command overshoots).
    """
    lim = command_limits(engine)["lpt_guide_area"][1]
    rows, rec = _event_rows(engine, "improved", 0.02, "lpt_guide_area", lim, 0.3,
                            "double_bypass")
    fine = _event_rows(engine, "improved", 0.001, "lpt_guide_area", lim, 0.3,
                       "double_bypass")[0]
    assert rec["failed_steps"] == 0 and rec["split_steps"] == 0
    assert ringing_steps(rows) == 0
    nl = TRACE.index("nl_rpm")
    at = np.interp(rows[:, 0], fine[:, 0], fine[:, nl])
    assert np.abs(rows[:, nl] / at - 1.0).max() < 0.01
    assert abs(rows[-1, nl] / at[-1] - 1.0) < 1e-4     # at the same time, near the end


def test_explicit_and_linearly_implicit_volume_updates_converge_together_at_first_order(
        engine):
    """The paper's explicit Euler (E4's paper setting) against the default update.

    The paper's 1 ms volumes (some 100 ms of flow, so explicit Euler is stable), a 0.2 s
    fuel ramp: both are first-order integrations of the same equations, so their largest nL
    difference halves with the step (it is the difference of their error constants); a
    wrong sign or a missing term in either would leave a gap that does not shrink.
    """
    scen = Scenario({"name": "ramp", "duration_s": 0.6, "mode": "double_bypass",
                     "commands": {"fuel_flow": [[0.0, 1.588], [0.1, 1.588], [0.3, 1.2],
                                                [0.6, 1.2]]}}, engine=engine)
    vols = PAPER.reference(engine)
    nl = TRACE.index("nl_rpm")
    gaps = []
    for h in (0.0005, 0.001, 0.002):
        runs = [run_scenario(engine, scen, "improved", h, vols, explicit_volumes=e)
                for e in (True, False)]
        assert all(r.final["failed_steps"] == 0 for r in runs)
        gaps.append(float(np.abs(runs[0].rows[:, nl] - runs[1].rows[:, nl]).max()))
    assert gaps[0] > 0.1  # rpm: two different updates
    assert gaps[1] / gaps[0] == pytest.approx(2.0, rel=0.1)
    assert gaps[2] / gaps[1] == pytest.approx(2.0, rel=0.1)


# ---- robustness (reduced grid; the full one is scripts/robustness.py) --------------------

def test_reduced_robustness_grid(engine):
    """The design trim, every command to its range ends: no failed step, no non-finite.

    Steps and ramps from the design trim in double-bypass mode and from idle in
    single-bypass mode, CLM_ImV at 1 and 20 ms (tuned volumes at 20 ms).

    The full grid (``scripts/robustness.py``, ``vce_sim paper``) has more trims, every step
    from 1 to 25 ms and the other two solvers.
    """
    idle = command_limits(engine)["fuel_flow"][0]
    cases = robustness_cases(engine, trims=[(engine.design_fuel_flow, "double_bypass"),
                                            (idle, "single_bypass")],
                             solvers=["improved"], steps=(0.001, 0.02))
    results, summary = run_robustness(engine, cases)
    assert summary["cases"] >= 80
    assert summary["failed_steps"] == 0, [r for r in results if r["failed_steps"]][:3]
    assert summary["non_finite_outputs"] == 0
    assert summary["cases_with_surge"] >= 1      # A8 at its minimum: reported as surge
    assert summarise_robustness(results) == summary


@pytest.mark.parametrize("solver", ["improved", "nr"])
def test_idle_mode_switch_runs_through_the_second_bypass_flow_reversal(engine, solver):
    """Idle, nozzle at its minimum, LPT guide area at its maximum, single -> double bypass.

    As the MSV opens, the fan's excess over the CDFS flow passes through zero (at an
    opening of about 0.41); the orifice law's infinite slope at zero pressure difference
    stalled CLM_ImV's loop there for good and NR for two steps (found by
    scripts/held_commands.py). Both run through now.
    """
    lim = command_limits(engine)
    doc = {"name": "idle mode switch", "duration_s": 3.0, "mode": "single_bypass",
           "commands": {"fuel_flow": [[0.0, lim["fuel_flow"][0]]],
                        "nozzle_area": [[0.0, lim["nozzle_area"][0]]],
                        "lpt_guide_area": [[0.0, lim["lpt_guide_area"][1]]],
                        "mode": [[1.0, "double_bypass"]]}}
    result = run_scenario(engine, Scenario(doc), solver, 0.001)
    rows, rec = result.rows, result.final
    assert rec["failed_steps"] == 0, rec["first_failure"]
    assert rows[-1, TRACE.index("msv_opening")] > 0.9


def test_front_mixer_choked_inlet_holds_its_flow_at_capacity(engine):
    """A first-bypass flow at its inlet's capacity: the CDFS condition is that capacity.

    Lowering the exit total pressure Pt15 no longer changes it (the pressure downstream of
    a choked inlet does not reach back up it), while the fan condition still moves.
    """
    from vce_ros.engine.solvers.front_mixer import front_conditions
    from vce_ros.engine.thermo.gasdyn import choked_static, choked_total
    prm = engine.prm
    a13, a224 = prm.a13, prm.a15 - prm.a13  # the design areas (MSV open)
    tt21, tt24, tt15 = 400.0, 450.0, 430.0
    w13, w27, pt15 = 8.0, 22.0, 2.8e5
    pt_c = choked_total(w27, tt24, a224, gas.gamma(tt24, 0.0), gas.gas_constant(0.0))
    pt13, pt224 = 3.0e5, 3.3e5
    low = front_conditions(1.0, a13, a224, prm.a15, w13, w27, w13, w27, 88.0, tt21, tt24,
                           tt15, pt13, pt224, pt15, 0.0)
    lower = front_conditions(1.0, a13, a224, prm.a15, w13, w27, w13, w27, 88.0, tt21, tt24,
                             tt15, pt13, pt224, 0.97 * pt15, 0.0)
    assert low[3] == 1.0 and lower[3] == 1.0
    k224 = gas.gamma(tt24, 0.0)
    assert low[2] < choked_static(w27, tt24, a224, k224, gas.gas_constant(0.0))  # choked
    assert low[1] == pytest.approx(pt224 / pt_c - 1.0, rel=1e-9)
    assert lower[1] == pytest.approx(low[1], rel=1e-12)
    assert abs(lower[0] - low[0]) > 1e-3


def test_an_idle_slam_at_5_ms_goes_through_surge_in_1_ms_sub_steps(engine):
    """Idle -> maximum fuel as a step at 5 ms (tuned volumes) surges, as at 1 ms.

    Each step that ends past a surge line is taken again in sub-steps of at most
    ``SURGE_STEP_S``, so the surge episode, and the nL t63 through it, is the 1 ms run's
    (within 1 %; taken whole, the 5 ms steps were several per cent late).
    """
    from vce_ros.engine.solvers.sub_steps import SURGE_STEP_S
    from vce_ros.engine.tuning.adaptive import adaptive_lookup
    from vce_ros.engine.tuning.fidelity import t63
    lim = command_limits(engine)["fuel_flow"]
    doc = event_scenario("slam", engine, "fuel_flow", value=lim[1], fuel=lim[0], duration=3.0)
    ref_rows = run_scenario(engine, Scenario(doc), "improved", 0.001).rows
    result = run_scenario(engine, Scenario(doc), "improved", 0.005,
                          adaptive_lookup(0.005, None)[0])
    rows, rec = result.rows, result.final
    sm = rows[:, [TRACE.index(k) for k in ("sm_fan", "sm_cdfs", "sm_hpc")]].min(axis=1)
    assert SURGE_STEP_S <= 0.001 and rec["failed_steps"] == 0
    assert np.count_nonzero(sm < 0.0) >= 10  # a surge episode, not a grazing point
    assert rec["split_steps"] >= 10
    assert t63(rows, "nl_rpm", EVENT_TIME_S) == pytest.approx(
        t63(ref_rows, "nl_rpm", EVENT_TIME_S), rel=0.01)


def test_a_large_step_at_20_ms_is_split_not_left_ringing(engine):
    """Idle -> maximum fuel flow as a step at 20 ms (tuned volumes): no failed step.

    Its first steps would move the combustor pressure by more than ``SPLIT_CHANGE``; taken
    whole, the model rang (W2 42 -> 19 -> 42 kg/s, surge margins -80 %) and then failed for
    good. Such steps go in sub-steps.
    """
    from vce_ros.engine.solvers.improved_run import SPLIT_CHANGE
    from vce_ros.engine.tuning.adaptive import adaptive_lookup
    lim = command_limits(engine)["fuel_flow"]
    doc = event_scenario("slam", engine, "fuel_flow", value=lim[1], fuel=lim[0])
    result = run_scenario(engine, Scenario(doc), "improved", 0.02,
                          adaptive_lookup(0.02, None)[0])
    rows, rec = result.rows, result.final
    assert rec["failed_steps"] == 0, rec["first_failure"]
    assert rec["split_steps"] >= 1
    w2 = rows[:, TRACE.index("w2_kg_s")]
    assert np.all(np.abs(np.diff(w2)) < SPLIT_CHANGE * np.max(w2))


def test_command_jumps_from_deep_surge_go_in_over_the_failed_step():
    """``scripts/held_commands.py --seed 4`` (every command jumps at once, then is held).

    Its first 65 s of model time hold three segments that jump from sustained fan surge
    (fuel maximum, nozzle minimum) to commands the loop could not reach from that state in
    one go: thousands of failed steps. Retried, a failed step now takes the commands from
    the last step's to the new ones over its sub-steps, and all of them run through.
    """
    script = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "held_commands.py"
    out = subprocess.run([sys.executable, str(script),
                          "--seed", "4", "--model-s", "65", "--go-on"],
                         capture_output=True, text=True, timeout=600, check=True)
    report = json.loads(out.stdout)
    assert report["model_s"] >= 65.0 and report["segments"] >= 20
    assert report["failed_segments"] == []


# ---- the bypass duct choking in a fast fuel cut ------------------------------------------

def _duct_capacity_total(st, prm):
    """The total pressure (Pa) station 15's flow needs at Mach 1 in the bypass duct."""
    tt15 = st[S15, TT]
    return choked_total(st[S15, W], tt15, prm.a15, gas.gamma(tt15, 0.0), gas.gas_constant(0.0))


def test_exit_total_is_the_rear_mixers_until_the_duct_chokes(engine):
    """Pt15 from downstream while the duct passes its flow, the flow's choked total past it."""
    prm, w15, tt15 = engine.prm, 38.0, 430.0
    pt_c = choked_total(w15, tt15, prm.a15, gas.gamma(tt15, 0.0), gas.gas_constant(0.0))
    assert exit_total(1.2 * pt_c, w15, tt15, prm.a15) == 1.2 * pt_c
    assert exit_total(0.9 * pt_c, w15, tt15, prm.a15) == pytest.approx(pt_c, rel=1e-14)
    assert exit_total(0.9 * pt_c, 1.1 * w15, tt15, prm.a15) == pytest.approx(1.1 * pt_c,
                                                                            rel=1e-12)


@pytest.mark.parametrize("fuel", [1.588, 1.8])
def test_a_fuel_cut_through_the_bypass_duct_choke_runs_at_1_ms(engine, fuel):
    """Fuel 1.588 (or 1.8) -> 0.5 kg/s as a step at 1 s, CLM_ImV at its default 1 ms.

    About 0.12 s into the cut the front mixer's exit (the bypass duct, area a15) reaches its
    capacity: before ``exit_total`` the loop then had no root (its residual folded where the
    exit impulse was taken at Mach 1 of a too-low Pt15) and every step from t = 1.121 s on
    failed, the state frozen. Now the duct chokes on the way and the run goes through
    without a failed step to NR's end state.
    """
    doc = event_scenario("cut", engine, "fuel_flow", value=0.5, fuel=fuel, duration=4.0)
    scen = Scenario(doc)
    sim = Simulation(engine, "improved", 0.001, scen.start_conditions(engine))
    inputs = scen.inputs(np.arange(4000) * 0.001, engine)
    rows = np.zeros((len(inputs), len(TRACE)))
    choked = 0
    for k in range(0, len(inputs), 10):
        sim.run_inputs(inputs[k:k + 10], rows[k:k + 10])
        choked += sim.st[S15, PT] <= _duct_capacity_total(sim.st, engine.prm) * (1 + 1e-9)
    assert sim.failures == 0 and sim.retrims == 0, sim.reason()
    assert choked > 0  # the duct choked on the way
    nr_end = run_scenario(engine, scen, "nr", 0.001).rows[-1]
    for name in ("nl_rpm", "nh_rpm"):
        assert rows[-1, TRACE.index(name)] == pytest.approx(nr_end[TRACE.index(name)],
                                                            rel=0.01)


def test_an_offline_run_retrims_after_a_step_that_fails_for_good(engine):
    """A slam that fails for good gets going again from a re-trim at that step's commands.

    ``TINY_VOLUMES`` at 10 ms: the slam fails within a few steps, and the last good state has
    no solution at the new commands, so stepping on from it (``advance_inputs``, the live
    plant's call, whose ``Recovery`` re-trims) fails every later step. An offline run
    (``run_inputs``) re-trims at the failed step and ends at the NR steady state.
    """
    scen = Scenario({"name": "slam", "duration_s": 1.0, "commands": {
        "fuel_flow": [[0.0, 0.3], [0.1, 0.3], [0.1, 1.8], [1.0, 1.8]]}})
    inputs = scen.inputs(np.arange(100) * 0.01, engine)
    held = Simulation(engine, "improved", 0.01, scen.start_conditions(engine), TINY_VOLUMES)
    held.advance_inputs(inputs)
    result = run_scenario(engine, scen, "improved", 0.01, TINY_VOLUMES)
    assert held.failures > 50  # frozen at the last good state
    assert result.failed_steps == 1 and result.final["retrims"] == 1
    status = result.rows[:, TRACE.index("status")]
    assert np.count_nonzero(status) == 1 and status[-1] == OK
    steady = Simulation(engine, "nr", 0.025, Conditions(engine, 1.8)).record()
    assert result.final["nl_rpm"] == pytest.approx(steady["nl_rpm"], rel=1e-6)
    assert held.record()["nl_rpm"] < 0.5 * steady["nl_rpm"]


# ---- rotor energy ------------------------------------------------------------------------

def test_speed_after_stores_exactly_the_work_done():
    """Kinetic energy after a step less before it is dt x the net power (to rounding)."""
    inertia, n, power, dt = 3.2, 9000.0, -2.5e6, 0.025
    n_new = speed_after(n, speed_rate(power, inertia, n), dt)
    energy = 0.5 * inertia * (np.pi / 30.0) ** 2 * (n_new ** 2 - n ** 2)
    assert energy == pytest.approx(dt * power, rel=1e-12)
    assert speed_after(100.0, -1e6, 1.0) == 0.0  # stopped: the speed guard fails the step


@pytest.mark.parametrize("solver", SOLVERS)
def test_rotors_store_the_work_done_on_them_over_a_fuel_cut(engine, solver):
    """Over 0.3 s of the E2 cut, each rotor's kinetic energy change is the net work on it.

    The net power of each step (``shaft_powers`` of the flow path at its start) times the
    step, summed, against ``J (pi / 30)^2 (n_end^2 - n_start^2) / 2``: within 1e-9 of the
    work (explicit Euler on the speed left 2e-4 for ImV at 1 ms, 5.4e-3 for NR at 25 ms).
    """
    scen = Scenario.load("config/scenarios/e2_fuel_cut.yaml")
    sim = Simulation(engine, solver, None, scen.start_conditions(engine))
    dt = sim.step_s
    inputs = scen.inputs(np.arange(int(round(1.3 / dt))) * dt, engine)
    sim.run_inputs(inputs[:int(round(1.0 / dt))], np.zeros((int(round(1.0 / dt)), len(TRACE))))
    prm, work = engine.prm, np.zeros(2)
    speeds = slice(5, 7) if solver == "nr" else slice(0, 2)  # XN.NL, XN.NH; X.NL, X.NH
    start = sim.state_vector()[speeds]
    for u in inputs[int(round(1.0 / dt)):]:
        sim.run_inputs(u[np.newaxis], np.zeros((1, len(TRACE))))
        work += dt * np.array(shaft_powers(prm, sim.ax))
    end = sim.state_vector()[speeds]
    stored = 0.5 * np.array([prm.j_low, prm.j_high]) * (np.pi / 30) ** 2 * (end ** 2
                                                                             - start ** 2)
    assert sim.failures == 0
    assert np.abs(stored - work).max() <= 1e-9 * np.abs(work).max(), (stored, work)
