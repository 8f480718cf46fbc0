#!/usr/bin/env python3
"""Steady states over the documented operating envelope in all three solvers, and its picture.

Every (altitude, Mach) of the grid that lies inside ``engine.envelope`` (ISA, double-bypass,
dry at the throttle-ratio Tt4 schedule): the NR trim at the scheduled Tt4 finds the fuel
flow (``envelope.trim_tt4``); CLM_ImV and CLM_V then start from an NR trim at that flight
condition and settle at that fuel flow (``vce_sim steady``'s path, ``steady_record``). Their
largest relative difference from NR over thrust, SFC, speeds and air flow is recorded, with
the thrust lapse against the reference of Mattingly, Heiser and Pratt
(``envelope.mattingly_lapse``). Then the same at max reheat (``reheat.max_reheat``: the
dry point's main fuel, Tt7 at its limit, A9/A8 at full expansion), with its thrust over
the dry point's. Points are tasks on ``engine.executor``.

Writes OUTDIR/summary.json and OUTDIR/envelope.png (the envelope with its points coloured by
net thrust; thrust lapse and SFC against Mach at each altitude, with the reference lapse).
"""
import argparse
import copy
import json
import os

import numpy as np

from vce_ros.engine import envelope, reheat
from vce_ros.engine.definition import load_engine
from vce_ros.engine.executor import Executor
from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.flowpath import U_A9R, U_WF, U_WFAB
from vce_ros.engine.solvers.simulation import steady_record

ALTITUDES_M = tuple(np.arange(0.0, 18001.0, 3000.0))
MACHS = tuple(np.round(np.arange(0.0, 2.01, 0.25), 2))
REDUCED = ((0.0, 0.5), (11000.0, 0.9), (16000.0, 1.75))  # the CI grid (test_envelope)
COMPARED = ("thrust_n", "sfc_kg_per_n_h", "nl_rpm", "nh_rpm", "w2_kg_s")
VOLUMETRIC = ("improved", "conventional")


def largest_difference(rec, ref):
    """Largest relative difference of the ``COMPARED`` fields of two records."""
    return max(abs(rec[k] / ref[k] - 1.0) for k in COMPARED)


def envelope_point(task):
    """One grid point in every solver: a JSON-ready dict (pure function of the task)."""
    altitude_m, mach, solvers = task
    engine = load_engine()
    cond, ref = envelope.trim_tt4(engine, altitude_m, mach)
    out = {"altitude_m": altitude_m, "mach": mach, "fuel_flow_kg_s": float(cond.u[U_WF]),
           "tt4_k": ref["stations"]["4"]["tt_k"], "thrust_n": ref["thrust_n"],
           "sfc_kg_per_n_h": ref["sfc_kg_per_n_h"], "nl_pct": 100 * ref["nl_rpm"]
           / engine.design.n_rpm[0], "nh_pct": 100 * ref["nh_rpm"] / engine.design.n_rpm[1],
           "off_map": ref["off_map"], "converged": {"nr": ref["converged"]},
           "reference_lapse": envelope.mattingly_lapse(altitude_m, mach), "difference": {}}
    for solver in solvers:
        rec = steady_record(engine, solver, cond)
        out["converged"][solver] = rec["converged"]
        out["difference"][solver] = largest_difference(rec, ref)
    out["reheat"] = reheat_point(engine, copy.deepcopy(cond), ref, solvers)
    return out


def reheat_point(engine, cond, dry, solvers):
    """Max reheat at a dry point's condition in every solver (JSON-ready; error text if none)."""
    try:
        cond, ref = reheat.max_reheat(engine, cond)
    except InputError as exc:
        return {"error": str(exc)}
    out = {"afterburner_fuel_flow_kg_s": float(cond.u[U_WFAB]),
           "nozzle_exit_ratio": float(cond.u[U_A9R]),
           "tt7_k": ref["tt7_k"], "thrust_n": ref["thrust_n"],
           "sfc_kg_per_n_h": ref["sfc_kg_per_n_h"], "thrust_ratio": ref["thrust_n"]
           / dry["thrust_n"], "converged": {"nr": ref["converged"]}, "difference": {}}
    for solver in solvers:
        rec = steady_record(engine, solver, cond)
        out["converged"][solver] = rec["converged"]
        out["difference"][solver] = largest_difference(rec, ref)
    return out


def run(points, solvers=VOLUMETRIC, workers=1):
    """The records of ``points`` ((altitude m, Mach) pairs), with the SLS thrust's lapse."""
    with Executor(workers) as ex:
        rows = ex.map(envelope_point, [(h, m, tuple(solvers)) for h, m in points])
    sls = envelope_point((0.0, 0.0, ()))["thrust_n"]
    for row in rows:
        row["lapse"] = row["thrust_n"] / sls
    return rows


def summary_of(rows, solvers):
    """The figures of the run: counts, agreement, lapse against the reference."""
    diffs = [r["difference"][s] for r in rows for s in solvers]
    cold = [r["lapse"] / r["reference_lapse"] for r in rows
            if envelope.theta0(r["altitude_m"], r["mach"]) <= envelope.THROTTLE_RATIO]
    return {"points": len(rows), "solvers": ["nr", *solvers],
            "all_converged": all(all(r["converged"].values()) for r in rows),
            "largest_difference": max(diffs) if diffs else 0.0,
            "off_map_points": sum(bool(r["off_map"]) for r in rows),
            "lapse_over_reference_cold": [min(cold), max(cold)],
            "sfc_range": [min(r["sfc_kg_per_n_h"] for r in rows),
                          max(r["sfc_kg_per_n_h"] for r in rows)],
            "q_min_pa": envelope.Q_MIN_PA, "q_max_pa": envelope.Q_MAX_PA,
            "mach_max": envelope.MACH_MAX, "altitude_max_m": envelope.ALTITUDE_MAX_M,
            "throttle_ratio": envelope.THROTTLE_RATIO, **reheat_summary(rows, solvers),
            "rows": rows}


def reheat_summary(rows, solvers):
    """The max-reheat figures of the run: points, agreement, thrust over dry."""
    lit = [r["reheat"] for r in rows if "error" not in r["reheat"]]
    ratios = [x["thrust_ratio"] for x in lit]
    return {"reheat_points": len(lit), "reheat_failed": len(rows) - len(lit),
            "reheat_all_converged": all(all(x["converged"].values()) for x in lit),
            "reheat_largest_difference": max((x["difference"][s] for x in lit
                                              for s in solvers), default=0.0),
            "reheat_thrust_ratio": [min(ratios), max(ratios)] if ratios else []}


def picture(rows, path):
    """The envelope with its points (net thrust), lapse and SFC against Mach."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    h = np.linspace(0.0, envelope.ALTITUDE_MAX_M, 200)
    low, high = np.array([envelope.mach_range(x) for x in h]).T
    axes[0].plot(low, h / 1e3, "k-", high, h / 1e3, "k-")
    sc = axes[0].scatter([r["mach"] for r in rows], [r["altitude_m"] / 1e3 for r in rows],
                         c=[r["thrust_n"] / 1e3 for r in rows], cmap="viridis")
    fig.colorbar(sc, ax=axes[0], label="net thrust, kN")
    axes[0].set(xlabel="Mach", ylabel="altitude, km", title="operating envelope (dry, ISA)")
    for alt in sorted({r["altitude_m"] for r in rows}):
        at = sorted((r for r in rows if r["altitude_m"] == alt), key=lambda r: r["mach"])
        m = [r["mach"] for r in at]
        line, = axes[1].plot(m, [r["lapse"] for r in at], "o-", label=f"{alt / 1e3:g} km")
        axes[1].plot(m, [max(r["reference_lapse"], 0.0) for r in at], ":",
                     color=line.get_color())
        axes[2].plot(m, [r["sfc_kg_per_n_h"] for r in at], "o-", color=line.get_color())
    axes[1].set(xlabel="Mach", ylabel="F / F_SLS",
                title="thrust lapse (dotted: Mattingly, military)")
    axes[1].legend(fontsize=7, ncol=2)
    axes[2].set(xlabel="Mach", ylabel="SFC, kg/(N h)", title="specific fuel consumption")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    """Run the grid, write the summary and the picture."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("outdir")
    ap.add_argument("--reduced", action="store_true", help="the CI grid only")
    ap.add_argument("--solvers", nargs="*", default=list(VOLUMETRIC),
                    choices=VOLUMETRIC, help="volumetric solvers compared with NR")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    os.makedirs(args.outdir, exist_ok=True)
    points = REDUCED if args.reduced else envelope.grid(ALTITUDES_M, MACHS)
    summary = summary_of(run(points, args.solvers, args.workers), args.solvers)
    with open(os.path.join(args.outdir, "summary.json"), "w") as fh:
        json.dump(summary, fh, indent=1)
    picture(summary["rows"], os.path.join(args.outdir, "envelope.png"))
    print(json.dumps({k: v for k, v in summary.items() if k != "rows"}))


if __name__ == "__main__":
    main()
