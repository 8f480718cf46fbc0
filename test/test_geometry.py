"""The variable geometry (CDFS guide vane, FVABI, RVABI): the mode switch it makes, commands.

Issue 12's target: at design fuel, sea level, the bypass ratio changes by at least 30 %
between the modes, single-bypass being the high specific thrust, low bypass ratio mode and
double-bypass the low-SFC one at equal thrust; the CDFS on its map in both modes.
"""
import numpy as np
import pytest

from vce_ros.engine.components.geometry import capped, igv_factors
from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.modes import bypass_ratio, mode_switch
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import A_FVABI, A_IGV, A_RVABI, U_FVABI, U_IGV, U_RVABI
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions, solve_nr_steady


@pytest.fixture(scope="module")
def engine():
    return load_engine()


@pytest.fixture(scope="module")
def switch(engine):
    return mode_switch(engine)


def test_mode_switch_bypass_ratio_change(switch):
    """Single-bypass: bypass ratio at least 30 % below double-bypass, higher specific thrust."""
    double, single = (switch["design_fuel"][m] for m in ("double_bypass", "single_bypass"))
    assert double["converged"] and single["converged"], (double["reason"], single["reason"])
    assert abs(double["bypass_ratio"] - 0.5015) < 1e-3  # the design cycle's
    assert switch["bypass_ratio_change"] >= 0.30, switch["bypass_ratio_change"]
    assert single["specific_thrust_n_s_per_kg"] > double["specific_thrust_n_s_per_kg"]


def test_double_bypass_is_the_low_sfc_mode_at_equal_thrust(switch):
    double, single = (switch["equal_thrust"][m] for m in ("double_bypass", "single_bypass"))
    assert double["converged"]
    assert abs(double["thrust_n"] / single["thrust_n"] - 1.0) < 1e-6
    assert single["sfc_kg_per_n_h"] > 1.05 * double["sfc_kg_per_n_h"]
    assert double["fuel_flow_kg_s"] < single["fuel_flow_kg_s"]


def test_cdfs_on_its_map_in_both_modes(switch):
    """Inside the map (no clamped look-up) with a surge margin of the design's order."""
    for point in switch["design_fuel"].values():
        assert point["off_map"] == [], point["mode"]
        assert 0.05 < point["surge_margins"]["cdfs"] < 0.3, point
        assert point["surge_margins"]["fan"] > 0.03, point


def test_single_bypass_schedule_moves_the_geometry(engine, switch):
    prm = engine.prm
    double, single = (switch["design_fuel"][m] for m in ("double_bypass", "single_bypass"))
    assert double["cdfs_igv_angle_rad"] == prm.igv_design
    assert double["fvabi_area_m2"] == prm.a15 - prm.a13
    assert double["rvabi_area_m2"] == prm.a163
    assert single["cdfs_igv_angle_rad"] < prm.igv_design     # opened
    assert single["fvabi_area_m2"] < prm.a224                 # first bypass throttled
    assert single["rvabi_area_m2"] > prm.a163                 # rear splitter towards bypass


def test_design_geometry_commanded_is_the_default_double_bypass(engine):
    """Commanding the design geometry changes nothing (to 1e-12) from the schedule."""
    prm = engine.prm
    assert igv_factors(prm, prm.igv_design) == (1.0, 1.0, 1.0)
    free = solve_nr_steady(engine, Conditions(engine, 1.2))
    held = solve_nr_steady(engine, Conditions(engine, 1.2, cdfs_igv_angle=prm.igv_design,
                                              fvabi_area=prm.a15 - prm.a13,
                                              rvabi_area=prm.a163))
    assert free[0] == held[0] == 0
    assert np.allclose(free[2], held[2], rtol=1e-12, atol=0.0)


def test_guide_vane_factors(engine):
    """Closing 0.1 rad: flow x (1 - 0.1 k_w), PR - 1 x (1 - 0.1 k_pr), eta x (1 - 0.01 k_eta)."""
    prm = engine.prm
    f = igv_factors(prm, prm.igv_design + 0.1)
    assert f == pytest.approx((1 - 0.1 * prm.igv_flow, 1 - 0.1 * prm.igv_pr,
                               1 - 0.01 * prm.igv_eta), rel=1e-12)


def test_commanded_geometry_moves_the_bypass_ratio(engine):
    """In double-bypass a closed FVABI lowers the bypass ratio; an opened RVABI slows nL."""
    wf = engine.design_fuel_flow
    base = solve_nr_steady(engine, Conditions(engine, wf))
    fv = solve_nr_steady(engine, Conditions(engine, wf, fvabi_area=0.8 * engine.prm.a224))
    rv = solve_nr_steady(engine, Conditions(engine, wf, rvabi_area=1.2 * engine.prm.a163))
    assert base[0] == fv[0] == rv[0] == 0
    assert bypass_ratio(fv[3]) < bypass_ratio(base[3]) - 0.005
    assert rv[2][5] < base[2][5] - 50.0  # nL rpm: the LPT's back pressure rises


def test_scheduled_command_goes_back_to_its_schedule(engine):
    cond = Conditions(engine, 1.2, fvabi_area=0.03)
    assert "fvabi_area 0.03 m^2" in cond.held_text()
    cond.set("fvabi_area", None)
    assert "fvabi_area" not in cond.held_text()
    assert np.isnan(cond.u).sum() == 3


@pytest.mark.parametrize("name, value", [("cdfs_igv_angle", 2.0), ("fvabi_area", 1.0),
                                         ("rvabi_area", -0.1), ("fvabi_area", "wide")])
def test_bad_geometry_command_is_refused_naming_value_and_range(engine, name, value):
    with pytest.raises(InputError) as err:
        Conditions(engine, 1.2, **{name: value})
    text = str(err.value)
    assert "allowed" in text and str(value) in text and "\n" not in text


def test_scenario_geometry_table_is_checked_and_played(engine):
    doc = {"name": "igv", "duration_s": 0.05,
           "commands": {"fuel_flow": [[0.0, 1.2]], "cdfs_igv_angle": [[0.0, 0.35],
                                                                       [0.05, 0.45]]}}
    scen = Scenario(doc, engine=engine)
    u = scen.inputs(np.array([0.0, 0.025]), engine)
    assert u[1, U_IGV] == pytest.approx(0.40) and np.isnan(u[1, U_FVABI])
    assert np.isnan(u[1, U_RVABI])
    doc["commands"]["cdfs_igv_angle"] = [[0.0, 3.0]]
    with pytest.raises(InputError, match="cdfs_igv_angle"):
        Scenario(doc, engine=engine)


def test_mode_switch_transient_reaches_the_single_bypass_steady_state(engine, switch):
    """CLM_ImV through a mode switch at design fuel ends where NR's single-bypass state is."""
    sim = Simulation(engine, "improved", 0.005, Conditions(engine, engine.design_fuel_flow))
    sim.set_command("mode", "single_bypass")
    sim.advance(int(6.0 / 0.005))
    rec = sim.record()
    assert sim.failures == 0 and rec["msv_opening"] == 0.0
    single = switch["design_fuel"]["single_bypass"]
    assert rec["thrust_n"] == pytest.approx(single["thrust_n"], rel=2e-3)
    assert bypass_ratio(sim.st) == pytest.approx(single["bypass_ratio"], rel=5e-3)


def test_a_failed_steps_command_ramp_keeps_a_new_geometry_command():
    """A new geometry command holds at once in the sub-steps of a failed step.

    Those take the commands from the last step's to the new ones; NaN (schedule) at either
    end is not ramped.
    """
    from vce_ros.engine.solvers.flowpath import N_U, U_MSV, U_WF
    from vce_ros.engine.solvers.sub_steps import ramped_commands
    last, new = np.full(N_U, np.nan), np.full(N_U, np.nan)
    last[:U_MSV + 1], new[:U_MSV + 1] = (1.0, 0.17, 0.1, 1.0), (2.0, 0.17, 0.1, 0.0)
    new[U_IGV], last[U_RVABI] = 0.3, 0.1
    half = ramped_commands(last, new, 0.5)
    assert half[U_WF] == 1.5 and half[U_MSV] == 0.0
    assert half[U_IGV] == 0.3 and np.isnan(half[U_RVABI]) and np.isnan(half[U_FVABI])


def test_the_volume_jacobian_is_formed_again_when_the_geometry_moves(engine):
    """A guide vane command forms CLM_ImV's volume Jacobian again.

    The linearly implicit volume update keeps its Jacobian while nothing it depends on moved
    by 2 %; the geometry in effect is one of those things.
    """
    from vce_ros.engine.solvers.improved import LIN_IGV
    sim = Simulation(engine, "improved", 0.001)
    sim.advance(5)
    lin = sim.stepper.work.lin
    assert lin[0] == 1.0 and lin[1 + LIN_IGV] == pytest.approx(engine.prm.igv_design)
    sim.set_command("cdfs_igv_angle", engine.prm.igv_design + 0.05)
    sim.advance(1)
    assert lin[0] == 1.0 and lin[1 + LIN_IGV] == pytest.approx(engine.prm.igv_design + 0.05)


def test_capped_names_only_a_command_held_at_another_value(engine):
    """``capped``: the FVABI above what the open second bypass leaves is named, with both values."""
    cap = engine.prm.a15 - engine.prm.a13  # the MSV open
    for mode, area, held in (("double_bypass", 1.3 * cap, cap), ("single_bypass", 1.3 * cap,
                                                                 1.3 * cap)):
        cond = Conditions(engine, 1.4, mode=mode, fvabi_area=area)
        st, ax = solve_nr_steady(engine, cond)[3:]
        geometry = {"fvabi_area_m2": ax[A_FVABI], "cdfs_igv_angle_rad": ax[A_IGV],
                    "rvabi_area_m2": ax[A_RVABI]}
        assert geometry["fvabi_area_m2"] == pytest.approx(held, rel=1e-12)
        commanded = {"fvabi_area": area, "cdfs_igv_angle": float("nan"), "rvabi_area": None}
        expected = {"fvabi_area": (area, held)} if held != area else {}
        assert capped(commanded, geometry) == expected, mode
    assert capped({"rvabi_area": 0.02}, {**geometry, "rvabi_area_m2": 0.02 * (1 + 1e-12)}) == {}
