"""``--help`` of every console script, and the command-line checks of the nodes.

Every console script of ``setup.py`` is started through its entry point with ``--help`` (and
``-h``) while a listener on the test's own ROS domain watches the graph: it must print its
usage, exit 0 quickly and never show up as a node. The nodes' usage lists the ROS arguments
form and every parameter with its default. Unknown parameter names (``-p`` or a params file)
and ``-p`` without ``--ros-args`` are refused with exit code 2 before any node starts.
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ros_helpers import Listener, child_env, domain
from vce_ros.nodes import speed_controller as controller_node
from vce_ros.nodes import parameters as plant_params
from vce_ros.plant.node_cli import ROS_PARAMETERS
from vce_ros.plant.plant_wait import WAIT_S
from vce_ros.tools import cli
from vce_ros.tools.cli import subcommands

ROOT = Path(__file__).resolve().parents[1]
DOMAIN_ID = domain(51)
HELP_S = 15.0  # "quickly": the plant's help loads the engine for its defaults (< 1 s alone)


def console_scripts():
    """Console script name -> (module, function), from setup.py."""
    text = (ROOT / "setup.py").read_text()
    return {m[0]: (m[1], m[2]) for m in re.findall(r'"(\w+) = ([\w.]+):(\w+)"', text)}


SCRIPTS = console_scripts()
NODES = {"vce_plant": plant_params.CLI, "vce_speed_controller": controller_node.CLI}


def run_script(name, *args, timeout=60):
    """Run a console script through its setup.py entry point; CompletedProcess."""
    module, func = SCRIPTS[name]
    code = (f"import sys; from {module} import {func}; sys.argv[0] = {name!r}; "
            f"sys.exit({func}())")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=timeout, env=child_env(DOMAIN_ID))


@pytest.fixture(scope="module")
def listener():
    lis = Listener(DOMAIN_ID, {}, name="help_watcher")
    yield lis
    lis.close()


def test_setup_declares_the_known_scripts():
    assert {"vce_plant", "vce_speed_controller", "vce_scenario", "vce_replay",
            "vce_sim"} <= set(SCRIPTS)


@pytest.mark.parametrize("flag", ["--help", "-h"])
@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_help_prints_usage_and_starts_no_node(name, flag, listener):
    module, func = SCRIPTS[name]
    code = (f"import sys; from {module} import {func}; sys.argv[0] = {name!r}; "
            f"sys.exit({func}())")
    start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", code, flag], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=child_env(DOMAIN_ID))
    seen = set()
    while proc.poll() is None and time.monotonic() - start < HELP_S:
        listener.exe.spin_once(timeout_sec=0.02)
        seen.update(listener.node.get_node_names())
    if proc.poll() is None:
        proc.kill()
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert time.monotonic() - start < HELP_S
    assert out.startswith("usage: ") and "Traceback" not in err
    assert seen <= {"help_watcher"}, f"{name} {flag} started a node: {seen}"


@pytest.mark.parametrize("name", sorted(NODES))
def test_node_usage_lists_ros_arguments_and_parameters(name):
    out = run_script(name, "--help").stdout
    assert "--ros-args" in out and "-p NAME:=VALUE" in out and "--params-file" in out
    rows = list(NODES[name].rows()) + list(ROS_PARAMETERS)
    for row in rows:
        assert f"  {row.name} = {row.default}; {row.allowed}" in out, row.name


def test_plant_usage_has_the_engine_defaults():
    specs = plant_params.plant_specs(plant_params.load_engine())
    out = run_script("vce_plant", "--help").stdout
    assert f"A8 = {specs['A8'].default:.6g}; 0.001..10 m^2" in out
    assert "solver = improved; one of 'improved', 'conventional', 'nr'" in out


@pytest.mark.parametrize("name", ["vce_scenario", "vce_replay"])
def test_players_usage_ends_with_the_ros_part(name):
    out = run_script(name, "--help").stdout
    assert f"(default: {WAIT_S})" in out  # --wait-s
    assert out.index("ROS arguments (after --ros-args)") > out.index("options:")
    assert "use_sim_time = false; true or false" in out


def test_vce_sim_help_shows_defaults_and_choices():
    commands = subcommands()
    assert {"steady", "run", "bench", "tune", "compare", "paper"} <= set(commands)
    for name, sub in commands.items():
        options = sub.format_help().split("options:")[1].split("\n  -")[2:]  # after -h
        for text in options:
            assert "default" in text or "required" in text, (name, text)
    steady = commands["steady"].format_help()
    assert "{improved,conventional,nr}" in steady and "{double_bypass,single_bypass}" in steady
    assert "(default: improved)" in steady
    assert "default: 30" in commands["tune"].format_help()  # --particles, no help text


@pytest.mark.parametrize("name,bad,near", [("vce_plant", "nmae", "mode"),
                                           ("vce_plant", "comands_from", "commands_from"),
                                           ("vce_speed_controller", "kpp", "kp")])
def test_unknown_parameter_is_refused_with_the_nearest_name(name, bad, near):
    start = time.monotonic()
    proc = run_script(name, "--ros-args", "-p", f"{bad}:=1")
    assert proc.returncode == 2 and time.monotonic() - start < HELP_S
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"unknown parameter '{bad}'" in lines[0] and f"did you mean '{near}'" in lines[0]


def test_unknown_parameter_in_a_params_file_is_refused(tmp_path):
    good = ROOT / "config" / "plant.yaml"
    bad = tmp_path / "plant.yaml"
    bad.write_text(good.read_text().replace("publish_rate:", "publish_rat:")
                   + "other_node:\n  ros__parameters:\n    not_ours: 1\n")
    proc = run_script("vce_plant", "--ros-args", "--params-file", str(bad))
    assert proc.returncode == 2
    assert "unknown parameter 'publish_rat'; did you mean 'publish_rate'" in proc.stderr
    assert "not_ours" not in proc.stderr  # aimed at another node


@pytest.mark.parametrize("name,args", [
    ("vce_plant", ["-p", "commands_from:=run.mcap"]),
    ("vce_speed_controller", ["-p", "kp:=0.001"]),
    ("vce_replay", ["bags/e2_nr.mcap", "-p", "use_sim_time:=true"]),
    ("vce_scenario", ["config/scenarios/e2_fuel_cut.yaml", "--params-file", "x.yaml"])])
def test_ros_argument_without_ros_args_is_an_error(name, args):
    proc = run_script(name, *args)
    assert proc.returncode == 2
    assert "put --ros-args before it" in proc.stderr and "Traceback" not in proc.stderr
    fixed = proc.stderr.rsplit("(", 1)[-1]
    assert fixed.startswith(name) and "--ros-args " + " ".join(args[-2:]) in fixed


def test_plant_refuses_stray_arguments():
    proc = run_script("vce_plant", "run.mcap")
    assert proc.returncode == 2 and "unexpected argument 'run.mcap'" in proc.stderr


# --------------------------------------------------------------------------- vce_sim output

# inputs inside the accepted ranges where NR finds no steady state (far outside the flight
# envelope); the test takes the first the current engine cannot solve
NOT_CONVERGING = (("--fuel-flow", "1.8", "--nozzle-area", "0.1397"),  # past the fan surge line
                  ("--fuel-flow", "1.8", "--mach", "2.5"),
                  ("--fuel-flow", "0.3", "--altitude", "15000"),
                  ("--fuel-flow", "1.8", "--altitude", "20000"))


def test_not_converged_keeps_the_inputs_and_sets_the_last_iterate_apart():
    last = {"solver": "nr", "converged": False, "residual": 0.02, "reason": "singular",
            "nl_rpm": 7000.0, "fuel_flow_kg_s": 1.55125, "stations": {"2": {}},
            "inputs": {"fuel_flow_kg_s": 1.0}}
    out = cli.not_converged(last)
    assert out["fuel_flow_kg_s"] == 1.0 and out["inputs"] == {"fuel_flow_kg_s": 1.0}
    assert out["nl_rpm"] is None and out["stations"] is None
    assert out["converged"] is False and out["reason"] == "singular"
    assert out["last_iterate"]["fuel_flow_kg_s"] == 1.55125 and "inputs" not in out["last_iterate"]


def test_steady_not_converged_reports_the_inputs_asked_for():
    for inputs in NOT_CONVERGING:
        proc = run_script("vce_sim", "steady", "--solver", "nr", *inputs, "--json")
        if proc.returncode == 1:
            break
    else:
        pytest.skip("the engine converges at every candidate of NOT_CONVERGING")
    out = json.loads(proc.stdout)
    asked = float(inputs[1])
    assert out["converged"] is False and out["reason"]
    assert out["fuel_flow_kg_s"] == asked and out["inputs"]["fuel_flow_kg_s"] == asked
    assert out["nl_rpm"] is None and out["stations"] is None
    assert out["last_iterate"]["converged"] is False
    text = run_script("vce_sim", "steady", "--solver", "nr", *inputs).stdout
    assert text.startswith("NOT CONVERGED") and f"asked for: fuel flow {asked:g} kg/s" in text


@pytest.mark.parametrize("args,expect", [
    (["tune", "--step", "0.005", "--particles", "2", "--iterations", "0", "--polish-rounds",
      "1", "--workers", "1", "--no-progress"], "tuned volumes (m^3)"),
    (["bench", "--repeats", "1"], "median time of one model step"),
    (["steady", "--solver", "nr", "--fuel-flow", "1.2"], "converged (residual")])
def test_vce_sim_prints_json_only_with_json(args, expect):
    human = run_script("vce_sim", *args)
    assert human.returncode == 0 and expect in human.stdout
    with pytest.raises(json.JSONDecodeError):
        json.loads(human.stdout)
    machine = run_script("vce_sim", *args, "--json")
    assert machine.returncode == 0 and isinstance(json.loads(machine.stdout), dict)


def test_a_signal_while_the_node_is_made_ends_it_cleanly():
    """Ctrl-C while the node is made: the constructor finishes, the node never spins, exit 0.

    The signal only is noted (rclpy's handlers, which would shut the context down under the
    constructor's next rcl call, are off): the parameter declared after it still works.
    """
    code = ("import os, signal, sys; from rclpy.node import Node\n"
            "from vce_ros.nodes.node_main import spin_node\n"
            "def make():\n"
            "    node = Node('being_made')\n"
            "    os.kill(os.getpid(), signal.SIGINT)\n"
            "    node.declare_parameter('solver', 'improved')  # publishes a parameter event\n"
            "    node.create_timer(0.01, lambda: print('spun', flush=True))\n"
            "    return node\n"
            "sys.exit(spin_node(make, 'being_made', argv=['being_made']))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=child_env(DOMAIN_ID))
    assert "spun" not in run.stdout
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr[-2000:]
