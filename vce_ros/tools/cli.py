"""``vce_sim``: offline work, no ROS graph (steady, run, bench, tune, compare, paper, ...).

Every subcommand prints a human summary, or with ``--json`` one JSON object on stdout (its
fields: ``docs/INTERFACE.md``). Exit code 0 when done, 1 when done but not converged or a
self-check failed, 2 on bad input (one line on stderr; with ``--json`` ``{"error": ...}``).

Heavy libraries load only where they are used: ``main`` builds the arguments of the one
subcommand asked for (the others are a name and a help line), and each ``cmd_*`` imports
what it runs, so ``vce_sim --help`` loads no numba and ``vce_sim steady`` no python-control,
matplotlib, Dask or rclpy (``test/test_cli.py`` checks ``sys.modules``).
"""
import atexit
import importlib
import json
import os
import signal
import sys

from vce_ros.engine.inputs import InputError, check_number
from vce_ros.engine.output_files import (OVERWRITE_OPTION, check_output, open_output,
                                         output_dir)
from vce_ros.engine.resources import config_path, packaged_scenarios
from vce_ros.engine.vocabulary import DEFAULT_STEP, SOLVERS
from vce_ros.plant.node_cli import HelpFormatter, OneLineParser
from vce_ros.tools.summaries import (show_bench, show_compare, show_paper, show_recover,
                                     show_run, show_steady, show_tune, show_warmup)


DESCRIPTION = ("Offline work with the engine model, no ROS graph: steady operating points, "
               "scenario runs and run files, benchmarks, volume tuning, run-file comparison, "
               "the paper report and linear models. A human summary, or one JSON object with "
               "--json.")
WRITERS = ("run", "compare", "recover", "paper", "batch", "linearize")  # take --overwrite
OVERWRITE_HELP = ("replace output files that exist (without it an existing file, or a "
                  "folder with files, is refused; a symbolic link is refused either way)")
MAX_REPEATS = 1000  # timed runs of vce_sim bench, per solver
STEADY_META = ("solver", "converged", "residual", "reason", "settle_time_s", "inputs")


def steady_inputs(args, cond):
    """The inputs a steady solve was asked for (defaults filled in), SI units in the keys."""
    from vce_ros.engine.solvers.steady import COMMAND_INDEX, REHEAT_INDEX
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
    from vce_ros.engine.definition import load_engine
    from vce_ros.engine.solvers.simulation import steady_record
    from vce_ros.tools.condition_args import conditions_from, health_engine, report_capped
    engine = health_engine(load_engine(args.engine), args.health)
    cond = conditions_from(engine, args, args.fuel_flow)
    rec = steady_record(engine, args.solver, cond, args.step)
    report_capped("vce_sim steady", cond, rec["geometry"])
    rec["inputs"] = steady_inputs(args, cond)
    return rec if rec["converged"] else not_converged(rec)


def cmd_run(args):
    """Run a scenario file with a solver at a step."""
    import numpy as np

    from vce_ros.engine.definition import load_engine
    from vce_ros.engine.scenario import Scenario
    from vce_ros.engine.solvers.simulation import (TRACE, check_solver, mixer_deviation_pct,
                                                   run_scenario)
    from vce_ros.plant.offline import device_config, devices_for
    from vce_ros.plant.scenario_params import scenario_faults
    from vce_ros.runs.runfile import run_to_file
    from vce_ros.tools.batch_faults import run_with_devices
    from vce_ros.tools.volume_args import resolve_volumes
    check_solver(args.solver)
    args.volumes = resolve_volumes(args.volumes, args.solver, args.step, args.volumes_table)
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario, engine)
    scenario_faults(scen)  # refused as vce_scenario refuses it
    faults = list(scen.fault_lines) + list(args.fault or [])
    devices = devices_for(args.devices, faults)
    if args.devices_file and devices == "none":  # refused if bad all the same (a run with
        device_config("modelled", args.devices_file)  # devices reads it before it steps)
    if args.csv:  # refused before the run, not after it
        check_output(args.csv, "--csv", args.overwrite)
    info = sensed = None
    if args.out:
        stations = args.stations.split(",") if args.stations else None
        result = run_to_file(
            engine, scen, args.out, args.solver, args.step, args.volumes, args.publish_rate,
            **({"stations": stations} if stations else {}), devices=devices,
            devices_file=args.devices_file, faults=faults, overwrite=args.overwrite)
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
        with open_output(args.csv, "--csv", args.overwrite) as fh:
            np.savetxt(fh, rows, delimiter=",", header=",".join(TRACE), comments="")
        out["csv"] = args.csv
    if info is not None:
        out["out"] = info
    return out


def cmd_bench(args):
    """Median time of one model step on the E2 transient, per solver."""
    if not 1 <= args.repeats <= MAX_REPEATS:
        raise InputError(f"--repeats {args.repeats}: allowed 1..{MAX_REPEATS} timed runs")
    from vce_ros.engine.definition import load_engine
    from vce_ros.engine.scenario import Scenario
    from vce_ros.engine.solvers.simulation import bench
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario or config_path("scenarios", "e2_fuel_cut.yaml"), engine)
    out = {"scenario": scen.name}
    for solver in ("nr", "conventional", "improved"):
        step = DEFAULT_STEP[solver]
        out[solver] = {"step_us": bench(engine, scen, solver, step, args.repeats),
                       "step_s": step}
    return out


def cmd_compare(args):
    """Compare two run files (vce_ros.tools.compare): per-signal RMSE, mixer ratios, lines, J."""
    from vce_ros.tools.compare import compare, plot

    check_number("--settled-s", args.settled_s, 0.001, 1e6, "s")
    if args.plots:  # refused before the comparison, not after it
        output_dir(args.plots, "--plots", args.overwrite)
    out, run_a, run_b = compare(args.a, args.b, args.settled_s, args.state_time)
    if args.plots:
        out["plots"] = plot(run_a, run_b, args.plots, args.overwrite)
    return out


def cmd_recover(args):
    """Rewrite a (killed or damaged) run file whole (vce_ros.runs.runfile.recover)."""
    from vce_ros.runs.runfile import recover
    return recover(args.file, args.out, args.overwrite)


def cmd_paper(args):
    """Rerun the paper's experiments E1-E6 (vce_ros.tools.paper) and write the report."""
    from vce_ros.tools.paper import run_paper
    return run_paper(args.outdir, args.quick, args.engine, args.overwrite)


def _lazy(target):
    """A function ``module:name`` imported when first called (its module may be heavy)."""
    module, _, name = target.partition(":")

    def call(*args):
        return getattr(importlib.import_module(module), name)(*args)
    return call


def _steady_arguments(s):
    from vce_ros.tools.condition_args import add_condition_arguments, add_health_argument

    s.add_argument("--solver", default="improved", choices=SOLVERS, help="engine model")
    s.add_argument("--step", type=float, default=None,
                   help="model step of the volumetric settle, s (default: the largest the "
                   "solver settles robustly at, then its own; a steady state does not depend "
                   "on the step)")
    s.add_argument("--fuel-flow", type=float, required=True, help="main fuel flow, kg/s")
    add_condition_arguments(s)
    add_health_argument(s)


def _run_arguments(r):
    from vce_ros.plant.offline import DEVICES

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


def _bench_arguments(b):
    b.add_argument("--scenario", default=None,
                   help="scenario YAML (default: config/scenarios/e2_fuel_cut.yaml)")
    b.add_argument("--repeats", type=int, default=5, help="timed runs per solver")


def _recover_arguments(rc):
    rc.add_argument("file", help="run file (MCAP)")
    rc.add_argument("out", nargs="?", default=None,
                    help="output file (default: FILE with .recovered before .mcap)")


def _compare_arguments(c):
    c.add_argument("a", help="run file A (the reference)")
    c.add_argument("b", help="run file B")
    c.add_argument("--plots", default=None, metavar="DIR",
                   help="write PNG plots to DIR (default: no plots)")
    c.add_argument("--settled-s", type=float, default=1.0,
                   help="length of the final settled window, s")
    c.add_argument("--state-time", action="store_true",
                   help="move each file's outputs back by its model step (state time)")


def _paper_arguments(pp):
    pp.add_argument("outdir", help="folder for report.md, report.json and the PNGs")
    pp.add_argument("--quick", action="store_true", help="reduced budget (CI, < 2 min)")


# name -> (help, adds the arguments, runs it, prints its summary); the functions of other
# modules are named "module:function" and imported only when the subcommand is used
SUBCOMMANDS = {
    "steady": ("steady operating point at the given commands", _steady_arguments,
               cmd_steady, show_steady),
    "run": ("run a scenario file", _run_arguments, cmd_run, show_run),
    "bench": ("median time per model step of each solver", _bench_arguments, cmd_bench,
              show_bench),
    "compare": ("compare two run files (MCAP) on common model times", _compare_arguments,
                cmd_compare, show_compare),
    "recover": ("rewrite a run file whole (a killed run's or a damaged one): intact chunks "
                "kept, summary and footer written", _recover_arguments, cmd_recover,
                show_recover),
    "paper": ("rerun the paper's experiments E1-E6, write a report", _paper_arguments,
              cmd_paper, show_paper),
    "warmup": ("compile the numba kernels of every executable ahead (set-up does it; "
               "an installed package's first run otherwise compiles, about a minute)",
               "vce_ros.tools.warmup:add_warmup_arguments", "vce_ros.tools.warmup:cmd_warmup",
               show_warmup),
    "tune": ("PSO-tune the virtual volumes for a time step (E4)",
             "vce_ros.tools.tune_cli:add_tune_arguments", "vce_ros.tools.tune_cli:run_tune",
             show_tune),
    "batch": ("run a study (a grid or random sample of cases) into a table",
              "vce_ros.tools.batch:add_batch_arguments", "vce_ros.tools.batch:run_batch_args",
              "vce_ros.tools.batch:show_batch"),
    "linearize": ("linear model (A, B, C, D) at a trim point or over a fuel sweep, from the "
                  "model's own derivatives (central differences)",
                  "vce_ros.tools.linear_cli:add_linearize_arguments",
                  "vce_ros.tools.linear_cli:run_linearize",
                  "vce_ros.tools.linear_cli:show_linearize"),
    "fmu": ("build an FMI 2.0 co-simulation FMU of the engine (needs a Python with vce_ros "
            "on the host)", "vce_ros.tools.fmu:add_fmu_arguments", "vce_ros.tools.fmu:run_fmu",
            "vce_ros.tools.fmu:show_fmu"),
}


def _function(f):
    return _lazy(f) if isinstance(f, str) else f


def build_parser(only=None):
    """Argument parser of vce_sim (every subcommand's arguments by default).

    With ``only`` (a subcommand's name, or "" for none) the others get their name and help
    line alone, and nothing of theirs is imported.
    """
    return _parsers(only)[0]


def subcommands():
    """Subcommand name -> its argument parser (for help texts and the docs)."""
    return dict(_parsers()[1].choices)


def _parsers(only=None):
    p = OneLineParser(prog="vce_sim", description=DESCRIPTION, formatter_class=HelpFormatter)
    p.add_argument("--engine", default=None,
                   help="engine YAML (default: the packaged config/engine/vce_generic.yaml)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           parser_class=_SubParser)
    for name, (text, arguments, func, show) in SUBCOMMANDS.items():
        q = sub.add_parser(name, help=text, description=text)
        if only is None or name == only:
            _function(arguments)(q)
            if name in WRITERS:
                q.add_argument(OVERWRITE_OPTION, action="store_true", help=OVERWRITE_HELP)
            q.add_argument("--json", action="store_true", help="print one JSON object")
            q.set_defaults(func=_function(func), show=_function(show))
    return p, sub


def requested(argv):
    """The subcommand an argument list asks for ("" if none): the first word after --engine."""
    words = list(argv)
    while words and words[0].startswith("-"):
        words = words[2:] if words[0] == "--engine" else words[1:]
    return words[0] if words and words[0] in SUBCOMMANDS else ""


class _SubParser(OneLineParser):
    """Subcommand parsers with vce_sim's help format (defaults and choices shown)."""

    def __init__(self, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(**kwargs)


def main(argv=None):
    """Entry point of the vce_sim console script."""
    if argv is None:  # the console script: a closed pipe (vce_sim ... | head) ends it quietly
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser(requested(argv)).parse_args(argv)
    try:
        out = args.func(args)
    except KeyboardInterrupt:  # Ctrl-C: one line, the shell's code for SIGINT
        print("vce_sim: interrupted", file=sys.stderr)
        return 130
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


def console():
    """The vce_sim console script: ``main``, the exit handlers, then a prompt exit.

    The interpreter's own teardown (numba's and LLVM's objects, ~0.4 s) is skipped: what a
    run writes is closed by then, and ``atexit`` handlers (Dask, temporary files) still run.
    """
    code = main()
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    console()
