"""``vce_sim``: offline work, no ROS graph (steady, run, bench, tune, compare, paper, ...).

Every subcommand prints a human summary, or with ``--json`` one JSON object on stdout (its
fields: ``docs/INTERFACE.md``). Exit code 0 when done, 1 when done but not converged or a
self-check failed, 2 on bad input (one line on stderr; with ``--json`` ``{"error": ...}``).
"""
import argparse
import json
import sys

import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError
from vce_ros.engine.resources import config_path, packaged_scenarios
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import (TRACE, bench, check_solver,
                                               mixer_deviation_pct, run_scenario, steady_record)
from vce_ros.engine.solvers.steady import COMMAND_INDEX, REHEAT_INDEX
from vce_ros.engine.vocabulary import DEFAULT_STEP, SOLVERS
from vce_ros.plant.node_cli import HelpFormatter
from vce_ros.plant.offline import DEVICES, devices_for
from vce_ros.plant.scenario_params import scenario_faults
from vce_ros.runs.runfile import recover, run_to_file
from vce_ros.tools.batch import add_batch_parser, run_batch_args, show_batch
from vce_ros.tools.batch_faults import run_with_devices
from vce_ros.tools.compare import compare, format_text, plot
from vce_ros.tools.condition_args import (add_condition_arguments, add_health_argument,
                                          conditions_from, health_engine, report_capped)
from vce_ros.tools.volume_args import resolve_volumes
from vce_ros.tools.linear_cli import add_linearize_parser, run_linearize, show_linearize
from vce_ros.tools.paper import run_paper
from vce_ros.tools.tune_cli import add_tune_parser, run_tune


DESCRIPTION = ("Offline work with the engine model, no ROS graph: steady operating points, "
               "scenario runs and run files, benchmarks, volume tuning, run-file comparison, "
               "the paper report and linear models. A human summary, or one JSON object with "
               "--json.")
STEADY_META = ("solver", "converged", "residual", "reason", "settle_time_s", "inputs")


def steady_inputs(args, cond):
    """The inputs a steady solve was asked for (defaults filled in), SI units in the keys."""
    return {"fuel_flow_kg_s": float(cond.u[COMMAND_INDEX["fuel_flow"]]),
            "nozzle_area_m2": float(cond.u[COMMAND_INDEX["nozzle_area"]]),
            "lpt_guide_area_m2": float(cond.u[COMMAND_INDEX["lpt_guide_area"]]),
            "mode": cond.mode, "altitude_m": args.altitude, "mach": args.mach,
            "isa_deviation_k": args.isa_deviation,
            "afterburner_fuel_flow_kg_s": float(cond.u[REHEAT_INDEX["afterburner_fuel_flow"]]),
            "nozzle_exit_ratio": float(cond.u[REHEAT_INDEX["nozzle_exit_ratio"]])}


def not_converged(rec):
    """A steady result that did not converge: the inputs asked for and no operating point.

    Every operating-point field is null except ``fuel_flow_kg_s`` (the fuel flow asked
    for); the solver's last iterate (e.g. a fuel-continuation stage) is kept apart in
    ``last_iterate`` for diagnosis.
    """
    out = {k: (rec[k] if k in STEADY_META else None) for k in rec}
    out["fuel_flow_kg_s"] = rec["inputs"]["fuel_flow_kg_s"]
    out["last_iterate"] = {k: v for k, v in rec.items() if k != "inputs"}
    return out


def cmd_steady(args):
    """Steady operating point at the given commands."""
    engine = health_engine(load_engine(args.engine), args.health)
    cond = conditions_from(engine, args, args.fuel_flow)
    rec = steady_record(engine, args.solver, cond, args.step)
    report_capped("vce_sim steady", cond, rec["geometry"])
    rec["inputs"] = steady_inputs(args, cond)
    return rec if rec["converged"] else not_converged(rec)


def cmd_run(args):
    """Run a scenario file with a solver at a step."""
    check_solver(args.solver)
    args.volumes = resolve_volumes(args.volumes, args.solver, args.step, args.volumes_table)
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario, engine)
    scenario_faults(scen)  # refused as vce_scenario refuses it
    faults = list(scen.fault_lines) + list(args.fault or [])
    devices = devices_for(args.devices, faults)
    info = sensed = None
    if args.out:
        stations = args.stations.split(",") if args.stations else None
        result = run_to_file(
            engine, scen, args.out, args.solver, args.step, args.volumes, args.publish_rate,
            **({"stations": stations} if stations else {}), devices=devices,
            devices_file=args.devices_file, faults=faults)
        info = result.info
    elif devices != "none":
        result = run_with_devices(engine, scen, args.solver, args.step, args.volumes, devices,
                                  faults, args.devices_file)
        sensed = result.sensed
    else:
        result = run_scenario(engine, scen, args.solver, args.step, args.volumes)
    rows, final, failures = result.rows, result.final, result.failed_steps
    step = DEFAULT_STEP[args.solver] if args.step is None else args.step
    out = {"solver": args.solver, "scenario": scen.name, "step_s": step,
           "steps": int(len(rows)), "wall_s": result.wall_s,
           "step_us_median": result.step_us, "failed_steps": failures, "ok": failures == 0,
           "first_failure": final.get("first_failure", ""), "final": final,
           "mixer_ps_deviation_max_pct": mixer_deviation_pct(rows), "devices": devices,
           "faults": faults}
    if sensed is not None:
        out["sensed"] = sensed
    if args.csv:
        np.savetxt(args.csv, rows, delimiter=",", header=",".join(TRACE), comments="")
        out["csv"] = args.csv
    if info is not None:
        out["out"] = info
    return out


def cmd_bench(args):
    """Median time of one model step on the E2 transient, per solver."""
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario or config_path("scenarios", "e2_fuel_cut.yaml"), engine)
    out = {"scenario": scen.name}
    for solver in ("nr", "conventional", "improved"):
        step = DEFAULT_STEP[solver]
        out[solver] = {"step_us": bench(engine, scen, solver, step, args.repeats),
                       "step_s": step}
    return out


def cmd_tune(args):
    """PSO tuning of the virtual volumes for one step (vce_ros.engine.tuning.adaptive)."""
    return run_tune(args)


def cmd_compare(args):
    """Compare two run files (vce_ros.tools.compare): per-signal RMSE, mixer ratios, lines, J."""
    out, run_a, run_b = compare(args.a, args.b, args.settled_s, args.state_time)
    if args.plots:
        out["plots"] = plot(run_a, run_b, args.plots)
    return out


def cmd_recover(args):
    """Rewrite a (killed or damaged) run file whole (vce_ros.runs.runfile.recover)."""
    return recover(args.file, args.out)


def cmd_paper(args):
    """Rerun the paper's experiments E1-E6 (vce_ros.tools.paper) and write the report."""
    return run_paper(args.outdir, args.quick, args.engine)


def _table(rec):
    keys = ("nl_rpm", "nh_rpm", "thrust_n", "sfc_kg_per_n_h", "w2_kg_s", "fuel_flow_kg_s")
    return "\n".join(f"{k:>18}: {rec[k]:.6g}" for k in keys)


def _inputs_text(inputs):
    reheat = inputs.get("afterburner_fuel_flow_kg_s", 0.0) > 0.0 or inputs.get(
        "nozzle_exit_ratio", 1.0) != 1.0
    return (f"fuel flow {inputs['fuel_flow_kg_s']:g} kg/s, A8 {inputs['nozzle_area_m2']:.6g} "
            f"m^2, ALT {inputs['lpt_guide_area_m2']:.6g} m^2, {inputs['mode']}, altitude "
            f"{inputs['altitude_m']:g} m, Mach {inputs['mach']:g}, ISA "
            f"{inputs['isa_deviation_k']:+g} K" + (
                f", afterburner fuel {inputs['afterburner_fuel_flow_kg_s']:g} kg/s, A9/A8 "
                f"{inputs['nozzle_exit_ratio']:g}" if reheat else ""))


def show_steady(out):
    """Human summary of ``steady``."""
    if not out["converged"]:
        last = out["last_iterate"]
        print(f"NOT CONVERGED: {out['reason'] or 'no steady state'} "
              f"(residual {out['residual']:.2e})")
        print(f"asked for: {_inputs_text(out['inputs'])}")
        print(f"no operating point; the solver stopped at fuel flow "
              f"{last['fuel_flow_kg_s']:.6g} kg/s (--json: last_iterate)")
        return
    print(f"converged (residual {out['residual']:.2e}) at {_inputs_text(out['inputs'])}")
    print(_table(out))
    print(f"{'Tt4_k':>18}: {out['stations']['4']['tt_k']:.6g}")


def show_run(out):
    """Human summary of ``run``."""
    print(f"{out['scenario']}: {out['steps']} steps of {out['step_s']} s with "
          f"{out['solver']}, {out['wall_s']:.3f} s wall, {out['failed_steps']} failed")
    if out["first_failure"]:
        print(f"first failure: {out['first_failure']}")
    print(_table(out["final"]))
    m = out["mixer_ps_deviation_max_pct"]
    print(f"mixer Ps ratio change: front {m['front']:.4g} %, rear {m['rear']:.4g} %")
    if out["devices"] != "none":
        print(f"devices {out['devices']}, faults: " + ("; ".join(out["faults"]) or "none"))
    if "out" in out:
        print(f"run file {out['out']['path']}: {out['out']['messages']} messages, "
              f"{out['out']['bytes'] / 1e6:.2f} MB")


def show_bench(out):
    """Human summary of ``bench``."""
    print(f"median time of one model step on {out['scenario']}:")
    for solver in ("nr", "conventional", "improved"):
        r = out[solver]
        print(f"{solver:>14}: {r['step_us']:.1f} us (step {r['step_s'] * 1e3:g} ms)")


def show_tune(out):
    """Human summary of ``tune``."""
    vols = ", ".join(f"{k} {v:.4g}" for k, v in out["volumes_m3"].items())
    print(f"step {out['step_s'] * 1e3:g} ms on {out['scenario']}: J {out['J_untuned']:.6f} "
          f"untuned -> {out['J_tuned']:.6f} tuned ({out['evaluations']} runs, "
          f"{out['wall_s']:.1f} s)")
    print(f"tuned volumes (m^3): {vols}")
    for tag in ("untuned", "tuned"):
        if f"lag_nl_ms_{tag}" in out:
            print(f"speed lag against the benchmark, {tag}: nL {out[f'lag_nl_ms_{tag}']:+.2f} "
                  f"ms, nH {out[f'lag_nh_ms_{tag}']:+.2f} ms")
        if f"nr_rmse_pct_{tag}" in out:
            print(f"nL + nH RMSE against NR at 1 ms, {tag}: {out[f'nr_rmse_pct_{tag}']:.4g} %")


def show_compare(out):
    """Human summary of ``compare``."""
    print(format_text(out))


def show_recover(out):
    """Human summary of ``recover``."""
    print(f"recovered {out['path']} -> {out['out']}: {out['messages']} messages on "
          f"{out['channels']} channels, {out['duration_s']:.3f} s of log time, "
          f"{out['damaged_chunks']} damaged chunks skipped")
    for text in out["damage"]:
        print(f"  {text}")
    for count, what, names in (
            (out["unknown_type_messages"], "of types not installed here", out["unknown_types"]),
            (out["undecodable_messages"], "whose payload does not decode as its type",
             out["undecodable_topics"])):
        if count:
            print(f"kept {count} messages {what}: "
                  + ", ".join(f"{k} ({n})" for k, n in names.items()))


def show_paper(out):
    """Human summary of ``paper``."""
    for text, c in out["checks"].items():
        print(f"{'PASS' if c['ok'] else 'FAIL'}: {text} (got {c['value']:.3g})")
    print(f"report: {out['report']} ({out['wall_s']:.1f} s)")


def _subcommand(sub, name, text, func, show):
    q = sub.add_parser(name, help=text, description=text)
    q.set_defaults(func=func, show=show)
    return q


def _steady_parser(sub):
    s = _subcommand(sub, "steady", "steady operating point at the given commands",
                    cmd_steady, show_steady)
    s.add_argument("--solver", default="improved", choices=SOLVERS, help="engine model")
    s.add_argument("--step", type=float, default=None,
                   help="model step, s (volumetric solvers; default: the solver's)")
    s.add_argument("--fuel-flow", type=float, required=True, help="main fuel flow, kg/s")
    add_condition_arguments(s)
    add_health_argument(s)
    return s


def _run_parser(sub):
    r = _subcommand(sub, "run", "run a scenario file", cmd_run, show_run)
    r.add_argument("scenario", help="scenario YAML, or the name of a packaged one "
                   f"({', '.join(packaged_scenarios())})")
    r.add_argument("--solver", default="improved", choices=SOLVERS, help="engine model")
    r.add_argument("--step", type=float, default=None,
                   help="model step, s (default: the solver's: 0.001, nr 0.025)")
    r.add_argument("--csv", default=None,
                   help="write the time histories to this CSV file (default: none)")
    r.add_argument("--out", default=None,
                   help="write a run file (MCAP, the plant's layout) (default: none)")
    r.add_argument("--publish-rate", type=float, default=100.0,
                   help="messages per second per topic in --out, Hz")
    r.add_argument("--stations", default=None,
                   help="comma-separated published stations for --out (default: the plant's)")
    r.add_argument("--volumes", nargs="+", default=None, metavar="V",
                   help="virtual volumes: one size in m^3 per volume of the solver, "
                   "'adaptive' (tuned for the step, config/volumes_tuned.yaml) or "
                   "'reference' (default: the engine's reference volumes)")
    r.add_argument("--volumes-table", default=None, metavar="FILE",
                   help="tuned volumes table YAML for --volumes adaptive (default: the packaged "
                   "config/volumes_tuned.yaml)")
    r.add_argument("--devices", default=None, choices=DEVICES,
                   help="the plant's actuators and sensors around the model: modelled "
                   "(--devices-file), ideal (commands act at once, true values sensed) or none "
                   "(default: modelled when there are faults, else none)")
    r.add_argument("--devices-file", default="", metavar="FILE",
                   help="actuators and sensors YAML over the packaged config/devices.yaml "
                   "(default: the packaged file alone)")
    r.add_argument("--fault", action="append", default=None, metavar="LINE",
                   help="inject a fault 'KIND TARGET [VALUE] [start_s=T] [end_s=T]' (as the "
                   "plant's faults parameter), after the scenario's fault table; repeatable "
                   "(default: the scenario's fault table alone)")
    return r


def _compare_parser(sub):
    c = _subcommand(sub, "compare", "compare two run files (MCAP) on common model times",
                    cmd_compare, show_compare)
    c.add_argument("a", help="run file A (the reference)")
    c.add_argument("b", help="run file B")
    c.add_argument("--plots", default=None, metavar="DIR",
                   help="write PNG plots to DIR (default: no plots)")
    c.add_argument("--settled-s", type=float, default=1.0,
                   help="length of the final settled window, s")
    c.add_argument("--state-time", action="store_true",
                   help="move each file's outputs back by its model step (state time)")
    return c


def build_parser():
    """Argument parser of vce_sim."""
    return _parsers()[0]


def subcommands():
    """Subcommand name -> its argument parser (for help texts and the docs)."""
    return dict(_parsers()[1].choices)


def _parsers():
    p = argparse.ArgumentParser(prog="vce_sim", description=DESCRIPTION,
                                formatter_class=HelpFormatter)
    p.add_argument("--engine", default=None,
                   help="engine YAML (default: the packaged config/engine/vce_generic.yaml)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           parser_class=_SubParser)
    parsers = [_steady_parser(sub), _run_parser(sub)]
    b = _subcommand(sub, "bench", "median time per model step of each solver", cmd_bench,
                    show_bench)
    b.add_argument("--scenario", default=None,
                   help="scenario YAML (default: config/scenarios/e2_fuel_cut.yaml)")
    b.add_argument("--repeats", type=int, default=5, help="timed runs per solver")
    rc = _subcommand(sub, "recover", "rewrite a run file whole (a killed run's or a damaged "
                     "one): intact chunks kept, summary and footer written", cmd_recover,
                     show_recover)
    rc.add_argument("file", help="run file (MCAP)")
    rc.add_argument("out", nargs="?", default=None,
                    help="output file (default: FILE with .recovered before .mcap)")
    parsers += [b, _compare_parser(sub), rc]
    pp = _subcommand(sub, "paper", "rerun the paper's experiments E1-E6, write a report",
                     cmd_paper, show_paper)
    pp.add_argument("outdir", help="folder for report.md, report.json and the PNGs")
    pp.add_argument("--quick", action="store_true", help="reduced budget (CI, < 2 min)")
    parsers.append(pp)
    for q in parsers:
        q.add_argument("--json", action="store_true", help="print one JSON object")
    add_tune_parser(sub).set_defaults(func=cmd_tune, show=show_tune)
    add_batch_parser(sub).set_defaults(func=run_batch_args, show=show_batch)
    add_linearize_parser(sub).set_defaults(func=run_linearize, show=show_linearize)
    return p, sub


class _SubParser(argparse.ArgumentParser):
    """Subcommand parsers with vce_sim's help format (defaults and choices shown)."""

    def __init__(self, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(**kwargs)


def main(argv=None):
    """Entry point of the vce_sim console script."""
    args = build_parser().parse_args(argv)
    try:
        out = args.func(args)
    except (InputError, OSError) as exc:  # bad input; an output file that cannot be written
        if args.json:
            print(json.dumps({"error": str(exc)}))
        else:
            print(f"vce_sim: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out))
    else:
        args.show(out)
    return 0 if out.get("converged", True) and out.get("ok", True) else 1


if __name__ == "__main__":
    sys.exit(main())
