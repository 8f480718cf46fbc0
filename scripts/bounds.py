#!/usr/bin/env python3
"""Peak memory of the largest inputs the limits accept (a benchmark, not a test).

Each case runs in a child process of its own; its peak resident memory is the child's
``ru_maxrss`` (``os.wait4``), over ``--repeats`` runs (the median and the largest are
reported, MB = 1e6 bytes). The inputs are made at the limits of ``docs/INTERFACE.md``
("Limits"), in a temporary folder:

- ``scenario_nr`` / ``scenario_improved``: the largest accepted scenario (3600 s, its tables
  filled with points up to the YAML text limit, every point a different value) run by
  ``vce_sim run`` with NR at 25 ms and with CLM_ImV at the step that makes the most steps a
  run takes (``MAX_RUN_STEPS``); ``scenario_out`` the same with the plant's modelled devices
  and its run file (``--out``, 100 Hz: about 0.4 GB on disk);
- ``yaml_worst``: a YAML file at the text limit made of the smallest items PyYAML builds a
  node for (``[0,0],`` ...), read by the shared loader (refused after parsing: over the table
  limit; memory is what the parse takes);
- ``play_table``: a ``~/play`` table of ``MAX_EVENTS`` commands parsed as the plant parses it,
  in a process that has loaded what a plant loads (rclpy, the engine, a model);
- ``study_cases``: a study of ``MAX_CASES`` cases loaded and checked (``Study.load``).

Prints one JSON object: per case the median and largest peak MB, the wall time, and
``ok`` (every peak at most ``LIMIT_MB``).

    .venv/bin/python scripts/bounds.py            # every case, 3 runs each
    .venv/bin/python scripts/bounds.py --cases play_table --repeats 1
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import MAX_YAML_TEXT
from vce_ros.engine.scenario import MAX_DURATION_S, MAX_TABLE_POINTS
from vce_ros.engine.solvers.simulation import MAX_RUN_STEPS
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.vocabulary import NUMERIC_COMMANDS
from vce_ros.runs.command_table import MAX_EVENTS
from vce_ros.tools.study import MAX_CASES

LIMIT_MB = 500.0
TABLES = NUMERIC_COMMANDS  # the largest scenario's tables

PLAY_TABLE = f"""
import sys
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
import vce_ros.nodes.plant_node  # what a plant process loads (rclpy, messages)
from vce_ros.runs.command_table import CommandTable
Simulation(load_engine(), "improved")
with open(sys.argv[1], encoding="utf-8") as fh:
    text = fh.read()  # as the plant receives it: one std_msgs/String
table = CommandTable.from_text(text)
assert sum(len(t) for t in table.times.values()) == {MAX_EVENTS}
"""

STUDY_CASES = """
import sys
from vce_ros.tools.study import Study
assert len(Study.load(sys.argv[1])) == int(sys.argv[2])
"""

YAML_WORST = """
import sys
from vce_ros.engine.inputs import InputError
from vce_ros.engine.scenario import Scenario
try:
    Scenario.load(sys.argv[1])
except InputError as exc:
    print(exc)
"""


def largest_scenario(folder: Path) -> Path:
    """The largest accepted scenario: 3600 s, its tables as long as the YAML limit allows."""
    limits = command_limits(load_engine())
    tables = {}
    per_point = len("[3599.123456, 1.234567], ")
    points = min(MAX_TABLE_POINTS, MAX_YAML_TEXT // per_point // len(TABLES) - 100)
    for name in TABLES:  # the middle half of each command's range, every point another value
        low, high, _ = limits[name]
        low, high = low + 0.25 * (high - low), high - 0.25 * (high - low)
        tables[name] = [[round(MAX_DURATION_S * i / (points - 1), 6),
                         round(low + (high - low) * ((i * 7919) % points) / points, 6)]
                        for i in range(points)]
    doc = {"name": "bounds_largest", "duration_s": MAX_DURATION_S, "commands": tables}
    path = folder / "largest.yaml"
    path.write_text(yaml.safe_dump(doc, default_flow_style=True, width=1 << 30))
    assert len(path.read_text()) <= MAX_YAML_TEXT
    return path


def worst_yaml(folder: Path) -> Path:
    """A YAML text at the limit made of the cheapest-to-write nodes PyYAML builds."""
    head, item = "commands: {fuel_flow: [", "[0,0],"
    n = (MAX_YAML_TEXT - len(head) - 3) // len(item)
    path = folder / "worst.yaml"
    path.write_text(head + item * n + "]}\n")
    return path


def play_table(folder: Path) -> Path:
    """A ``~/play`` table text of ``MAX_EVENTS`` commands (fuel flow and mode, 1 ms apart)."""
    def event(i):
        return (f'[{i * 1e-3!r},"fuel_flow",{1.0 + (i % 500) * 1e-3!r}]' if i % 2
                else f'[{i * 1e-3!r},"mode","double_bypass"]')
    path = folder / "play.json"
    with open(path, "w", encoding="utf-8") as fh:
        fh.write('{"name":"bounds","events":[')
        fh.write(",".join(event(i) for i in range(MAX_EVENTS)))
        fh.write("]}")
    return path


def big_study(folder: Path) -> Path:
    """A study of ``MAX_CASES`` cases (a grid of altitude x ISA deviation)."""
    side = int(round(MAX_CASES ** 0.5))
    doc = {"name": "bounds_study", "scenario": "e2_fuel_cut", "fixed": {"solver": "nr"},
           "grid": {"ambient.altitude_m": [float(i) for i in range(side)],
                    "ambient.isa_deviation_k": [i * 1e-3 for i in range(MAX_CASES // side)]}}
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(doc, default_flow_style=True, width=1 << 30))
    return path


def peak_mb(cmd: list[str]) -> tuple[float, float]:
    """(peak resident memory MB, wall s) of the command ``cmd`` run to its end."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}: "
                         f"{proc.stderr.read().decode()[-2000:]}")
    return usage.ru_maxrss * 1024 / 1e6, wall


def cases(folder: Path) -> dict[str, list[str]]:
    """Case name -> the command of its child process."""
    py, sim = sys.executable, [sys.executable, "-m", "vce_ros.tools.cli"]
    scenario = str(largest_scenario(folder))
    step = MAX_DURATION_S / MAX_RUN_STEPS
    return {"scenario_nr": [*sim, "run", scenario, "--solver", "nr"],
            "scenario_improved": [*sim, "run", scenario, "--solver", "improved",
                                  "--step", repr(step)],
            "scenario_out": [*sim, "run", scenario, "--solver", "improved", "--step",
                             repr(step), "--devices", "modelled", "--out",
                             str(folder / "largest.mcap"), "--overwrite"],
            "yaml_worst": [py, "-c", YAML_WORST, str(worst_yaml(folder))],
            "play_table": [py, "-c", PLAY_TABLE, str(play_table(folder))],
            "study_cases": [py, "-c", STUDY_CASES, str(big_study(folder)), str(MAX_CASES)]}


def main(argv=None) -> int:
    """Run the cases, print the JSON report; exit 1 when a peak is above ``LIMIT_MB``."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs of each case (1..20)")
    ap.add_argument("--cases", nargs="+", default=None, help="cases to run (default: all)")
    args = ap.parse_args(argv)
    if not 1 <= args.repeats <= 20:
        ap.error(f"--repeats {args.repeats}: allowed 1..20")
    out = {"limit_mb": LIMIT_MB, "repeats": args.repeats, "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        todo = cases(Path(tmp))
        for name in args.cases or todo:
            if name not in todo:
                ap.error(f"--cases {name}: unknown; allowed: {', '.join(todo)}")
            runs = [peak_mb(todo[name]) for _ in range(args.repeats)]
            peaks = [p for p, _ in runs]
            out["cases"][name] = {"peak_mb_median": round(statistics.median(peaks), 1),
                                  "peak_mb_max": round(max(peaks), 1),
                                  "wall_s_median": round(statistics.median(w for _, w in runs),
                                                         1)}
            print(f"{name}: {out['cases'][name]}", file=sys.stderr, flush=True)
    out["ok"] = all(c["peak_mb_max"] <= LIMIT_MB for c in out["cases"].values())
    print(json.dumps(out))
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
