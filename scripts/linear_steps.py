#!/usr/bin/env python3
"""Figure of the linear models against the nonlinear ones: a 1 % fuel step at two trims.

Usage: linear_steps.py OUTDIR

At the design fuel flow and at 50 % of it: the nL and Fn changes over the first 2 s of the
NR rotor model (linear) against CLM_NR at 1 ms, and of the CLM_ImV rotor and volume model
(linear) against CLM_ImV at 0.1 ms, with linear - nonlinear below each panel. Writes
OUTDIR/fuel_steps.png (the README's figure is docs/linear/fuel_steps.png).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from vce_ros.engine.definition import load_engine  # noqa: E402
from vce_ros.engine.solvers.steady import Conditions  # noqa: E402
from vce_ros.engine.tuning import linear  # noqa: E402
from vce_ros.tools.plots import Panel, paired_figure  # noqa: E402

MODELS = (("nr", 0.001, "-", "--"), ("improved", 0.0001, "-", ":"))  # model, step, styles
SIGNALS = (("nl_rpm", "nL change (rpm)"), ("thrust_n", "Fn change (N)"))
STEP = ("fuel_flow_kg_s", 0.01, 2.0)  # input, relative size, duration s


def panels(engine, share):
    """The nL and Fn panels of one trim (``share`` of the design fuel flow)."""
    cond = Conditions(engine, share * engine.design_fuel_flow)
    runs = []
    for solver, step_s, style_nl, style_lin in MODELS:
        model = linear.linearize(engine, cond, solver)
        t, nonlinear = linear.nonlinear_step(engine, cond, *STEP, step_s, solver)
        runs.append((solver, step_s, t, nonlinear, linear.linear_step(model, *STEP[:2], t),
                     style_nl, style_lin))
    out = []
    for name, label in SIGNALS:
        curves = []
        for solver, step_s, t, nonlinear, lin, style_nl, style_lin in runs:
            curves += [(t, nonlinear[name], f"{solver} at {step_s * 1e3:g} ms", style_nl),
                       (t, lin[name], f"{solver} linear", style_lin)]
        t, nonlinear, lin = runs[0][2], runs[0][3][name], runs[0][4][name]
        out.append(Panel(f"{label}, {100 * share:.0f} % fuel", curves, (t, lin - nonlinear),
                         "nr linear - nonlinear"))
    return out


def main(argv=None):
    """Write OUTDIR/fuel_steps.png; returns 0."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("outdir", help="folder for fuel_steps.png")
    args = p.parse_args(argv)
    os.makedirs(args.outdir, exist_ok=True)
    engine = load_engine()
    path = paired_figure(panels(engine, 1.0) + panels(engine, 0.5), 2,
                         os.path.join(args.outdir, "fuel_steps.png"),
                         "Linear models against the nonlinear models: +1 % fuel flow at t = 0",
                         (12, 8), xlabel="time from the step (s)")
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
