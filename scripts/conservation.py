#!/usr/bin/env python3
"""Mass and energy balance of each solver's volumes over a scenario (``tools.conservation``).

``python scripts/conservation.py [--scenario FILE] [--solver nr|improved|conventional]...
[--step S] [--conservative] [--json]``: E2 and the three solvers at 1 ms by default;
``--conservative``: CLM_ImV's volumes by backward Euler on their mass and energy.
"""
import argparse
import json

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.tools.conservation import E2, VOLUMES, audit


def main():
    """Audit each solver asked for and print the balances (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(E2), help="scenario file (default: E2)")
    p.add_argument("--solver", action="append", choices=sorted(VOLUMES),
                   help="solver (repeatable; default: all three; nr stores nothing, so its "
                   "error is what its continuity and energy residuals leave)")
    p.add_argument("--step", type=float, default=0.001, help="model step, s (default 0.001)")
    p.add_argument("--conservative", action="store_true",
                   help="CLM_ImV's volumes by backward Euler on mass and energy (improved only)")
    p.add_argument("--json", action="store_true", help="one JSON object")
    args = p.parse_args()
    engine = load_engine()
    scenario = Scenario.load(args.scenario, engine)
    solvers = args.solver or (["improved"] if args.conservative else sorted(VOLUMES))
    try:
        results = [audit(engine, scenario, s, args.step, args.conservative) for s in solvers]
    except InputError as e:
        p.exit(2, f"{p.prog}: error: {e}\n")
    if args.json:
        print(json.dumps(results, indent=1))
        return
    for r in results:
        name = r["solver"] + (" (backward Euler)" if r["conservative"] else "")
        for end, key in (("start", "{}_flows_at_start"), ("end", "{}_flows_at_end"),
                         ("end state", "{}_end_state")):
            for what, unit, scale in (("mass", "kg", "through_flow_kg"),
                                      ("energy", "J", "fuel_heat_j")):
                a = r.get(key.format(what))
                if a is None:
                    continue
                print(f"{name:12s} {what:6s} flows at each step's {end:9s}: error "
                      f"{a['error']:.4g} {unit} ({a['relative']:.3g} of {r[scale]:.4g} {unit}), "
                      f"largest step {a['largest_step_error']:.3g} {unit} at "
                      f"{a['largest_at_s']:.3f} s")


if __name__ == "__main__":
    main()
