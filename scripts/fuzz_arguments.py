#!/usr/bin/env python3
"""Fuzz every executable's command line: random options with hostile values, as processes.

    .venv/bin/python scripts/fuzz_arguments.py [--count 2000] [--seed 0] [--workers 2]

Each invocation runs one console script of the venv (``vce_sim`` with one of its
subcommands, ``vce_scenario``, ``vce_replay``, ``vce_plant``, ``vce_speed_controller``) with one
to four options drawn from what its ``--help`` lists (the nodes: ``-p NAME:=VALUE`` over
their declared parameters), each given a value from a table of hostile ones (nan, inf,
negative, huge, empty, unicode, a namespace that is not one, a path that escapes, a missing
file, a FIFO, a folder, an empty or binary file) or a plausible one, in a scratch folder. A
plant gets ``run_duration_s:=1`` and a sim clock first (the fuzzed values come after and
win), a player ``--wait-s 2``, so that a valid command line ends by itself; the speed
controller, which runs until stopped, gets ``NODE_TIMEOUT_S``.

Outcomes: ``ok`` (exit 0 or 1), ``refused`` (exit 2 with one line of output: on stderr, or
the ``{"error": ...}`` object of ``--json``), ``interrupted`` (still
running at ``--timeout-s``, ended by SIGINT with exit 0, or 130 from ``vce_sim``: a long
valid run, not a hang), and
the failures: ``traceback`` (anywhere in the output), ``many_lines`` (exit 2 with more than
one line), ``exit_code`` (another code or a signal), ``stuck`` (not ended 10 s after the
SIGINT to its process group, as Ctrl-C). Prints the counts per executable, every failure's
command line and the output of the first few;
exit code 1 if there was one. ``--list`` prints the command lines only.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[1]
NODES = ("vce_plant", "vce_speed_controller")
PLAYERS = ("vce_scenario", "vce_replay")
SHOWN_FAILURES = 5
NODE_TIMEOUT_S = 8.0  # s before the speed controller, which does not end by itself, gets SIGINT
FAILURES = ("traceback", "many_lines", "exit_code", "stuck")
HOSTILE = ["nan", "inf", "-inf", "-1", "0", "-0", "1e308", "1e-320", "1e300", "abc", "", " ",
           "bad ns!", "/1x", "1bad", "../../../../outside/escape", "{missing}", "{fifo}", "{dir}",
           "{empty}", "{binary}", "{text}", "x" * 5000, "é∂", "--", "-h", "true", "[1, 2",
           "{'a': 1}", "0x10", "1_000", "18446744073709551617"]
PLAUSIBLE = ["1.2", "0.001", "10", "2", "e2_fuel_cut", "improved", "nr", "{scenario}",
             "{bag}", "double_bypass", "/vce"]
OPTION = re.compile(r"^\s+(--[a-z][a-z0-9-]*)(?: ([A-Z_]+))?", re.M)
COMMAND = re.compile(r"^    ([a-z]+) {2,}", re.M)


def help_text(*argv):
    """The ``--help`` text of a console script call."""
    return subprocess.run([str(BIN / argv[0]), *argv[1:], "--help"], capture_output=True,
                          text=True, timeout=120).stdout


def options(text):
    """(option, takes a value) pairs of a --help text, -h/--help left out."""
    return [(o, bool(v)) for o, v in OPTION.findall(text) if o != "--help"]


def node_parameters(exe):
    """The parameter names a node's --help lists (``name = default; allowed`` rows)."""
    return re.findall(r"^  ([A-Za-z_][\w.]*) = ", help_text(exe), re.M)


def grammar():
    """What can be fuzzed: {executable or 'vce_sim SUB': (options, parameter names)}."""
    table = {}
    for sub in COMMAND.findall(help_text("vce_sim").split("positional arguments:")[1]):
        table[f"vce_sim {sub}"] = (options(help_text("vce_sim", sub)), [])
    for exe in PLAYERS:
        table[exe] = (options(help_text(exe)), [])
    for exe in NODES:
        table[exe] = ([], [p for p in node_parameters(exe) if p != "run_duration_s"])
    return table


def scratch_files(folder):
    """The files a ``{name}`` value stands for, made in ``folder``."""
    folder = Path(folder)
    files = {"missing": folder / "missing.yaml", "dir": folder / "a_folder",
             "empty": folder / "empty.yaml", "binary": folder / "binary.mcap",
             "text": folder / "text.yaml", "fifo": folder / "fifo.yaml",
             "scenario": ROOT / "config" / "scenarios" / "e2_fuel_cut.yaml",
             "bag": folder / "e2.mcap"}
    files["dir"].mkdir(exist_ok=True)
    files["empty"].write_bytes(b"")
    files["binary"].write_bytes(bytes(range(256)) * 16)
    files["text"].write_text("root:x:0:0:secret first line\n")
    if not files["fifo"].exists():
        os.mkfifo(files["fifo"])
    if not files["bag"].exists():
        subprocess.run([str(BIN / "vce_sim"), "run", "e2_fuel_cut", "--solver", "nr", "--out",
                        str(files["bag"])], capture_output=True, timeout=600, check=True)
    return {k: str(v) for k, v in files.items()}


def value(rng, files):
    """One value: hostile or plausible, even odds; ``{name}`` made a path."""
    text = rng.choice(HOSTILE if rng.random() < 0.5 else PLAUSIBLE)
    return files.get(text[1:-1], text) if text.startswith("{") else text


def invocation(rng, table, files):
    """A random command line (a list), its executable first."""
    what = rng.choice(sorted(table))
    opts, params = table[what]
    argv = what.split()
    if what in NODES:
        argv.append("--ros-args")
        if what == "vce_plant":  # a run that ends by itself unless a fuzzed value says otherwise
            argv += ["-p", "run_duration_s:=1.0", "-p", "clock:=sim",
                     "-p", "real_time_factor:=0.0"]
        for name in rng.sample(params, rng.randint(1, 3)):
            argv += ["-p", f"{name}:={value(rng, files)}"]
        return argv
    if what in PLAYERS:
        argv += [value(rng, files), "--wait-s", "2"]
    elif what in ("vce_sim run", "vce_sim recover", "vce_sim batch"):
        argv.append(value(rng, files))
    elif what == "vce_sim compare":
        argv += [value(rng, files), value(rng, files)]
    for opt, takes in rng.sample(opts, min(len(opts), rng.randint(1, 4))):
        argv += [opt, value(rng, files)] if takes else [opt]
    return argv


def outcome(argv, cwd, env, timeout_s):
    """Run one command line; (outcome, exit code, output tail)."""
    proc = subprocess.Popen([str(BIN / argv[0]), *argv[1:]], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd, env=env,
                            start_new_session=True)
    interrupted = False
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        interrupted = True
        os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole group
        try:
            out, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            return "stuck", None, (out + err)[-800:]
    text = out + err
    lines = [line for line in text.splitlines() if line.strip()]
    if "Traceback" in text:
        kind = "traceback"
    elif interrupted:
        kind = "interrupted" if proc.returncode in (0, 130) else "exit_code"
    elif proc.returncode in (0, 1):
        kind = "ok"
    elif proc.returncode == 2:
        kind = "refused" if len(lines) == 1 else "many_lines"
    else:
        kind = "exit_code"
    return kind, proc.returncode, text[-800:]


def worker(count, seed_value, domain_id, timeout_s):
    """Run ``count`` invocations drawn from ``seed_value``; (per-executable Counters, failures)."""
    rng = random.Random(seed_value)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    counts, failures = {}, []
    with tempfile.TemporaryDirectory(prefix="fuzz_args_") as folder:
        files = scratch_files(folder)
        table = grammar()
        for i in range(count):
            argv = invocation(rng, table, files)
            kind, code, tail = outcome(argv, folder, env, NODE_TIMEOUT_S
                                       if argv[0] == "vce_speed_controller" else timeout_s)
            key = argv[0] if argv[0] != "vce_sim" else f"vce_sim {argv[1]}"
            counts.setdefault(key, Counter())[kind] += 1
            if kind in FAILURES:
                failures.append((kind, code, argv, tail))
            if (i + 1) % 100 == 0:
                print(f"worker {seed_value}: {i + 1}/{count}", file=sys.stderr, flush=True)
    return counts, failures


def shown(argv):
    """A command line for a report, long values cut."""
    return " ".join(a if len(a) < 60 else a[:20] + f"...({len(a)} chars)" for a in argv)


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=2000, help="invocations in all")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--timeout-s", type=float, default=20.0,
                        help="wall time before an invocation gets SIGINT, s")
    parser.add_argument("--domain", type=int, default=93, help="first ROS_DOMAIN_ID")
    parser.add_argument("--list", action="store_true", help="print the command lines only")
    opts = parser.parse_args()
    if opts.list:
        rng, table = random.Random(opts.seed), grammar()
        with tempfile.TemporaryDirectory() as folder:
            files = {k: f"{folder}/{k}" for k in ("missing", "dir", "empty", "binary", "text",
                                                   "fifo", "scenario", "bag")}
            for _ in range(opts.count):
                print(shown(invocation(rng, table, files)))
        return 0
    t0 = time.monotonic()
    shares = [opts.count // opts.workers + (w < opts.count % opts.workers)
              for w in range(opts.workers)]
    with concurrent.futures.ProcessPoolExecutor(opts.workers) as pool:
        results = list(pool.map(worker, shares,
                                [opts.seed * opts.workers + w for w in range(opts.workers)],
                                [opts.domain + w for w in range(opts.workers)],
                                [opts.timeout_s] * opts.workers))
    counts, failures = {}, []
    for c, f in results:
        for key, counter in c.items():
            counts.setdefault(key, Counter()).update(counter)
        failures += f
    kinds = ("ok", "refused", "interrupted") + FAILURES
    print(f"{'executable':24s} " + " ".join(f"{k:>11s}" for k in kinds))
    total = Counter()
    for key in sorted(counts):
        total.update(counts[key])
        print(f"{key:24s} " + " ".join(f"{counts[key][k]:11d}" for k in kinds))
    print(f"{'all':24s} " + " ".join(f"{total[k]:11d}" for k in kinds))
    print(f"{sum(total.values())} invocations in {time.monotonic() - t0:.0f} s, "
          f"{len(failures)} failures")
    for kind, code, argv, _ in failures:
        print(f"{kind} (exit {code}): {shown(argv)}")
    for kind, code, argv, tail in failures[:SHOWN_FAILURES]:
        print(f"\n{kind} (exit {code}): {shown(argv)}\n{tail}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
