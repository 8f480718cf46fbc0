#!/usr/bin/env python3
"""Mass and energy balance of each solver's volumes over a scenario (``tools.conservation``).

``python scripts/conservation.py [--scenario FILE] [--solver nr|improved|conventional]...
[--step S] [--json]``: E2 and the three solvers at 1 ms by default.
"""
import argparse
import json

from vce_ros.engine.definition import load_engine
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
            for what, unit, scale in (("mass", "kg", "through_flow_kg"),
                                      ("energy", "J", "fuel_heat_j")):
                a = r.get(f"{what}_flows_at_{end}")
                if a is None:
                    continue
                print(f"{r['solver']:12s} {what:6s} flows at each step's {end:5s}: error "
                      f"{a['error']:.4g} {unit} ({a['relative']:.3g} of {r[scale]:.4g} {unit}), "
                      f"largest step {a['largest_step_error']:.3g} {unit} at "
                      f"{a['largest_at_s']:.3f} s")


if __name__ == "__main__":
    main()
