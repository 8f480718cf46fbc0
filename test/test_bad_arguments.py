"""Bad arguments exit 2 with one line that names the value, never a traceback or a hang.

Each executable runs as its own process (console-script modules); a run file's schema name
never makes the reader import a module that is not a ROS interface package.
"""
import os
import subprocess
import sys

import pytest

from ros_helpers import domain

MODULES = {"vce_sim": "vce_ros.tools.cli", "vce_scenario": "vce_ros.nodes.scenario_player",
           "vce_replay": "vce_ros.nodes.replay_player",
           "vce_speed_controller": "vce_ros.nodes.speed_controller",
           "vce_plant": "vce_ros.nodes.plant_node"}
CASES = [
    ("vce_scenario", ["e2_fuel_cut", "--namespace", "bad ns!"], "--namespace 'bad ns!'"),
    ("vce_scenario", ["e2_fuel_cut", "--namespace", "/1x"], "--namespace '/1x'"),
    ("vce_replay", ["bags/e2_nr.mcap", "--namespace", "1bad"], "--namespace '1bad'"),
    ("vce_replay", ["bags/e2_nr.mcap", "--wait-s", "inf"], "--wait-s inf"),
    ("vce_speed_controller", ["--ros-args", "-p", "rate_hz:=0"], "rate_hz 0"),
    ("vce_speed_controller", ["--ros-args", "-p", "rate_hz:=0.0"], "rate_hz"),
    ("vce_speed_controller", ["--ros-args", "-p", "nl_demand_rpm:=-1"], "nl_demand_rpm -1"),
    ("vce_sim", ["compare", "bags/e2_nr.mcap", "bags/e2_nr.mcap", "--settled-s", "nan"],
     "--settled-s nan"),
    ("vce_sim", ["compare", "bags/e2_nr.mcap", "bags/e2_nr.mcap", "--settled-s", "-1"],
     "--settled-s -1"),
    ("vce_sim", ["bench", "--repeats", "0"], "--repeats 0"),
    ("vce_sim", ["warmup", "--jobs", "0"], "--jobs 0"),
    ("vce_sim", ["steady", "--fuel-flow", "x"], "--fuel-flow: invalid float value: 'x'"),
    ("vce_sim", ["tune", "--workers"], "--workers: expected one argument"),
    ("vce_sim", ["tune", "--step", "0.01", "--lag-weight", "nan"],
     "--lag-weight nan is outside the allowed 0..1000"),
    ("vce_sim", ["tune", "--step", "0.01", "--setting", "other"],
     "argument --setting: invalid choice: 'other'"),
    ("vce_scenario", ["--wait-s"], "--wait-s: expected one argument"),
    ("vce_speed_controller", ["--ros-args", "-p", "tt4_limit_k:="], "'tt4_limit_k:='"),
    ("vce_speed_controller", ["--ros-args", "-p", "kp:=[1, 2"], "is not YAML"),
    ("vce_sim", ["run", "e2_fuel_cut", "--devices-file", "missing.yaml"], "'missing.yaml'"),
    ("vce_sim", ["run", "e2_fuel_cut", "--volumes-table", "missing.yaml"], "'missing.yaml'"),
    ("vce_plant", ["--ros-args", "-p", "volumes_table:=missing.yaml"], "'missing.yaml'"),
]


@pytest.mark.parametrize("exe, args, named", CASES, ids=[" ".join(c[1]) for c in CASES])
def test_bad_argument_is_one_line_and_exit_2(exe, args, named):
    env_domain = {"ROS_DOMAIN_ID": str(domain(107)), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    out = subprocess.run([sys.executable, "-m", MODULES[exe], *args], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ, **env_domain),
                         cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    lines = [line for line in (out.stdout + out.stderr).splitlines() if line.strip()]
    assert out.returncode == 2, out.stdout + out.stderr
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in lines[0], lines


def test_a_schema_name_imports_no_other_module():
    code = ("import sys\n"
            "from vce_ros.runs.mcap_records import RunFileError, message_class\n"
            "try:\n    message_class('this/msg/Zen')\nexcept RunFileError as exc:\n"
            "    print('refused', exc)\n"
            "message_class('std_msgs/msg/Float64')\n"
            "print('this' in sys.modules, 'std_msgs.msg' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("refused") and "this/msg/Zen" in lines[0]
    assert lines[-1] == "False True"


@pytest.mark.parametrize("exe, args", [
    ("vce_sim", ["run", "{fifo}"]), ("vce_scenario", ["{fifo}"]),
    ("vce_sim", ["compare", "{fifo}", "bags/e2_nr.mcap"]), ("vce_replay", ["{fifo}"])])
def test_a_fifo_given_as_a_file_is_refused_not_waited_on(exe, args, tmp_path):
    fifo = tmp_path / "commands.yaml"
    os.mkfifo(fifo)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-m", MODULES[exe],
                          *[a.format(fifo=fifo) for a in args]], capture_output=True,
                         text=True, timeout=120, cwd=root)
    assert out.returncode == 2 and "is not a regular file" in out.stderr, out.stderr


@pytest.mark.parametrize("exe", ["vce_sim", "vce_plant", "vce_scenario", "vce_replay",
                                 "vce_speed_controller"])
def test_a_closed_pipe_on_the_help_ends_quietly(exe):
    """``EXE --help | true``: the reader is gone before the help is written; no traceback.

    (``python -m vce_ros.nodes.plant_node --help | true`` printed a BrokenPipeError.)
    """
    script = os.path.join(os.path.dirname(sys.executable), exe)
    run = subprocess.run(f"'{script}' --help | true", shell=True, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0 and run.stderr == "", run.stderr
