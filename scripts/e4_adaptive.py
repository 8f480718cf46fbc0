#!/usr/bin/env python3
"""E4 reproduction of the adaptive virtual volume (paper Table 3 analog).

Usage: e4_adaptive.py OUTDIR [--setting project|paper] [--particles N] [--iterations K]
                        [--seed S] [--no-table]

For 2, 5, 10, 20 and 25 ms: PSO-tunes the three volumes of CLM_ImV (II, III, V) on the E4
deceleration against the 1 ms benchmark in one setting (``tuning.settings``): the project's
(linearly implicit update, geometric volumes, J less lag and CLM_NR-fidelity terms) or the
paper's (explicit Euler, the paper's 1 ms volumes, J alone). Writes to OUTDIR the J (and the
objective) before/after tuning, the lag of nL and nH against the benchmark (time to 50 % of
the speed change) before/after, PNG figures (fan co-operating lines on the fan map; nL(t)),
results.json and results.md. Unless --no-table, the setting's tuned table is written
(config/volumes_tuned.yaml, config/volumes_paper.yaml).
"""
import argparse
import json
import os
import sys
import time

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from vce_ros.engine.tuning import adaptive  # noqa: E402
from vce_ros.engine.tuning.settings import SETTINGS  # noqa: E402
from vce_ros.engine.definition import load_engine  # noqa: E402
from vce_ros.engine.solvers.simulation import TRACE, run_scenario  # noqa: E402
from vce_ros.tools.paper_e4 import PAPER_J  # noqa: E402
from vce_ros.tools.plots import draw_fan_map  # noqa: E402



def _fan_line(rows):
    return rows[:, TRACE.index("wc_fan_kg_s")], rows[:, TRACE.index("pr_fan")]


def figures(outdir, engine, bench, step, untuned, tuned):
    """Fan co-operating lines on the fan map, and nL(t); returns the file names."""
    ms = f"{step * 1e3:g}"
    runs = (("benchmark 1 ms", bench.rows, "k", "-"),
            (f"{ms} ms untuned", untuned, "tab:red", "--"),
            (f"{ms} ms tuned", tuned, "tab:blue", ":"))
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5))
    draw_fan_map(a, engine)
    for lab, r, c, ls in runs:
        if r is not None:
            a.plot(*_fan_line(r), color=c, ls=ls, lw=1.2, label=lab)
    a.legend(fontsize=8)
    a.set_title(f"E4 fan co-operating lines on the fan map, {ms} ms")
    for lab, r, c, ls in runs:
        if r is not None:
            w, p = _fan_line(r)
            b.plot(w, p, color=c, ls=ls, lw=1.2, label=lab)
    b.set_xlabel("fan corrected flow (kg/s)")
    b.set_ylabel("fan pressure ratio")
    b.set_title("zoom: end of the deceleration")
    w, p = _fan_line(bench.rows)
    b.set_xlim(w.min() - 0.3, w.min() + 2.5)
    b.set_ylim(p.min() - 0.02, p.min() + 0.12)
    b.legend(fontsize=8)
    fig.tight_layout()
    f1 = f"fan_map_{ms}ms.png"
    fig.savefig(os.path.join(outdir, f1), dpi=110)
    plt.close(fig)

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    t50 = adaptive.half_change_time(bench.rows, "nl_rpm")
    for lab, r, c, ls in runs:
        if r is not None:
            for ax in (a, b):
                ax.plot(r[:, 0], r[:, TRACE.index("nl_rpm")], color=c, ls=ls, lw=1.2,
                        label=lab)
    a.set_xlim(0, 6)
    a.set_title(f"E4 low-pressure spool speed, {ms} ms")
    b.set_xlim(t50 - 0.05, t50 + 0.05)
    nl = bench.rows[:, TRACE.index("nl_rpm")]
    mid = nl[0] + 0.5 * (nl[-1] - nl[0])
    b.set_ylim(mid - 60, mid + 60)
    b.axhline(mid, color="0.6", lw=0.6)
    b.set_title("zoom at 50 % of the speed change")
    for ax in (a, b):
        ax.set_xlabel("t (s)")
        ax.set_ylabel("nL (rpm)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    f2 = f"nl_{ms}ms.png"
    fig.savefig(os.path.join(outdir, f2), dpi=110)
    plt.close(fig)
    return [f1, f2]


def _paper_j(step):
    return f"{PAPER_J[step]:.4f}" if step in PAPER_J else "-"


def markdown(results, smooth, bench_wall, setting):
    """The results table as markdown."""
    lines = [f"# E4 adaptive virtual volume (CLM_ImV, paper Table 3 analog), {setting.name} "
             "setting", "",
             f"Volumes by {setting.update}. Benchmark: CLM_ImV at 1 ms with "
             f"{setting.reference_text}, 10 s run "
             f"in {bench_wall * 1e3:.1f} ms wall. J of Eq. 20 against the benchmark "
             "(cosine of the tangents at 200 points evenly spaced in normalised arc length, "
             "lines normalised by the design point). Objective: J less "
             f"{setting.lag_weight:g} per ms of nL + nH lag and {setting.nr_weight:g} per % of "
             "nL + nH RMSE against CLM_NR at 1 ms. Lag: time to 50 % of the speed change "
             "minus the benchmark's (ms, + = later).", "",
             "| step | J untuned | J tuned | paper J | objective untuned | tuned | "
             "nL lag untuned | nL lag tuned | "
             "nH lag untuned | nH lag tuned | nL+nH RMSE % vs NR untuned | tuned | "
             "tuning wall s | 10 s run wall ms |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | "
             "--- |"]
    for r in results:
        lines.append(
            f"| {r['step_s'] * 1e3:g} ms | {r['J_untuned']:.6f} | {r['J_tuned']:.6f} | "
            f"{_paper_j(r['step_s'])} | {r['objective_untuned']:.6f} | "
            f"{r['objective_tuned']:.6f} | {r.get('lag_nl_ms_untuned', float('nan')):+.2f} | "
            f"{r.get('lag_nl_ms_tuned', float('nan')):+.2f} | "
            f"{r.get('lag_nh_ms_untuned', float('nan')):+.2f} | "
            f"{r.get('lag_nh_ms_tuned', float('nan')):+.2f} | "
            f"{r.get('nr_rmse_pct_untuned', float('nan')):.3f} | "
            f"{r.get('nr_rmse_pct_tuned', float('nan')):.3f} | {r['wall_s']:.1f} | "
            f"{r['run_wall_s'] * 1e3:.1f} |")
    lines += ["", "Tuned volumes (m^3):", "", "| step | " + " | ".join(adaptive.VOLUME_LABELS)
              + " |", "| --- |" + " --- |" * len(adaptive.VOLUME_LABELS)]
    for r in results:
        lines.append(f"| {r['step_s'] * 1e3:g} ms | "
                     + " | ".join(f"{v:.3f}" for v in r["volumes_m3"].values()) + " |")
    lines += ["", "Per-component cosines (untuned -> tuned):", ""]
    for r in results:
        parts = [f"{c} {r['cos_untuned'].get(c, 0):.4f} -> {r['cos_tuned'].get(c, 0):.4f}"
                 for c in r["cos_tuned"]]
        lines.append(f"- {r['step_s'] * 1e3:g} ms: " + ", ".join(parts))
    lines += ["", "Benchmark smoothness (all volumes scaled together, 1 ms):", "",
              "| scale | fan max 2nd difference | rate reversals fan/cdfs/hpc/hpt/lpt |",
              "| --- | --- | --- |"]
    for s in smooth:
        lines.append(f"| {s['scale']:g} | {s['fan_max_second_difference']:.3g} | "
                     + "/".join(str(v) for v in s["rate_reversals"].values()) + " |")
    lines += ["", "Figures: " + ", ".join(f for r in results for f in r["figures"]), ""]
    return "\n".join(lines)


def main(argv=None):
    """Run the reproduction."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("outdir")
    p.add_argument("--setting", choices=sorted(SETTINGS), default="project")
    p.add_argument("--particles", type=int, default=adaptive.DEFAULT_PARTICLES)
    p.add_argument("--iterations", type=int, default=adaptive.DEFAULT_ITERATIONS)
    p.add_argument("--seed", type=int, default=adaptive.DEFAULT_SEED)
    p.add_argument("--no-table", action="store_true", help="do not write the config table")
    args = p.parse_args(argv)
    os.makedirs(args.outdir, exist_ok=True)
    setting = SETTINGS[args.setting]
    engine = load_engine()
    scen = adaptive.load_scenario()
    bench = adaptive.run_benchmark(engine, scen, setting=setting)
    ref_vols = setting.reference(engine)
    bench_wall = float(np.median([run_scenario(engine, scen, "improved", 0.001, ref_vols,
                                               explicit_volumes=setting.explicit).wall_s
                                  for _ in range(3)]))
    results = []
    for step in adaptive.TUNED_STEPS:
        t0 = time.perf_counter()
        r = adaptive.tune(step, args.particles, args.iterations, args.seed, setting=setting)
        print(f"{step * 1e3:g} ms: J {r['J_untuned']:.4f} -> {r['J_tuned']:.4f} in "
              f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
        vols = np.array(list(r["volumes_m3"].values()))
        untuned = adaptive.evaluate(engine, scen, step, ref_vols, bench)["rows"]
        tuned = adaptive.evaluate(engine, scen, step, vols, bench)["rows"]
        r["figures"] = figures(args.outdir, engine, bench, step, untuned, tuned)
        results.append(r)
    smooth = adaptive.benchmark_smoothness(engine, scen, setting=setting)
    with open(os.path.join(args.outdir, "results.json"), "w", encoding="utf-8") as fh:
        json.dump({"benchmark_run_wall_s": bench_wall, "results": results,
                   "smoothness": smooth}, fh, indent=1)
    with open(os.path.join(args.outdir, "results.md"), "w", encoding="utf-8") as fh:
        fh.write(markdown(results, smooth, bench_wall, setting))
    if not args.no_table:
        adaptive.write_table(results, engine, bench_wall_s=bench_wall, setting=setting)
    print(markdown(results, smooth, bench_wall, setting))
    return 0


if __name__ == "__main__":
    sys.exit(main())
