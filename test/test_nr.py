"""CLM_NR physics and behaviour: E1 sweep, balances, trends, A8, modes, E2, bad input."""
import numpy as np
import pytest

from vce_ros.engine.solvers import nr
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.flowpath import AUX, FAR, S2, S4, S8, STATIONS, TT, W
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import TRACE, run_scenario, steady_record
from vce_ros.engine.solvers.steady import Conditions, command_limits, solve_nr_steady

A = {k: i for i, k in enumerate(AUX)}
FRACTIONS = np.arange(0.30, 1.0001, 0.05)


@pytest.fixture(scope="module")
def engine():
    return load_engine()


@pytest.fixture(scope="module")
def sweep(engine):
    points, guess = [], None
    for frac in FRACTIONS[::-1]:
        cond = Conditions(engine, frac * engine.design_fuel_flow)
        status, err, x, st, ax = solve_nr_steady(engine, cond, guess)
        guess = x.copy()
        points.append((frac, status, err, x.copy(), st.copy(), ax.copy()))
    return points[::-1]


def test_design_point_is_reproduced(engine):
    status, err, x, st, ax = solve_nr_steady(engine, Conditions(engine, 1.588))
    assert status == nr.OK
    np.testing.assert_allclose(x[:5], engine.design.pr, rtol=1e-8)
    np.testing.assert_allclose(x[5:7], engine.design.n_rpm, rtol=1e-8)
    np.testing.assert_allclose(x[nr.XN.PT15] * engine.design.stations["2"][0],
                               engine.design.stations["15"][0], rtol=1e-8)
    assert 60e3 < ax[A["thrust_net"]] < 80e3
    assert 0.07 < ax[A["sfc"]] < 0.09
    assert 1700.0 < st[S4, TT] < 1850.0


def test_e1_all_points_converge_with_tight_residual(sweep):
    assert len(sweep) == 15
    for frac, status, err, *_ in sweep:
        assert status == nr.OK, frac
        assert err <= 1e-9


def test_e1_mass_and_power_balance(engine, sweep):
    for frac, _, _, x, st, ax in sweep:
        w_in = st[S2, W] + ax[A["fuel_flow"]]
        assert abs(st[S8, W] + ax[A["w_bleed"]] - w_in) / w_in <= 1e-9  # bleed: overboard
        low = engine.prm.eta_m_low * ax[A["p_lpt"]] - ax[A["p_fan"]]
        high = engine.prm.eta_m_high * ax[A["p_hpt"]] - ax[A["p_cdfs"]] - ax[A["p_hpc"]]
        assert abs(low) <= 1e-9 * ax[A["p_fan"]]
        assert abs(high) <= 1e-9 * (ax[A["p_cdfs"]] + ax[A["p_hpc"]])


def test_e1_trends_rise_with_fuel(sweep):
    thrust = [p[5][A["thrust_net"]] for p in sweep]
    nl = [p[5][A["nl"]] for p in sweep]
    nh = [p[5][A["nh"]] for p in sweep]
    tt4 = [p[4][S4, TT] for p in sweep]
    for series in (thrust, nl, nh, tt4):
        assert np.all(np.diff(series) > 0)


def test_combustor_fuel_air_ratio_consistent(sweep):
    for _, _, _, _, st, ax in sweep:
        assert st[S4, FAR] == pytest.approx(ax[A["fuel_flow"]] / (st[S4, W] - ax[A["fuel_flow"]]))


def test_opening_a8_raises_nl_and_lpt_pressure_ratio(engine):
    base = solve_nr_steady(engine, Conditions(engine, 1.4))
    opened = solve_nr_steady(engine, Conditions(engine, 1.4, 1.02 * engine.prm.a8_design))
    assert base[0] == nr.OK and opened[0] == nr.OK
    assert opened[4][A["nl"]] > base[4][A["nl"]]
    assert opened[4][A["pr_lpt"]] > base[4][A["pr_lpt"]]


def test_single_and_double_bypass_both_converge(engine):
    i13 = STATIONS.index("13")
    double = solve_nr_steady(engine, Conditions(engine, 1.4, mode="double_bypass"))
    single = solve_nr_steady(engine, Conditions(engine, 1.4, mode="single_bypass"))
    assert double[0] == nr.OK and single[0] == nr.OK
    assert double[3][i13, W] > 0.05 * double[3][S2, W]
    assert single[3][i13, W] < 1e-6 * single[3][S2, W]
    # with the second bypass shut, all fan air passes the CDFS
    i24 = STATIONS.index("24")
    assert single[3][i24, W] == pytest.approx(single[3][S2, W], rel=1e-8)
    assert single[3][S2, W] < double[3][S2, W]


def test_e2_converges_every_step_and_settles(engine):
    scen = Scenario.load("config/scenarios/e2_fuel_cut.yaml")
    result = run_scenario(engine, scen, "nr", 0.025)
    rows, final, failures = result.rows, result.final, result.failed_steps
    assert failures == 0
    assert np.all(rows[:, TRACE.index("residual")] <= 1e-9)
    ref = solve_nr_steady(engine, Conditions(engine, 0.988))
    assert abs(final["nl_rpm"] / ref[4][A["nl"]] - 1) <= 1e-4
    assert abs(final["nh_rpm"] / ref[4][A["nh"]] - 1) <= 1e-4
    assert abs(final["thrust_n"] / ref[4][A["thrust_net"]] - 1) <= 1e-4
    # the low spool decelerates after the cut with at most a small undershoot
    nl = rows[:, TRACE.index("nl_rpm")]
    before = nl[rows[:, 0] < 1.0][-1]
    after = nl[rows[:, 0] > 1.05]
    assert after[0] < before
    assert after.min() > final["nl_rpm"] * 0.99


@pytest.mark.parametrize("kwargs, word", [
    (dict(fuel_flow=float("nan")), "fuel flow"),
    (dict(fuel_flow=-1.0), "fuel flow"),
    (dict(fuel_flow=1.0, nozzle_area=0.0), "nozzle area"),
    (dict(fuel_flow=1.0, lpt_guide_area=-0.5), "LPT guide area"),
    (dict(fuel_flow=1.0, mode="triple_bypass"), "mode"),
])
def test_bad_input_raises_value_error_naming_value(engine, kwargs, word):
    with pytest.raises(ValueError) as err:
        Conditions(engine, **kwargs)
    assert word in str(err.value)
    assert "allowed" in str(err.value)


def test_unreachable_point_reports_not_converged(engine):
    with pytest.raises(ValueError, match="outside the allowed 0.3..1.8 kg/s"):
        Conditions(engine, 4.0)
    cond = Conditions(engine, 1.0)
    cond.limits["fuel_flow"] = (0.0, 10.0, "kg/s")  # past the accepted range on purpose
    cond.set("fuel_flow", 8.0)
    status, err, *_ = solve_nr_steady(engine, cond, max_iter=20)
    assert status != nr.OK
    assert err > 1e-9


def test_overspeed_and_off_map_points_are_not_converged(engine):
    lim = command_limits(engine)
    fast = steady_record(engine, "nr", Conditions(engine, lim["fuel_flow"][1],
                                                  lim["nozzle_area"][1]))
    assert fast["nl_rpm"] > 1.05 * engine.design.n_rpm[0] and not fast["off_map"]
    assert not fast["converged"] and fast["overspeed"][0].startswith("nL 10")
    assert "overspeed: nL" in fast["reason"] and "above 105 %" in fast["reason"]
    edge = steady_record(engine, "nr", Conditions(engine, lim["fuel_flow"][1],
                                                  lim["nozzle_area"][0]))
    assert edge["off_map"] == ["fan"] and not edge["converged"]
    assert "off the map of fan" in edge["reason"]
    design = steady_record(engine, "nr", Conditions(engine, engine.design_fuel_flow))
    assert design["converged"] and design["overspeed"] == [] and design["reason"] == ""


def test_deep_fuel_cut_runs_through_a_choked_first_bypass_inlet(engine):
    """Design -> minimum fuel flow in 25 ms, double bypass: NR converges every step.

    The first-bypass stream reaches its front-mixer inlet's choking capacity on the way
    down (its own static pressure then stands above the second-bypass one). With each
    stream's static computed from its flow, NR had 798 failed steps here; with the exit
    total pressure Pt15 an unknown and the mixer back-solved, none.
    """
    from vce_ros.tools.transients import FAST_RAMP_S, event_scenario
    wf_min = command_limits(engine)["fuel_flow"][0]
    doc = event_scenario("deep cut", engine, "fuel_flow", value=wf_min, ramp=FAST_RAMP_S)
    result = run_scenario(engine, Scenario(doc), "nr", 0.001)
    rows, rec = result.rows, result.final
    assert rec["failed_steps"] == 0, rec["first_failure"]
    ps13, ps224 = rows[:, TRACE.index("ps13_pa")], rows[:, TRACE.index("ps224_pa")]
    assert np.max(ps224 / ps13) > 1.01            # the choked stretch was crossed
    assert abs(ps224[-1] / ps13[-1] - 1.0) < 1e-6  # and the balance holds again at idle
