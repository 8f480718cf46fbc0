"""Customer bleed and turbine cooling: mass, energy and shaft balances, trends, agreement.

Every balance is taken from the model's own steady state in each solver and checked with
enthalpies computed here (``gas.h``); the design values come from the packaged engine file.
"""
import fuzz_cases
import numpy as np
import pytest
import yaml

from vce_ros.engine.definition import load_engine
from vce_ros.engine.envelope import trim_tt4
from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.flowpath import (A_PCDFS, A_PFAN, A_PHPC, A_PHPT, A_PLPT, A_WBLEED,
                                             A_WLPTC, A_WNGV, A_WROTOR, FAR, S2, S3, S4, S8, S41,
                                             S42, S43, S44, S49, S5, TT, U_WF, U_WFAB, W)
from vce_ros.engine.solvers.simulation import Simulation, settle_at, steady_record
from vce_ros.engine.solvers.steady import Conditions, solve_nr_steady
from vce_ros.engine.thermo import gas

ENGINE = load_engine()
SOLVERS = ("nr", "improved", "conventional")
OFFTAKE_W = 150e3
TOL = 1e-9


def _steady(engine, solver, wf, wf_ab=0.0):
    """(station table, aux, inputs) of a steady state: NR solved, volumetric settled."""
    cond = Conditions(engine, wf, afterburner_fuel_flow=wf_ab)
    if solver == "nr":
        status, _, _, st, ax = solve_nr_steady(engine, cond)
        assert status == 0
        return st, ax, cond.u
    sim = Simulation(engine, solver, None, Conditions(engine, engine.design_fuel_flow))
    settled, _ = settle_at(sim, cond)
    assert settled
    sim.advance(1)
    return sim.st, sim.ax, sim.cond.u


def _with(engine=ENGINE, **fields):
    return engine._replace(prm=engine.prm._replace(**fields))


def _close(a, b, rel=TOL):
    return abs(a - b) <= rel * max(abs(a), abs(b))


def test_design_values_come_from_the_engine_file():
    prm, st = ENGINE.prm, ENGINE.design.stations
    assert (prm.f_bleed, prm.f_ngv, prm.f_rotor, prm.f_lpt_cool) == (0.01, 0.06, 0.04, 0.02)
    w3 = st["3"][2]
    # the design cycle carries them: combustor air, then each re-entry
    assert _close(st["4"][2], 0.87 * w3 + ENGINE.design_fuel_flow)
    assert _close(st["41"][2], st["4"][2] + 0.06 * w3)
    assert _close(st["43"][2], st["41"][2] + 0.04 * w3)
    assert _close(st["5"][2], st["43"][2] + 0.02 * w3)
    assert st["41"][1] < st["4"][1] and st["43"][1] < st["42"][1] and st["5"][1] < st["49"][1]


@pytest.mark.parametrize("share", [-0.01, 0.25, "x"])
def test_a_bleed_share_out_of_range_is_rejected(tmp_path, share):
    doc = fuzz_cases.engine_doc()
    doc["bleeds"] = dict(doc["bleeds"], customer_bleed_of_w3=share)
    path = tmp_path / "engine.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(InputError, match=r"bleeds\.customer_bleed_of_w3 .*allowed.* 0\.\.0\.2"):
        load_engine(str(path))


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("wf, wf_ab", [(1.2, 0.0), (1.588, 0.8)])
def test_whole_engine_and_mixing_points_conserve_mass(solver, wf, wf_ab):
    st, ax, u = _steady(ENGINE, solver, wf, wf_ab)
    prm, w3 = ENGINE.prm, st[S3, W]
    assert u[U_WF] == wf and u[U_WFAB] == wf_ab
    # fan inlet and fuel = nozzle and overboard bleed
    assert _close(st[S2, W] + wf + wf_ab, st[S8, W] + ax[A_WBLEED])
    shares = np.array([ax[A_WBLEED], ax[A_WNGV], ax[A_WROTOR], ax[A_WLPTC]]) / w3
    assert np.allclose(shares, [prm.f_bleed, prm.f_ngv, prm.f_rotor, prm.f_lpt_cool],
                       rtol=TOL, atol=0.0)
    assert _close(st[S4, W], w3 * (1.0 - shares.sum()) + wf)  # burner air and fuel
    assert _close(st[S41, W], st[S4, W] + ax[A_WNGV])
    assert _close(st[S43, W], st[S42, W] + ax[A_WROTOR])
    assert _close(st[S5, W], st[S49, W] + ax[A_WLPTC])
    assert _close(st[S42, W], st[S41, W]) and _close(st[S44, W], st[S43, W])
    # the fuel-air ratio is the fuel over the air that has reached each station
    air = w3 * (1.0 - shares.sum())
    for i, cooling in ((S4, 0.0), (S41, ax[A_WNGV]), (S43, ax[A_WROTOR]), (S5, ax[A_WLPTC])):
        air += cooling
        assert _close(st[i, FAR], wf / air), i


@pytest.mark.parametrize("solver", SOLVERS)
def test_cooling_mixing_points_conserve_energy(solver):
    st, ax, _ = _steady(ENGINE, solver, 1.3)
    h3 = gas.h(st[S3, TT], 0.0)

    def flux(i):
        return st[i, W] * gas.h(st[i, TT], st[i, FAR])

    for main, out, cooling in ((S4, S41, ax[A_WNGV]), (S42, S43, ax[A_WROTOR]),
                               (S49, S5, ax[A_WLPTC])):
        assert _close(flux(main) + cooling * h3, flux(out)), (main, out)
        assert st[out, TT] < st[main, TT]


@pytest.mark.parametrize("solver", SOLVERS)
def test_hpt_works_on_the_mixed_flow_and_the_shafts_balance_the_offtake(solver):
    engine = _with(offtake_w=OFFTAKE_W)
    st, ax, _ = _steady(engine, solver, 1.3)
    prm = engine.prm
    # the HPT's power is the NGV-cooled flow's expansion 41 -> 42; the rotor cooling adds none
    p_hpt = st[S41, W] * (gas.h(st[S41, TT], st[S41, FAR]) - gas.h(st[S42, TT], st[S41, FAR]))
    assert _close(ax[A_PHPT], p_hpt)
    assert _close(prm.eta_m_high * ax[A_PHPT], ax[A_PCDFS] + ax[A_PHPC] + OFFTAKE_W)
    assert _close(prm.eta_m_high * ax[A_PHPT] - ax[A_PCDFS] - ax[A_PHPC], OFFTAKE_W, 1e-8)
    # the LPT expands 44 (with the rotor cooling) -> 49; its cooling joins behind it
    p_lpt = st[S44, W] * (gas.h(st[S44, TT], st[S44, FAR]) - gas.h(st[S49, TT], st[S44, FAR]))
    assert _close(ax[A_PLPT], p_lpt)
    assert _close(prm.eta_m_low * ax[A_PLPT], ax[A_PFAN])


def test_more_customer_bleed_at_fixed_fuel_runs_hotter_for_less_thrust():
    """Walsh & Fletcher 5.2.4, 7.1: bleed is air compressed but not expanded."""
    cond = Conditions(ENGINE, 1.4)
    base = steady_record(ENGINE, "nr", cond)
    more = steady_record(_with(f_bleed=0.04), "nr", cond)
    assert base["converged"] and more["converged"]
    assert more["stations"]["4"]["tt_k"] > base["stations"]["4"]["tt_k"] + 5.0
    assert more["thrust_n"] < 0.99 * base["thrust_n"]
    assert more["sfc_kg_per_n_h"] > 1.01 * base["sfc_kg_per_n_h"]
    assert more["bleeds_kg_s"]["customer"] > 3.5 * base["bleeds_kg_s"]["customer"]


def test_more_cooling_at_fixed_tt4_costs_thrust():
    tt4 = ENGINE.design.stations["4"][1] - 100.0
    _, base = trim_tt4(ENGINE, 0.0, 0.0, tt4_k=tt4)
    _, more = trim_tt4(_with(f_ngv=0.09, f_rotor=0.06), 0.0, 0.0, tt4_k=tt4)
    assert more["stations"]["4"]["tt_k"] == pytest.approx(tt4, rel=1e-6)
    assert more["thrust_n"] < 0.98 * base["thrust_n"]


@pytest.mark.parametrize("wf", [0.9, 1.588])
def test_the_three_solvers_agree_with_bleeds(wf):
    cond = Conditions(ENGINE, wf)
    ref = steady_record(ENGINE, "nr", cond)
    for solver in ("improved", "conventional"):
        rec = steady_record(ENGINE, solver, cond)
        assert rec["converged"], rec["reason"]
        for key in ("thrust_n", "nh_rpm", "nl_rpm", "sfc_kg_per_n_h"):
            assert rec[key] == pytest.approx(ref[key], rel=1e-6), (solver, key)
        for label in ("4", "41", "43", "5"):
            assert rec["stations"][label]["tt_k"] == pytest.approx(
                ref["stations"][label]["tt_k"], rel=1e-6), (solver, label)
        for name, w in ref["bleeds_kg_s"].items():
            assert rec["bleeds_kg_s"][name] == pytest.approx(w, rel=1e-6), (solver, name)
