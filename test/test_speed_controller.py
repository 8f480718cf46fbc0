"""vce_speed_controller closes the loop with vce_plant over DDS (two processes, sim clock).

The plant runs the improved model on a simulated /clock at 5x real time and records its run;
the controller runs on that clock (use_sim_time). A 10 % of design nL demand step (7200 ->
8000 rpm) must settle within 2 % (of the step) in under 5 s of model time, without
overshooting the Tt4 limit. The figures are taken from the plant's own run file.
"""
from __future__ import annotations

import signal

import pytest
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from ros_helpers import Listener, bag_series, domain, start, stop
from vce_ros.control.law import ControlConfig, step_metrics

DOMAIN_ID = domain(72)
NS = "/vce"
RTF = 5.0
START_RPM, TARGET_RPM = 7200.0, 8000.0


@pytest.fixture
def loop(tmp_path):
    record = tmp_path / "closed_loop.mcap"
    plant = start(tmp_path, "plant", "vce_plant", DOMAIN_ID, params=(
        "solver:=improved", "clock:=sim", f"real_time_factor:={RTF}", "publish_rate:=40.0",
        "initial_fuel_flow:=1.3365", 'published_stations:=["4"]', f"record:={record}"))
    ctl = start(tmp_path, "controller", "vce_speed_controller", DOMAIN_ID, params=(
        "use_sim_time:=true", f"nl_demand_rpm:={START_RPM}", "rate_hz:=100.0"))
    lis = Listener(DOMAIN_ID, {"/clock": Clock, f"{NS}/rotor/low_speed": JointState,
                               f"{NS}/controller/active": String},
                   publish={f"{NS}/cmd/nl_demand": Float64})
    try:
        yield plant, ctl, lis, record
    finally:
        lis.close()
        stop(ctl)
        stop(plant)


def test_closed_loop_follows_10_percent_nl_step(loop):
    plant, ctl, lis, record = loop
    procs = (plant, ctl)
    pub = lis.pubs[f"{NS}/cmd/nl_demand"]
    lis.spin_until(lambda: lis.clock_s() > 0 and pub.get_subscription_count() > 0, 60.0,
                   "plant clock and controller", procs)
    lis.spin_until(lambda: "closing the loop" in ctl.log_path.read_text(), 30.0,
                   "controller start", procs)
    t_hold = lis.clock_s() + 2.0
    lis.spin_until(lambda: lis.clock_s() >= t_hold, 30.0, "2 s at the start demand", procs)
    t_step = lis.clock_s()  # the demand reaches the controller at or after this model time
    pub.publish(Float64(data=TARGET_RPM))
    lis.spin_until(lambda: lis.clock_s() >= t_step + 6.0, 30.0, "6 s after the step", procs)
    stop(ctl)
    stop(plant, signal.SIGINT)
    assert plant.returncode == 0, plant.log_path.read_text()[-2000:]
    for p in procs:
        assert "Traceback" not in p.log_path.read_text(), p.log_path.read_text()[-3000:]

    s = bag_series(record, ("rotor/low_speed", "stations/s4/total_temperature",
                            "cmd/fuel_flow"))
    t_nl, nl = s["rotor/low_speed"]
    assert len(s["cmd/fuel_flow"][0]) > 100  # the controller drove the plant
    before = [v for t, v in zip(t_nl, nl) if t_step - 1.0 <= t < t_step]
    assert all(abs(v - START_RPM) < 0.02 * (TARGET_RPM - START_RPM) for v in before), \
        "not settled at the start demand"
    after = [(t - t_step, v) for t, v in zip(t_nl, nl) if t >= t_step]
    m = step_metrics([a for a, _ in after], [b for _, b in after], START_RPM, TARGET_RPM)
    t_tt, tt4 = s["stations/s4/total_temperature"]
    tt4_max = max(v for t, v in zip(t_tt, tt4) if t >= t_step - 1.0)
    print(f"closed loop over DDS: overshoot {m['overshoot_pct']:.2f} %, 2 % settling "
          f"{m['settling_time_s']:.3f} s, max Tt4 {tt4_max:.1f} K")
    assert m["settling_time_s"] < 5.0, m
    assert m["overshoot_pct"] < 5.0, m
    assert tt4_max < ControlConfig().tt4_limit_k
    assert after[-1][0] > 5.0
