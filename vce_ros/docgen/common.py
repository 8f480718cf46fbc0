"""What several generated sections share: markdown pieces, the checkout, cached runs.

Nothing is computed at import: the repository root, the engine and the runs are found or made
on first use (and cached).
"""
import contextlib
import functools
import importlib
import io
import json
import os
import re
import sys
import tempfile
from pathlib import Path

from vce_ros.engine.definition import load_engine
from vce_ros.engine.resources import CONFIG_DIR
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.solvers.simulation import steady_record
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.nodes import entry
from vce_ros.runs.runfile import run_to_file
from vce_ros.runs.runlog import read_run_metadata
from vce_ros.tools import cli

E2 = f"{CONFIG_DIR}/scenarios/e2_fuel_cut.yaml"
CHECKOUT_FILES = ("README.md", "setup.py")  # what marks the repository root


@functools.cache
def root():
    """The source checkout: the folder holding the package, with README.md and setup.py.

    The docs are generated in a checkout only; an installed package is in none (RuntimeError).
    """
    folder = Path(__file__).resolve().parent
    while (folder / "__init__.py").is_file():  # up out of vce_ros
        folder = folder.parent
    missing = [name for name in CHECKOUT_FILES if not (folder / name).is_file()]
    if missing:
        raise RuntimeError(f"vce_ros in {folder} is not a source checkout (no "
                           f"{' or '.join(missing)} there): generate the docs in a checkout "
                           "of the repository")
    return folder


def table(header, rows):
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def code(text):
    """A fenced text block."""
    return "```text\n" + text.rstrip() + "\n```"


def g(x, digits=4):
    """A number in ``digits`` significant digits."""
    return f"{x:.{digits}g}"


def msg_type(cls):
    """ROS type name of a message class: std_msgs/Float64."""
    return f"{cls.__module__.split('.')[0]}/{cls.__name__}"


@functools.cache
def engine():
    """The packaged engine."""
    return load_engine()


@functools.cache
def design_record():
    """NR steady state at the engine's design point (a JSON-ready record)."""
    e = engine()
    return steady_record(e, "nr", Conditions(e, e.design_fuel_flow))


@functools.cache
def console_scripts():
    """Console script name -> (module, function), from setup.py."""
    text = (root() / "setup.py").read_text()
    return {m[0]: (m[1], m[2]) for m in re.findall(r'"(\w+) = ([\w.]+):(\w+)"', text)}


def captured(func, argv):
    """The stdout of ``func()`` run with ``sys.argv = argv`` (SystemExit caught)."""
    buf, old = io.StringIO(), sys.argv
    sys.argv = list(argv)
    try:
        with contextlib.redirect_stdout(buf):
            with contextlib.suppress(SystemExit):
                func()
    finally:
        sys.argv = old
    return buf.getvalue()


def executable_module(prog):
    """The module that implements a console script (the nodes' start under ``nodes.entry``)."""
    module, func = console_scripts()[prog]
    return entry.MODULES[func] if module == entry.__name__ else module


def entry_point(prog):
    """The function behind a console script."""
    module, func = console_scripts()[prog]
    return getattr(importlib.import_module(module), func)


@functools.cache
def vce_sim_json(*args):
    """The ``--json`` object of one vce_sim call (a run in this process)."""
    return json.loads(captured(cli.main, ["vce_sim", *args, "--json"]))


@functools.cache
def offline_file():
    """(metadata, bytes, model seconds) of an offline E2 run file (improved, 1 ms, 100 Hz)."""
    scen = Scenario.load(E2)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "e2.mcap")
        info = run_to_file(engine(), scen, path, "improved", 0.001).info
        return read_run_metadata(path), info["bytes"], scen.duration


@functools.cache
def paper_report():
    """docs/paper/report.json, written by ``vce_sim paper docs/paper``."""
    return json.loads((root() / "docs" / "paper" / "report.json").read_text())

