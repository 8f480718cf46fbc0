#!/usr/bin/env python3
"""Mass balance of the volumetric solvers' volumes over a scenario: what is stored, what flows.

``python scripts/conservation.py [--scenario FILE] [--solver improved|conventional]...
[--step S] [--json]`` (E2 and both solvers at 1 ms by default) steps the scenario one model
step at a time. After each step it takes the mass each volume stores, ``P V / (R(far) T)``
from the volume's states, and the volume's net inflow from the stations the step set, the
flows its equations take (``VOLUMES``). The cumulative error is the stored change less dt x
the net inflow, summed over the steps, with the flows at each step's start and at its end.
It is given in kg, per volume and in all, and relative to the through-flow (dt x W2 summed),
with the largest error of one step and when it came.

A conservative update would give zero against the flows at the end of each step, within its
solve's tolerance. Mass only: the volumes' energy is not audited here.
"""
import argparse
import json
from pathlib import Path

import numpy as np

from vce_ros.engine.components.bleed import burner_air
from vce_ros.engine.definition import load_engine
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.collaborative import X
from vce_ros.engine.solvers.flowpath import (A_WNGV, FAR, N_TRACE, S2, S6, S7, S8, S13, S24, S25,
                                             S27, S41, S43, S44, S5, S65, S224, U_WF, U_WFAB, W)
from vce_ros.engine.solvers.simulation import Simulation, run_steps
from vce_ros.engine.solvers.volumetric import XV
from vce_ros.engine.thermo import gas

ROOT = Path(__file__).resolve().parents[1]
E2 = ROOT / "config" / "scenarios" / "e2_fuel_cut.yaml"


def _core_air(prm, st, ax, u):
    """Into II: combustor air, NGV cooling and the fuel (kg/s)."""
    return burner_air(prm, st[S25, W]) + ax[A_WNGV] + u[U_WF]


# solver -> [(label, index of its pressure in the state (temperature next), station whose
# fuel-air ratio it holds (None: air), net inflow (prm, st, ax, u) -> kg/s)]
VOLUMES = {
    "improved": [
        ("II", X.P_II, S41, lambda p, st, ax, u: _core_air(p, st, ax, u) - st[S41, W]),
        ("III", X.P_III, S44, lambda p, st, ax, u: st[S43, W] - st[S44, W]),
        ("V", X.P_V, S7, lambda p, st, ax, u: st[S65, W] + u[U_WFAB] - st[S8, W])],
    "conventional": [
        ("I,s", XV.PIS, None, lambda p, st, ax, u: st[S2, W] - st[S24, W] - st[S13, W]),
        ("I,d", XV.PID, None, lambda p, st, ax, u: st[S27, W] - st[S224, W]),
        ("II", XV.P2, S41, lambda p, st, ax, u: _core_air(p, st, ax, u) - st[S41, W]),
        ("III", XV.P3, S44, lambda p, st, ax, u: st[S43, W] - st[S44, W]),
        ("IV", XV.P4, S6, lambda p, st, ax, u: st[S5, W] - st[S6, W]),
        ("V", XV.P5, S7, lambda p, st, ax, u: st[S65, W] + u[U_WFAB] - st[S8, W])],
}


def _masses(volumes, x, sizes, st):
    """The mass (kg) each volume stores: P V / (R T) at its states.

    R at the fuel-air ratio of the stations ``st`` (those the last step set: the ratio moves
    only while the fuel does).
    """
    return [x[i] * v / (gas.gas_constant(0.0 if s is None else st[s, FAR]) * x[i + 1])
            for (_, i, s, _), v in zip(volumes, sizes)]


def audit(engine, scenario, solver, step):
    """The mass balance of ``solver``'s volumes over ``scenario`` (a dict, module docstring)."""
    sim = Simulation(engine, solver, step, scenario.start_conditions(engine))
    n = run_steps(scenario.duration, sim.step_s)
    inputs = scenario.inputs(np.arange(n) * sim.step_s, engine)
    row, volumes, prm = np.zeros((1, N_TRACE)), VOLUMES[solver], engine.prm
    x, sizes, dt = sim.stepper.x, sim.stepper.volumes, sim.step_s
    stored, flows, inlet = [], [], []
    for k in range(n):  # after step k: x at its end, the stations at its start
        stored.append(_masses(volumes, x, sizes, sim.st))
        sim.run_inputs(inputs[k:k + 1], row)
        flows.append([net(prm, sim.st, sim.ax, inputs[k]) for *_, net in volumes])
        inlet.append(sim.st[S2, W])
    stored.append(_masses(volumes, x, sizes, sim.st))
    stored, flows = np.array(stored), np.array(flows)
    change = np.diff(stored, axis=0)  # step k: from its start to its end
    through = dt * float(np.sum(inlet))
    out = {"solver": solver, "step_s": dt, "steps": n, "failed_steps": sim.failures,
           "through_flow_kg": through,
           "stored_change_kg": float(stored[-1].sum() - stored[0].sum())}
    for end, net in (("start", flows), ("end", flows[1:])):
        err = change[:len(net)] - dt * net
        total = err.sum(axis=1)
        worst = int(np.argmax(np.abs(total)))
        out[f"flows_at_{end}"] = {
            "error_kg": float(total.sum()), "error_of_through_flow": float(total.sum()) / through,
            "by_volume_kg": {v[0]: float(e) for v, e in zip(volumes, err.sum(axis=0))},
            "largest_step_error_kg": float(total[worst]), "largest_at_s": worst * dt}
    return out


def main():
    """Audit each solver asked for and print the balances (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(E2), help="scenario file (default: E2)")
    p.add_argument("--solver", action="append", choices=sorted(VOLUMES),
                   help="volumetric solver (repeatable; default: both)")
    p.add_argument("--step", type=float, default=0.001, help="model step, s (default 0.001)")
    p.add_argument("--json", action="store_true", help="one JSON object")
    args = p.parse_args()
    engine = load_engine()
    scenario = Scenario.load(args.scenario, engine)
    results = [audit(engine, scenario, s, args.step) for s in args.solver or sorted(VOLUMES)]
    if args.json:
        print(json.dumps(results, indent=1))
        return
    for r in results:
        for end in ("start", "end"):
            a = r[f"flows_at_{end}"]
            print(f"{r['solver']:12s} flows at each step's {end:5s}: error {a['error_kg']:.4g} kg "
                  f"({a['error_of_through_flow']:.3g} of {r['through_flow_kg']:.1f} kg through; "
                  f"stored change {r['stored_change_kg']:.4g} kg), largest "
                  f"{a['largest_step_error_kg']:.3g} kg at {a['largest_at_s']:.3f} s")


if __name__ == "__main__":
    main()
