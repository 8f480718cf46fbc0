"""Mass and energy over a transient: what is stored is what flowed in less what left.

The audit (``tools.conservation``) reads what each volume stores from its states and its
inflows and outflows from the stations the model set. CLM_NR stores nothing: its balance
at the places of CLM_ImV's volumes is what its continuity and energy residuals leave. The
volumetric solvers' P-T states and first-order end flows leave a drift (MODEL.md, section
3): measured here, with what the quasi-steady composition adds, against the figures of an
independent reckoning of the step's linearisation error. CLM_ImV's backward Euler volumes
balance to issue 30's targets against the flow path evaluated afresh at each step's end.
"""
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.tools.conservation import E2, audit

MASS_OF_THROUGH_FLOW = 1e-9  # issue 30's targets over E2
ENERGY_OF_FUEL_HEAT = 1e-8


@pytest.fixture(scope="module")
def engine():
    return load_engine()


@pytest.fixture(scope="module")
def e2(engine):
    """``audit`` of E2 for (solver, step s, conservative), each run once in the module."""
    scen, done = Scenario.load(E2, engine), {}

    def audited(solver, step, conservative=False):
        key = (solver, step, conservative)
        if key not in done:
            done[key] = audit(engine, scen, solver, step, conservative)
        return done[key]
    return audited


@pytest.mark.parametrize("step", [0.025, 0.001])
def test_nr_passes_on_what_enters_each_volume_place_over_e2(engine, step):
    r = audit(engine, Scenario.load(E2, engine), "nr", step)
    assert r["failed_steps"] == 0 and r["stored_change_kg"] == 0.0
    for end in ("start", "end"):
        assert abs(r[f"mass_flows_at_{end}"]["relative"]) <= MASS_OF_THROUGH_FLOW
        assert abs(r[f"energy_flows_at_{end}"]["relative"]) <= ENERGY_OF_FUEL_HEAT


@pytest.mark.parametrize("solver", ["improved", "conventional"])
def test_the_volumetric_drift_is_the_first_order_steps_and_composition_a_step_apart(e2, solver):
    """The drift halves with the step: it is the first-order update's, not a leak.

    What the quasi-steady composition moves (the volumes' gas revalued at their inflow's
    fuel-air ratio) is the model's, whatever the step. Over E2 at 1 ms the drift is 5.6e-5
    of the through-flow for CLM_ImV and 1.9e-4 for CLM_V; issue 30's 1e-9 needs
    conserved states and an iterated implicit step (MODEL.md, section 3).
    """
    runs = [e2(solver, h) for h in (0.001, 0.002)]
    drift = [r["mass_flows_at_end"]["relative"] for r in runs]
    assert drift[1] / drift[0] == pytest.approx(2.0, rel=0.02), drift
    assert drift[0] > 1e-5
    if solver == "improved":  # against the end state evaluated afresh: the same drift
        ends = [r["mass_end_state"]["relative"] for r in runs]
        assert ends[1] / ends[0] == pytest.approx(2.0, rel=0.05) and ends[0] > 1e-5, ends
    comp = [r["composition_mass_of_through_flow"] for r in runs]
    assert comp[0] == pytest.approx(comp[1], rel=1e-2) and comp[0] < 0.0


def test_backward_euler_volumes_balance_against_their_end_state_over_e2(e2):
    """CLM_ImV's conservative volumes (backward Euler on mass and energy) over E2 at 1 ms.

    Each step's stored change against the flows of the flow path evaluated afresh at the
    step's end state with its commands (the loop solved anew to its steady tolerance, in
    copies): within 1e-9 of the through-flow and 1e-8 of the fuel heat, where the default
    update leaves over 1e-5 (above). No step fails, and the volumes end where the default's do.
    """
    kept, default = e2("improved", 0.001, True), e2("improved", 0.001)
    assert kept["failed_steps"] == 0
    assert abs(kept["mass_end_state"]["relative"]) <= MASS_OF_THROUGH_FLOW, kept
    assert abs(kept["energy_end_state"]["relative"]) <= ENERGY_OF_FUEL_HEAT, kept
    assert kept["stored_change_kg"] == pytest.approx(default["stored_change_kg"], rel=0.02)


def test_conservative_volumes_are_the_improved_solver_s_only(engine):
    with pytest.raises(InputError, match="conservative volumes: only the improved solver"):
        Simulation(engine, "conventional", 0.001, conservative_volumes=True)
