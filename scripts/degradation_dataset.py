#!/usr/bin/env python3
"""A small run-to-failure data set in the C-MAPSS layout (one row per cycle), and its picture.

Each engine (``unit``) starts with a random initial wear of every component (deltas
uniform in -1 %..0, manufacturing and early wear) and then degrades, cycle by cycle, along
an exponential profile as in Saxena et al. (2008, the C-MAPSS data sets): the HPC's
efficiency and flow delta (and in odd units the fan's efficiency too, a second fault mode)
fall by ``a (exp(b t) - 1)`` with ``a``, ``b`` random per unit. A unit fails at the first
cycle where the HPC efficiency delta reaches ``FAILURE_DELTA`` or the engine no longer
trims; the cycles before it carry ``RUL`` = cycles left. Each cycle is one steady CLM_NR
operating point at one of ``CONDITIONS`` (altitude, Mach, throttle as a fraction of the
design corrected fuel flow), chosen at random, with the sensor channels of ``SENSORS`` plus
Gaussian measurement noise (``NOISE`` relative). Units are tasks on ``engine.executor``
(pure functions of unit and seed), so the file is the same on any number of workers.

Writes OUTDIR/train.csv, OUTDIR/summary.json and OUTDIR/degradation.png (T5 residual
against the new engine at the same condition, against RUL; the HPC efficiency delta). The
columns ``T5_residual`` and ``hpc_efficiency_delta`` are the ground truth, not sensors.
"""
import argparse
import csv
import json
import math
import os

import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.executor import Executor
from vce_ros.engine.health import HEALTH_KEYS, with_health
from vce_ros.engine.vocabulary import COMPONENTS, P_STD_PA, T_STD_K
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.thermo.atmosphere import flight_condition

# (altitude m, Mach, throttle: fuel as a fraction of the design fuel flow, corrected)
CONDITIONS = ((0.0, 0.0, 1.0), (1500.0, 0.2, 0.8), (3000.0, 0.3, 0.9), (6000.0, 0.5, 0.85),
              (9000.0, 0.7, 0.95), (11000.0, 0.8, 1.0))
# channel -> (station, quantity) of the operating-point record, or a record key
SENSORS = {"T2_K": ("2", "tt_k"), "T21_K": ("21", "tt_k"), "T24_K": ("24", "tt_k"),
           "T3_K": ("3", "tt_k"), "T44_K": ("44", "tt_k"), "T5_K": ("5", "tt_k"),
           "P2_Pa": ("2", "pt_pa"), "P21_Pa": ("21", "pt_pa"), "P24_Pa": ("24", "pt_pa"),
           "P3_Pa": ("3", "pt_pa"), "P5_Pa": ("5", "pt_pa"), "Ps13_Pa": ("13", "ps_pa"),
           "nL_rpm": "nl_rpm", "nH_rpm": "nh_rpm", "W2_kg_s": "w2_kg_s",
           "thrust_N": "thrust_n"}
NOISE = 0.001  # relative standard deviation of every sensor
FAILURE_DELTA = -0.06  # HPC efficiency delta at the end of life
MAX_CYCLES = 600
HPC_EFF, HPC_FLOW, FAN_EFF = (HEALTH_KEYS.index(k) for k in
                              ("hpc.efficiency", "hpc.flow", "fan.efficiency"))


def conditions(engine, index):
    """Conditions of flight condition ``index``: fuel scaled by delta sqrt(theta) at the inlet."""
    alt, mach, throttle = CONDITIONS[index]
    _, _, pt0, tt0, _ = flight_condition(alt, mach, 0.0)
    wf = throttle * engine.design_fuel_flow * (pt0 / P_STD_PA) * math.sqrt(tt0 / T_STD_K)
    return Conditions(engine, wf, altitude_m=alt, mach=mach)


def sensors(rec):
    """The noise-free sensor channels of an operating-point record."""
    return {k: rec["stations"][s[0]][s[1]] if isinstance(s, tuple) else rec[s]
            for k, s in SENSORS.items()}


def unit_history(task):
    """Rows of one unit to failure: task = (unit number, seed)."""
    unit, seed = task
    engine = load_engine()
    rng = np.random.default_rng([seed, unit])
    start = rng.uniform(-0.01, 0.0, len(HEALTH_KEYS))
    a, b = rng.uniform(0.001, 0.004), rng.uniform(0.01, 0.02)
    rows, new = [], {}
    for cycle in range(1, MAX_CYCLES + 1):
        wear = a * (math.exp(b * cycle) - 1.0)
        health = start.copy()
        health[[HPC_EFF, HPC_FLOW]] -= (wear, 0.6 * wear)
        if unit % 2:
            health[FAN_EFF] -= 0.5 * wear
        where = int(rng.integers(len(CONDITIONS)))
        if health[HPC_EFF] <= FAILURE_DELTA:
            break
        rec = steady_record(with_health(engine, health.reshape(len(COMPONENTS), -1)), "nr",
                            conditions(engine, where))
        if not rec["converged"]:
            break
        if where not in new:
            new[where] = sensors(steady_record(engine, "nr", conditions(engine, where)))
        alt, mach, throttle = CONDITIONS[where]
        clean = sensors(rec)
        row = {"unit": unit, "cycle": cycle, "altitude_m": alt, "mach": mach,
               "throttle": throttle}
        row.update({k: v * (1.0 + NOISE * rng.standard_normal()) for k, v in clean.items()})
        row["T5_residual"] = clean["T5_K"] / new[where]["T5_K"] - 1.0
        row["hpc_efficiency_delta"] = float(health[HPC_EFF])
        rows.append(row)
    for row in rows:
        row["RUL"] = len(rows) - row["cycle"]
    return rows


def picture(rows_by_unit, path):
    """T5 residual against RUL (every unit) and the HPC efficiency delta against cycles."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for rows in rows_by_unit:
        rul = [r["RUL"] for r in rows]
        left.plot(rul, [100 * r["T5_residual"] for r in rows], lw=0.7, alpha=0.7)
        right.plot([r["cycle"] for r in rows],
                   [100 * r["hpc_efficiency_delta"] for r in rows], lw=0.7, alpha=0.7)
    left.invert_xaxis()
    left.set(xlabel="RUL (cycles)", ylabel="T5 against a new engine, same condition (%)",
             title="LPT exit temperature residual (noise-free)")
    right.set(xlabel="cycle", ylabel="HPC efficiency delta (%)",
              title=f"degradation profiles to failure ({FAILURE_DELTA:.0%})")
    for ax in (left, right):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main():
    """Write the data set, its summary and its picture."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("outdir")
    ap.add_argument("--engines", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    with Executor(args.workers) as ex:
        units = ex.map(unit_history, [(u, args.seed) for u in range(1, args.engines + 1)])
    columns = list(units[0][0])
    with open(os.path.join(args.outdir, "train.csv"), "w", newline="") as fh:
        out = csv.DictWriter(fh, columns, lineterminator="\n")
        out.writeheader()
        for rows in units:  # six significant digits: the noise is 0.1 %
            out.writerows({k: f"{v:.6g}" if isinstance(v, float) else v for k, v in r.items()}
                          for r in rows)
    lives = [len(rows) for rows in units]
    summary = {"engines": args.engines, "seed": args.seed, "rows": sum(lives),
               "life_cycles_min_median_max": [min(lives), int(np.median(lives)), max(lives)],
               "conditions": [list(c) for c in CONDITIONS], "sensors": list(SENSORS),
               "noise_relative": NOISE, "failure_hpc_efficiency_delta": FAILURE_DELTA,
               "columns": columns}
    with open(os.path.join(args.outdir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    picture(units, os.path.join(args.outdir, "degradation.png"))
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
