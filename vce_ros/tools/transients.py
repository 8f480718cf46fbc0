"""Transient studies of the solvers: fidelity of CLM_ImV against CLM_NR, and a robustness grid.

* ``fidelity_scenarios(engine)``: E2, E3, E4, A8 steps +-15 %, ALT steps +-10 %, a mode
  switch each way, fuel steps to 30 % of design and to the minimum fuel flow (a step is a
  25 ms ramp, as the paper's E2 fuel "cut"; the robustness grid has true steps).
* ``fidelity_table(engine)``: each of those with CLM_ImV and CLM_NR at 1 ms, measured by
  ``engine.tuning.fidelity`` (t63, RMSE, settled RMSE, surge margins, W2 kinks).
* ``robustness_cases(engine)``: steps and ramps of every command to the ends of its range
  (and to intermediate values) from several trim points, in both modes, at every
  supported step of each solver, and a fuel step between every two of the fuel trims
  (``fuel_trims``: idle, ``FUEL_TRIM_FRACTIONS`` of design, the top of the range) in both
  modes; ``run_robustness`` counts failed steps and non-finite outputs, surge episodes,
  and the nL t63 at larger steps against the 1 ms run.
"""
import itertools
import os

import numpy as np

from vce_ros.engine.resources import SCENARIO_DIR
from vce_ros.engine.executor import Executor
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import TRACE
from vce_ros.engine.solvers.simulation import run_scenario
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.tuning.adaptive import adaptive_lookup, load_table
from vce_ros.engine.tuning.fidelity import (fidelity, first_change_time, meets_targets,
                                             ringing_steps, t63)

EVENT_TIME_S = 1.0
DURATION_S = 6.0
RAMP_S = 0.5
# the fuel trims of the robustness grid besides the ends of the range, x design fuel flow
FUEL_TRIM_FRACTIONS = (0.3, 0.45, 0.6, 0.75, 0.9, 1.0)
FAST_RAMP_S = 0.025  # a "step" of the fidelity study: a 25 ms ramp, as the paper's E2
STUDY_AREA = 0.15  # the studies move A8 and ALT by up to this fraction of design
RESOLVED_STEPS = 20  # a response is resolved by a step when its 1 ms t63 spans this many
SOLVER_STEPS = {"improved": (0.001, 0.002, 0.005, 0.01, 0.02, 0.025),
                "conventional": (0.001, 0.002),
                "nr": (0.001, 0.025)}


def _step_table(before, after, t=EVENT_TIME_S, ramp=0.0, end=DURATION_S):
    return [[0.0, before], [t, before], [t + ramp, after], [end, after]]


def event_scenario(name, engine, command, factor=None, value=None, ramp=0.0, fuel=None,
                   mode="double_bypass", duration=DURATION_S):
    """A scenario dict: a trim, then one command step or ramp at 1 s.

    The trim is at ``fuel`` (kg/s, default design) and ``mode``; the command steps (or
    ramps over ``ramp`` s) to ``value`` or to ``factor`` x its design value.
    """
    prm = engine.prm
    fuel = engine.design_fuel_flow if fuel is None else fuel
    design = {"fuel_flow": fuel, "nozzle_area": prm.a8_design,
              "lpt_guide_area": prm.alt_design}
    doc = {"name": name, "duration_s": duration, "mode": mode,
           "commands": {"fuel_flow": [[0.0, fuel], [duration, fuel]]}}
    if command == "mode":
        other = "single_bypass" if mode == "double_bypass" else "double_bypass"
        doc["commands"]["mode"] = [[EVENT_TIME_S, other]]
        return doc
    target = value if value is not None else factor * design[command]
    doc["commands"][command] = _step_table(design[command], target, ramp=ramp, end=duration)
    return doc


def fidelity_scenarios(engine):
    """(label, Scenario) pairs of the fidelity study."""
    files = [("E2", "e2_fuel_cut"), ("E3", "e3_fuel_ramp"), ("E4", "e4_deceleration")]
    out = [(label, Scenario.load(os.path.join(SCENARIO_DIR, f"{stem}.yaml")))
           for label, stem in files]
    wf_min = command_limits(engine)["fuel_flow"][0]
    events = [("A8 +15 %", "nozzle_area", 1.15, None, "double_bypass"),
              ("A8 -15 %", "nozzle_area", 0.85, None, "double_bypass"),
              ("ALT +10 %", "lpt_guide_area", 1.10, None, "double_bypass"),
              ("ALT -10 %", "lpt_guide_area", 0.90, None, "double_bypass"),
              ("mode to single", "mode", None, None, "double_bypass"),
              ("mode to double", "mode", None, None, "single_bypass"),
              ("fuel to 30 %", "fuel_flow", None, 0.3 * engine.design_fuel_flow,
               "double_bypass"),
              ("fuel to minimum", "fuel_flow", None, wf_min, "double_bypass")]
    for label, command, factor, value, mode in events:
        doc = event_scenario(label, engine, command, factor, value, ramp=FAST_RAMP_S,
                             mode=mode)
        out.append((label, Scenario(doc)))
    return out


def study_engine(engine):
    """The engine with the area limits widened to the studies' (A8 and ALT x 0.85..1.15).

    The plant accepts the engine file's limits, which hold a steady state at every fuel
    flow down to idle; at and near design fuel, where the fidelity study and the paper's
    E5 move the areas, the engine has steady states over this wider range.
    """
    lim = dict(engine.limits)
    for key in ("nozzle_area_of_design", "lpt_guide_area_of_design"):
        lim[key] = [min(lim[key][0], 1 - STUDY_AREA), max(lim[key][1], 1 + STUDY_AREA)]
    return engine._replace(limits=lim)


def fidelity_table(engine, step=0.001, volumes=None):
    """CLM_ImV against CLM_NR, both at ``step``, over ``fidelity_scenarios``: rows (dicts)."""
    table = []
    engine = study_engine(engine)
    for label, scen in fidelity_scenarios(engine):
        result = run_scenario(engine, scen, "nr", step)
        ref, ref_rec = result.rows, result.final
        result = run_scenario(engine, scen, "improved", step, volumes)
        rows, rec = result.rows, result.final
        fid = fidelity(rows, ref)
        fid.update(scenario=label, failed_steps=rec["failed_steps"],
                   failed_steps_ref=ref_rec["failed_steps"], missed=meets_targets(fid))
        table.append(fid)
    return table


def fuel_trims(engine):
    """The fuel flows (kg/s) of the robustness grid's trims, idle to the top of the range.

    The ends of the accepted fuel range and ``FUEL_TRIM_FRACTIONS`` of the design fuel flow.
    """
    low, high = command_limits(engine)["fuel_flow"][:2]
    return sorted({low, high, *(f * engine.design_fuel_flow for f in FUEL_TRIM_FRACTIONS)})


def _case_label(fuel, mode, command, value, ramp):
    return (f"{mode[:6]} {fuel:.3f} kg/s: {command} -> "
            f"{'switch' if value is None else f'{value:.4g}'}{' ramp' if ramp else ' step'}")


def _fuel_pairs(engine, trims):
    """(fuel, mode, value) of a fuel step from every fuel trim to every other, both modes.

    With given ``trims``, the pairs among their fuel flows in their modes.
    """
    if trims:
        levels, modes = sorted({f for f, _ in trims}), sorted({m for _, m in trims})
    else:
        levels, modes = fuel_trims(engine), ("double_bypass", "single_bypass")
    return [(a, mode, b) for mode in modes for a, b in itertools.permutations(levels, 2)]


def robustness_cases(engine, trims=None, steps=None, solvers=None):
    """Case dicts (solver, step_s, label, scenario doc) of the robustness grid.

    ``trims`` (fuel kg/s, mode) pairs: from each, every command steps and ramps to the ends
    of its range and to values between; and the fuel steps between every two trims
    (``_fuel_pairs``).
    """
    lim = command_limits(engine)
    wf_lo, wf_hi = lim["fuel_flow"][:2]
    wf_d = engine.design_fuel_flow
    given_trims = trims
    trims = trims or [(wf_lo, "double_bypass"), (0.6 * wf_d, "double_bypass"),
                      (wf_d, "double_bypass"), (wf_lo, "single_bypass"),
                      (0.6 * wf_d, "single_bypass"), (wf_d, "single_bypass")]
    prm = engine.prm
    targets = [("fuel_flow", v) for v in (wf_lo, 0.3 * wf_d, 0.75 * wf_d, wf_d, wf_hi)]
    targets += [("nozzle_area", v) for v in lim["nozzle_area"][:2]]
    targets += [("nozzle_area", prm.a8_design * f) for f in (0.9, 0.95)]
    targets += [("lpt_guide_area", v) for v in lim["lpt_guide_area"][:2]]
    targets += [("mode", None)]
    events = [(fuel, mode, command, value, ramp) for (fuel, mode), (command, value), ramp
              in itertools.product(trims, targets, (0.0, RAMP_S))
              if not (command == "mode" and ramp)]
    events += [(fuel, mode, "fuel_flow", value, 0.0)
               for fuel, mode, value in _fuel_pairs(engine, given_trims)]
    cases, labels = [], set()
    for fuel, mode, command, value, ramp in events:
        label = _case_label(fuel, mode, command, value, ramp)
        if label in labels:
            continue
        labels.add(label)
        doc = event_scenario(label, engine, command, value=value, ramp=ramp, fuel=fuel,
                             mode=mode, duration=4.0)
        for solver in solvers or SOLVER_STEPS:
            for step in steps or SOLVER_STEPS[solver]:
                cases.append({"solver": solver, "step_s": step, "label": label, "doc": doc})
    return cases


def run_case(engine, case, table=None):
    """One robustness case: dict with failures, non-finite count, surge steps, nL t63.

    CLM_ImV above 1 ms takes the tuned volumes of ``table`` (rows of ``load_table``; None
    reads the packaged table).
    """
    vols = None
    if case["solver"] == "improved" and case["step_s"] != 0.001:
        vols = adaptive_lookup(case["step_s"], table)[0]
    result = run_scenario(engine, Scenario(case["doc"]), case["solver"], case["step_s"],
                          vols)
    rows, rec = result.rows, result.final
    good = rows[:, TRACE.index("status")] == 0  # a failed step's row is not an output
    outputs = rows[good, 1:TRACE.index("status")]
    t_start = first_change_time(rows)
    margins = rows[:, [TRACE.index(k) for k in ("sm_fan", "sm_cdfs", "sm_hpc")]]
    return {"solver": case["solver"], "step_s": case["step_s"], "label": case["label"],
            "failed_steps": rec["failed_steps"], "first_failure": rec["first_failure"],
            "split_steps": rec["split_steps"], "ringing_steps": ringing_steps(rows[good]),
            "non_finite": int(np.count_nonzero(~np.isfinite(outputs))),
            "surge_steps": int(np.count_nonzero(np.any(margins < 0.0, axis=1))),
            "t63_nl_s": t63(rows, "nl_rpm", t_start)}


def _t63_deviations(results, keep):
    """Largest |t63 / t63(1 ms) - 1| of CLM_ImV's nL at 2, 5, 10 ms, per step.

    Over the cases ``keep(case, its 1 ms case)`` accepts, both free of failed steps.
    """
    ref = {r["label"]: r for r in results
           if r["solver"] == "improved" and r["step_s"] == 0.001 and not r["failed_steps"]}
    dev = {}
    for r in results:
        base = ref.get(r["label"])
        if r["solver"] == "improved" and r["step_s"] in (0.002, 0.005, 0.01) and base \
                and base["t63_nl_s"] and r["t63_nl_s"] is not None and not r["failed_steps"] \
                and keep(r, base):
            key = f"{r['step_s'] * 1e3:g} ms"
            dev[key] = max(dev.get(key, 0.0), abs(r["t63_nl_s"] / base["t63_nl_s"] - 1.0))
    return dev


def summarise_robustness(results):
    """Totals of a robustness run, and the nL t63 of CLM_ImV at 2, 5, 10 ms against 1 ms.

    The t63 comparison takes the cases that ran without a failed step at both steps; the
    ``_fuel`` figure only the fuel steps and ramps (nL moves a lot: t63 well defined), and
    ``_fuel_no_surge`` those of them that stay out of surge at both steps (a slam from idle
    to high fuel surges in every solver; its t63 is that of a surge episode); ``_resolved``
    every case whose 1 ms t63 spans at least ``RESOLVED_STEPS`` of the larger step (a
    response of a few steps lags by about one step at any volumes: the step's resolution).
    """
    def fuel(r, base):
        return "fuel_flow" in r["label"]

    def fuel_no_surge(r, base):
        return fuel(r, base) and not r["surge_steps"] and not base["surge_steps"]

    def resolved(r, base):
        return base["t63_nl_s"] >= RESOLVED_STEPS * r["step_s"]

    return {"cases": len(results),
            "cases_with_failed_steps": sum(1 for r in results if r["failed_steps"]),
            "failed_steps": sum(r["failed_steps"] for r in results),
            "cases_with_split_steps": sum(1 for r in results if r["split_steps"]),
            "split_steps": sum(r["split_steps"] for r in results),
            "non_finite_outputs": sum(r["non_finite"] for r in results),
            "cases_ringing": sum(1 for r in results if r["ringing_steps"]),
            "cases_with_surge": sum(1 for r in results if r["surge_steps"]),
            "t63_nl_max_dev_vs_1ms": _t63_deviations(results, lambda r, base: True),
            "t63_nl_max_dev_vs_1ms_fuel": _t63_deviations(results, fuel),
            "t63_nl_max_dev_vs_1ms_fuel_no_surge": _t63_deviations(results, fuel_no_surge),
            "t63_nl_max_dev_vs_1ms_resolved": _t63_deviations(results, resolved)}


def _robustness_task(task):
    """``run_case`` of task = (engine, case, tuned table): an executor's task."""
    return run_case(*task)


def run_robustness(engine, cases, workers=1, scheduler=None):
    """Run every case; returns (per-case results, summary).

    In this process (``workers`` 1), or on a local pool of ``workers`` processes or the
    Dask cluster at ``scheduler`` (``engine.executor``): the same results.
    """
    table = load_table()
    if workers == 1 and scheduler is None:
        results = [run_case(engine, c, table) for c in cases]
    else:
        with Executor(workers, scheduler) as ex:
            results = ex.map(_robustness_task, [(engine, c, table) for c in cases])
    return results, summarise_robustness(results)
