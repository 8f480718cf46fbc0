"""An FMU host for test_fmu and scripts/bench_fmu.py: fmpy simulates an FMU in this process.

``python fmu_host.py FMU OUT.json [--step H] [--stop S] [--scenario FILE]
[--start NAME=VALUE ...] [--input NAME=V0[,T:V]...] [--repeats N]`` writes one JSON object: the
outputs at every communication point (``result``: name -> list), the FMU's log lines (``log``:
[status, text]), the error fmpy raised (``error``, "" if none) and the wall time of each
simulation (``wall_s``). With ``--scenario`` the scenario's numeric command tables are the
input signals (their points, linear between them as fmpy applies them at each communication
point); with ``--input`` one input stepped at the times given. The process ends with ``os._exit`` once the file is written (see the README's FMU
limits: pythonfmu's library may abort a host at its exit).
"""
import argparse
import json
import os
import sys
import time

import numpy as np
from fmpy import simulate_fmu

from vce_ros.engine.definition import load_engine
from vce_ros.engine.scenario import Scenario


def scenario_signals(path):
    """The fmpy input array of a scenario's numeric tables (a common time grid of their points)."""
    scen = Scenario.load(path, load_engine())
    names = sorted(scen.tables)
    times = np.unique(np.concatenate([scen.tables[n][:, 0] for n in names]))
    rows = [(t, *(scen.value(n, t) for n in names)) for t in times]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def stepped_signal(text):
    """The fmpy input array of ``NAME=V0[,T:V]...``: V0 from t = 0, then V from each T (s)."""
    name, _, spec = text.partition("=")
    first, *steps = spec.split(",")
    rows = [(0.0, float(first))]
    for step in steps:
        t, _, value = step.partition(":")
        rows += [(float(t), rows[-1][1]), (float(t), float(value))]
    return np.array(rows, dtype=[("time", float), (name, float)])


def start_values(pairs):
    """NAME=VALUE start values (numbers where they parse as one)."""
    out = {}
    for pair in pairs:
        name, _, text = pair.partition("=")
        try:
            out[name] = float(text)
        except ValueError:
            out[name] = text
    return out


def main(argv):
    """Simulate as asked and write the JSON file (module docstring)."""
    p = argparse.ArgumentParser()
    p.add_argument("fmu")
    p.add_argument("out")
    p.add_argument("--step", type=float, default=0.01)
    p.add_argument("--stop", type=float, default=None)
    p.add_argument("--scenario", default=None)
    p.add_argument("--start", nargs="*", default=[])
    p.add_argument("--input", default=None)
    p.add_argument("--repeats", type=int, default=1)
    args = p.parse_args(argv)
    signals = (scenario_signals(args.scenario) if args.scenario else
               stepped_signal(args.input) if args.input else None)
    log, walls, error, result = [], [], "", None

    def logger(_env, _name, status, _category, message):
        log.append([int(status), message.decode()])

    for _ in range(args.repeats):
        t0 = time.perf_counter()
        try:
            result = simulate_fmu(args.fmu, stop_time=args.stop, output_interval=args.step,
                                  input=signals, start_values=start_values(args.start),
                                  logger=logger, debug_logging=True)
        except Exception as exc:  # noqa: BLE001 - what the host got is the test's subject
            error = str(exc)
        walls.append(time.perf_counter() - t0)
    out = {"log": log, "error": error, "wall_s": walls,
           "result": None if result is None else {
               name: result[name].tolist() for name in result.dtype.names}}
    with open(args.out, "w") as fh:
        json.dump(out, fh)
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main(sys.argv[1:])
