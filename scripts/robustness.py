#!/usr/bin/env python3
"""Robustness grid of the three solvers; --json prints every case.

Steps and ramps of every command to the ends of its range, from several trims, and fuel
steps between every two fuel trims (idle to the top of the range), in both modes, at every
supported step: failed steps, non-finite outputs, surge episodes, and CLM_ImV's nL t63 at
2/5/10 ms against 1 ms.
"""
import argparse
import json
import time

from vce_ros.engine.definition import load_engine
from vce_ros.tools.transients import robustness_cases, run_robustness


def main():
    """Run the grid and print the summary (and the failing cases)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--engine", default=None, help="engine YAML (default: the packaged one)")
    ap.add_argument("--json", action="store_true", help="print every case as JSON")
    ap.add_argument("--workers", type=int, default=1, help="local worker processes")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address (instead)")
    args = ap.parse_args()
    engine = load_engine(args.engine)
    t0 = time.perf_counter()
    results, summary = run_robustness(engine, robustness_cases(engine), args.workers,
                                      args.scheduler)
    summary["wall_s"] = time.perf_counter() - t0
    if args.json:
        print(json.dumps({"summary": summary, "cases": results}, indent=1))
        return
    print(json.dumps(summary, indent=1))
    for r in results:
        if r["failed_steps"] or r["non_finite"]:
            print(f"FAILED {r['solver']} {r['step_s']:g} s {r['label']}: {r['failed_steps']} "
                  f"steps, {r['first_failure'][:120]}")


if __name__ == "__main__":
    main()
