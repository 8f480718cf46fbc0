"""``vce_sim``: offline work without a ROS graph (steady, run, bench); ``--json`` for scripts."""
import argparse
import json
import os
import sys

import numpy as np

from vce_ros.engine.definition import CONFIG_DIR, load_engine
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import (DEFAULT_STEP, TRACE, bench, check_solver,
                                               mixer_deviation_pct, run_scenario,
                                               solver_volume_labels, steady_record)
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.tuning.adaptive import adaptive_lookup
from vce_ros.runs.runfile import run_to_file
from vce_ros.tools.compare import compare, format_text, plot
from vce_ros.tools.paper import run_paper
from vce_ros.tools.tune_cli import add_tune_parser, run_tune


def cmd_steady(args):
    """Steady operating point at the given commands."""
    engine = load_engine(args.engine)
    cond = Conditions(engine, args.fuel_flow, args.nozzle_area, args.lpt_guide_area, args.mode,
                      args.altitude, args.mach, args.isa_deviation)
    return steady_record(engine, args.solver, cond, args.step)


def resolve_volumes(spec, solver, step):
    """Volumes (m^3) from a --volumes argument: None, 'reference', 'adaptive' or six numbers."""
    if not spec or spec == ["reference"] or solver == "nr":
        return None
    if spec == ["adaptive"]:
        return adaptive_lookup(DEFAULT_STEP[solver] if step is None else step)[0]
    try:
        return [float(v) for v in spec]
    except ValueError:
        raise ValueError(f"volumes {' '.join(spec)!r}: give the sizes in m^3 ("
                         f"{' '.join(solver_volume_labels(solver))}), 'adaptive' or "
                         "'reference'") from None


def cmd_run(args):
    """Run a scenario file with a solver at a step."""
    check_solver(args.solver)
    args.volumes = resolve_volumes(args.volumes, args.solver, args.step)
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario)
    info = None
    if args.out:
        stations = args.stations.split(",") if args.stations else None
        rows, final, wall, failures, step_us, info = run_to_file(
            engine, scen, args.out, args.solver, args.step, args.volumes, args.publish_rate,
            **({"stations": stations} if stations else {}))
    else:
        rows, final, wall, failures, step_us = run_scenario(engine, scen, args.solver,
                                                            args.step, args.volumes)
    step = DEFAULT_STEP[args.solver] if args.step is None else args.step
    out = {"solver": args.solver, "scenario": scen.name, "step_s": step,
           "steps": int(len(rows)), "wall_s": wall,
           "step_us_median": step_us, "failed_steps": failures, "ok": failures == 0,
           "first_failure": final.get("first_failure", ""), "final": final,
           "mixer_ps_deviation_max_pct": mixer_deviation_pct(rows)}
    if args.csv:
        np.savetxt(args.csv, rows, delimiter=",", header=",".join(TRACE), comments="")
        out["csv"] = args.csv
    if info is not None:
        out["out"] = info
    return out


def cmd_bench(args):
    """Median time of one model step on the E2 transient, per solver."""
    engine = load_engine(args.engine)
    scen = Scenario.load(args.scenario)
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
    for path in (args.a, args.b):
        if not os.path.isfile(path):
            raise ValueError(f"run file {path!r} not found")
    out, run_a, run_b = compare(args.a, args.b, args.settled_s, args.state_time)
    if args.plots:
        out["plots"] = plot(run_a, run_b, args.plots)
    return out


def cmd_paper(args):
    """Rerun the paper's experiments E1-E6 (vce_ros.tools.paper) and write the report."""
    return run_paper(args.outdir, args.quick, args.engine)


def _table(rec):
    keys = ("nl_rpm", "nh_rpm", "thrust_n", "sfc_kg_per_n_h", "w2_kg_s", "fuel_flow_kg_s")
    return "\n".join(f"{k:>18}: {rec[k]:.6g}" for k in keys)


def _print_human(name, out):
    if name == "steady":
        print(("converged" if out["converged"] else "NOT CONVERGED: " + out["reason"])
              + f" (residual {out['residual']:.2e})")
        print(_table(out))
        print(f"{'Tt4_k':>18}: {out['stations']['4']['tt_k']:.6g}")
    elif name == "run":
        print(f"{out['scenario']}: {out['steps']} steps of {out['step_s']} s with "
              f"{out['solver']}, {out['wall_s']:.3f} s wall, {out['failed_steps']} failed")
        print(_table(out["final"]))
        if "out" in out:
            print(f"run file {out['out']['path']}: {out['out']['messages']} messages, "
                  f"{out['out']['bytes'] / 1e6:.2f} MB")
    elif name == "compare":
        print(format_text(out))
    elif name == "paper":
        for text, c in out["checks"].items():
            print(f"{'PASS' if c['ok'] else 'FAIL'}: {text} (got {c['value']:.3g})")
        print(f"report: {out['report']} ({out['wall_s']:.1f} s)")
    else:
        print(json.dumps(out, indent=2))


def build_parser():
    """Argument parser of vce_sim."""
    p = argparse.ArgumentParser(prog="vce_sim", description=__doc__)
    p.add_argument("--engine", default=None, help="engine YAML (default: config/engine)")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("steady", help="steady operating point")
    s.add_argument("--solver", default="improved", help="improved, conventional or nr")
    s.add_argument("--step", type=float, default=None, help="s (volumetric solvers)")
    s.add_argument("--fuel-flow", type=float, required=True, help="kg/s")
    s.add_argument("--mode", default="double_bypass")
    s.add_argument("--nozzle-area", type=float, default=None, help="A8, m^2")
    s.add_argument("--lpt-guide-area", type=float, default=None, help="ALT, m^2")
    s.add_argument("--altitude", type=float, default=0.0, help="m")
    s.add_argument("--mach", type=float, default=0.0)
    s.add_argument("--isa-deviation", type=float, default=0.0, help="K")
    r = sub.add_parser("run", help="run a scenario file")
    r.add_argument("scenario")
    r.add_argument("--solver", default="improved", help="improved, conventional or nr")
    r.add_argument("--step", type=float, default=None, help="s")
    r.add_argument("--csv", default=None, help="write the time histories to this CSV file")
    r.add_argument("--out", default=None, help="write a run file (MCAP, the plant's layout)")
    r.add_argument("--publish-rate", type=float, default=100.0,
                   help="Hz, messages per second per topic in --out (default 100)")
    r.add_argument("--stations", default=None,
                   help="comma-separated published stations for --out (default: the plant's)")
    r.add_argument("--volumes", nargs="+", default=None, metavar="V",
                   help="virtual volumes: six sizes in m^3 (I_s I_d II III IV V), "
                   "'adaptive' (tuned for the step, config/volumes_tuned.yaml) or "
                   "'reference' (the engine's, default)")
    b = sub.add_parser("bench", help="time per model step")
    b.add_argument("--scenario", default=None)
    b.add_argument("--repeats", type=int, default=5)
    c = sub.add_parser("compare", help="compare two run files (MCAP)")
    c.add_argument("a", help="run file A (the reference)")
    c.add_argument("b", help="run file B (interpolated onto A's times)")
    c.add_argument("--plots", default=None, metavar="DIR", help="write PNG plots to DIR")
    c.add_argument("--settled-s", type=float, default=1.0,
                   help="length of the final settled window, s (default 1)")
    c.add_argument("--state-time", action="store_true",
                   help="move each file's outputs back by its model step (state time)")
    pp = sub.add_parser("paper", help="rerun the paper's experiments E1-E6, write a report")
    pp.add_argument("outdir", help="folder for report.md, report.json and the PNGs")
    pp.add_argument("--quick", action="store_true", help="reduced budget (CI, < 2 min)")
    for q in (s, r, b, c, pp):
        q.add_argument("--json", action="store_true", help="print one JSON object")
    add_tune_parser(sub)
    return p


def main(argv=None):
    """Entry point of the vce_sim console script."""
    args = build_parser().parse_args(argv)
    if args.command == "bench" and args.scenario is None:
        args.scenario = f"{CONFIG_DIR}/scenarios/e2_fuel_cut.yaml"
    handlers = {"steady": cmd_steady, "run": cmd_run, "bench": cmd_bench, "tune": cmd_tune,
                "compare": cmd_compare, "paper": cmd_paper}
    try:
        out = handlers[args.command](args)
    except (ValueError, OSError) as exc:  # bad values, missing or unreadable files
        if getattr(args, "json", False):
            print(json.dumps({"error": str(exc)}))
        else:
            print(f"vce_sim: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(out))
    else:
        _print_human(args.command, out)
    return 0 if out.get("converged", True) and out.get("ok", True) else 1


if __name__ == "__main__":
    sys.exit(main())
