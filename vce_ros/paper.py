"""``vce_sim paper OUTDIR [--quick]``: rerun the paper's experiments E1-E6 (MODEL.md section 5).

Writes ``OUTDIR/report.md``, ``OUTDIR/report.json`` and PNGs, with this project's numbers beside
the paper's. ``--quick`` is a reduced budget for CI (fewer E1/E5 points, one bench repeat, E4
from the tuned table without re-running it). Both modes check their own figures against the
targets (E1: largest relative difference of ImV and V against NR <= 5e-6; E3: ImV mixer
static-pressure ratio changes <= 0.01 %) and ``main`` returns 1 if one is not met.
Progress goes to stderr.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np

from .engine.definition import CONFIG_DIR, load_engine
from .engine.scenario import Scenario
from .engine.simulation import DEFAULT_STEP, bench, mixer_deviation_pct, run_scenario
from .engine.steady import Conditions, solve_nr_steady

SCEN = os.path.join(CONFIG_DIR, "scenarios")
E1_KEYS = ("nl_rpm", "nh_rpm", "w2_kg_s", "tt4_k", "pt6_pa", "thrust_n", "sfc_kg_per_n_h")
PAPER = {
    "E1": {"max_rel_pct": 0.0052, "rmse_pct": 0.003},
    "E3": {"nr": (0.09, 0.09), "conventional": (0.69, 0.21), "improved": (0.08, 0.10)},
    "E6": {"nr": 269.0, "conventional": 105.0, "improved": 103.0},
    "E4": {0.001: 5.0, 0.002: 4.9999, 0.005: 4.9995, 0.01: 4.9977},
}
TARGETS = {"e1_max_rel": 5e-6, "e3_improved_pct": 0.01}


def _log(text):
    print(f"[vce_sim paper] {text}", file=sys.stderr, flush=True)


def _values(rec):
    s = rec["stations"]
    return {"nl_rpm": rec["nl_rpm"], "nh_rpm": rec["nh_rpm"], "w2_kg_s": rec["w2_kg_s"],
            "tt4_k": s["4"]["tt_k"], "pt6_pa": s["6"]["pt_pa"], "thrust_n": rec["thrust_n"],
            "sfc_kg_per_n_h": rec["sfc_kg_per_n_h"]}


def e1(engine, quick):
    """Steady sweep, 30..100 % design fuel: ImV and V against NR (Table 1)."""
    from .cli import steady_record
    fracs = (0.30, 0.50, 0.70, 0.85, 1.00) if quick else tuple(np.round(
        np.arange(0.30, 1.0001, 0.05), 2))
    out = {"fuel_fractions": list(map(float, fracs))}
    refs = [steady_record(engine, "nr", Conditions(engine, f * engine.design_fuel_flow))
            for f in fracs]
    for solver in ("improved", "conventional"):
        rel = {k: [] for k in E1_KEYS}
        ok = True
        for f, ref in zip(fracs, refs):
            rec = steady_record(engine, solver, Conditions(engine, f * engine.design_fuel_flow))
            ok &= bool(rec["converged"] and ref["converged"])
            a, b = _values(rec), _values(ref)
            for k in E1_KEYS:
                rel[k].append(a[k] / b[k] - 1.0)
        out[solver] = {"converged": ok, "signals": {
            k: {"max_rel_pct": float(100 * np.max(np.abs(v))),
                "rmse_pct": float(100 * np.sqrt(np.mean(np.square(v))))}
            for k, v in rel.items()}}
        out[solver]["max_rel"] = max(s["max_rel_pct"] for s in out[solver]["signals"].values()
                                     ) / 100.0
        _log(f"E1 {solver}: largest relative difference to NR {out[solver]['max_rel']:.2e}")
    return out


def e2(engine, outdir):
    """E2 run files by NR (25 ms) and ImV (1 ms), compared and plotted (Fig. 10, 11)."""
    from .compare import compare, plot
    from .runfile import run_to_file
    scen = Scenario.load(os.path.join(SCEN, "e2_fuel_cut.yaml"))
    files = {}
    for solver in ("improved", "nr"):
        files[solver] = os.path.join(outdir, f"e2_{solver}.mcap")
        run_to_file(engine, scen, files[solver], solver, DEFAULT_STEP[solver])
    res, a, b = compare(files["improved"], files["nr"])
    plots = plot(a, b, outdir)
    _log("E2: run files and plots written")
    return {"files": files, "plots": plots, "signals": res["signals"],
            "fan_cos": res["J"]["fan"]}


def e3(engine):
    """E3 fuel ramp: largest change of the mixer static-pressure ratios, all solvers."""
    scen = Scenario.load(os.path.join(SCEN, "e3_fuel_ramp.yaml"))
    out = {}
    for solver in ("nr", "conventional", "improved"):
        rows = run_scenario(engine, scen, solver, DEFAULT_STEP[solver])[0]
        out[solver] = mixer_deviation_pct(rows)
        _log(f"E3 {solver}: front {out[solver]['front']:.3g} %, rear "
             f"{out[solver]['rear']:.3g} %")
    return out


def e4(engine, quick):
    """Tuned virtual volumes (Table 3) from config/volumes_tuned.yaml; rechecked unless quick."""
    try:
        from .engine import adaptive
        rows = adaptive.load_table()
    except (ImportError, OSError) as exc:
        return {"available": False, "note": f"not available ({exc})"}
    out = {"available": True, "rows": []}
    bench_run = None
    if not quick:
        scen = adaptive.load_scenario()
        bench_run = adaptive.run_benchmark(engine, scen)
    for r in rows:
        row = {"step_s": r["step_s"], "volumes_m3": [float(v) for v in r["volumes"]],
               "J_untuned": r.get("J_untuned"), "J_tuned": r.get("J_tuned"),
               "run_wall_s": r.get("run_wall_s")}
        if bench_run is not None:
            ev = adaptive.evaluate(engine, scen, r["step_s"], r["volumes"], bench_run)
            row["J_rerun"] = ev["J"]
            row["rerun_wall_s"] = ev["wall_s"]
        out["rows"].append(row)
    _log("E4: tuned-volume table " + ("read" if quick else "read and rerun"))
    return out


def _thrust_held_sfc(engine, target, **areas):
    """SFC (and fuel flow) of the steady state that holds ``target`` thrust (secant on wf)."""
    def fn(wf):
        status, _, _, st, ax = solve_nr_steady(engine, Conditions(engine, wf, **areas))
        from .engine.flowpath import AUX
        a = dict(zip(AUX, ax.tolist()))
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
            return a["sfc"], w1
    return math.nan, math.nan


def e5(engine, quick, outdir):
    """SFC against A8 and against ALT at the design-point thrust (steady NR, secant on wf)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    prm = engine.prm
    _, _, _, _, ax = solve_nr_steady(engine, Conditions(engine, engine.design_fuel_flow))
    from .engine.flowpath import AUX
    target = float(ax[AUX.index("thrust_net")])
    fr = (0.9, 1.0, 1.1) if quick else (0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15)
    out = {"thrust_target_n": target}
    for key, design, kw in (("A8", prm.a8_design, "nozzle_area"),
                            ("ALT", prm.alt_design, "lpt_guide_area")):
        pts = []
        for f in fr:
            sfc, wf = _thrust_held_sfc(engine, target, **{kw: f * design})
            pts.append({"area_m2": f * design, "sfc_kg_per_n_h": sfc, "fuel_flow_kg_s": wf})
        out[key] = pts
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for axis, key in zip(axes, ("A8", "ALT")):
        x = [p["area_m2"] for p in out[key]]
        axis.plot(x, [p["sfc_kg_per_n_h"] for p in out[key]], "o-")
        axis.set_xlabel(f"{key} (m^2)")
        axis.set_ylabel("SFC (kg/(N h))")
        axis.set_title(f"SFC vs {key} at Fn = {target / 1e3:.1f} kN")
        axis.grid(alpha=0.3)
    fig.tight_layout()
    out["plot"] = os.path.join(outdir, "e5_sfc_constant_thrust.png")
    fig.savefig(out["plot"], dpi=110)
    plt.close(fig)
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
    m = rep["E3"]["improved"]
    v = max(m["front"], m["rear"])
    checks["E3 improved mixer ratio change <= 0.01 %"] = {
        "value": v, "ok": bool(v <= TARGETS["e3_improved_pct"])}
    return checks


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
          "## E2 fuel cut: ImV 1 ms against NR 25 ms (paper Fig. 10, 11)", "",
          "| signal | RMSE % | max rel % | last 1 s max % |", "| --- | --- | --- | --- |"]
    for k, s in rep["E2"]["signals"].items():
        L.append(f"| {k} | {s['rmse_pct']:.3g} | {s['max_rel_pct']:.3g} | "
                 f"{s['settled_max_rel_pct']:.2e} |")
    L += ["", f"Fan co-operating line cosine similarity (NR against ImV): "
          f"{rep['E2']['fan_cos']:.4f}.", ""]
    L += [f"![{os.path.basename(p)}]({os.path.basename(p)})" for p in rep["E2"]["plots"]]
    L += ["", "## E3 mixer static-pressure ratio changes (paper Fig. 12)", "",
          "| solver | front Ps13/Ps224 % | rear Ps163/Ps6 % | paper front / rear % |",
          "| --- | --- | --- | --- |"]
    for s, m in rep["E3"].items():
        p = PAPER["E3"][s]
        L.append(f"| {s} | {m['front']:.3g} | {m['rear']:.3g} | {p[0]} / {p[1]} |")
    L += ["", "## E4 tuned virtual volumes (paper Table 3)", ""]
    e4r = rep["E4"]
    if not e4r.get("available"):
        L.append(e4r.get("note", "not available"))
    else:
        L += ["| step ms | volumes m^3 | J untuned | J tuned | J rerun | paper J |",
              "| --- | --- | --- | --- | --- | --- |"]
        for r in e4r["rows"]:
            pj = PAPER["E4"].get(round(r["step_s"], 6), "")
            L.append(f"| {r['step_s'] * 1e3:g} | {' '.join(f'{v:.3g}' for v in r['volumes_m3'])}"
                     f" | {_f(r.get('J_untuned'))} | {_f(r.get('J_tuned'))} | "
                     f"{_f(r.get('J_rerun'))} | {pj} |")
    e5r = rep["E5"]
    L += ["", f"## E5 SFC at constant thrust ({e5r['thrust_target_n'] / 1e3:.2f} kN)", "",
          "| variable | area m^2 | fuel kg/s | SFC kg/(N h) |", "| --- | --- | --- | --- |"]
    for key in ("A8", "ALT"):
        for p in e5r[key]:
            L.append(f"| {key} | {p['area_m2']:.4g} | {p['fuel_flow_kg_s']:.4g} | "
                     f"{p['sfc_kg_per_n_h']:.5g} |")
    L += ["", f"![E5]({os.path.basename(e5r['plot'])})", "",
          "## E6 time per model step (paper Table 2, Intel i5-12400)", "",
          "| solver | step | us per step | paper us |", "| --- | --- | --- | --- |"]
    for s, v in rep["E6"].items():
        L.append(f"| {s} | {v['step_s'] * 1e3:g} ms | {v['step_us']:.1f} | {PAPER['E6'][s]} |")
    return "\n".join(L) + "\n"


def _f(x):
    return "" if x is None else f"{x:.5f}"


def run_paper(outdir, quick=False, engine_path=None):
    """Run E1-E6 into ``outdir``; returns the report dict (``checks`` says what passed)."""
    t0 = time.perf_counter()
    os.makedirs(outdir, exist_ok=True)
    engine = load_engine(engine_path)
    rep = {"quick": bool(quick), "engine": engine.name, "engine_sha256": engine.sha256,
           "paper": {k: {str(kk): vv for kk, vv in v.items()} for k, v in PAPER.items()}}
    rep["E1"] = e1(engine, quick)
    rep["E2"] = e2(engine, outdir)
    rep["E3"] = e3(engine)
    rep["E4"] = e4(engine, quick)
    rep["E5"] = e5(engine, quick, outdir)
    rep["E6"] = e6(engine, quick)
    rep["checks"] = _checks(rep)
    rep["ok"] = all(c["ok"] for c in rep["checks"].values())
    rep["wall_s"] = time.perf_counter() - t0
    with open(os.path.join(outdir, "report.json"), "w", encoding="utf-8") as fh:
        json.dump(rep, fh, indent=1, default=float)
    with open(os.path.join(outdir, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(_markdown(rep))
    rep["report"] = os.path.join(outdir, "report.md")
    _log(f"report written to {rep['report']} ({rep['wall_s']:.1f} s); "
         + ("all checks passed" if rep["ok"] else "SOME CHECKS FAILED"))
    return rep
