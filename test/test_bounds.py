"""Every input that scales work or memory has a limit, refused beyond and accepted at it.

A refusal is one line naming the value and the limit.

The memory within the limits is measured by ``scripts/bounds.py`` (a benchmark, not a test).
"""
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import MAX_YAML_TEXT, InputError, read_yaml
from vce_ros.engine.scenario import MAX_TABLE_POINTS, Scenario
from vce_ros.engine.solvers.simulation import MAX_RUN_STEPS, Simulation
from vce_ros.plant import param_table
from vce_ros.runs import command_table, playlist
from vce_ros.tools import compare

ROOT = Path(__file__).resolve().parents[1]
ENGINE = load_engine()
BAG = ROOT / "bags" / "e2_nr.mcap"


def vce_sim(*args):
    """``vce_sim ARGS`` as a process: (exit code, the lines it printed)."""
    out = subprocess.run([sys.executable, "-m", "vce_ros.tools.cli", *map(str, args)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    return out.returncode, [x for x in (out.stdout + out.stderr).splitlines() if x.strip()]


def ramp(points, duration_s=100.0, low=1.0, high=1.5):
    """A fuel table of ``points`` [t_s, kg/s] pairs over ``duration_s``."""
    return [[round(duration_s * i / (points - 1), 6), low + (high - low) * (i % 2)]
            for i in range(points)]


def test_a_table_at_the_limit_is_taken_one_more_point_is_refused():
    doc = {"duration_s": 100.0, "commands": {"fuel_flow": ramp(MAX_TABLE_POINTS)}}
    scen = Scenario(doc, engine=ENGINE)
    assert len(scen.tables["fuel_flow"]) == MAX_TABLE_POINTS
    doc["commands"]["fuel_flow"] = ramp(MAX_TABLE_POINTS + 1)
    with pytest.raises(InputError, match=f"has {MAX_TABLE_POINTS + 1} points; at most "
                                         f"{MAX_TABLE_POINTS} are allowed"):
        Scenario(doc, engine=ENGINE)


def test_a_yaml_file_over_the_limit_is_refused_unparsed(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("# " + "x" * MAX_YAML_TEXT + "\nduration_s: 1\n")
    with pytest.raises(InputError, match=f"longer than the {MAX_YAML_TEXT} characters"):
        read_yaml(path, "scenario")
    path.write_text(yaml.safe_dump({"duration_s": 100.0, "commands": {
        "fuel_flow": ramp(MAX_TABLE_POINTS)}}, default_flow_style=True, width=1 << 30))
    assert len(path.read_text()) <= MAX_YAML_TEXT  # the longest table fits in a file
    assert len(Scenario.load(path, ENGINE).tables["fuel_flow"]) == MAX_TABLE_POINTS


def test_a_run_of_too_many_steps_is_refused_before_it_starts(tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump({"duration_s": 3600.0,
                                    "commands": {"fuel_flow": [[0.0, 1.2]]}}))
    code, lines = vce_sim("run", path, "--solver", "improved", "--step", "0.001")
    assert code == 2 and len(lines) == 1, lines
    assert "3600000 model steps" in lines[0] and f"at most {MAX_RUN_STEPS}" in lines[0]


def test_a_scenario_sampled_into_too_many_commands_is_refused():
    scen = Scenario({"duration_s": 3600.0, "commands": {"fuel_flow": [[0.0, 1.2]],
                                                        "nozzle_area": [[0.0, 0.3]]}})
    with pytest.raises(InputError, match="a table holds at most"):
        command_table.CommandTable.from_scenario(scen, 1000.0)
    assert len(command_table.CommandTable.from_scenario(scen, 10.0).events()) == 3 * 36001


@pytest.mark.parametrize("volumes", [[1e300, 0.018, 0.25], [1e-9, 0.018, 0.25]])
def test_volumes_outside_their_range_are_refused_everywhere(volumes):
    with pytest.raises(InputError, match=r"sizes of 1e-06..1000 m\^3"):
        Simulation(ENGINE, "improved", volumes=volumes)
    reason = param_table.validate_param(param_table.param_specs(ENGINE)["volumes"], volumes)
    assert reason and "1e-06..1000 m^3" in reason
    code, lines = vce_sim("run", "e2_fuel_cut", "--volumes", *volumes)
    assert code == 2 and len(lines) == 1 and "1e-06..1000" in lines[0], lines


@pytest.mark.parametrize("args, named", [
    (["bench", "--repeats", "1001"], "allowed 1..1000"),
    (["tune", "--step", "0.005", "--particles", "1001"], "--particles 1001: allowed 1..1000"),
    (["tune", "--step", "0.005", "--iterations", "100000"], "allowed 0..10000"),
    (["tune", "--step", "0.005", "--polish-rounds", "-1"], "--polish-rounds -1: allowed 0..1000"),
    (["batch", "config/studies/fan_wear.yaml", "--workers", "100000", "--out", "{tmp}/t.csv"],
     "1..256"),
    (["linearize", "--sweep", ",".join(["1.2"] * 1001)], "at most 1000 are allowed")])
def test_counts_that_scale_work_are_bounded(tmp_path, args, named):
    code, lines = vce_sim(*(a.format(tmp=tmp_path) for a in args))
    assert code == 2 and len(lines) == 1 and named in lines[0], lines


def test_run_file_readers_refuse_beyond_their_limits(monkeypatch):
    """The readers count what they hold (the limits lowered here to a small file's size)."""
    monkeypatch.setattr(compare, "MAX_SIGNAL_VALUES", 1000)
    with pytest.raises(InputError, match="more than 1000 signal values to compare"):
        compare.RunFile(BAG)
    monkeypatch.setattr(playlist, "MAX_MESSAGES", 100)
    with pytest.raises(InputError, match="more than 100 messages to replay"):
        playlist.load_playlist(BAG, "all")
    monkeypatch.setattr(command_table, "MAX_EVENTS", 10)
    with pytest.raises(InputError, match="more than 10 command messages"):
        command_table.CommandTable.from_run_file(BAG)
