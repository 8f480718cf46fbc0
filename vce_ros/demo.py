"""Main job for now: the E1 steady sweep and the E2 transient with CLM_NR, as tables."""
import numpy as np

from .engine import nr
from .engine.definition import CONFIG_DIR, load_engine
from .engine.flowpath import AUX, S4, TT
from .engine.scenario import Scenario
from .engine.simulation import TRACE, run_scenario
from .engine.steady import Conditions, solve_nr_steady

A = {k: i for i, k in enumerate(AUX)}


def e1_table(engine):
    """Print the E1 sweep: fuel 30..100 % of design in 5 % steps."""
    print("E1 steady sweep (CLM_NR, SLS ISA, double-bypass)")
    print(f"{'Wf kg/s':>8} {'nL rpm':>8} {'nH rpm':>8} {'Fn kN':>7} {'SFC kg/(N h)':>12} "
          f"{'Tt4 K':>7} {'residual':>9}")
    guess = None
    for frac in np.arange(1.0, 0.2999, -0.05):
        wf = frac * engine.design_fuel_flow
        status, err, x, st, ax = solve_nr_steady(engine, Conditions(engine, wf), guess)
        guess = x.copy()
        flag = "" if status == nr.OK else "  NOT CONVERGED"
        print(f"{wf:8.4f} {ax[A['nl']]:8.1f} {ax[A['nh']]:8.1f} {ax[A['thrust_net']] / 1e3:7.2f} "
              f"{ax[A['sfc']]:12.5f} {st[S4, TT]:7.1f} {err:9.1e}{flag}")


def e2_table(engine):
    """Print the E2 fuel cut every 0.25 s."""
    scen = Scenario.load(f"{CONFIG_DIR}/scenarios/e2_fuel_cut.yaml")
    rows, _, wall, failures, step_us = run_scenario(engine, scen, "nr", 0.025)
    print(f"\nE2 fuel cut (CLM_NR, 25 ms): {len(rows)} steps, {failures} failed, "
          f"median {step_us:.1f} us a step (Python driver), {wall:.2f} s wall")
    cols = ("t_s", "fuel_flow_kg_s", "nl_rpm", "nh_rpm", "pt3_pa", "pt6_pa", "thrust_n")
    print(" ".join(f"{c:>14}" for c in cols))
    idx = [TRACE.index(c) for c in cols]
    for row in rows[::10]:
        print(" ".join(f"{row[i]:14.6g}" for i in idx))


def main():
    """Run the demo tables."""
    engine = load_engine()
    e1_table(engine)
    e2_table(engine)


if __name__ == "__main__":
    main()
