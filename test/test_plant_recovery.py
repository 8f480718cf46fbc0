"""vce_plant as a real process over DDS: recovery from a failed step, truthful limits, fuzz.

One improved plant on clock sim at 10x real time, recording, started with a nozzle range
widened far below the engine's (``A8_min``, as an operator could) so that a real command
makes the model fail where no steady state exists, and with a Tt4 limit (38 K above the
design point's) that full fuel with the nozzle open exceeds. Its actuators are ideal (commands act at once): the
recovery's holds and re-trims are about the commands the model holds; the actuators' own
dynamics are tested in ``test_plant_devices``. The tests talk to it from this process with
rclpy.
"""
from __future__ import annotations

import math
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from ros_helpers import (Listener, child_env, domain, held_text, held_value, running_plant,
                         start, stop)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.runs.runlog import read_messages

DOMAIN_ID = domain(57)
NS = "/vce"
NL = f"{NS}/rotor/low_speed"
RPM = 2 * math.pi / 60
ENGINE = load_engine()
LIMITS = command_limits(ENGINE)
A8, ALT, WF = ENGINE.prm.a8_design, ENGINE.prm.alt_design, ENGINE.design_fuel_flow
TT4_LIMIT_K = round(ENGINE.design.stations["4"][1]) + 38.0  # above design, below full fuel
DESIGN = {"fuel_flow": WF, "nozzle_area": A8, "lpt_guide_area": ALT, "mode": "double_bypass"}
CMD_TYPES = {"fuel_flow": Float64, "nozzle_area": Float64, "lpt_guide_area": Float64,
             "mode": String}


@pytest.fixture(scope="module")
def plant(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recovery")
    record = tmp / "recovery.mcap"
    proc = start(tmp, "plant", "vce_plant", DOMAIN_ID, params=(
        "solver:=improved", "clock:=sim", "real_time_factor:=10.0", "publish_rate:=2.0",
        "diagnostics_period:=2.0", f"A8_min:={0.25 * A8}", f"tt4_limit_k:={TT4_LIMIT_K}",
        'published_stations:=["4"]', "actuators:=ideal", f"record:={record}"))
    lis = Listener(DOMAIN_ID, {"/clock": Clock, "/diagnostics": DiagnosticArray,
                               NL: JointState},
                   publish={f"{NS}/cmd/{c}": t for c, t in CMD_TYPES.items()},
                   name="recovery_probe", keep=("/clock",))
    proc.record, proc.lis = record, lis
    with running_plant(proc, lis):
        yield proc


def _send(lis, cmd, value):
    """A command; a numeric one again until the plant holds it (``Listener.send_held``)."""
    if cmd == "mode":
        lis.pubs[f"{NS}/cmd/{cmd}"].publish(String(data=value))
    else:
        lis.send_held(f"{NS}/cmd/{cmd}", value)


def _model(plant):
    """{key: value} of the latest model status on /diagnostics."""
    msg = plant.lis.last["/diagnostics"]
    status = next(s for s in msg.status if s.name.endswith(": model"))
    return {kv.key: kv.value for kv in status.values}


def _wait_model_time(plant, dt, what):
    plant.lis.wait_model_s(dt, (plant,), what)


def _nl_rpm(plant):
    return plant.lis.last[NL].velocity[0] / RPM


def _stamp_s(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _holds_design(msg):
    """True when a /diagnostics message's commands status holds all of ``DESIGN``."""
    return all(held_text(msg, c) == v if c == "mode" else held_value(msg, c) == pytest.approx(v)
               for c, v in DESIGN.items())


def _back_to_design(plant):
    """The design command, then 4 s of model time: until an nL sample stamped that late is in.

    Model time from the plant's own stamps: the /diagnostics message that first holds the
    whole design command, then an nL sample 4 s after it. A test process starved of the CPU
    reads /clock and the samples in turn, late, so its latest /clock can be seconds behind
    the plant (CI: an nL sample 4 s after that /clock still preceded the re-trim the design
    command made).
    """
    lis = plant.lis
    for cmd, value in DESIGN.items():
        _send(lis, cmd, value)
    lis.spin_until(lambda: _holds_design(lis.last.get("/diagnostics")), 60.0,
                   "the design command held", (plant,))
    due_s = _stamp_s(lis.last["/diagnostics"]) + 4.0
    lis.spin_until(lambda: _stamp_s(lis.last[NL]) >= due_s, 60.0,
                   "an nL sample 4 s after the design command", (plant,))


def _assert_nl_at_design(plant):
    ratio = _nl_rpm(plant) / ENGINE.design.n_rpm[0]
    assert abs(ratio - 1) < 1e-3, f"nL at {ratio:.4f} of design; model status {_model(plant)}"


def test_forced_failure_recovers_and_design_command_brings_design_back(plant):
    lis = plant.lis
    _send(lis, "nozzle_area", 0.3 * A8)  # accepted (A8_min widened), no steady state there
    lis.spin_until(lambda: _model(plant).get("recovery_state") == "holding", 60.0,
                   "the failure and the hold", (plant,))
    d = _model(plant)
    assert d["failure_episodes"] == "1" and d["converged"] == "False"
    assert "step failed" in d["last_failure_cause"] and d["last_failure_time_s"]
    t_hold = lis.clock_s()
    _wait_model_time(plant, 2.0, "model time while holding")
    assert _model(plant)["recovery_state"] == "holding"
    _back_to_design(plant)
    d = _model(plant)
    assert d["recovery_state"] in ("running", "recovering") and d["converged"] == "True"
    assert d["last_recovery"].startswith("re-trim at the held commands")
    _assert_nl_at_design(plant)
    clocks = [m.clock.sec + 1e-9 * m.clock.nanosec for m in lis.all["/clock"]]
    assert clocks[0] < t_hold < clocks[-1]
    assert all(b > a for a, b in zip(clocks, clocks[1:])), "sim time stood still"
    log = plant.log_path.read_text()
    assert log.count("model step failed") == 1 and "Traceback" not in log


def test_overspeed_is_not_converged_and_exceedances_carry_values(plant):
    lis = plant.lis
    _send(lis, "fuel_flow", LIMITS["fuel_flow"][1])
    _send(lis, "nozzle_area", LIMITS["nozzle_area"][1])
    lis.spin_until(lambda: _model(plant)["overspeed"] != "none", 60.0, "overspeed", (plant,))
    _wait_model_time(plant, 3.0, "3 s at full fuel")
    d = _model(plant)
    assert d["converged"] == "False" and d["off_map"] == "none" and d["surge"] == "none"
    assert "nL" in d["overspeed"] and "% of design, above 105 %" in d["overspeed"]
    assert _nl_rpm(plant) > 1.05 * ENGINE.design.n_rpm[0]
    assert d["over_temperature"].startswith("Tt4 ") and \
        f"above the limit {TT4_LIMIT_K:.0f} K" in d["over_temperature"]
    assert float(d["tt4_k"]) > TT4_LIMIT_K
    _back_to_design(plant)
    d = _model(plant)
    assert d["converged"] == "True" and d["overspeed"] == "none"
    assert d["over_temperature"] == "none"


COMMAND = st.one_of(
    st.tuples(st.sampled_from(("fuel_flow", "nozzle_area", "lpt_guide_area")),
              st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                        st.sampled_from([v for k in ("fuel_flow", "nozzle_area",
                                                     "lpt_guide_area")
                                         for v in LIMITS[k][:2]]))),
    st.tuples(st.just("mode"), st.one_of(st.sampled_from(("single_bypass", "double_bypass")),
                                         st.text(max_size=40))))


@settings(max_examples=8, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(COMMAND, min_size=1, max_size=60))
def test_random_command_bursts_never_stop_time_or_publish_non_finite(plant, burst):
    lis = plant.lis
    for cmd, value in burst:  # as sent, rejected or not (a burst, not a confirmed command)
        lis.pubs[f"{NS}/cmd/{cmd}"].publish(String(data=value) if cmd == "mode"
                                            else Float64(data=value))
    t0 = lis.clock_s()
    _wait_model_time(plant, 1.0, "model time after a burst")
    assert lis.clock_s() > t0 and plant.poll() is None
    assert math.isfinite(_nl_rpm(plant)) and math.isfinite(float(_model(plant)["tt4_k"]))


def test_design_state_after_the_fuzz_and_run_file_holds_the_exceedances(plant):
    _back_to_design(plant)
    _assert_nl_at_design(plant)
    stop(plant, signal.SIGINT)
    assert plant.returncode == 0 and "Traceback" not in plant.log_path.read_text()
    clocks, overspeed = [], []
    for schema, channel, message in read_messages(plant.record):
        if channel.topic == "/clock":
            clocks.append(message.log_time)
        elif channel.topic == "/diagnostics":
            msg = deserialize_message(message.data, DiagnosticArray)
            overspeed += [kv.value for s in msg.status for kv in s.values
                          if kv.key == "overspeed" and kv.value != "none"]
    assert len(clocks) > 40 and all(b > a for a, b in zip(clocks, clocks[1:]))
    assert overspeed and all("% of design" in v for v in overspeed)


def _anon_rss_kb(pid):
    """Resident anonymous memory of a process (heap and the like, what a leak grows), kB.

    Not VmRSS: that counts the file-backed pages of the shared libraries too, which the
    page cache maps in and out (llvmlite's 40 MB more on a fresh clone, whose files were
    just written, and rising as the run touches more of them).
    """
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("RssAnon:"))


def test_memory_is_flat_while_recording_as_fast_as_possible(tmp_path):
    """Anonymous RSS after 180-300 s of model time vs after 480-600 s (rtf 0, recording).

    The first minutes settle the allocator's and DDS's buffers: on a loaded host they grew by
    up to 1.2 MB over them, in steps of some hundred kB, then stayed. A leak of 22 bytes a
    recorded message (77 topics at 2 Hz) adds the 1 MB allowed between the two windows.
    """
    proc = start(tmp_path, "fast", "vce_plant", domain(58), params=(
        "clock:=sim", "real_time_factor:=0.0", "publish_rate:=2.0",
        f"record:={tmp_path / 'fast.mcap'}"))
    lis = Listener(domain(58), {"/clock": Clock}, name="memory_probe")
    try:
        samples = {}
        for model_s in range(60, 601, 60):
            lis.spin_until(lambda: lis.clock_s() >= model_s, 300.0, f"model time {model_s} s",
                           (proc,))
            samples[model_s] = _anon_rss_kb(proc.pid)
    finally:
        lis.close()
        stop(proc)
    growth_kb = min(samples[t] for t in (480, 540, 600)) - max(samples[t] for t in (180, 240, 300))
    assert growth_kb < 1024, samples
    assert "Traceback" not in proc.log_path.read_text()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_under_a_busy_step_loop_ends_cleanly(tmp_path, sig):
    """A signal inside a long tick ends the plant with exit 0 and nothing logged above INFO.

    At real_time_factor 0 a tick steps the model for as long as it may, publishing as it
    goes; a signal then lands inside that callback. The plant used to shut its context down
    at once, and the callback's next publish logged FATAL ("publisher's context is invalid").
    Now the callback finishes, the spin ends, the run file is closed, every /clock message in
    the file advancing.
    """
    record = tmp_path / "busy.mcap"
    proc = start(tmp_path, "busy", "vce_plant", domain(58), params=(
        "clock:=sim", "real_time_factor:=0.0", "publish_rate:=50.0", f"record:={record}"))
    lis = Listener(domain(58), {"/clock": Clock}, name="signal_probe")
    try:
        lis.spin_until(lambda: lis.clock_s() >= 5.0, 300.0, "model time 5 s", (proc,))
    finally:
        lis.close()
        stop(proc, sig)
    log = proc.log_path.read_text()
    assert proc.returncode == 0, log
    for word in ("FATAL", "ERROR", "WARN", "Traceback", "Failed to publish"):
        assert word not in log, log
    assert "run recorded to" in log
    clocks = [m.log_time for _, channel, m in read_messages(record) if channel.topic == "/clock"]
    assert len(clocks) > 100 and all(b > a for a, b in zip(clocks, clocks[1:]))


# the signalled plants' sample rate: their files (hundreds of seconds of model time each) are
# read whole, message by message, by this process (at 10 Hz that took 13 s more of its CPU)
MOMENTS_PUBLISH_RATE_HZ = 2.0
# moments, s: within a start (from the first import on), and after the plant's first log line
# (its step loop has begun: busy at real_time_factor 0, a core a second)
MOMENTS_IN_START_S = 2.0
MOMENTS_IN_LOOP_S = 1.5


def _signal_at_a_moment(run, rng):
    """Signal ``run`` at a random moment of its start or of its step loop; (signal, when, out).

    ``out``: what the plant printed up to the signal. A plant that ends before its first line
    is not signalled (its exit and output are checked all the same).
    """
    sig = rng.choice((signal.SIGINT, signal.SIGTERM))
    if rng.random() < 0.5:
        delay_s = rng.uniform(0.0, MOMENTS_IN_START_S)
        time.sleep(delay_s)
        run.send_signal(sig)
        return sig, f"{delay_s:.2f} s after the start", ""
    delay_s = rng.uniform(0.0, MOMENTS_IN_LOOP_S)
    first = run.stdout.readline()  # the loop's first line; "" if the plant ended first
    if first:
        time.sleep(delay_s)
        run.send_signal(sig)
    return sig, f"{delay_s:.2f} s after its first line", first


def test_signals_at_random_moments_of_a_start_and_a_run_end_every_plant_cleanly(tmp_path):
    """Ten plants (the console script, as a user starts it) signalled at random moments.

    From the first import to a busy step loop (half of the moments in the start, half after
    the plant's first log line): each exits 0 with nothing above INFO in its output, and a run
    file it began opens in ``mcap``'s reader to its last message.
    """
    rng = random.Random(31)
    script = Path(sys.executable).parent / "vce_plant"
    for i in range(10):
        record = tmp_path / f"moment_{i}.mcap"
        run = subprocess.Popen(
            [str(script), "--ros-args", "-p", "clock:=sim", "-p", "real_time_factor:=0.0",
             "-p", f"publish_rate:={MOMENTS_PUBLISH_RATE_HZ}", "-p", f"record:={record}"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env=child_env(domain(58)))
        sig, when, first = _signal_at_a_moment(run, rng)
        out = first + run.communicate(timeout=60)[0]
        what = f"{sig.name} {when}:\n{out}"
        assert run.returncode == 0, what
        for word in ("FATAL", "ERROR", "WARN", "Traceback", "Failed to publish"):
            assert word not in out, what
        if record.exists():  # the plant had begun its run file: it says how much it holds
            with open(record, "rb") as f:
                read = sum(1 for _ in make_reader(f).iter_messages())
            assert f"run recorded to {record} ({read} messages)" in out, what
