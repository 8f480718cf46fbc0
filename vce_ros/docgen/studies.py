"""The study sections: scenario and study files, batch columns, envelope, reheat, health, faults.

Kinds ``scenarios``, ``studies``, ``batch-columns``, ``dataset``, ``envelope``,
``envelope-reheat``, ``reheat``, ``health``, ``fault-ranges``.
"""
import fnmatch
import json
from pathlib import Path

import numpy as np

from vce_ros.devices import faults
from vce_ros.docgen.common import design_record, engine, g, root, table
from vce_ros.engine import reheat
from vce_ros.engine.health import HEALTH_KEYS, new_engine_health, with_health
from vce_ros.engine.resources import CONFIG_DIR
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.flowpath import TRACE_COLUMN, U_A9R, U_WFAB
from vce_ros.engine.solvers.simulation import run_scenario, steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.tools import batch
from vce_ros.tools.study import Study


def scenarios(_):
    """The packaged scenario files: name, duration and the first comment line."""
    rows = []
    for path in sorted(Path(CONFIG_DIR, "scenarios").glob("*.yaml")):
        scen = Scenario.load(str(path))
        first = path.read_text().splitlines()[0].lstrip("# ").strip()
        rows.append((f"`config/scenarios/{path.name}`", scen.name, f"{scen.duration:g} s",
                     first))
    return table(("file", "name", "duration", "what"), rows)


def studies(_):
    """The packaged study files: name, cases and the second comment line."""
    rows = []
    for path in sorted(Path(CONFIG_DIR, "studies").glob("*.yaml")):
        study = Study.load(str(path))
        what = path.read_text().splitlines()[1].lstrip("# ").strip()
        rows.append((f"`config/studies/{path.name}`", study.name, str(len(study)), what))
    return table(("file", "name", "cases", "what"), rows)


BATCH_COLUMNS = {  # column, or a glob of columns -> meaning
    "case": "case number (the study's order: sample point, then grid)",
    "scenario": "scenario file or packaged name", "solver": "solver",
    "step_s": "model step, s", "volumes": "`reference`, `adaptive` or the sizes, m^3",
    "altitude_m": "flight altitude, m", "mach": "flight Mach number",
    "isa_deviation_k": "ambient deviation from ISA, K",
    "health.*": "health deltas in use (relative, 0 = new engine)",
    "ok": "true when every step succeeded", "failed_steps": "failed model steps",
    "reason": "first failure, or why the case could not start ('' if none)",
    "final_*": "at the end of the run: nL, nH rpm, W2 kg/s, net thrust N, SFC kg/(N h), "
               "Tt4 K",
    "*_max*": "largest over the run: Tt4 K, nL, nH rpm",
    "sm_*_min": "smallest surge margin over the run (fraction): fan, CDFS, HPC",
    "devices": "devices around the model: `none`, `ideal` or `modelled` (the plant's)",
    "faults": "the fault lines injected, `; `-separated: the case's, then its scenario's",
    "sensed_final_*": "last sensed value (faults applied; NaN without devices): nL rpm, Tt4 K",
    "sensed_mean_*": "mean sensed value over the instants that have one: nL rpm, Tt4 K",
    "residual_*": "sensed - true at the same instant: last, mean and largest absolute (peak)",
    "sensed_missing_*": "share of the instants without a sensed value (a dropout), 0..1",
    "run_file": "the case's run file, relative to the table's folder ('' if not kept)",
}


def batch_columns(_):
    """The columns of a ``vce_sim batch`` table, checked against ``batch.COLUMNS``."""
    loose = [c for c in batch.COLUMNS if not any(fnmatch.fnmatch(c, k) for k in BATCH_COLUMNS)]
    if loose:
        raise KeyError(f"batch columns {loose} need a meaning in BATCH_COLUMNS of "
                       f"{__name__}")
    rows = [(", ".join(f"`{c}`" for c in batch.COLUMNS if fnmatch.fnmatch(c, k)), v)
            for k, v in BATCH_COLUMNS.items()]
    return table(("column", "meaning"), rows)


def dataset(_):
    """The degradation data set's figures, from docs/degradation/summary.json (its script's)."""
    d = json.loads((root() / "docs/degradation/summary.json").read_text())
    lo, mid, hi = d["life_cycles_min_median_max"]
    return (f"{d['engines']} engines (seed {d['seed']}), {d['rows']} cycles in all, lives "
            f"{lo} / {mid} / {hi} cycles (shortest / median / longest), "
            f"{len(d['conditions'])} flight conditions, {len(d['sensors'])} sensor channels "
            f"({', '.join(d['sensors'])}) with {100 * d['noise_relative']:g} % noise; failure "
            f"at an HPC efficiency delta of {100 * d['failure_hpc_efficiency_delta']:g} %.\n")


def envelope_figures(_):
    """The envelope grid's figures, from docs/envelope/summary.json (scripts/envelope.py's)."""
    d = json.loads((root() / "docs/envelope/summary.json").read_text())
    lo, hi = d["lapse_over_reference_cold"]
    sfc_lo, sfc_hi = d["sfc_range"]
    rows = [(f"{r['altitude_m'] / 1e3:g}", f"{r['mach']:g}", g(r["fuel_flow_kg_s"]),
             f"{r['tt4_k']:.0f}", f"{r['thrust_n'] / 1e3:.1f}", f"{r['lapse']:.3f}",
             f"{max(r['reference_lapse'], 0.0):.3f}", g(r["sfc_kg_per_n_h"]),
             f"{r['nl_pct']:.1f}", f"{max(r['difference'].values()):.1e}")
            for r in d["rows"] if r["mach"] in (0.0, 0.5, 1.0, 1.5, 2.0)]
    text = (f"{d['points']} steady states inside the envelope (altitude 0 ... "
            f"{d['altitude_max_m'] / 1e3:g} km, Mach to {d['mach_max']:g}, q "
            f"{d['q_min_pa'] / 1e3:g} ... {d['q_max_pa'] / 1e3:g} kPa), dry at the Tt4 "
            f"schedule (throttle ratio {d['throttle_ratio']:g}), in "
            f"{', '.join(d['solvers'])}: all converged: {d['all_converged']}; largest "
            f"relative difference from NR (thrust, SFC, nL, nH, W2) "
            f"{d['largest_difference']:.1e}; points off a map: {d['off_map_points']}. Thrust "
            f"lapse over Mattingly's military lapse where theta0 <= TR: {lo:.2f} ... {hi:.2f}; "
            f"SFC {sfc_lo:.3f} ... {sfc_hi:.3f} kg/(N h). Every point at Mach 0, 0.5, 1, 1.5 "
            "and 2:\n\n")
    return text + table(("altitude km", "Mach", "Wf kg/s", "Tt4 K", "Fn kN", "F/F_SLS",
                         "Mattingly", "SFC kg/(N h)", "nL %", "largest diff."), rows)


def envelope_reheat(_):
    """Max reheat over the envelope grid, from docs/envelope/summary.json."""
    d = json.loads((root() / "docs/envelope/summary.json").read_text())
    lo, hi = d["reheat_thrust_ratio"]
    rows = [(f"{r['altitude_m'] / 1e3:g}", f"{r['mach']:g}", g(x["afterburner_fuel_flow_kg_s"]),
             f"{x['nozzle_exit_ratio']:.3f}", f"{x['thrust_n'] / 1e3:.1f}",
             f"{x['thrust_ratio']:.3f}", g(x["sfc_kg_per_n_h"]),
             f"{max(x['difference'].values()):.1e}")
            for r in d["rows"] if r["mach"] in (0.0, 0.5, 1.0, 1.5, 2.0)
            for x in [r["reheat"]] if "error" not in x]
    text = (f"Max reheat (Tt7 at its limit, A9/A8 at full expansion, the dry point's main "
            f"fuel) at the {d['points']} points: {d['reheat_points']} lit, "
            f"{d['reheat_failed']} without a max-reheat point; all converged in "
            f"{', '.join(d['solvers'])}: {d['reheat_all_converged']}; largest relative "
            f"difference from NR {d['reheat_largest_difference']:.1e}; net thrust over the dry "
            f"point's {lo:.2f} ... {hi:.2f} (the ram drag is the same, so the ratio grows with "
            "Mach). Every point at Mach 0, 0.5, 1, 1.5 and 2:\n\n")
    return text + table(("altitude km", "Mach", "Wf,AB kg/s", "A9/A8", "Fn kN", "F/F_dry",
                         "SFC kg/(N h)", "largest diff."), rows)


def reheat_figures(_):
    """Sea-level static dry and reheat (NR) and the E7 reheat cycle in the three solvers."""
    e = engine()
    dry = design_record()
    points = [("max dry (design point)", dry, 0.0, 1.0)]
    for label, best in (("max reheat, convergent", False), ("max reheat, C-D", True)):
        cond = Conditions(e, e.design_fuel_flow)
        cond, rec = (reheat.max_reheat(e, cond) if best else reheat.trim_tt7(e, cond))
        points.append((label, rec, cond.u[U_WFAB], cond.u[U_A9R]))
    rows = [(label, g(r["afterburner_fuel_flow_kg_s"]), f"{ratio:.3f}",
             f"{r['tt7_k']:.0f}", g(r["nozzle_throat_m2"]), f"{r['thrust_n'] / 1e3:.2f}",
             f"{r['thrust_n'] / dry['thrust_n']:.3f}", g(r["sfc_kg_per_n_h"]),
             f"{r['gross_thrust_coefficient']:.4f}", g(r["pressure_ratios"]["fan"]))
            for label, r, _, ratio in points]
    out = table(("sea level static", "Wf,AB kg/s", "A9/A8", "Tt7 K", "A8 m^2", "Fn kN",
                 "F/F_dry", "SFC kg/(N h)", "Cfg", "PR fan"), rows)
    sc = Scenario.load("e7_reheat", e)
    i = TRACE_COLUMN
    cycle = []
    for solver in ("improved", "nr", "conventional"):
        result = run_scenario(e, sc, solver)
        trace, rec, failures = result.rows, result.final, result.failed_steps
        pr = trace[:, i["pr_fan"]]
        cycle.append((solver, str(failures), f"{100 * np.max(np.abs(pr / pr[0] - 1)):.2f}",
                      f"{np.min(trace[:, i['sm_fan']]):.3f}",
                      f"{np.max(trace[:, i['tt7_k']]):.0f}",
                      f"{np.max(trace[:, i['thrust_n']]) / 1e3:.2f}",
                      f"{abs(trace[-1, i['thrust_n']] / trace[0, i['thrust_n']] - 1):.1e}"))
    return out + "\n\nThe E7 reheat cycle (`config/scenarios/e7_reheat.yaml`, default " \
        "steps):\n\n" + table(("solver", "failed steps", "largest fan PR change %",
                                 "lowest fan SM", "peak Tt7 K", "peak Fn kN",
                                 "end thrust vs start"), cycle)


def health(_):
    """NR at design fuel: change of Tt4, nL, nH, W2, thrust and SFC per 2 % health delta."""
    e = engine()
    cond = Conditions(e, e.design_fuel_flow)
    new = design_record()
    rows = []
    for i, key in enumerate(HEALTH_KEYS):
        h = new_engine_health()
        h.flat[i] = -0.02
        rec = steady_record(with_health(e, h), "nr", cond)
        rows.append([f"`{key}` -2 %"] + [
            f"{100 * (get(rec) / get(new) - 1):+.2f}" for get in (
                lambda r: r["stations"]["4"]["tt_k"], lambda r: r["nl_rpm"],
                lambda r: r["nh_rpm"], lambda r: r["w2_kg_s"], lambda r: r["thrust_n"],
                lambda r: r["sfc_kg_per_n_h"])])
    return table(("delta", "Tt4 %", "nL %", "nH %", "W2 %", "Fn %", "SFC %"), rows)


def fault_ranges(_):
    """The values a fault line takes, by sensor kind (``vce_ros.devices.faults``)."""
    rows = [(f"`{kind}`", f"-{span:g}..{span:g} {faults.UNITS[kind]}",
             f"-{span:g}..{span:g} {faults.UNITS[kind]}/s", f"0..{span:g} {faults.UNITS[kind]}")
            for kind, span in faults.SPAN.items()]
    return table(("sensor kind", "bias B", "drift R", "stuck V"), rows) + (
        f"\n\n`slow F` on an actuator: F in {faults.SLOW_LOWEST:g}..1; `start_s`, `end_s`: "
        f"0..{faults.LATEST_S:g} s of model time, `end_s` after `start_s`.")
