"""Mass and energy over a transient: what is stored is what flowed in less what left.

The audit (``tools.conservation``) reads what each volume stores from its states and its
inflows and outflows from the stations the model set. CLM_NR stores nothing: its balance
at the places of CLM_ImV's volumes is what its continuity and energy residuals leave. The
volumetric solvers' P-T states and first-order end flows leave a drift (MODEL.md, section
3): measured here, with what the quasi-steady composition adds, against the figures of an
independent reckoning of the step's linearisation error.
"""
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.scenario import Scenario
from vce_ros.tools.conservation import E2, audit

MASS_OF_THROUGH_FLOW = 1e-9  # issue 30's targets over E2
ENERGY_OF_FUEL_HEAT = 1e-8


@pytest.fixture(scope="module")
def engine():
    return load_engine()


@pytest.mark.parametrize("step", [0.025, 0.001])
def test_nr_passes_on_what_enters_each_volume_place_over_e2(engine, step):
    r = audit(engine, Scenario.load(E2, engine), "nr", step)
    assert r["failed_steps"] == 0 and r["stored_change_kg"] == 0.0
    for end in ("start", "end"):
        assert abs(r[f"mass_flows_at_{end}"]["relative"]) <= MASS_OF_THROUGH_FLOW
        assert abs(r[f"energy_flows_at_{end}"]["relative"]) <= ENERGY_OF_FUEL_HEAT


@pytest.mark.parametrize("solver", ["improved", "conventional"])
def test_the_volumetric_drift_is_the_first_order_steps_and_composition_a_step_apart(engine,
                                                                                     solver):
    """The drift halves with the step: it is the first-order update's, not a leak.

    What the quasi-steady composition moves (the volumes' gas revalued at their inflow's
    fuel-air ratio) is the model's, whatever the step. Over E2 at 1 ms the drift is 5.6e-5
    of the through-flow for CLM_ImV and 1.9e-4 for CLM_V; issue 30's 1e-9 needs
    conserved states and an iterated implicit step (MODEL.md, section 3).
    """
    scen = Scenario.load(E2, engine)
    runs = [audit(engine, scen, solver, h) for h in (0.001, 0.002)]
    drift = [r["mass_flows_at_end"]["relative"] for r in runs]
    assert drift[1] / drift[0] == pytest.approx(2.0, rel=0.02), drift
    assert drift[0] > 1e-5
    comp = [r["composition_mass_of_through_flow"] for r in runs]
    assert comp[0] == pytest.approx(comp[1], rel=1e-2) and comp[0] < 0.0
