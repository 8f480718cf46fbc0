"""``vce_sim paper OUTDIR [--quick]``: rerun the paper's experiments E1-E6 (MODEL.md section 5).

Writes ``OUTDIR/report.md``, ``OUTDIR/report.json`` and PNGs, with this project's numbers beside
the paper's. ``--quick`` is a reduced budget for CI (fewer E1/E5 points, one bench repeat, E4
from the tuned table without re-running it). Both modes check their own figures against the
targets (E1: largest relative difference of ImV and V against NR <= 5e-6; E3: ImV mixer
static-pressure ratio changes, each stream's own static, <= 0.10 % and below CLM_V's; the
ImV section of ``paper_fidelity``: E2 fidelity against NR, the loop gain, the robustness
grid) and ``main`` returns 1 if one is not met.
Progress goes to stderr.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.resources import SCENARIO_DIR
from vce_ros.engine.output_files import open_output, output_dir
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import AUX, STATIONS
from vce_ros.engine.solvers.simulation import (bench, mixer_deviation_pct,
                                               mixer_inlet_step_change_pct, run_scenario,
                                               steady_record)
from vce_ros.engine.solvers.collaborative import LOOP_TOL
from vce_ros.engine.solvers.nr import RES_TOL
from vce_ros.engine.solvers.steady import Conditions, solve_nr_steady
from vce_ros.engine.vocabulary import COMPONENTS, DEFAULT_STEP
from vce_ros.runs.runfile import run_to_file
from vce_ros.tools.compare import compare, plot
from vce_ros.tools.paper_e4 import PAPER_J, e4, e4_figures, e4_markdown
from vce_ros.tools.paper_fidelity import fidelity_markdown, fidelity_section, paper_checks
from vce_ros.tools.paper_made_with import made_with
from vce_ros.tools.transients import study_engine
from vce_ros.tools.plots import plt, write_png

SCEN = SCENARIO_DIR
E1_KEYS = ("nl_rpm", "nh_rpm", "w2_kg_s", "tt4_k", "pt6_pa", "thrust_n", "sfc_kg_per_n_h")
PAPER = {
    "E1": {"max_rel_pct": 0.0052, "rmse_pct": 0.003},
    "E3": {"nr": (0.09, 0.09), "conventional": (0.69, 0.21), "improved": (0.08, 0.10)},
    "E6": {"nr": 269.0, "conventional": 105.0, "improved": 103.0},
    "E4": PAPER_J,
}
TARGETS = {"e1_max_rel": 5e-6, "e3_improved_pct": 0.10}


def _log(text):
    print(f"[vce_sim paper] {text}", file=sys.stderr, flush=True)


def _values(rec):
    s = rec["stations"]
    return {"nl_rpm": rec["nl_rpm"], "nh_rpm": rec["nh_rpm"], "w2_kg_s": rec["w2_kg_s"],
            "tt4_k": s["4"]["tt_k"], "pt6_pa": s["6"]["pt_pa"], "thrust_n": rec["thrust_n"],
            "sfc_kg_per_n_h": rec["sfc_kg_per_n_h"]}


def e1(engine, quick):
    """Steady sweep, 30..100 % design fuel: ImV and V against NR (Table 1)."""
    fracs = (0.30, 0.50, 0.70, 0.85, 1.00) if quick else tuple(np.round(
        np.arange(0.30, 1.0001, 0.05), 2))
    out = {"fuel_fractions": list(map(float, fracs))}
    refs = [steady_record(engine, "nr", Conditions(engine, f * engine.design_fuel_flow))
            for f in fracs]
    out["values"] = {"nr": {k: [_values(r)[k] for r in refs] for k in E1_KEYS}}
    for solver in ("improved", "conventional"):
        rel = {k: [] for k in E1_KEYS}
        vals = {k: [] for k in E1_KEYS}
        ok = True
        for f, ref in zip(fracs, refs):
            rec = steady_record(engine, solver, Conditions(engine, f * engine.design_fuel_flow))
            ok &= bool(rec["converged"] and ref["converged"])
            a, b = _values(rec), _values(ref)
            for k in E1_KEYS:
                rel[k].append(a[k] / b[k] - 1.0)
                vals[k].append(a[k])
        out["values"][solver] = vals
        out[solver] = {"converged": ok, "signals": {
            k: {"max_rel_pct": float(100 * np.max(np.abs(v))),
                "rmse_pct": float(100 * np.sqrt(np.mean(np.square(v))))}
            for k, v in rel.items()}}
        out[solver]["max_rel"] = max(s["max_rel_pct"] for s in out[solver]["signals"].values()
                                     ) / 100.0
        _log(f"E1 {solver}: largest relative difference to NR {out[solver]['max_rel']:.2e}")
    return out


E1_FIG = (("nl_rpm", "nL (rpm)", 1.0), ("nh_rpm", "nH (rpm)", 1.0),
          ("w2_kg_s", "W2 (kg/s)", 1.0), ("tt4_k", "Tt4 (K)", 1.0),
          ("pt6_pa", "Pt6 (kPa)", 1e-3), ("thrust_n", "Fn (kN)", 1e-3))


def e1_figure(e1r, engine, outdir):
    """Paper Fig. 9: steady states of the three models and the ImV-NR relative error bars."""
    wf = np.array(e1r["fuel_fractions"]) * engine.design_fuel_flow
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for axis, (key, label, scale) in zip(axes.flat, E1_FIG):
        v = e1r["values"]
        axis.plot(wf, np.array(v["nr"][key]) * scale, "k-", label="CLM_NR")
        axis.plot(wf, np.array(v["conventional"][key]) * scale, "s", mfc="none",
                  label="CLM_V")
        axis.plot(wf, np.array(v["improved"][key]) * scale, "x", label="CLM_ImV")
        axis.set_xlabel("fuel flow (kg/s)")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
        err = axis.twinx()
        rel = 100 * (np.array(v["improved"][key]) / np.array(v["nr"][key]) - 1.0)
        err.bar(wf, np.abs(rel), width=0.02, color="tab:orange", alpha=0.4)
        err.set_ylabel("|ImV - NR| / NR (%)", fontsize=8)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle("E1 steady states, 30-100 % design fuel (cf. paper Fig. 9)")
    fig.tight_layout()
    path = os.path.join(outdir, "fig9_e1_steady.png")
    return write_png(fig, path)


def e2(engine, outdir):
    """E2 run files by NR (25 ms) and ImV (1 ms), compared and plotted (Fig. 10, 11)."""
    scen = Scenario.load(os.path.join(SCEN, "e2_fuel_cut.yaml"))
    files = {}
    for solver in ("improved", "nr"):
        files[solver] = os.path.join(outdir, f"e2_{solver}.mcap")
        run_to_file(engine, scen, files[solver], solver, DEFAULT_STEP[solver], overwrite=True)
    res, a, b = compare(files["improved"], files["nr"])
    plots = plot(a, b, outdir, overwrite=True)  # the report's folder, taken by run_paper
    _log("E2: run files and plots written")
    return {"files": files, "plots": plots, "signals": res["signals"], "J": res["J"]}


def e3(engine):
    """E3 fuel ramp, all solvers: the two readings of the paper's Fig. 12 measure.

    Returns (largest change of the mixer static-pressure ratios: the balance the paper's
    text argues about, largest step-to-step change of an inlet static pressure).
    """
    scen = Scenario.load(os.path.join(SCEN, "e3_fuel_ramp.yaml"))
    balance, steepest = {}, {}
    for solver in ("nr", "conventional", "improved"):
        rows = run_scenario(engine, scen, solver, DEFAULT_STEP[solver]).rows
        balance[solver] = mixer_deviation_pct(rows)
        steepest[solver] = mixer_inlet_step_change_pct(rows)
        _log(f"E3 {solver}: front {balance[solver]['front']:.3g} %, rear "
             f"{balance[solver]['rear']:.3g} %")
    return balance, steepest


def _thrust_held_sfc(engine, target, **areas):
    """SFC (and fuel flow) of the steady state that holds ``target`` thrust (secant on wf)."""
    def fn(wf):
        status, _, _, st, ax = solve_nr_steady(engine, Conditions(engine, wf, **areas))
        a = dict(zip(AUX, ax.tolist()))
        a["w2"] = float(st[STATIONS.index("2"), 2])
        return (a["thrust_net"] - target if status == 0 else math.nan), a
    w0, w1 = engine.design_fuel_flow, engine.design_fuel_flow * 1.02
    f0, _ = fn(w0)
    f1, a = fn(w1)
    for _ in range(30):
        if not (math.isfinite(f0) and math.isfinite(f1)) or f1 == f0:
            return math.nan, math.nan
        w0, w1, f0 = w1, w1 - f1 * (w1 - w0) / (f1 - f0), f1
        f1, a = fn(w1)
        if abs(f1) < 1e-6 * target:
            return a["sfc"], w1, a["w2"]
    return math.nan, math.nan, math.nan


def _sfc_against_thrust(engine, quick):
    """Steady NR fuel sweeps in both modes: thrust and SFC per point."""
    fracs = (0.5, 0.75, 1.0) if quick else (0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
    out = {}
    for mode in ("double_bypass", "single_bypass"):
        pts, guess = [], None
        for f in fracs[::-1]:
            status, _, x, st, ax = solve_nr_steady(
                engine, Conditions(engine, f * engine.design_fuel_flow, mode=mode), guess)
            guess = x.copy()
            a = dict(zip(AUX, ax.tolist()))
            if status == 0:
                pts.append({"fuel_flow_kg_s": f * engine.design_fuel_flow,
                            "thrust_n": a["thrust_net"], "sfc_kg_per_n_h": a["sfc"],
                            "w2_kg_s": float(st[STATIONS.index("2"), 2])})
        out[mode] = pts[::-1]
    return out


def e5(engine, quick, outdir):
    """SFC against A8 and against ALT at the design-point thrust (steady NR, secant on wf)."""
    engine = study_engine(engine)
    prm = engine.prm
    _, _, _, _, ax = solve_nr_steady(engine, Conditions(engine, engine.design_fuel_flow))
    target = float(ax[AUX.index("thrust_net")])
    fr = (0.9, 1.0, 1.1) if quick else (0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15)
    out = {"thrust_target_n": target}
    for key, design, kw in (("A8", prm.a8_design, "nozzle_area"),
                            ("ALT", prm.alt_design, "lpt_guide_area")):
        pts = []
        for f in fr:
            sfc, wf, w2 = _thrust_held_sfc(engine, target, **{kw: f * design})
            pts.append({"area_m2": f * design, "sfc_kg_per_n_h": sfc, "fuel_flow_kg_s": wf,
                        "w2_rel": w2 / engine.design.w2})
        out[key] = pts
    out["thrust_sweep"] = _sfc_against_thrust(engine, quick)
    fig, axes = plt.subplots(1, 4, figsize=(18, 4))
    for axis, key in zip(axes, ("A8", "ALT")):
        x = [p["area_m2"] for p in out[key]]
        axis.plot(x, [p["sfc_kg_per_n_h"] for p in out[key]], "o-")
        axis.set_xlabel(f"{key} (m^2)")
        axis.set_ylabel("SFC (kg/(N h))")
        axis.set_title(f"SFC vs {key} at Fn = {target / 1e3:.1f} kN (Fig. 7)")
        axis.grid(alpha=0.3)
    for key, mark in (("A8", "o-"), ("ALT", "s-")):
        axes[2].plot([p["w2_rel"] for p in out[key]], [p["sfc_kg_per_n_h"] for p in out[key]],
                     mark, label=f"varying {key}")
    axes[2].set_xlabel("relative inlet flow W2 / W2,design")
    axes[2].set_ylabel("SFC (kg/(N h))")
    axes[2].set_title("SFC vs inlet flow at constant thrust (Fig. 8a)")
    axes[2].legend(fontsize=8)
    axes[2].grid(alpha=0.3)
    for mode, pts in out["thrust_sweep"].items():
        axes[3].plot([p["thrust_n"] / 1e3 for p in pts], [p["sfc_kg_per_n_h"] for p in pts],
                     "o-", label=mode)
    axes[3].set_xlabel("net thrust (kN)")
    axes[3].set_ylabel("SFC (kg/(N h))")
    axes[3].set_title("SFC vs thrust, both modes (Fig. 8b)")
    axes[3].legend(fontsize=8)
    axes[3].grid(alpha=0.3)
    fig.tight_layout()
    out["plot"] = os.path.join(outdir, "e5_sfc_constant_thrust.png")
    write_png(fig, out["plot"])
    _log("E5: SFC at constant thrust done")
    return out


def e6(engine, quick):
    """Median time per model step on E2, per solver (Table 2)."""
    scen = Scenario.load(os.path.join(SCEN, "e2_fuel_cut.yaml"))
    out = {s: {"step_us": bench(engine, scen, s, DEFAULT_STEP[s], 1 if quick else 5),
               "step_s": DEFAULT_STEP[s]} for s in ("nr", "conventional", "improved")}
    _log("E6: " + ", ".join(f"{s} {v['step_us']:.1f} us" for s, v in out.items()))
    return out


def _checks(rep):
    checks = {}
    for solver in ("improved", "conventional"):
        v = rep["E1"][solver]["max_rel"]
        checks[f"E1 {solver} max relative difference <= 5e-6"] = {
            "value": v, "ok": bool(v <= TARGETS["e1_max_rel"] and rep["E1"][solver]["converged"])}
    m, c = rep["E3"]["improved"], rep["E3"]["conventional"]
    v = max(m["front"], m["rear"])
    checks["E3 improved mixer ratio change <= 0.10 % at both mixers, below conventional"] = {
        "value": v, "ok": bool(v <= TARGETS["e3_improved_pct"] and m["front"] < c["front"]
                               and m["rear"] < c["rear"])}
    checks.update(paper_checks(rep["ImV"]))
    return checks


def _e3_reading(rep):
    """Which of the two E3 measures is the paper's, from the figures of this run."""
    conv, nr = rep["E3"]["conventional"], rep["E3_step_change"]["nr"]
    paper = PAPER["E3"]["conventional"]
    low, high = (f(PAPER["E3"]["nr"] + PAPER["E3"]["improved"]) for f in (min, max))
    return ("Two readings of the paper's \"maximum change rate of static pressure at the mixer "
            "inlet\": the balance (the ratio of the two inlet statics, its largest change from "
            "the balanced start: the first two columns, this project's measure) and the "
            "steepest step of an inlet static pressure (the third). The paper's text argues "
            "about the balance, and its CLM_V figures have the balance's shape: front over "
            f"rear {paper[0] / paper[1]:.2f} in the paper, {conv['front'] / conv['rear']:.2f} "
            "here. The steepest step does not fit the paper's NR: "
            f"{max(nr.values()):.2g} % a step at NR's {DEFAULT_STEP['nr'] * 1e3:g} ms here "
            f"against its {max(PAPER['E3']['nr'])} %. Read as the balance, the paper's NR and "
            f"ImV figures ({low:g}-{high:g} %) are those of iterations closed to about 1e-3 "
            f"(the paper gives no tolerance); this project closes NR to a residual of "
            f"{RES_TOL:g} and the ImV loop to {LOOP_TOL:g}, hence its far smaller figures.")


def _markdown(rep):
    L = [f"# vce_ros: the paper's experiments rerun{' (quick)' if rep['quick'] else ''}", "",
         f"Engine `{rep['engine']}` (sha256 `{rep['engine_sha256'][:12]}...`), "
         f"{rep['wall_s']:.1f} s wall.", "", "## Checks", ""]
    L += [f"- {'PASS' if c['ok'] else 'FAIL'}: {k} (got {c['value']:.3g})"
          for k, c in rep["checks"].items()]
    e1r = rep["E1"]
    L += ["", f"## E1 steady states ({len(e1r['fuel_fractions'])} points), against NR "
          "(paper Table 1)", "",
          "| signal | ImV max % | ImV RMSE % | V max % | V RMSE % |",
          "| --- | --- | --- | --- | --- |"]
    for k in E1_KEYS:
        i, c = e1r["improved"]["signals"][k], e1r["conventional"]["signals"][k]
        L.append(f"| {k} | {i['max_rel_pct']:.2e} | {i['rmse_pct']:.2e} | "
                 f"{c['max_rel_pct']:.2e} | {c['rmse_pct']:.2e} |")
    L += ["", f"Paper: ImV vs NR max {PAPER['E1']['max_rel_pct']} %, RMSE about "
          f"{PAPER['E1']['rmse_pct']} %.", "",
          f"![E1]({os.path.basename(e1r['plot'])})", "",
          "## E2 fuel cut: ImV 1 ms against NR 25 ms (paper Fig. 10, 11)", "",
          "| signal | RMSE % | max rel % | last 1 s max % |", "| --- | --- | --- | --- |"]
    for k, s in rep["E2"]["signals"].items():
        L.append(f"| {k} | {s['rmse_pct']:.3g} | {s['max_rel_pct']:.3g} | "
                 f"{s['settled_max_rel_pct']:.2e} |")
    j = rep["E2"]["J"]
    L += ["", "Co-operating line cosine similarity of NR against ImV (Eq. 19): " + ", ".join(
        f"{c} {j[c]:.4f}" for c in COMPONENTS if j[c] is not None)
        + (f"; J = {j['total']:.4f} (Eq. 20)." if j["total"] is not None else "."), ""]
    L += [f"![{os.path.basename(p)}]({os.path.basename(p)})" for p in rep["E2"]["plots"]]
    L += ["", "## E3 mixer static-pressure ratio changes (paper Fig. 12)", "",
          "| solver | front Ps13/Ps224 % | rear Ps163/Ps6 % | steepest step front / rear % "
          "| paper front / rear % |", "| --- | --- | --- | --- | --- |"]
    for s, m in rep["E3"].items():
        p, k = PAPER["E3"][s], rep["E3_step_change"][s]
        L.append(f"| {s} | {m['front']:.3g} | {m['rear']:.3g} | {k['front']:.3g} / "
                 f"{k['rear']:.3g} | {p[0]} / {p[1]} |")
    L += ["", _e3_reading(rep)]
    L += e4_markdown(rep["E4"])
    L += [""] + [f"![{os.path.basename(p)}]({os.path.basename(p)})"
                 for p in rep["E4_plots"]]
    e5r = rep["E5"]
    L += ["", f"## E5 SFC at constant thrust ({e5r['thrust_target_n'] / 1e3:.2f} kN)", "",
          "| variable | area m^2 | fuel kg/s | SFC kg/(N h) |", "| --- | --- | --- | --- |"]
    for key in ("A8", "ALT"):
        for p in e5r[key]:
            L.append(f"| {key} | {p['area_m2']:.4g} | {p['fuel_flow_kg_s']:.4g} | "
                     f"{p['sfc_kg_per_n_h']:.5g} |")
    L += ["", "SFC against thrust (steady NR fuel sweeps):", "",
          "| mode | fuel kg/s | Fn kN | SFC kg/(N h) | W2 kg/s |",
          "| --- | --- | --- | --- | --- |"]
    for mode, pts in e5r["thrust_sweep"].items():
        L += [f"| {mode} | {p['fuel_flow_kg_s']:.4g} | {p['thrust_n'] / 1e3:.2f} | "
              f"{p['sfc_kg_per_n_h']:.5f} | {p['w2_kg_s']:.2f} |" for p in pts]
    L += ["", f"![E5]({os.path.basename(e5r['plot'])})", "",
          "## E6 time per model step (paper Table 2, Intel i5-12400)", "",
          "| solver | step | us per step | paper us |", "| --- | --- | --- | --- |"]
    for s, v in rep["E6"].items():
        L.append(f"| {s} | {v['step_s'] * 1e3:g} ms | {v['step_us']:.1f} | {PAPER['E6'][s]} |")
    L += fidelity_markdown(rep["ImV"])
    return "\n".join(L) + "\n"


def run_paper(outdir, quick=False, engine_path=None, overwrite=False):
    """Run E1-E6 into ``outdir``; returns the report dict (``checks`` says what passed).

    ``outdir`` is new or empty, or its files are replaced with ``overwrite``
    (``engine.output_files.output_dir``).
    """
    t0 = time.perf_counter()
    output_dir(outdir, "paper OUTDIR", overwrite)
    engine = load_engine(engine_path)
    rep = {"quick": bool(quick), "engine": engine.name, "engine_sha256": engine.sha256,
           "made_with": made_with(engine),
           "paper": {k: {str(kk): vv for kk, vv in v.items()} for k, v in PAPER.items()}}
    rep["E1"] = e1(engine, quick)
    rep["E1"]["plot"] = e1_figure(rep["E1"], engine, outdir)
    rep["E2"] = e2(engine, outdir)
    rep["E3"], rep["E3_step_change"] = e3(engine)
    rep["E4"] = e4(engine, quick)
    rep["E4_plots"] = e4_figures(engine, rep["E4"], outdir)
    rep["E5"] = e5(engine, quick, outdir)
    rep["E6"] = e6(engine, quick)
    rep["ImV"] = fidelity_section(engine, quick)
    rep["checks"] = _checks(rep)
    rep["ok"] = all(c["ok"] for c in rep["checks"].values())
    rep["wall_s"] = time.perf_counter() - t0
    with open_output(os.path.join(outdir, "report.json"), "report", overwrite=True) as fh:
        json.dump(rep, fh, indent=1, default=float)
    with open_output(os.path.join(outdir, "report.md"), "report", overwrite=True) as fh:
        fh.write(_markdown(rep))
    rep["report"] = os.path.join(outdir, "report.md")
    _log(f"report written to {rep['report']} ({rep['wall_s']:.1f} s); "
         + ("all checks passed" if rep["ok"] else "SOME CHECKS FAILED"))
    return rep
