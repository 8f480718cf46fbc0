"""E4 of ``vce_sim paper``: the adaptive virtual volume in both settings (Table 3, Figs. 13-14).

Each setting (``tuning.settings``: the project's and the paper's) has its tuned table; the
report gives, per tabulated step, the volumes, J untuned and tuned (and, unless quick, J
rerun now from the table's volumes), the objective the setting maximises, and the nL and nH
lags against the setting's 1 ms benchmark, beside the paper's J. The figures per setting:
the untuned co-operating lines at 1-10 ms against CLM_NR (Fig. 5a), and the tuned lines and
nL before and after tuning (Figs. 13, 14).
"""
from __future__ import annotations

import os

from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.flowpath import TRACE_COLUMN
from vce_ros.engine.solvers.simulation import run_scenario
from vce_ros.engine.tuning import adaptive
from vce_ros.engine.tuning.settings import PAPER, PROJECT
from vce_ros.tools.plots import draw_fan_map, plt, write_png

PAPER_J = {0.001: 5.0, 0.002: 4.9999, 0.005: 4.9995, 0.01: 4.9977}  # paper Table 3
FIGURE_STEPS = (0.001, 0.002, 0.005, 0.01)
ROW_KEYS = ("J_untuned", "J_tuned", "objective_untuned", "objective_tuned",
            "lag_nl_ms_untuned", "lag_nl_ms_tuned", "lag_nh_ms_untuned", "lag_nh_ms_tuned")


def e4(engine, quick):
    """Both settings' tuned tables: {setting name: rows, or available False and a note}."""
    scen = adaptive.load_scenario()
    return {s.name: _setting_rows(engine, scen, s, quick) for s in (PROJECT, PAPER)}


def _setting_rows(engine, scen, setting, quick):
    """A setting's table rows (J rerun unless ``quick``)."""
    try:
        rows = adaptive.load_table(setting.table)
    except InputError as exc:
        return {"available": False, "note": f"not available ({exc})"}
    out = {"available": True, "update": setting.update, "reference": setting.reference_text,
           "lag_weight": setting.lag_weight, "nr_weight": setting.nr_weight, "rows": []}
    bench = None if quick else adaptive.run_benchmark(engine, scen, setting=setting)
    for r in rows:
        row = {"step_s": r["step_s"], "volumes_m3": [float(v) for v in r["volumes"]],
               **{k: r.get(k) for k in ROW_KEYS}}
        if bench is not None:
            row["J_rerun"] = adaptive.evaluate(engine, scen, r["step_s"], r["volumes"],
                                               bench)["J"]
        out["rows"].append(row)
    return out


def _fan_and_nl(engine, scen, step, volumes, explicit):
    """(fan corrected flow, fan PR, t, nL) of an ImV run (``volumes`` None: NR at 25 ms)."""
    if volumes is None:
        rows = run_scenario(engine, scen, "nr", 0.025).rows
    else:
        rows = run_scenario(engine, scen, "improved", step, volumes,
                            explicit_volumes=explicit).rows
    i = TRACE_COLUMN
    return rows[:, i["wc_fan_kg_s"]], rows[:, i["pr_fan"]], rows[:, i["t_s"]], rows[:, i["nl_rpm"]]


def e4_figures(engine, e4r, outdir):
    """Figs. 5a and 13/14 of each setting with a table; the file paths."""
    scen = adaptive.load_scenario()
    nr_run = _fan_and_nl(engine, scen, 0.025, None, False)
    files = []
    for setting in (PROJECT, PAPER):
        if e4r[setting.name].get("available"):
            files += _setting_figures(engine, scen, setting, e4r[setting.name], nr_run, outdir)
    return files


def _setting_figures(engine, scen, setting, rep, nr_run, outdir):
    ref = setting.reference(engine)
    untuned = {h: _fan_and_nl(engine, scen, h, ref, setting.explicit) for h in FIGURE_STEPS}
    tuned = {round(r["step_s"], 6): r["volumes_m3"] for r in rep["rows"]}
    runs = {h: _fan_and_nl(engine, scen, h, tuned[h], setting.explicit)
            for h in FIGURE_STEPS if h in tuned}
    name = setting.name
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 5.5))
    for axis in (a, b):
        draw_fan_map(axis, engine, annotate=axis is a)
        axis.plot(nr_run[0], nr_run[1], "k--", lw=1.2, label="CLM_NR 25 ms")
        for h, r in untuned.items():
            axis.plot(r[0], r[1], lw=1.2, label=f"ImV {h * 1e3:g} ms untuned")
    b.set_xlim(min(r[0].min() for r in untuned.values()) - 1, nr_run[0].max() + 1)
    b.set_ylim(min(r[1].min() for r in untuned.values()) - 0.05, nr_run[1].max() + 0.05)
    a.legend(fontsize=8, loc="lower right")
    a.set_title(f"E4 fan co-operating lines, {name} setting, reference volumes (cf. Fig. 5a)")
    b.set_title("zoom")
    fig.tight_layout()
    files = [os.path.join(outdir, f"fig5_e4_steps_untuned_{name}.png")]
    write_png(fig, files[-1])
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    draw_fan_map(axes[0], engine)
    for h, r in runs.items():
        axes[0].plot(r[0], r[1], lw=1.2, label=f"ImV {h * 1e3:g} ms tuned")
    axes[0].legend(fontsize=8, loc="lower right")
    axes[0].set_title(f"E4 fan co-operating lines, {name} setting, tuned (cf. Fig. 13)")
    for h in FIGURE_STEPS:
        axes[1].plot(untuned[h][2], untuned[h][3], lw=1.0, ls="--",
                     label=f"{h * 1e3:g} ms untuned")
        if h in runs:
            axes[1].plot(runs[h][2], runs[h][3], lw=1.2, label=f"{h * 1e3:g} ms tuned")
    axes[1].set_xlim(0.8, 4.0)
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("nL (rpm)")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    axes[1].set_title(f"nL before and after tuning, {name} setting (cf. Fig. 14)")
    fig.tight_layout()
    files.append(os.path.join(outdir, f"fig13_14_e4_tuned_{name}.png"))
    write_png(fig, files[-1])
    return files


def e4_markdown(e4r):
    """The report's E4 section: one table per setting, then the figures."""
    lines = ["", "## E4 adaptive virtual volumes (paper Table 3, Figs. 5a, 13, 14)", "",
             "Two settings (MODEL.md, adaptive virtual volumes). Lags: time to 50 % of the "
             "speed change minus the setting's 1 ms benchmark's, ms (+ = later). The objective "
             "is what the swarm maximised: J (Eq. 20) less the setting's weights on the lags "
             "and on the nL + nH RMSE against CLM_NR at 1 ms."]
    for name, rep in ((s.name, e4r[s.name]) for s in (PROJECT, PAPER)):
        lines += ["", f"### {name.capitalize()} setting", ""]
        if not rep.get("available"):
            lines.append(rep.get("note", "not available"))
            continue
        lines += [f"Volumes by {rep['update']}; benchmark: CLM_ImV at 1 ms with "
                  f"{rep['reference']}; objective J less {rep['lag_weight']:g} per ms of lag "
                  f"and {rep['nr_weight']:g} per % of RMSE against NR.", "",
                  "| step ms | volumes II III V m^3 | J untuned | J tuned | J rerun | paper J | "
                  "objective untuned | tuned | nL lag untuned | tuned | nH lag untuned | "
                  "tuned |", "| --- " * 12 + "|"]
        for r in rep["rows"]:
            cells = [f"{r['step_s'] * 1e3:g}", " ".join(f"{v:.4g}" for v in r["volumes_m3"])]
            cells += [_f(r.get(k), 6) for k in ("J_untuned", "J_tuned", "J_rerun")]
            cells.append(f"{PAPER_J[round(r['step_s'], 6)]:.4f}"
                         if round(r["step_s"], 6) in PAPER_J else "")
            cells += [_f(r.get(k), 6) for k in ("objective_untuned", "objective_tuned")]
            cells += [_f(r.get(k), 2, "+") for k in ("lag_nl_ms_untuned", "lag_nl_ms_tuned",
                                                      "lag_nh_ms_untuned", "lag_nh_ms_tuned")]
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def _f(x, digits, sign=""):
    return "" if x is None else f"{x:{sign}.{digits}f}"
