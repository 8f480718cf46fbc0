"""Playback true to model time, as real processes over DDS.

- E2 played by ``vce_scenario`` into a sim-clock plant at 5 x and as fast as possible: the
  plant ends the run by itself (``stop_when: commands_end``, exit 0); every recorded fuel
  command is on the scenario's 100 Hz grid within one model step; against the offline run of
  the same scenario through the same devices (``vce_sim run --devices modelled``, an
  independent process with no DDS): nL RMSE at most 0.01 %, fuel flow at most 0.1 %.
- That run replayed by ``vce_replay`` into a second plant of the same solver (5 x): nL and
  thrust RMSE against it at most 0.01 %, J at least 4.9999.
- ``run_duration_s`` ends a run at its model time with the run file whole, dated: its log
  times are the run's start (UTC) plus model time in ``mcap``'s reader and ``rosbags``, its
  header stamps model time; a table that is not one is refused on ``~/events`` and the plant
  runs on.
"""
import datetime
import subprocess
import sys
import time

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from ros_helpers import Listener, domain, start, stop, wait_exit
from vce_ros.runs.runlog import read_messages, read_run_metadata
from vce_ros.tools.compare import compare

SCENARIO_DOMAIN = domain(105)
STOP_DOMAIN = domain(106)
NS = "/vce"
STEP_NS = 1_000_000  # the improved plant's 1 ms step
GRID_NS = 10_000_000  # the scenario's 100 Hz


def _play(tmp, name, player, rtf, record, dom):
    """A sim-clock plant (stop_when commands_end) played by ``player`` (args); both exit 0."""
    plant = start(tmp, f"plant_{name}", "vce_plant", dom, params=(
        "clock:=sim", f"real_time_factor:={rtf}", f"record:={record}",
        "stop_when:=commands_end"))
    proc = start(tmp, f"player_{name}", player[0], dom, args=player[1:],
                 params=("use_sim_time:=true",))
    try:
        assert wait_exit(proc, 240) == 0, proc.log_path.read_text()[-3000:]
        assert wait_exit(plant, 60) == 0, plant.log_path.read_text()[-3000:]
    finally:
        stop(proc)
        stop(plant)
    log = plant.log_path.read_text()
    assert "run ends: the commands of" in log and "Traceback" not in log
    return record


@pytest.fixture(scope="module")
def offline(tmp_path_factory):
    """E2 offline through the plant's devices (vce_sim run in its own process)."""
    out = tmp_path_factory.mktemp("offline") / "e2_devices.mcap"
    subprocess.run([sys.executable, "-m", "vce_ros.tools.cli", "run", "e2_fuel_cut",
                    "--solver", "improved", "--devices", "modelled", "--out", str(out),
                    "--json"], check=True, capture_output=True, timeout=600)
    return out


@pytest.fixture(scope="module")
def played(tmp_path_factory):
    """E2 played by vce_scenario into a 5 x sim-clock plant: the run file."""
    tmp = tmp_path_factory.mktemp("played")
    return _play(tmp, "scenario", ("vce_scenario", "e2_fuel_cut"), 5.0, tmp / "run.mcap",
                 SCENARIO_DOMAIN)


def _fuel_times_ns(path):
    return [m.log_time for _, c, m in read_messages(path) if c.topic == f"{NS}/cmd/fuel_flow"]


def _rmse(result, name):
    return result["signals"][name]["rmse_pct"]


def _check_against_offline(run, offline):
    times = _fuel_times_ns(run)
    assert len(times) == 601  # 6 s at 100 Hz, t = 0 included
    offsets = [t - times[0] for t in times]
    assert all(abs(off - k * GRID_NS) < STEP_NS for k, off in enumerate(offsets))
    result, _, _ = compare(offline, run)
    assert _rmse(result, "nl_rpm") <= 0.01
    assert _rmse(result, "fuel_flow_kg_s") <= 0.1
    return result


def test_scenario_into_a_5x_plant_is_the_offline_run(played, offline):
    result = _check_against_offline(played, offline)
    print(f"5x: nL RMSE {_rmse(result, 'nl_rpm'):.2e} %, fuel "
          f"{_rmse(result, 'fuel_flow_kg_s'):.2e} %")


def test_scenario_into_an_as_fast_as_possible_plant_is_the_offline_run(tmp_path, offline):
    run = _play(tmp_path, "fast", ("vce_scenario", "e2_fuel_cut"), 0.0, tmp_path / "fast.mcap",
                SCENARIO_DOMAIN)
    _check_against_offline(run, offline)


def test_replay_into_a_same_solver_plant_gives_the_run_back(played, tmp_path):
    replay = _play(tmp_path, "replay", ("vce_replay", str(played)), 5.0,
                   tmp_path / "replay.mcap", SCENARIO_DOMAIN)
    result, _, _ = compare(played, replay)
    assert _rmse(result, "nl_rpm") <= 0.01 and _rmse(result, "thrust_n") <= 0.01
    assert result["J"]["total"] >= 4.9999
    a, b = _fuel_times_ns(played), _fuel_times_ns(replay)
    assert len(a) == len(b) and all(
        (tb - b[0]) - (ta - a[0]) == 0 for ta, tb in zip(a, b))  # the same grid, no burst


def test_run_duration_ends_the_run_at_its_model_time(tmp_path):
    record = tmp_path / "bounded.mcap"
    plant = start(tmp_path, "plant", "vce_plant", STOP_DOMAIN, params=(
        "clock:=sim", "real_time_factor:=0.0", "run_duration_s:=2.0", f"record:={record}"))
    try:
        assert wait_exit(plant, 120) == 0, plant.log_path.read_text()[-3000:]
    finally:
        stop(plant)
    origin = int(read_run_metadata(record)["log_time_origin_ns"])
    stamps = [m.log_time - origin for _, c, m in read_messages(record)
              if c.topic == f"{NS}/rotor/low_speed"]
    assert stamps[-1] == 2_000_000_000 and len(stamps) == 201
    assert "run_duration_s 2 s of model time reached" in plant.log_path.read_text()
    _dated_today(record, origin)


def _dated_today(record, origin):
    """Both readers see the run on its real date; the header stamps keep model time."""
    now = time.time_ns()
    assert now - 600e9 < origin < now  # the plant started a moment ago
    with open(record, "rb") as f:
        first = next(make_reader(f).iter_messages(log_time_order=True))
    assert first[2].log_time == origin
    with AnyReader([record]) as reader:
        assert reader.start_time == origin
        day = datetime.datetime.fromtimestamp(reader.start_time * 1e-9, datetime.timezone.utc)
        assert day.date() == datetime.datetime.now(datetime.timezone.utc).date() or \
            (now - origin) < 600e9  # a run started just before midnight UTC
        connection = next(c for c in reader.connections if c.topic == f"{NS}/rotor/low_speed")
        _, _, raw = next(reader.messages([connection]))
        msg = reader.deserialize(raw, connection.msgtype)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)  # model time 0


def test_a_bad_table_is_refused_and_the_plant_runs_on(tmp_path):
    plant = start(tmp_path, "plant", "vce_plant", STOP_DOMAIN, params=(
        "clock:=sim", "real_time_factor:=1.0"))
    lis = Listener(STOP_DOMAIN, {f"{NS}/vce_plant/events": String},
                   publish={f"{NS}/vce_plant/play": String}, keep=(f"{NS}/vce_plant/events",))
    try:
        pub = lis.pubs[f"{NS}/vce_plant/play"]
        lis.spin_until(lambda: pub.get_subscription_count() > 0
                       and lis.node.count_publishers(f"{NS}/vce_plant/events") > 0, 120.0,
                       "the plant's ~/play", (plant,))
        matched = time.monotonic() + 0.5  # the plant's side of the match too
        lis.spin_until(lambda: time.monotonic() > matched, 5.0, "the match")
        pub.publish(String(data='{"events": [[0.0, "fuel_flow", "lots"]]}'))
        lis.spin_until(lambda: lis.all[f"{NS}/vce_plant/events"], 20.0, "an event", (plant,))
        text = lis.all[f"{NS}/vce_plant/events"][0].data
        assert text.startswith("play refused: command table event") and "fuel_flow must be " \
            "a number" in text
        assert plant.poll() is None
    finally:
        lis.close()
        stop(plant)
    assert plant.returncode == 0
