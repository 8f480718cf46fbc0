#!/usr/bin/env python3
"""Time a new user's first contact on fresh clones of this checkout (whole processes, medians).

For each of ``--clones`` fresh clones (``git clone`` of the repository's HEAD into a scratch
folder): ``./scripts/setup.sh && ./scripts/demo.sh`` the first time, then ``./scripts/demo.sh``
again; in the last clone ``vce_sim steady --fuel-flow 1.2 --json`` and ``vce_sim --help``
``--runs`` times each; with ``--suite`` also ``./scripts/test.sh`` (set-up included) and its
fast tier ``./scripts/test.sh -m "not ros"`` in each of ``--suite-runs`` fresh clones of their
own. Prints each figure's
runs and median (s), as JSON with ``--json``. Every command must exit 0: one that does not ends
the script with its output's tail, its whole output kept in a ``first_contact_*.log`` file in
the temporary folder, which the message names.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# what a new user's shell does not have: a developer's PYTHONDONTWRITEBYTECODE would make every
# command compile the clone's modules from source again
USER_UNSET = ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONDONTWRITEBYTECODE")


def timed(cmd, cwd):
    """Wall seconds of one shell command in ``cwd`` (SystemExit naming it unless exit 0)."""
    env = {k: v for k, v in os.environ.items() if k not in USER_UNSET}
    t0 = time.perf_counter()
    proc = subprocess.run(["bash", "-c", cmd], cwd=cwd, env=env, capture_output=True,
                          text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        fd, log = tempfile.mkstemp(prefix="first_contact_", suffix=".log")
        with os.fdopen(fd, "w") as f:  # kept: the scratch clones go, and a tail loses the cause
            f.write(f"$ {cmd}\n{proc.stdout}\n--- stderr ---\n{proc.stderr}")
        sys.exit(f"{cmd} in {cwd}: exit {proc.returncode} (whole output: {log})\n"
                 f"{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return wall


def clone(base):
    """A fresh clone of this repository's HEAD under ``base``."""
    dest = Path(tempfile.mkdtemp(dir=base)) / "c"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(dest)], check=True)
    return dest


def figures(args):
    """{figure: [wall s of each run]}."""
    out = {"setup_and_first_demo_s": [], "second_demo_s": [], "steady_json_s": [],
           "help_s": []}
    with tempfile.TemporaryDirectory() as base:
        for _ in range(args.clones):
            c = clone(base)
            out["setup_and_first_demo_s"].append(
                timed("./scripts/setup.sh && ./scripts/demo.sh", c))
            out["second_demo_s"].append(timed("./scripts/demo.sh", c))
        for _ in range(args.runs):
            out["steady_json_s"].append(timed(".venv/bin/vce_sim steady --fuel-flow 1.2 "
                                              "--json", c))
            out["help_s"].append(timed(".venv/bin/vce_sim --help", c))
        if args.suite:
            out["suite_with_setup_s"], out["fast_tier_s"] = [], []
            for _ in range(args.suite_runs):
                s = clone(base)
                out["suite_with_setup_s"].append(timed("./scripts/test.sh", s))
                out["fast_tier_s"].append(timed("./scripts/test.sh -m 'not ros'", s))
    return out


def main():
    """Run the timings; print them."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--clones", type=int, default=1, help="fresh clones for the demo figures")
    p.add_argument("--runs", type=int, default=5, help="runs of the short commands")
    p.add_argument("--suite", action="store_true", help="time the test suite and its fast tier")
    p.add_argument("--suite-runs", type=int, default=1,
                   help="fresh clones the suite is timed in (with --suite)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args()
    for name in ("clones", "runs", "suite_runs"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} {getattr(args, name)}: at least 1 is required")
    runs = figures(args)
    result = {k: {"runs": [round(v, 2) for v in vs], "median": round(statistics.median(vs), 2)}
              for k, vs in runs.items()}
    if args.json:
        print(json.dumps(result))
    else:
        for k, r in result.items():
            print(f"{k:>24}: median {r['median']:.2f} s  (runs {r['runs']})")


if __name__ == "__main__":
    main()
