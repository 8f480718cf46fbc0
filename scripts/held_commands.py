#!/usr/bin/env python3
"""The soak's command pattern offline: every command jumps at once, then is held.

Each segment sets every command to the low end, the high end or a uniform value of its
accepted range, and the mode at random, then holds them 0.5..5 s of model time (as
``scripts/soak.py`` sends them to the live plant). The model runs without ROS, so a failing
segment is found in seconds and can be replayed: the report gives, per failed segment, its
start time, the commands before and after, the failed steps and the first failure's text;
a failed segment ends the run (the plant would re-trim there), unless ``--go-on``.

    python scripts/held_commands.py --seed 1 --model-s 600
"""
import argparse
import json
import random

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.vocabulary import MODES, SOLVERS


def draw(rng, limits):
    """One command set: each value low end, high end or inside its range; a random mode."""
    commands = {}
    for name, (low, high, _) in limits.items():
        kind = rng.choice(("low", "high", "inside"))
        commands[name] = {"low": low, "high": high, "inside": rng.uniform(low, high)}[kind]
    commands["mode"] = rng.choice(tuple(MODES))
    return commands


def run(engine, solver, step_s, seed, model_s, go_on):
    """Segments until ``model_s`` of model time (or the first failure); the report dict."""
    rng = random.Random(seed)
    limits = command_limits(engine)
    sim = Simulation(engine, solver, step_s)
    before, failed, segments = None, [], 0
    while sim.time_s < model_s and (go_on or not failed):
        commands = draw(rng, limits)
        for name, value in commands.items():
            sim.set_command(name, value)
        start_s, failures = sim.time_s, sim.failures
        sim.advance(int(rng.uniform(0.5, 5.0) / step_s))
        segments += 1
        if sim.failures > failures:
            failed.append({"start_s": round(start_s, 6), "before": before, "commands": commands,
                           "failed_steps": sim.failures - failures, "reason": sim.reason()})
        before = commands
    return {"solver": solver, "step_s": step_s, "seed": seed, "model_s": round(sim.time_s, 3),
            "segments": segments, "failed_segments": failed}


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
    args = ap.parse_args()
    print(json.dumps(run(load_engine(), args.solver, args.step, args.seed, args.model_s,
                         args.go_on), indent=1))


if __name__ == "__main__":
    main()
