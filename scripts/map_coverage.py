#!/usr/bin/env python3
"""Map coverage: where the NR model finds operating points on the component maps.

Two checks at sea level static (ISA), both with the Newton-Raphson model:

1. Steady states for fuel flow 0.2, 0.25, ..., 2.5 kg/s in double- and single-bypass mode
   (swept outwards from the design fuel flow, each point starting from its neighbour's
   solution): converged or not, nL, nH (rpm), Tt4 (K), surge margins and any off-map flag
   (a component whose map lookup had to be clamped).
2. Transients at a 1 ms step from the design point: fuel steps to 0.3, 0.4, 0.5 and
   0.6 kg/s, nozzle area A8 x 0.85 and x 1.15, LPT guide area ALT x 0.9 and x 1.1, 3 s
   each: the number of steps whose Newton iteration did not converge and of steps with
   an off-map flag.

Run from the repository root::

    .venv/bin/python scripts/map_coverage.py [--json FILE] [--maps DIR] [--modes M ...]

``--maps DIR`` takes the five ``.map`` files from DIR instead of the engine's (e.g. to
compare with older maps); ``--json FILE`` also writes the tables as one JSON object.
"""
import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np
import yaml

from vce_ros.engine.definition import DEFAULT_ENGINE, load_engine
from vce_ros.engine.solvers import nr
from vce_ros.engine.solvers.flowpath import AUX, STATIONS, TT
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions, solve_nr_steady
from vce_ros.engine.vocabulary import COMPONENTS

OFF = [AUX.index("off_" + c) for c in COMPONENTS]
S4 = STATIONS.index("4")
FUELS = np.round(np.arange(0.2, 2.5 + 1e-9, 0.05), 2)
STEP_S = 0.001
DURATION_S = 3.0


def engine_with_maps(map_dir):
    """The default engine with its maps read from ``map_dir`` (None: the engine's own)."""
    if map_dir is None:
        return load_engine()
    with open(DEFAULT_ENGINE, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh)
    doc["maps"] = {c: os.path.abspath(os.path.join(map_dir, f"{c}.map")) for c in COMPONENTS}
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as fh:
        yaml.safe_dump(doc, fh)
        path = fh.name
    try:
        return load_engine(path)
    finally:
        os.unlink(path)


def off_map(ax):
    """Names of the components flagged off their map in an aux array."""
    return [c for c, i in zip(COMPONENTS, OFF) if ax[i] > 0.5]


def steady_point(engine, wf, mode, guess):
    """One NR steady state; returns (record, solution or None)."""
    cond = Conditions(engine, engine.design_fuel_flow, mode=mode)
    cond.limits["fuel_flow"] = (0.0, 10.0, "kg/s")  # probe beyond the accepted range
    cond.set("fuel_flow", float(wf))
    status, err, x, st, ax = solve_nr_steady(engine, cond, guess=guess)
    a = dict(zip(AUX, ax))
    ok = status == nr.OK
    rec = {"fuel_flow_kg_s": float(wf), "converged": ok, "residual": float(err),
           "nl_rpm": a["nl"], "nh_rpm": a["nh"], "tt4_k": float(st[S4, TT]),
           "sm_fan": a["sm_fan"], "sm_cdfs": a["sm_cdfs"], "sm_hpc": a["sm_hpc"],
           "off_map": off_map(ax) if ok else []}
    return rec, (x.copy() if ok else None)


def lowest_on_map(rows):
    """Lowest fuel flow with a converged steady state that is on every map (None if none)."""
    good = [r["fuel_flow_kg_s"] for r in rows if r["converged"] and not r["off_map"]]
    return min(good) if good else None


def steady_sweep(engine, mode):
    """Steady states at every fuel flow of ``FUELS``, swept outwards from the design.

    Returns (rows, lowest): ``lowest`` is the lowest fuel flow (kg/s, in 0.01 steps below
    the table down to the 0.05 kg/s command limit) with a converged steady state on the maps.
    """
    wd = engine.design_fuel_flow
    recs, guesses = {}, {}
    for direction in (FUELS[FUELS <= wd][::-1], FUELS[FUELS > wd]):
        guess = None
        for wf in direction:
            rec, x = steady_point(engine, wf, mode, guess)
            guess = x if x is not None else guess
            recs[float(wf)], guesses[float(wf)] = rec, guess
    rows = [recs[float(wf)] for wf in FUELS]
    lowest = lowest_on_map(rows)
    if lowest is not None and lowest == FUELS[0]:
        guess = guesses[float(FUELS[0])]
        for wf in np.round(np.arange(FUELS[0] - 0.01, 0.05 - 1e-9, -0.01), 2):
            rec, x = steady_point(engine, wf, mode, guess)
            if x is None or rec["off_map"]:
                break
            lowest, guess = float(wf), x
    return rows, lowest


def transient_cases(engine):
    """(label, command, value) of the transient checks."""
    prm = engine.prm
    cases = [(f"fuel {wf:g} kg/s", "fuel_flow", wf) for wf in (0.3, 0.4, 0.5, 0.6)]
    cases += [(f"A8 x {f:g}", "nozzle_area", f * prm.a8_design) for f in (0.85, 1.15)]
    cases += [(f"ALT x {f:g}", "lpt_guide_area", f * prm.alt_design) for f in (0.9, 1.1)]
    return cases


def transient(engine, mode, command, value, duration=DURATION_S, step=STEP_S):
    """Step one command from the design point; counts of failed and off-map NR steps."""
    sim = Simulation(engine, "nr", step, Conditions(engine, engine.design_fuel_flow,
                                                    mode=mode))
    sim.set_command(command, value)
    failed, offmap, first_fail = 0, {c: 0 for c in COMPONENTS}, None
    n_off = 0
    for k in range(int(round(duration / step))):
        sim.advance(1)
        if not sim.ok:
            failed += 1
            first_fail = k * step if first_fail is None else first_fail
        names = off_map(sim.ax)
        n_off += bool(names)
        for c in names:
            offmap[c] += 1
    a = dict(zip(AUX, sim.ax))
    return {"steps": sim.steps, "not_converged": failed, "off_map_steps": n_off,
            "off_map_by_component": offmap, "first_failure_s": first_fail,
            "final_nl_rpm": a["nl"], "final_nh_rpm": a["nh"]}


def _fmt_sm(rec):
    return " ".join(f"{rec[k]:6.3f}" for k in ("sm_fan", "sm_cdfs", "sm_hpc"))


def print_steady(mode, rows):
    """Print one mode's steady table."""
    print(f"\nsteady states, sea level static, {mode} (NR)")
    print("  Wf kg/s  conv    nL rpm    nH rpm  Tt4 K  SM fan   cdfs    hpc  off-map")
    for r in rows:
        if r["converged"]:
            print(f"  {r['fuel_flow_kg_s']:6.2f}   yes  {r['nl_rpm']:8.0f}  {r['nh_rpm']:8.0f} "
                  f"{r['tt4_k']:6.0f}  {_fmt_sm(r)}  {','.join(r['off_map']) or '-'}")
        else:
            print(f"  {r['fuel_flow_kg_s']:6.2f}    no  (residual {r['residual']:.2e})")


def main(argv=None):
    """Command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", default=None, help="also write the tables to this JSON file")
    ap.add_argument("--maps", default=None, help="directory of fan/cdfs/hpc/hpt/lpt .map files")
    ap.add_argument("--modes", nargs="+", default=["double_bypass", "single_bypass"],
                    choices=["double_bypass", "single_bypass"])
    ap.add_argument("--no-transients", action="store_true", help="steady table only")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    engine = engine_with_maps(args.maps)
    out = {"maps": os.path.abspath(args.maps) if args.maps else "engine default",
           "steady": {}, "lowest_fuel_on_map_kg_s": {}, "transients": {}}
    for mode in args.modes:
        rows, lowest = steady_sweep(engine, mode)
        out["steady"][mode] = rows
        out["lowest_fuel_on_map_kg_s"][mode] = lowest
        print_steady(mode, rows)
        print(f"  lowest fuel flow with a converged steady state on the maps: {lowest} kg/s"
              f" (probed below the table in 0.01 kg/s steps)")
    if not args.no_transients:
        for mode in args.modes:
            res = {}
            print(f"\nNR transients at {STEP_S * 1e3:g} ms from the design fuel flow, "
                  f"{DURATION_S:g} s each, {mode}")
            print("  step                 not converged  off-map steps  first failure s")
            for label, command, value in transient_cases(engine):
                r = transient(engine, mode, command, value)
                res[label] = r
                ff = "-" if r["first_failure_s"] is None else f"{r['first_failure_s']:.3f}"
                print(f"  {label:20s} {r['not_converged']:13d}  {r['off_map_steps']:13d}  "
                      f"{ff:>15s}")
            out["transients"][mode] = res
    out["wall_s"] = time.perf_counter() - t0
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)
    print(f"\n({out['wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
