"""``vce_sim linearize``: linear models of the engine at trim points (engine.tuning.linear)."""
import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.output_files import check_output
from vce_ros.engine.tuning import linear
from vce_ros.tools.condition_args import add_condition_arguments, conditions_from, report_capped

MAX_SWEEP = 1000  # fuel flows of a --sweep (one trim and linearisation each)
ONE_OF = "one of --fuel-flow, --thrust, --sweep is required"


def add_linearize_arguments(q):
    """Add the arguments of ``vce_sim linearize`` to its parser ``q``."""
    trim = q.add_mutually_exclusive_group(required=True)
    trim.add_argument("--fuel-flow", type=float, default=None,
                      help=f"trim at this main fuel flow, kg/s ({ONE_OF})")
    trim.add_argument("--thrust", type=float, default=None,
                      help=f"trim at the fuel flow giving this net thrust, N ({ONE_OF})")
    trim.add_argument("--sweep", default=None, metavar="F1,F2,...",
                      help=f"one model per fuel flow, comma-separated kg/s ({ONE_OF})")
    q.add_argument("--solver", default="nr", choices=linear.LINEAR_SOLVERS,
                   help="model linearised: nr, states nL and nH; improved, also Pt and Tt of "
                   "CLM_ImV's volumes II, III and V")
    add_condition_arguments(q)
    q.add_argument("--npz", default=None, metavar="FILE",
                   help="write the matrices to this .npz file (a sweep: stacked on a first "
                   "axis) (default: none)")


def sweep_fuel_flows(text):
    """The fuel flows (kg/s) of a --sweep text "F1,F2,..."; InputError unless numbers."""
    try:
        flows = [float(v) for v in text.split(",")]
    except ValueError:
        flows = []
    if not flows:
        raise InputError(f"sweep {shown(text)}: give fuel flows in kg/s separated by commas, "
                         "e.g. 0.8,1.2,1.588")
    if len(flows) > MAX_SWEEP:
        raise InputError(f"sweep of {len(flows)} fuel flows; at most {MAX_SWEEP} are allowed")
    return flows


def run_linearize(args):
    """Linear model(s) for the parsed arguments; returns the JSON-ready result."""
    if args.npz:  # refused before the work, not after it
        check_output(args.npz, "--npz", args.overwrite)
    engine = load_engine(args.engine)
    cond = conditions_from(engine, args, engine.design_fuel_flow)
    if args.sweep is not None:
        models = []
        for fuel in sweep_fuel_flows(args.sweep):
            cond.set("fuel_flow", fuel)
            models.append(linear.linearize(engine, cond, args.solver))
        out = {"solver": args.solver, "models": [m.to_json() for m in models]}
    else:
        if args.thrust is not None:
            linear.fuel_for_thrust(engine, cond, args.thrust)
        else:
            cond.set("fuel_flow", args.fuel_flow)
        models = [linear.linearize(engine, cond, args.solver)]
        out = {"solver": args.solver, "thrust_target_n": args.thrust, **models[0].to_json()}
    report_capped("vce_sim linearize", cond, models[0].trim["geometry"])  # fuel moves no cap
    if args.npz:
        linear.save_models_npz(args.npz, models, stacked=args.sweep is not None,
                               overwrite=args.overwrite)
        out["npz"] = args.npz
    return out


def _matrix_lines(name, matrix, rows, columns):
    head = f"{name:>10} " + " ".join(f"{c['name']:>18}" for c in columns)
    body = [f"{r['name']:>10} " + " ".join(f"{v:>18.6g}" for v in line)
            for r, line in zip(rows, matrix)]
    return [head] + body


def _eigen_text(model):
    return ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in model["eigenvalues"])


def _trim_text(model):
    u0, y0 = model["trim"]["u0"], model["trim"]["y0"]
    return (f"fuel flow {u0['fuel_flow_kg_s']:.6g} kg/s, A8 {u0['nozzle_area_m2']:.6g} m^2, "
            f"ALT {u0['lpt_guide_area_m2']:.6g} m^2, {model['trim']['mode']}: nL "
            f"{y0['nl_rpm']:.6g} rpm, nH {y0['nh_rpm']:.6g} rpm, Fn {y0['thrust_n']:.6g} N")


def show_linearize(out):
    """Human summary of ``linearize``: the matrices, or a table over the sweep."""
    if "models" in out:
        print(f"{'Wf kg/s':>9} {'nL rpm':>9} {'Fn N':>10} {'dnL/dWf rpm s/kg':>17} "
              f"{'dFn/dWf N s/kg':>15}  eigenvalues of A (1/s)")
        for m in out["models"]:
            y0, gain = m["trim"]["y0"], np.array(m["dc_gain"])
            print(f"{m['trim']['u0']['fuel_flow_kg_s']:>9.4f} {y0['nl_rpm']:>9.1f} "
                  f"{y0['thrust_n']:>10.1f} {gain[0, 0]:>17.1f} {gain[2, 0]:>15.1f}  "
                  f"{_eigen_text(m)}")
    else:
        print(f"trim ({out['solver']}): {_trim_text(out)}")
        print(f"eigenvalues of A (1/s): {_eigen_text(out)} "
              f"({'stable' if out['stable'] else 'NOT stable'})")
        for name, rows, cols in (("A", "states", "states"), ("B", "states", "inputs"),
                                 ("C", "outputs", "states"), ("D", "outputs", "inputs")):
            print("\n".join(_matrix_lines(name, out[name.lower()], out[rows], out[cols])))
    if "npz" in out:
        print(f"written: {out['npz']}")
