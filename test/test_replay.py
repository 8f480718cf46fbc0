"""Replaying a recorded run: into an NR plant (vce_replay), and from the file (commands_from).

A short improved-plant run is recorded once, driven by vce_scenario over DDS on the plant's
simulated /clock (three settled fuel-flow segments). Then

- vce_replay hands its command table to a second plant with ``solver:=nr`` (config/plant.yaml
  with config/nr_plant.yaml over it), which plays it at model time; at the settled end of
  every segment both runs agree to 1e-4;
- a third plant takes the commands straight from the run file (``commands_from``) and runs as
  fast as it can; it and the original both match, at every published stamp, an offline
  re-run that applies the file's command table at the same model steps (the original and
  this plant run with ``actuators:=ideal``: the commands act at once, as offline).
"""
from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from rosgraph_msgs.msg import Clock

from ros_helpers import Listener, bag_series, domain, start, stop, wait_exit
from vce_ros.runs.command_table import CommandTable
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.runs.playlist import load_playlist

DOMAIN_ID = domain(74)
NS = "/vce"
RTF = 5.0
ROOT = Path(__file__).resolve().parents[1]
SCENARIO = {
    "name": "replay_test", "duration_s": 13.0, "mode": "double_bypass",
    "ambient": {"altitude_m": 0.0, "mach": 0.0, "isa_deviation_k": 0.0},
    "commands": {"fuel_flow": [[0.0, 1.588], [3.0, 1.588], [3.5, 1.30], [8.0, 1.30],
                               [8.3, 1.50], [13.0, 1.50]]},
}
SIGNALS = ("rotor/low_speed", "rotor/high_speed", "thrust", "air_flow",
           "stations/s3/total_pressure", "stations/s4/total_temperature",
           "stations/s6/total_pressure", "stations/s8/total_temperature")
WINDOW_S = 0.5  # settled window at the end of each constant-fuel segment


@pytest.fixture(scope="module")
def listener():
    lis = Listener(DOMAIN_ID, {"/clock": Clock})
    yield lis
    lis.close()


def _wait_clock(lis, t, procs, what):
    lis.spin_until(lambda: lis.clock_s() >= t, 60.0, what, procs)


@pytest.fixture(scope="module")
def original(tmp_path_factory, listener):
    """The recorded improved run (path), driven by vce_scenario on /clock."""
    tmp = tmp_path_factory.mktemp("original")
    scenario = tmp / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    record = tmp / "improved.mcap"
    plant = start(tmp, "plant_improved", "vce_plant", DOMAIN_ID, params=(
        "solver:=improved", "clock:=sim", f"real_time_factor:={RTF}", "publish_rate:=20.0",
        "actuators:=ideal", f"record:={record}"))
    player = None
    try:
        listener.spin_until(lambda: listener.clock_s() > 0, 60.0, "improved plant", (plant,))
        player = start(tmp, "scenario", "vce_scenario", DOMAIN_ID, args=(str(scenario),),
                       params=("use_sim_time:=true",))
        assert wait_exit(player, 60.0) == 0, player.log_path.read_text()
        _wait_clock(listener, listener.clock_s() + 0.3, (plant,), "end of the run")
    finally:
        if player is not None:
            stop(player)
        stop(plant)
    assert plant.returncode == 0 and "Traceback" not in plant.log_path.read_text()
    listener.forget()
    return record


def segments(path):
    """Settled windows ``(fuel, t_from, t_to)``: the last WINDOW_S of each constant-fuel run.

    Only segments of at least 2.5 s (and the first) count; the times are the file's own.
    """
    t, wf = bag_series(path, ("cmd/fuel_flow",))["cmd/fuel_flow"]
    out, start_i = [], 0
    for i in range(1, len(wf) + 1):
        if i == len(wf) or abs(wf[i] - wf[start_i]) > 1e-12:
            t_end = t[i] if i < len(wf) else t[-1]
            # the plant starts at 1.588 kg/s too: the first segment runs from the start
            if start_i == 0 or t_end - t[start_i] >= 2.5:
                out.append((wf[start_i], t_end - WINDOW_S, t_end))
            start_i = i
    return out


def window_means(path, windows):
    series = bag_series(path, SIGNALS)
    out = []
    for _, a, b in windows:
        row = {}
        for name, (t, v) in series.items():
            vals = [x for tt, x in zip(t, v) if a <= tt <= b]
            assert len(vals) >= 5, (path, name, a, b)
            spread = (max(vals) - min(vals)) / abs(sum(vals) / len(vals))
            assert spread < 2e-5, f"{path.name} {name} not settled in {a:.2f}..{b:.2f} s"
            row[name] = sum(vals) / len(vals)
        out.append(row)
    return out


def test_playlist_selects_and_retargets_commands(original):
    cmds = load_playlist(original, "commands", "/other")
    assert set(cmds.topics) == {"/other/cmd/fuel_flow", "/other/cmd/mode"}
    # the recorded commands span the scenario in model time, not in wall time (13 s / RTF =
    # 2.6 s), give or take discovery at the start and the last samples in flight when the
    # player exits (on a loaded machine the plant lags the player's clock by up to ~1 s)
    model_span_s, scenario_span_s = cmds.duration_s, SCENARIO["duration_s"]
    assert cmds.items[0][0] == 0.0 and abs(model_span_s - scenario_span_s) < 1.5
    every = load_playlist(original, "all")
    assert f"{NS}/rotor/low_speed" in every.topics and "/diagnostics" in every.topics
    assert len(every.items) > 10 * len(cmds.items)
    table = CommandTable.from_run_file(original)
    assert table.namespace == NS and table.commands == ("fuel_flow", "mode")
    times, values = table.times["fuel_flow"], table.values["fuel_flow"]
    t_cut = next(t for t, v in zip(times, values) if v < 1.588)
    assert table.value_at("fuel_flow", t_cut - 1e-6) == 1.588
    # the 1.30 kg/s hold, wherever a starved player's lag put its edges in model time
    t_low = next(t for t, v in zip(times, values) if v == pytest.approx(1.30))
    t_rise = next(t for t, v in zip(times, values) if t > t_low and v > 1.30 + 1e-9)
    assert t_rise - t_low > 2.5
    assert table.value_at("fuel_flow", 0.5 * (t_low + t_rise)) == pytest.approx(1.30)
    assert table.value_at("fuel_flow", t_rise - 1e-6) == pytest.approx(1.30)


def test_replay_into_nr_plant_agrees_on_settled_segments(original, listener, tmp_path):
    record = tmp_path / "nr_replayed.mcap"
    plant = start(tmp_path, "plant_nr", "vce_plant", DOMAIN_ID,
                  args=("--ros-args", "--params-file", str(ROOT / "config" / "plant.yaml"),
                        "--params-file", str(ROOT / "config" / "nr_plant.yaml")),
                  params=("clock:=sim", f"real_time_factor:={RTF}", f"record:={record}"))
    replay = None
    try:
        listener.spin_until(lambda: listener.clock_s() > 0, 60.0, "nr plant", (plant,))
        replay = start(tmp_path, "replay", "vce_replay", DOMAIN_ID, args=(str(original),),
                       params=("use_sim_time:=true",))
        assert wait_exit(replay, 60.0) == 0, replay.log_path.read_text()
        _wait_clock(listener, listener.clock_s() + 0.3, (plant,), "end of the replay")
    finally:
        if replay is not None:
            stop(replay)
        stop(plant)
    assert plant.returncode == 0 and "Traceback" not in plant.log_path.read_text()
    assert "play improved.mcap done at model time" in replay.log_path.read_text()
    listener.forget()

    seg_a, seg_b = segments(original), segments(record)
    assert [round(w, 6) for w, _, _ in seg_a] == [1.588, 1.3, 1.5]
    assert [round(w, 6) for w, _, _ in seg_b] == [1.588, 1.3, 1.5]
    worst = 0.0
    for ra, rb in zip(window_means(original, seg_a), window_means(record, seg_b)):
        for name in SIGNALS:
            rel = abs(rb[name] - ra[name]) / abs(ra[name])
            worst = max(worst, rel)
            assert rel < 1e-4, (name, ra[name], rb[name])
    print(f"replayed into nr: largest relative difference on settled segments {worst:.2e}")


def _offline_reference(table, step_s, stamps_s):
    """An offline improved run applying ``table`` like commands_from; nL, Tt4 at the stamps."""
    engine = load_engine()
    sim = Simulation(engine, "improved", step_s, Conditions(engine, engine.design_fuel_flow))
    cursor = table.cursor(step_s)
    out = {}
    for stamp in sorted(stamps_s):
        target = int(round(stamp / step_s))
        while sim.steps < target:
            for cmd, value, _ in cursor.due(sim.steps):
                sim.set_command(cmd, value)
            nxt = cursor.next_step()
            k = target if nxt is None else min(target, nxt)
            assert sim.advance(k - sim.steps) == 0
        rec = sim.record()
        out[round(stamp, 6)] = (rec["nl_rpm"], rec["stations"]["4"]["tt_k"])
    return out


def _compare_to_reference(path, table, until_s, min_stamps):
    s = bag_series(path, ("rotor/low_speed", "stations/s4/total_temperature"))
    t_nl, nl = s["rotor/low_speed"]
    t_tt, tt4 = s["stations/s4/total_temperature"]
    assert t_nl == t_tt
    keep = [i for i, t in enumerate(t_nl) if 0.0 < t <= until_s]
    assert len(keep) >= min_stamps
    ref = _offline_reference(table, 0.001, [t_nl[i] for i in keep])
    worst = 0.0
    for i in keep:
        r_nl, r_tt = ref[round(t_nl[i], 6)]
        worst = max(worst, abs(nl[i] / r_nl - 1), abs(tt4[i] / r_tt - 1))
    return worst, len(keep)


def test_commands_from_reruns_the_recording_deterministically(original, listener, tmp_path):
    table = CommandTable.from_run_file(original)
    record = tmp_path / "rerun.mcap"
    plant = start(tmp_path, "plant_rerun", "vce_plant", DOMAIN_ID, params=(
        "solver:=improved", "clock:=sim", "real_time_factor:=0.0", f"commands_from:={original}",
        "actuators:=ideal", f"record:={record}"))
    try:
        _wait_clock(listener, table.duration_s + 0.5, (plant,), "re-run past the table")
    finally:
        stop(plant)
    log = plant.log_path.read_text()
    assert plant.returncode == 0 and "Traceback" not in log, log[-3000:]
    assert "commands_from" in log and "not subscribed" in log
    listener.forget()
    rerun = CommandTable.from_run_file(record)  # the re-run logs the commands it applied
    assert rerun.value_at("fuel_flow", 6.0) == table.value_at("fuel_flow", 6.0)
    until = table.duration_s
    worst_orig, n_orig = _compare_to_reference(original, table, until, 100)
    # as fast as possible: a publish tick holds many steps, so there are fewer stamps
    worst_rerun, n_rerun = _compare_to_reference(record, table, until, 10)
    print(f"commands_from: {n_orig} stamps of the original and {n_rerun} of the re-run match "
          f"the offline re-run to {max(worst_orig, worst_rerun):.1e}")
    assert worst_rerun < 1e-9 and worst_orig < 1e-9
    assert math.isfinite(worst_rerun)


def test_replay_refuses_bad_input(tmp_path):
    import subprocess
    import sys

    bad = subprocess.run([sys.executable, "-m", "vce_ros.nodes.replay_player", str(tmp_path / "none.mcap")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "No such file" in bad.stderr
    rate = subprocess.run([sys.executable, "-m", "vce_ros.nodes.replay_player", "x.mcap", "--rate", "0"],
                          capture_output=True, text=True, timeout=60)
    assert rate.returncode == 2 and "--rate" in rate.stderr
