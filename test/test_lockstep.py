"""Lockstep, services and model-time rates of vce_plant, as real processes over DDS.

- Two lockstep runs of vce_plant + vce_speed_controller (three processes with this one,
  which only watches /clock) give the same run-file messages, byte for byte, commands
  included, up to a model time both passed.
- A lockstep plant driven from this process: ``~/step`` and acks advance exactly one sample
  period; a stale ack does not; commands announced by an ack are applied in its period;
  ``~/pause`` holds acks back; ``~/trim`` reaches a thrust target; ``~/reset`` returns to
  the initial trim and marks ``~/events``.
- clock sim, free running: samples and /clock every 1/publish_rate of model time,
  /diagnostics every diagnostics_period of model time, status names without a slash and a
  hardware id, under a remapped namespace; a second /clock publisher is warned about; a
  plant with ``clock_publish: none`` publishes no /clock.
- ``clock_publish: step``: a /clock at every model step (1 ms), the outputs at every sample.
"""
from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String, UInt64MultiArray
from std_srvs.srv import SetBool, Trigger

from ros_helpers import Listener, domain, start, stop
from vce_ros.runs.runlog import read_messages, read_run_metadata

LOOP_DOMAIN = domain(98)
DRIVE_DOMAIN = domain(99)
RATE_DOMAIN = domain(100)
STEP_CLOCK_DOMAIN = domain(101)
NS = "/vce"
PLANT = f"{NS}/vce_plant"
PERIOD_NS = 10_000_000  # publish_rate 100 Hz
LOCKSTEP = ("clock:=sim", "sync:=lockstep", "solver:=improved", "initial_fuel_flow:=1.3365",
            "log_time:=model")  # model-time log times: two runs give identical files


def _run_loop(tmp_path, record):
    """One lockstep closed loop to model time 2.1 s; returns the plant's log text."""
    plant = start(tmp_path, "plant", "vce_plant", LOOP_DOMAIN,
                  params=LOCKSTEP + (f"record:={record}",))
    ctl = start(tmp_path, "controller", "vce_speed_controller", LOOP_DOMAIN,
                params=("sync:=lockstep", "nl_demand_rpm:=8000.0"))
    lis = Listener(LOOP_DOMAIN, {"/clock": Clock})
    try:
        lis.spin_until(lambda: lis.clock_s() >= 2.1, 180.0, "2.1 s of lockstep", (plant, ctl))
    finally:
        lis.close()
        stop(ctl)
        stop(plant)
    assert plant.returncode == 0, plant.log_path.read_text()[-2000:]
    return plant.log_path.read_text()


def _messages(path, until_ns):
    return [(c.topic, m.log_time, bytes(m.data)) for _, c, m in read_messages(path)
            if m.log_time <= until_ns]


def test_two_lockstep_runs_give_the_same_messages(tmp_path):
    record = tmp_path / "run.mcap"
    _run_loop(tmp_path, record)
    first = tmp_path / "first.mcap"
    record.rename(first)
    _run_loop(tmp_path, record)
    a, b = _messages(first, 2_000_000_000), _messages(record, 2_000_000_000)
    commands = [m for m in a if m[0] == f"{NS}/cmd/fuel_flow"]
    assert len(commands) == 200  # one a period from the second sample on, at its stamp
    assert [t for _, t, _ in commands] == [k * PERIOD_NS for k in range(1, 201)]
    assert len(a) == len(b) and a == b
    meta = read_run_metadata(record)
    assert "started_utc" not in meta and meta == read_run_metadata(first)
    speeds = [m for m in a if m[0] == f"{NS}/rotor/low_speed"]
    assert [t for _, t, _ in speeds] == [k * PERIOD_NS for k in range(201)]


@pytest.fixture
def driven(tmp_path):
    plant = start(tmp_path, "plant", "vce_plant", DRIVE_DOMAIN, params=LOCKSTEP + (
        'published_stations:=["4"]', "lockstep_timeout_s:=1.0"))
    lis = Listener(DRIVE_DOMAIN, {"/clock": Clock, f"{NS}/rotor/low_speed": JointState,
                                  f"{NS}/thrust": WrenchStamped,
                                  f"{PLANT}/events": String, "/diagnostics": DiagnosticArray},
                   publish={f"{NS}/lockstep/ack": UInt64MultiArray,
                            f"{NS}/cmd/fuel_flow": Float64},
                   keep=(f"{PLANT}/events",))
    try:
        lis.spin_until(lambda: lis.clock_s() == 0.0 and f"{NS}/thrust" in lis.last, 120.0,
                       "the sample at t = 0", (plant,))
        yield plant, lis
    finally:
        lis.close()
        stop(plant)


def _clock_ns(lis):
    c = lis.last["/clock"].clock
    return c.sec * 1_000_000_000 + c.nanosec


def _wait_clock(lis, t_ns, plant):
    lis.spin_until(lambda: "/clock" in lis.last and _clock_ns(lis) == t_ns, 20.0,
                   f"/clock {t_ns} ns", (plant,))


def _trigger(lis, name, plant):
    return lis.call(Trigger, f"{PLANT}/{name}", Trigger.Request(), procs=(plant,))


def _loop_values(lis, plant, pred):
    def ready():
        msg = lis.last.get("/diagnostics")
        return msg is not None and pred({kv.key: kv.value for s in msg.status
                                         if s.name == "vce_plant: loop" for kv in s.values})
    lis.spin_until(ready, 20.0, "loop diagnostics", (plant,))


def _ack(lis, k, commands=0):
    lis.pubs[f"{NS}/lockstep/ack"].publish(UInt64MultiArray(data=[k * PERIOD_NS, commands]))


def _stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_step_ack_pause_trim_and_reset(driven):
    plant, lis = driven
    nl0 = lis.last[f"{NS}/rotor/low_speed"].velocity[0]
    for k in range(1, 4):
        assert _trigger(lis, "step", plant).success
        _wait_clock(lis, k * PERIOD_NS, plant)
    # an ack of another sample is stale: nothing moves; after lockstep_timeout_s the plant
    # reports the stall (log line, /diagnostics) and goes on waiting
    _ack(lis, 1)
    _loop_values(lis, plant, lambda kv: kv.get("lockstep_stale_acks") == "1"
                 and int(kv["lockstep_stalls"]) >= 1)
    assert "lockstep: nothing for 1 s" in plant.log_path.read_text()
    assert _clock_ns(lis) == 3 * PERIOD_NS
    # the ack announces one command: the period goes once it is in, with it applied
    _ack(lis, 3, commands=1)
    lis.pubs[f"{NS}/cmd/fuel_flow"].publish(Float64(data=1.2))
    _wait_clock(lis, 4 * PERIOD_NS, plant)
    # paused, an ack waits (~/step still goes); resuming lets the held ack go
    assert lis.call(SetBool, f"{PLANT}/pause", SetBool.Request(data=True)).success
    assert _trigger(lis, "step", plant).success
    _wait_clock(lis, 5 * PERIOD_NS, plant)
    _ack(lis, 5)
    lis.forget(0.5)
    assert "/clock" not in lis.last or _clock_ns(lis) == 5 * PERIOD_NS
    assert lis.call(SetBool, f"{PLANT}/pause", SetBool.Request(data=False)).success
    _wait_clock(lis, 6 * PERIOD_NS, plant)
    # trim to 50 kN: one period later the plant is at that steady state
    assert all(r.successful for r in lis.set_parameters(PLANT, {
        "trim_target": "thrust", "trim_value": 50000.0}, procs=(plant,)))
    reply = _trigger(lis, "trim", plant)
    assert reply.success, reply.message
    assert _trigger(lis, "step", plant).success
    lis.spin_until(lambda: _stamp_ns(lis.last[f"{NS}/thrust"]) == 7 * PERIOD_NS, 20.0,
                   "thrust at 70 ms", (plant,))
    assert lis.last[f"{NS}/thrust"].wrench.force.x == pytest.approx(50000.0, rel=1e-4)
    # reset: the initial trim again (the start's nL), marked on ~/events
    reply = _trigger(lis, "reset", plant)
    assert reply.success and "reset to the initial trim" in reply.message
    assert _trigger(lis, "step", plant).success
    lis.spin_until(lambda: _stamp_ns(lis.last[f"{NS}/rotor/low_speed"]) == 8 * PERIOD_NS,
                   20.0, "nL at 80 ms", (plant,))
    assert lis.last[f"{NS}/rotor/low_speed"].velocity[0] == pytest.approx(nl0, rel=1e-7)
    lis.spin_until(lambda: len(lis.all[f"{PLANT}/events"]) == 2, 20.0, "two events", (plant,))
    first, second = (m.data for m in lis.all[f"{PLANT}/events"])
    assert first.startswith("trim to thrust 50000 N (fuel flow ") and " at t = 0.060 s" in first
    assert second.startswith("reset to the initial trim at t = 0.070 s")


def test_wall_clock_plant_refuses_pause_and_step(tmp_path):
    plant = start(tmp_path, "plant", "vce_plant", DRIVE_DOMAIN, params=("clock:=wall",))
    lis = Listener(DRIVE_DOMAIN, {})
    try:
        reply = lis.call(SetBool, f"{PLANT}/pause", SetBool.Request(data=True), 120.0,
                         (plant,))
        assert not reply.success and "clock sim" in reply.message
        assert not _trigger(lis, "step", plant).success
    finally:
        lis.close()
        stop(plant)


def test_model_time_rates_names_and_clock_ownership(tmp_path):
    left = "/left"
    plant = start(tmp_path, "left", "vce_plant", RATE_DOMAIN,
                  args=("--ros-args", "-r", f"__ns:={left}"), params=(
                      "clock:=sim", "real_time_factor:=2.0", "publish_rate:=20.0",
                      "diagnostics_period:=0.5", 'published_stations:=["4"]'))
    quiet = start(tmp_path, "right", "vce_plant", RATE_DOMAIN,
                  args=("--ros-args", "-r", "__ns:=/right"), params=(
                      "clock:=sim", "clock_publish:=none", 'published_stations:=["4"]',
                      "hardware_id:=right_engine"))
    lis = Listener(RATE_DOMAIN, {"/clock": Clock, "/diagnostics": DiagnosticArray,
                                 "/right/rotor/low_speed": JointState},
                   publish={"/clock": Clock}, keep=("/clock", "/diagnostics"))
    procs = (plant, quiet)
    try:
        lis.spin_until(lambda: len(lis.all["/clock"]) >= 40
                       and "/right/rotor/low_speed" in lis.last
                       and {"left/vce_plant", "right_engine"} <= {
                           s.hardware_id for m in lis.all["/diagnostics"] for s in m.status},
                       120.0, "samples and both plants' diagnostics", procs)
        clocks = [m.clock.sec * 10**9 + m.clock.nanosec for m in lis.all["/clock"]]
        assert all(t % 50_000_000 == 0 for t in clocks), clocks[:20]  # 20 Hz of model time
        # every sample, but a starved listener may miss a few of those DDS keeps (last 10)
        gaps = [b - a for a, b in zip(clocks, clocks[1:])]
        assert min(gaps) == 50_000_000 and gaps.count(50_000_000) >= 0.9 * len(gaps), gaps
        diags = {}
        for msg in lis.all["/diagnostics"]:
            for s in msg.status:
                diags.setdefault((s.name, s.hardware_id), []).append(
                    msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
        assert {"vce_plant: loop", "vce_plant: model", "vce_plant: commands",
                "vce_plant: faults"} == {name for name, _ in diags}
        assert {hw for _, hw in diags} == {"left/vce_plant", "right_engine"}
        # a frame id per engine (the namespace), none on /diagnostics (diagnostic_updater's)
        assert lis.last["/right/rotor/low_speed"].header.frame_id == "right"
        assert {m.header.frame_id for m in lis.all["/diagnostics"]} == {""}
        left_stamps = diags[("vce_plant: loop", "left/vce_plant")]
        assert all(t % 500_000_000 == 0 for t in left_stamps) and len(left_stamps) >= 3
        # this process publishes /clock too: the left plant warns (the right one has none)
        fake = Clock()
        # (discovery may name this node late: the warning then repeats with the name)
        lis.spin_until(lambda: lis.pubs["/clock"].publish(fake) or "another publisher ("
                       "/test_listener)" in plant.log_path.read_text(), 60.0,
                       "the warning naming this node", procs)
        assert "another publisher" not in quiet.log_path.read_text()
    finally:
        lis.close()
        stop(quiet)
        stop(plant)


def test_lockstep_needs_the_sim_clock(tmp_path):
    plant = start(tmp_path, "plant", "vce_plant", DRIVE_DOMAIN, params=("sync:=lockstep",))
    assert plant.wait(timeout=120) == 2
    stop(plant)
    assert "needs clock 'sim'" in plant.log_path.read_text()



def test_clock_publish_step_stamps_every_model_step(tmp_path):
    step_ns, per_sample = 1_000_000, 5  # step 1 ms, publish_rate 200 Hz: 5 steps a sample
    plant = start(tmp_path, "plant", "vce_plant", STEP_CLOCK_DOMAIN, params=LOCKSTEP + (
        "clock_publish:=step", "step:=0.001", "publish_rate:=200.0",
        'published_stations:=["4"]'))
    lis = Listener(STEP_CLOCK_DOMAIN, {"/clock": Clock, f"{NS}/rotor/low_speed": JointState},
                   keep=("/clock", f"{NS}/rotor/low_speed"))
    try:
        lis.spin_until(lambda: f"{NS}/rotor/low_speed" in lis.last, 120.0, "the sample at t = 0",
                       (plant,))
        for k in range(1, 4):  # three sample periods, one ~/step each
            assert _trigger(lis, "step", plant).success
            _wait_clock(lis, k * per_sample * step_ns, plant)
    finally:
        lis.close()
        stop(plant)
    clocks = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for m in lis.all["/clock"]]
    moved = [t for t in clocks if t > 0]  # t = 0 is republished until the first step
    assert moved == [k * step_ns for k in range(1, 3 * per_sample + 1)], clocks
    speeds = [_stamp_ns(m) for m in lis.all[f"{NS}/rotor/low_speed"]]
    assert [t for t in speeds if t > 0] == [k * per_sample * step_ns for k in range(1, 4)]
