"""Every bad file kind at every entry point: exit code 2, one line on stderr, no traceback.

Each case is a real process (``vce_sim`` through its module, the nodes as ``python -m``, see
``ros_helpers.MODULES``) on its own ROS domain, given one bad file: an engine YAML (also one
whose map is bad), a scenario, a tuned volumes table, a run file or a node's params file. The processes run two at
a time; each test checks one. Plus: a rejected huge command text stays short in the plant's
log line and ``/diagnostics`` (the intake's reason, ``plant.command_intake``); YAML aliases and
Python tags are refused.
"""
import concurrent.futures
import re
import subprocess
import sys

import pytest
import yaml

import fuzz_cases
from ros_helpers import MODULES, child_env, domain
from vce_ros.engine.inputs import MAX_MESSAGE, InputError
from vce_ros.engine.scenario import Scenario
from vce_ros.plant import command_intake

DOMAIN_ID = domain(97)
ROOT = fuzz_cases.ROOT
E2 = str(ROOT / "config" / "scenarios" / "e2_fuel_cut.yaml")
GOOD_RUN = str(ROOT / "bags" / "e2_nr.mcap")
PASSWD = "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n"
PYTHON_TAG = "!!python/object/apply:os.system ['true']\n"


def _without(doc, section, key):
    doc = dict(doc, **{section: dict(doc[section])})
    del doc[section][key]
    return yaml.safe_dump(doc)


def _scenario(**change):
    doc = fuzz_cases.scenario_doc()
    doc.update(change)
    return yaml.safe_dump(doc)


def _fuel(table):
    return _scenario(commands={"fuel_flow": table})


def _bad_map_engine():
    doc = fuzz_cases.engine_doc()
    doc["maps"] = dict(doc["maps"], hpc="hpc.map")  # beside the engine file: see FILES
    return yaml.safe_dump(doc)


# name -> (kind, file text or bytes)
FILES = {
    "engine_malformed": ("engine", "design: [1, 2\n"),
    "engine_python_tag": ("engine", PYTHON_TAG),
    "engine_passwd": ("engine", PASSWD),
    "engine_missing_key": ("engine", _without(fuzz_cases.engine_doc(), "nozzle",
                                              "discharge_coefficient")),
    "engine_bad_map": ("engine", _bad_map_engine()),
    "scenario_nan_fuel": ("scenario", _fuel([[0.0, float("nan")]])),
    "scenario_nan_time": ("scenario", _fuel([[float("nan"), 1.2]])),
    "scenario_negative_fuel": ("scenario", _fuel([[0.0, -1.0]])),
    "scenario_over_range_fuel": ("scenario", _fuel([[0.0, 9.0]])),
    "scenario_mode_integer": ("scenario", _scenario(mode=1)),
    "scenario_ambient_list": ("scenario", _scenario(ambient=[0.0, 0.0])),
    # (put in after the dump: PyYAML's emitter takes 0.2 s to write a megabyte of text)
    "scenario_huge_mode": ("scenario", _scenario(mode="HUGE").replace("HUGE", "x" * 1_000_000)),
    "scenario_python_tag": ("scenario", PYTHON_TAG),
    "scenario_bad_fault": ("scenario", _scenario(faults=["bias sensed/rotor/low_speed x"])),
    "volumes_nan": ("volumes", yaml.safe_dump({"rows": [{"step_s": 0.001, "volumes_m3": {
        "II": float("nan"), "III": 0.018, "V": 0.25}}]})),
    "volumes_no_rows": ("volumes", "labels: [II, III, V]\n"),
    "volumes_python_tag": ("volumes", PYTHON_TAG),
    "run_unknown_type": ("run", fuzz_cases.run_file_bytes(
        [("/vce/cmd/fuel_flow", "no_such/msg/Type", b"\0\1\0\0"),
         ("/vce/rotor/low_speed", "no_such/msg/Type", b"\0\1\0\0")])),
    "run_short_payload": ("run", fuzz_cases.run_file_bytes(
        [("/vce/cmd/fuel_flow", "std_msgs/msg/Float64", b"\0\1\0\0"),
         ("/vce/rotor/low_speed", "sensor_msgs/msg/JointState", b"\0\1\0\0")])),
    "run_not_mcap": ("run", PASSWD),
    "params_python_tag": ("params", PYTHON_TAG),
    "params_passwd": ("params", PASSWD),
}


def _vce_sim(*args):
    return [sys.executable, "-m", "vce_ros.tools.cli", *args]


def _node(executable, *args):
    return [sys.executable, "-m", MODULES[executable], *args]


# entry point -> kind -> command line for a file F
ENTRY_POINTS = {
    "vce_sim": {
        "engine": lambda f: _vce_sim("--engine", f, "steady", "--fuel-flow", "1.2"),
        "scenario": lambda f: _vce_sim("run", f),
        "volumes": lambda f: _vce_sim("run", E2, "--volumes", "adaptive", "--volumes-table", f),
        "run": lambda f: _vce_sim("compare", f, GOOD_RUN)},
    "vce_plant": {
        "params": lambda f: _node("vce_plant", "--ros-args", "--params-file", f),
        "engine": lambda f: _node("vce_plant", "--ros-args", "-p", f"engine:={f}"),
        "volumes": lambda f: _node("vce_plant", "--ros-args", "-p", "volumes_mode:=adaptive",
                                   "-p", f"volumes_table:={f}"),
        "run": lambda f: _node("vce_plant", "--ros-args", "-p", f"commands_from:={f}")},
    "vce_scenario": {
        "scenario": lambda f: _node("vce_scenario", f),
        "engine": lambda f: _node("vce_scenario", E2, "--engine", f)},
    "vce_replay": {"run": lambda f: _node("vce_replay", f)},
}
# vce_sim gets every file; the costlier node starts get those the issue names
NODE_FILES = {
    "vce_plant": {"engine_malformed", "engine_python_tag", "engine_passwd",
                  "engine_missing_key", "volumes_nan", "run_unknown_type", "run_short_payload",
                  "params_python_tag", "params_passwd"},
    "vce_scenario": {"scenario_nan_fuel", "scenario_nan_time", "scenario_negative_fuel",
                     "scenario_over_range_fuel", "scenario_bad_fault", "engine_python_tag"},
    "vce_replay": {"run_unknown_type", "run_short_payload"}}
CASES = [(entry, name) for entry, kinds in ENTRY_POINTS.items() for name, (kind, _) in
         FILES.items() if kind in kinds and (entry == "vce_sim" or name in NODE_FILES[entry])]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """(exit code, stderr) of every case, run two at a time."""
    folder = tmp_path_factory.mktemp("bad_inputs")
    (folder / "hpc.map").write_text("kind compressor\nspeed\n1 nan\n")
    paths = {}
    for name, (kind, content) in FILES.items():
        path = folder / f"{name}.{'mcap' if kind == 'run' else 'yaml'}"
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
        paths[name] = str(path)

    def run(case):
        entry, name = case
        proc = subprocess.run(ENTRY_POINTS[entry][FILES[name][0]](paths[name]), cwd=folder,
                              env=child_env(DOMAIN_ID), capture_output=True, text=True,
                              timeout=120)
        return proc.returncode, proc.stderr

    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(CASES, pool.map(run, CASES)))


@pytest.mark.parametrize("entry,name", CASES, ids=[f"{e}-{n}" for e, n in CASES])
def test_bad_file_exits_2_with_one_line(results, entry, name):
    code, stderr = results[(entry, name)]
    lines = stderr.splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in stderr, stderr[-3000:]
    assert len(lines[0]) <= MAX_MESSAGE + 40 and name in lines[0], lines[0]


def test_every_kind_reaches_every_entry_point_that_reads_it():
    kinds = {(entry, FILES[name][0]) for entry, name in CASES}
    assert kinds == {(e, k) for e, ks in ENTRY_POINTS.items() for k in ks}
    assert {"engine", "scenario", "volumes", "run", "params"} == {k for _, k in kinds}


def test_huge_rejected_command_text_stays_short():
    intake = command_intake.CommandIntake(limits={}, held={"mode": "double_bypass"})
    ok, reason, _ = intake.offer("mode", "x" * 1_000_000, 0.0)
    assert not ok and 0 < len(reason) < 200 and "x" * 35 + "..." + "x" * 35 in reason
    assert intake.last_reason["mode"] == reason  # what /diagnostics shows


@pytest.mark.parametrize("text, why", [
    ("a: &x [1, 2]\nb: *x\n", "aliases (*name) are not allowed"),
    (PYTHON_TAG, "the tag 'tag:yaml.org,2002:python/object/apply:os.system' at line 1 is not "
                 "allowed")])
def test_yaml_alias_and_python_tag_are_refused(tmp_path, text, why):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(InputError, match=re.escape(why)):
        Scenario.load(path)
