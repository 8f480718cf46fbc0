"""The paper report's section on CLM_ImV itself: fidelity to NR, loop gain, robustness.

* the fidelity table of ``transients.fidelity_table`` (ImV and NR at 1 ms, with targets),
  and the same with every volume x ``SMALL_VOLUMES`` (what the volumes' size accounts for);
* the loop gain of the direct (substitution) form of the collaborative update at design,
  which is why the update is solved by Newton;
* the robustness grid of ``transients`` (reduced with ``quick``), counted per solver.
"""
import numpy as np

from vce_ros.engine.definition import reference_volumes
from vce_ros.engine.solvers import improved
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import kernel_model
from vce_ros.engine.tuning.fidelity import RMSE_SIGNALS
from vce_ros.engine.vocabulary import SOLVERS
from vce_ros.tools.transients import (RESOLVED_STEPS, fidelity_table, robustness_cases,
                                      run_robustness, summarise_robustness)

QUICK_STEPS = (0.001, 0.025)
SMALL_VOLUMES = 0.1  # the volume scale of the second fidelity table
T63_MEASURES = (("t63_nl_max_dev_vs_1ms_fuel", "fuel steps and ramps"),
                ("t63_nl_max_dev_vs_1ms_resolved",
                 f"cases whose 1 ms t63 spans {RESOLVED_STEPS} steps or more"),
                ("t63_nl_max_dev_vs_1ms", "every case"))


def direct_iteration_gain(engine, cond, x, st, ax, rel_step=1e-6):
    """Spectral radius of the direct (substitution) form of the collaborative update.

    The direct form sets each unknown to the value its back-solved mixer pressure implies,
    ``y <- G(y) = y / (1 + r(y))`` (open MSV: Pt21 from Pt13, Pt24 from Pt224, Pt5 from
    Pt6), with the volume states of ``x`` held. Its Jacobian's largest eigenvalue magnitude
    at the current solution is the loop gain: above 1 the substitution diverges.
    """
    model = kernel_model(engine, cond)
    y0 = x[improved.X.PT21:improved.X.PT5 + 1].copy()
    r = np.zeros(improved.N_LOOP)

    def g(y):
        improved.loop_residuals(model, cond.amb, cond.u, x.copy(), y,
                                st.copy(), ax.copy(), r)
        return y / (1.0 + r)

    g0 = g(y0)
    jac = np.empty((improved.N_LOOP, improved.N_LOOP))
    for j in range(improved.N_LOOP):
        yp = y0.copy()
        yp[j] *= 1.0 + rel_step
        jac[:, j] = (g(yp) - g0) / (y0[j] * rel_step)
    return float(np.max(np.abs(np.linalg.eigvals(jac))))


def loop_gain(engine):
    """Spectral radius of the direct form of the collaborative update at design."""
    sim = Simulation(engine, "improved", 0.001)
    return direct_iteration_gain(engine, sim.cond, sim.stepper.x, sim.st, sim.ax)


def robustness(engine, quick):
    """Robustness grid summaries: all cases, and per solver."""
    trims = None
    if quick:
        wf = engine.design_fuel_flow
        trims = [(wf, "double_bypass"), (0.6 * wf, "single_bypass")]
    cases = robustness_cases(engine, trims)
    if quick:
        cases = [c for c in cases if c["step_s"] in QUICK_STEPS]
    results, summary = run_robustness(engine, cases)
    summary["per_solver"] = {s: summarise_robustness([r for r in results if r["solver"] == s])
                             for s in SOLVERS}
    summary["failing_cases"] = [r for r in results if r["failed_steps"] or r["non_finite"]]
    return summary


def fidelity_section(engine, quick):
    """Everything the section reports (JSON-ready).

    ``table_small_volumes``: the same study with every volume x ``SMALL_VOLUMES``, which
    shows which misses of ``table`` come from the volumes' size (their physical lag).
    """
    small = reference_volumes(engine, improved.VOLUME_LABELS) * SMALL_VOLUMES
    return {"table": fidelity_table(engine), "loop_gain": loop_gain(engine),
            "small_volumes": SMALL_VOLUMES,
            "table_small_volumes": fidelity_table(engine, volumes=small),
            "robustness": robustness(engine, quick)}


def misses_lines(table):
    """Markdown list (lines) of the scenarios of a fidelity table that miss a target."""
    missed = [f"- {r['scenario']}: {'; '.join(r['missed'])}" for r in table if r["missed"]]
    return missed or ["- none"]


def _ms(v):
    return "-" if v is None else f"{1e3 * v:.0f}"


def fidelity_table_lines(table):
    """Markdown table (lines) of ``transients.fidelity_table`` rows, one per scenario."""
    lines = ["| scenario | t63 nL ImV / NR ms | t63 nH ImV / NR ms | largest RMSE % | "
             "largest settled | min fan SM ImV / NR | failed steps ImV / NR | missed |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in table:
        worst = max(r["rmse_pct"], key=r["rmse_pct"].get)
        worst_s = max(r["settled_rmse"], key=r["settled_rmse"].get)
        lines.append(
            f"| {r['scenario']} | {_ms(r['t63_s']['nl_rpm'])} / {_ms(r['t63_ref_s']['nl_rpm'])}"
            f" | {_ms(r['t63_s']['nh_rpm'])} / {_ms(r['t63_ref_s']['nh_rpm'])} | {worst} "
            f"{r['rmse_pct'][worst]:.3f} | {worst_s} {r['settled_rmse'][worst_s]:.1e} | "
            f"{r['min_sm']['sm_fan']:.3f} / {r['min_sm_ref']['sm_fan']:.3f} | "
            f"{r['failed_steps']} / {r['failed_steps_ref']} | "
            f"{'; '.join(r['missed']) or 'none'} |")
    return lines


def fidelity_markdown(sec):
    """Markdown lines of the section."""
    lines = ["", "## CLM_ImV against CLM_NR, 1 ms both (fidelity targets)", "",
             "A step is a 25 ms ramp, as the paper's E2. Targets: nL and nH t63 within 3 %; "
             "RMSE of " + ", ".join(RMSE_SIGNALS) + " <= 0.2 % (settled segments 1e-5); the "
             "smallest surge margins within 1 point of NR's; W2 no more kinked than NR's.", ""]
    lines += fidelity_table_lines(sec["table"])
    met = sum(1 for r in sec["table"] if not r["missed"])
    lines += ["", f"All targets met in {met} of {len(sec['table'])} scenarios.", ""]
    if "table_small_volumes" in sec:
        lines += [f"The same study with every volume x {sec['small_volumes']:g} (what the "
                  "volumes' size accounts for) misses:", ""]
        lines += misses_lines(sec["table_small_volumes"]) + [""]
    lines += [
              f"Loop gain of the direct (substitution) form of the collaborative update at "
              f"design: {sec['loop_gain']:.2f} (above 1: it diverges; the update is solved "
              "by a warm-started Newton iteration instead).", ""]
    rob = sec["robustness"]
    lines += [f"Robustness grid: {rob['cases']} cases (steps and ramps of every command to "
              "the ends of its range from several trims, fuel steps between every two fuel "
              "trims, both modes, every supported step).",
              "", "| solver | cases | cases with failed steps | failed steps | non-finite "
              "outputs | cases with surge | cases ringing |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    for s, v in rob["per_solver"].items():
        lines.append(f"| {s} | {v['cases']} | {v['cases_with_failed_steps']} | "
                     f"{v['failed_steps']} | {v['non_finite_outputs']} | "
                     f"{v['cases_with_surge']} | {v['cases_ringing']} |")
    lines += ["", "Ringing: W2 reversing twice running by over 0.5 kg/s a step "
              "(`fidelity.ringing_steps`)."]
    for key, what in T63_MEASURES:
        if rob[key]:
            lines += ["", f"CLM_ImV with the tuned volumes, largest nL t63 change against 1 ms "
                      f"({what}): " + ", ".join(f"{k} {100 * v:.1f} %"
                                                for k, v in rob[key].items()) + "."]
    worst = sorted(rob["failing_cases"], key=lambda r: -r["failed_steps"])[:8]
    if worst:
        lines += ["", "Cases with failed steps (largest first):", ""]
        lines += [f"- {r['solver']} {r['step_s'] * 1e3:g} ms, {r['label']}: "
                  f"{r['failed_steps']} steps" for r in worst]
    return lines


def paper_checks(sec):
    """Pass/fail checks of the section for the report's check list.

    The robustness grid is reported, not checked: its failing cases are listed instead.
    """
    return {"ImV E2 meets every fidelity target against NR": {
                "value": float(len(sec["table"][0]["missed"])),
                "ok": not sec["table"][0]["missed"]},
            "direct form of the collaborative update diverges (loop gain > 1)": {
                "value": sec["loop_gain"], "ok": bool(sec["loop_gain"] > 1.0)}}
