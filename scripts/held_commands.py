#!/usr/bin/env python3
"""The soak's command pattern offline: every command jumps at once, then is held.

Each segment sets every command to the low end, the high end or a uniform value of its
accepted range, and the mode at random, then holds them 0.5..5 s of model time (as
``scripts/soak.py`` sends them to the live plant). The model runs without ROS, so a failing
segment is found in seconds and can be replayed: the report gives, per failed segment, its
start time, the commands before and after, the failed steps and the first failure's text;
a failed segment ends the run (the plant would re-trim there), unless ``--go-on``. With
``--actuators`` the commands reach the engine through the live plant's default actuators
(``devices.actuators``, ``config/devices.yaml``: fuel metering valve lag and slew, A8 and ALT
slew limits), as they do in the plant; without, they act at once.

    python scripts/held_commands.py --seed 1 --model-s 600 [--actuators]
"""
import argparse
import json
import random

import numpy as np

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.solvers.flowpath import N_TRACE
from vce_ros.engine.vocabulary import MODES, NUMERIC_COMMANDS, SOLVERS
from vce_ros.devices.actuators import Actuators
from vce_ros.devices.device_set import load_config


def draw(rng, limits):
    """One command set: each value low end, high end or inside its range; a random mode."""
    commands = {}
    for name, (low, high, _) in limits.items():
        kind = rng.choice(("low", "high", "inside"))
        commands[name] = {"low": low, "high": high, "inside": rng.uniform(low, high)}[kind]
    commands["mode"] = rng.choice(tuple(MODES))
    return commands


def _plant_actuators(sim, limits):
    """The plant's default actuators, at the simulation's commands."""
    held = {name: float(sim.cond.u[i]) for i, name in enumerate(NUMERIC_COMMANDS)}
    return Actuators(load_config().actuators, held,
                     {name: limits[name][:2] for name in NUMERIC_COMMANDS})


def _advance(sim, actuators, n):
    """N steps, the commands through the actuators if any."""
    inputs = actuators.inputs(sim.cond.u, n, sim.step_s) if actuators else None
    if inputs is None:
        sim.advance(n)
    else:
        sim.run_inputs(inputs, np.zeros((n, N_TRACE)))


def run(engine, solver, step_s, seed, model_s, go_on, actuated=False):
    """Segments until ``model_s`` of model time (or the first failure); the report dict."""
    rng = random.Random(seed)
    limits = {name: value for name, value in command_limits(engine).items()
              if name in NUMERIC_COMMANDS}  # dry: the reheat commands are held at 0 and 1
    sim = Simulation(engine, solver, step_s)
    actuators = _plant_actuators(sim, limits) if actuated else None
    before, failed, segments = None, [], 0
    while sim.time_s < model_s and (go_on or not failed):
        commands = draw(rng, limits)
        for name, value in commands.items():
            if not (actuators and actuators.command(name, value)):
                sim.set_command(name, value)
        start_s, failures = sim.time_s, sim.failures
        _advance(sim, actuators, int(rng.uniform(0.5, 5.0) / step_s))
        segments += 1
        if sim.failures > failures:
            failed.append({"start_s": round(start_s, 6), "before": before, "commands": commands,
                           "failed_steps": sim.failures - failures, "reason": sim.reason()})
        before = commands
    return {"solver": solver, "step_s": step_s, "seed": seed, "actuators": actuated,
            "model_s": round(sim.time_s, 3), "segments": segments, "failed_segments": failed}


def main():
    """Parse the options, run, print the report as JSON."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--solver", choices=SOLVERS, default="improved")
    ap.add_argument("--step", type=float, default=0.001, help="model step, s")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model-s", type=float, default=600.0, help="model time to run, s")
    ap.add_argument("--go-on", action="store_true",
                    help="go on after a failed segment (from the last good state)")
    ap.add_argument("--actuators", action="store_true",
                    help="commands through the live plant's default actuators")
    args = ap.parse_args()
    print(json.dumps(run(load_engine(), args.solver, args.step, args.seed, args.model_s,
                         args.go_on, args.actuators), indent=1))


if __name__ == "__main__":
    main()
