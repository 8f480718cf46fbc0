"""The speed control law without ROS: limits, anti-windup, Tt4 limiter, closed loop offline."""
from __future__ import annotations

import math

import pytest

from vce_ros.control.law import (ACCEL, DECEL, TT4, WF_MAX, WF_MIN, ControlConfig, SpeedController,
                                 closed_loop, step_metrics)
from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions

DT = 0.01


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def test_bumpless_start_and_hold_at_zero_error():
    c = SpeedController(wf_initial=1.2)
    for _ in range(100):
        assert c.update(DT, 7000.0, 7000.0, 1600.0) == pytest.approx(1.2)
    assert c.active == "speed"


def test_bad_inputs_hold_the_output():
    c = SpeedController(wf_initial=1.2)
    for args in ((0.0, 8000.0, 7000.0), (-DT, 8000.0, 7000.0), (math.nan, 8000.0, 7000.0),
                 (DT, math.nan, 7000.0), (DT, 8000.0, math.inf)):
        assert c.update(*args) == 1.2
    c.update(DT, 8000.0, 7000.0, math.nan)  # no Tt4: the limiter stays out
    assert c.active != TT4


def test_rate_and_range_limits_are_respected():
    cfg = ControlConfig(accel_limit=0.8, decel_limit=1.6, wf_min=0.4, wf_max=1.9)
    c = SpeedController(cfg, wf_initial=1.0)
    prev = c.wf
    ups = []
    for _ in range(200):  # huge demand: accelerate at the limit, then sit on wf_max
        wf = c.update(DT, 20000.0, 7000.0, 1500.0)
        ups.append((wf - prev) / DT)
        prev = wf
        assert cfg.wf_min <= wf <= cfg.wf_max
    assert max(ups) == pytest.approx(0.8, rel=1e-9)
    assert c.wf == cfg.wf_max and c.active == WF_MAX
    downs = []
    for _ in range(200):
        wf = c.update(DT, 0.0, 7000.0, 1500.0)
        downs.append((wf - prev) / DT)
        prev = wf
    assert min(downs) == pytest.approx(-1.6, rel=1e-9)
    assert c.wf == cfg.wf_min and c.active == WF_MIN
    c.reset(1.0)
    c.update(DT, 20000.0, 7000.0, 1500.0)
    assert c.active == ACCEL
    c.reset(1.0)
    c.update(DT, 0.0, 7000.0, 1500.0)
    assert c.active == DECEL


def test_anti_windup_keeps_integrators_bounded_and_recovers_fast():
    cfg = ControlConfig()
    c = SpeedController(cfg, wf_initial=1.5)
    # 100 s against wf_max with a large speed error: without anti-windup the speed integrator
    # would grow by ki * error * time = 4e-3 * 3000 * 100 = 1200 kg/s
    seen = []
    for k in range(10_000):
        c.update(DT, 11000.0, 8000.0, 1700.0)
        if k % 1000 == 999:
            seen.append(c.i_speed)
    assert c.wf == cfg.wf_max
    # the integrator settles (no growth) where the speed loop asks for wf_max plus
    # tracking_time * ki * error, and stays there
    assert max(seen) - min(seen) < 1e-9
    assert c.u_speed == pytest.approx(cfg.wf_max + cfg.tracking_time_s * cfg.ki * 3000.0)
    assert abs(c.i_speed) < 5.0
    assert c.u_tt4 < cfg.wf_max + 1.0
    # the demand drops below the speed: the output leaves the limit on the very next steps
    first = c.update(DT, 7000.0, 8000.0, 1700.0)
    assert first < cfg.wf_max
    for _ in range(20):
        c.update(DT, 7000.0, 8000.0, 1700.0)
    assert c.wf < cfg.wf_max - 0.25


def test_tt4_limit_reduces_fuel():
    cfg = ControlConfig(tt4_limit_k=1750.0)
    free, limited = SpeedController(cfg, 1.5), SpeedController(cfg, 1.5)
    for _ in range(50):  # speed loop asks for more fuel; Tt4 is 30 K above its limit
        a = free.update(DT, 8500.0, 8000.0, None)
        b = limited.update(DT, 8500.0, 8000.0, 1780.0)
    assert limited.active == TT4 and free.active != TT4
    assert b < 1.5 < a
    # and below the limit the Tt4 loop does not interfere
    c = SpeedController(cfg, 1.5)
    for _ in range(50):
        c.update(DT, 8000.0, 8000.0, 1600.0)
    assert c.wf == pytest.approx(1.5) and c.active == "speed"


def test_config_is_checked():
    with pytest.raises(ValueError, match="wf_min"):
        ControlConfig(wf_min=2.0, wf_max=1.0)
    with pytest.raises(ValueError, match="accel_limit"):
        ControlConfig(accel_limit=0.0)
    with pytest.raises(ValueError, match="kp"):
        ControlConfig(kp=math.nan)


def test_step_metrics():
    times = [0.0, 0.1, 0.2, 0.3, 0.4]
    m = step_metrics(times, [0.0, 0.5, 1.1, 1.01, 1.0], 0.0, 1.0)
    assert m["overshoot_pct"] == pytest.approx(10.0)
    assert m["settling_time_s"] == pytest.approx(0.3)
    assert step_metrics(times, [0, 0, 0, 0, 0.5], 0.0, 1.0)["settling_time_s"] == math.inf


def _step(engine, solver, wf0, target_rpm, cfg=None, delay_s=0.03, t_step=0.5, duration=6.0):
    step = 0.001 if solver != "nr" else 0.025
    sim = Simulation(engine, solver, step, Conditions(engine, wf0))
    nl0 = sim.record()["nl_rpm"]
    ctl = SpeedController(cfg or ControlConfig(), wf0)
    res = closed_loop(sim, ctl, lambda t: nl0 if t < t_step else target_rpm, duration,
                      DT if solver != "nr" else step, delay_s)
    assert res["ok"]
    i = next(k for k, t in enumerate(res["t_s"]) if t >= t_step)
    m = step_metrics([t - t_step for t in res["t_s"][i:]], res["nl_rpm"][i:], nl0, target_rpm)
    m["tt4_max_k"] = max(res["tt4_k"])
    return m, res


@pytest.mark.parametrize("solver, wf0, target", [
    ("improved", 1.3365, 8000.0),   # 90 % -> 100 % of design nL (a 10 % of design step up)
    ("improved", 1.588, 7200.0),    # 100 % -> 90 % (down)
    ("nr", 1.3365, 8000.0),
])
def test_closed_loop_follows_10_percent_step(engine, solver, wf0, target):
    cfg = ControlConfig()
    m, res = _step(engine, solver, wf0, target, cfg)
    assert m["settling_time_s"] < 5.0, m
    assert m["overshoot_pct"] < 5.0, m
    assert m["tt4_max_k"] < cfg.tt4_limit_k, m
    assert abs(res["nl_rpm"][-1] - target) < 0.02 * 800.0


def test_closed_loop_tt4_limiter_caps_the_acceleration_peak(engine):
    free, _ = _step(engine, "improved", 1.3365, 8000.0, ControlConfig())
    limit = engine.design.stations["4"][1] + 20.0  # K, above the design point's Tt4
    assert free["tt4_max_k"] > limit + 20.0  # the unlimited acceleration would exceed it
    m, res = _step(engine, "improved", 1.3365, 8000.0, ControlConfig(tt4_limit_k=limit))
    assert TT4 in res["active"]
    assert m["tt4_max_k"] <= limit + 1.0, m
    assert m["settling_time_s"] < 5.0, m
