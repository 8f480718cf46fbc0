#!/usr/bin/env python3
"""Where the suite's time goes, by test file: wall and CPU time, of the tests and their processes.

``.venv/bin/python scripts/suite_durations.py [--workers 4] [--json] [PYTEST ARGS ...]`` runs
``pytest test`` as ``scripts/test.sh`` does (pytest-xdist, one module per worker, one
OpenBLAS thread, localhost discovery), with this file as a pytest plugin and any further
pytest arguments (``-m "not ros"``, ``-k ...``; test files or folders instead of ``test``).
For each test file it gives:

- ``wall_s``: its tests' wall time summed over set-up, call and teardown (a module fixture
  counts in the first test that takes it);
- ``cpu_s``: the CPU time (user + system) the worker spent while they ran, and that of the
  processes they started and waited for (``RUSAGE_CHILDREN``: a process nobody waited for, or
  a grandchild its parent did not wait for, is not counted);
- ``worker_cpu_s``: the worker's own share of ``cpu_s`` (the tests' in-process work: their
  listeners, readers, fuzzing), the rest being their processes'.

Files are sorted by CPU time, with the totals and the run's own wall time. On two cores the
suite is CPU-bound: the CPU column is where a cut shows; the wall column shows which file a
worker ends on. Exit code: pytest's.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RECORDS_VARIABLE = "SUITE_DURATIONS_DIR"  # where each worker appends its tests' records


def _cpu_s():
    """(this process's CPU s, its waited-for children's CPU s)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Plugin hook: one JSON line per test (file, wall s, CPU s) into the records folder."""
    folder = os.environ.get(RECORDS_VARIABLE)
    t0, (own0, kids0) = time.monotonic(), _cpu_s()
    yield
    if folder:
        own1, kids1 = _cpu_s()
        record = {"file": item.nodeid.split("::")[0], "wall_s": time.monotonic() - t0,
                  "cpu_s": own1 - own0 + kids1 - kids0, "worker_cpu_s": own1 - own0}
        with open(Path(folder) / f"{os.getpid()}.jsonl", "a") as f:
            f.write(json.dumps(record) + "\n")


def by_file(folder):
    """{file: {"tests", "wall_s", "cpu_s", "worker_cpu_s"}} of ``folder``'s records, by CPU."""
    files = collections.defaultdict(lambda: {"tests": 0, "wall_s": 0.0, "cpu_s": 0.0,
                                             "worker_cpu_s": 0.0})
    for path in Path(folder).glob("*.jsonl"):
        for line in path.read_text().splitlines():
            record = json.loads(line)
            row = files[record["file"]]
            row["tests"] += 1
            row["wall_s"] += record["wall_s"]
            row["cpu_s"] += record["cpu_s"]
            row["worker_cpu_s"] += record["worker_cpu_s"]
    return dict(sorted(files.items(), key=lambda kv: -kv[1]["cpu_s"]))


def run_suite(workers, pytest_args, folder):
    """The exit code and wall time (s) of pytest running the suite with this plugin."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               **{RECORDS_VARIABLE: str(folder)})
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "scripts"),
                                                      env.get("PYTHONPATH")]))
    named = any(not a.startswith("-") and (ROOT / a.split("::")[0]).exists()
                for a in pytest_args)  # test files or folders given: those instead of test/
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "suite_durations", "-n", str(workers),
           "--dist", "loadfile", "--no-loadscope-reorder", *([] if named else ["test"]),
           *pytest_args]
    t0 = time.monotonic()
    code = subprocess.run(cmd, cwd=ROOT, env=env).returncode
    return code, time.monotonic() - t0


def main():
    """Run the suite, print the table (or JSON); pytest's exit code."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=4, help="pytest-xdist workers")
    p.add_argument("--json", action="store_true", help="one JSON object")
    opts, pytest_args = p.parse_known_args()
    if opts.workers < 1:
        p.error(f"--workers {opts.workers}: give 1 or more")
    with tempfile.TemporaryDirectory(prefix="suite_durations_") as folder:
        code, wall_s = run_suite(opts.workers, pytest_args, folder)
        files = by_file(folder)
    totals = {"tests": sum(r["tests"] for r in files.values()),
              "cpu_s": sum(r["cpu_s"] for r in files.values()),
              "worker_cpu_s": sum(r["worker_cpu_s"] for r in files.values()), "wall_s": wall_s,
              "pytest_exit_code": code}
    if opts.json:
        print(json.dumps({"files": files, "totals": totals}, indent=1))
    else:
        print(f"\n{'file':44s} {'tests':>5s} {'wall s':>8s} {'cpu s':>8s} {'worker':>8s}")
        for name, row in files.items():
            print(f"{name:44s} {row['tests']:5d} {row['wall_s']:8.1f} {row['cpu_s']:8.1f} "
                  f"{row['worker_cpu_s']:8.1f}")
        print(f"{'all':44s} {totals['tests']:5d} {wall_s:8.1f} {totals['cpu_s']:8.1f} "
              f"{totals['worker_cpu_s']:8.1f} (wall: the run's own)")
    return code


if __name__ == "__main__":
    sys.exit(main())
