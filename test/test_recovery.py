"""The plant's recovery policy (vce_ros.plant.recovery) on the real engine, no ROS graph.

Failures are forced with real commands: a nozzle area far below the accepted range (limits
widened as the plant's A8_min parameter can) on the improved model, where no steady state
exists either, and an in-range slam (``SLAM``): from a trim at 0.344 kg/s, double bypass,
the LPT guide area at its minimum, to 0.959 kg/s, the nozzle open, single bypass, all at
once, on CLM_ImV at 10 ms with ``TINY_VOLUMES`` (a hundred times below the combustor's):
a step within the first 0.1 s fails, and a steady state exists at the new commands. (At
the reference volumes that slam failed at 1 ms until the bypass duct's choking was modelled,
``front_mixer.exit_total``; it runs through now at 1, 10 and 20 ms.)
"""
import pytest

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.flowpath import AUX
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions, command_limits, solve_nr_steady
from vce_ros.plant import limits, recovery
from vce_ros.engine.vocabulary import OK, WARN

TICK_STEPS = 10
SLAM_FROM = {"fuel_flow": 0.344, "nozzle_area": 0.165, "lpt_guide_area": "low",
             "mode": "double_bypass"}
SLAM = {"fuel_flow": 0.959, "nozzle_area": "high", "lpt_guide_area": 0.901,
        "mode": "single_bypass"}
SLAM_STEP_S = 0.01
TINY_VOLUMES = [1e-4, 1e-4, 1e-4]  # m^3, II, III, V


@pytest.fixture(scope="module")
def engine():
    return load_engine()


def _tick(rec, clock_s):
    """One plant tick: the steps of a 10 ms tick at 1 ms (or 10 NR steps), then its check."""
    before = rec.sim.steps
    rec.step(TICK_STEPS, clock_s)
    out = rec.end_tick(clock_s).record
    assert rec.sim.steps == before + TICK_STEPS  # model time goes on whatever happens
    return out


def _run(rec, model_s, clock_s=0.0):
    """Ticks for ``model_s`` of model time; the records published."""
    n = int(round(model_s / (TICK_STEPS * rec.sim.step_s)))
    return [_tick(rec, clock_s + 0.01 * k) for k in range(n)]


def test_no_steady_state_holds_then_the_design_command_brings_design_back(engine):
    sim = Simulation(engine, "improved")
    design = sim.record()
    rec = recovery.Recovery(sim, retry_s=1.0, clean_s=1.0)
    sim.cond.limits["nozzle_area"] = (0.01, 1.0, "m^2")
    sim.set_command("nozzle_area", 0.3 * engine.prm.a8_design)
    t0 = sim.time_s
    _run(rec, 2.0)
    assert sim.time_s == pytest.approx(t0 + 2.0)
    assert rec.holding and rec.episodes == 1 and rec.retrims == 0
    ok, reason = rec.status()
    assert not ok and "no steady state at the held commands" in reason
    held = dict(rec.diagnostics())
    assert held["recovery_state"] == "holding" and "step failed" in held["last_failure_cause"]
    assert [m[0] for m in rec.take_messages()] == ["error"]

    sim.set_command("nozzle_area", engine.prm.a8_design)
    rec.commands_changed(5.0)
    assert rec.state == recovery.RECOVERING and rec.retrims == 1
    out = _run(rec, 2.0, 5.0)
    assert abs(out[-1]["nl_rpm"] / design["nl_rpm"] - 1) < 1e-6
    assert abs(out[-1]["thrust_n"] / design["thrust_n"] - 1) < 1e-6
    assert rec.state == recovery.RUNNING and rec.status() == (True, "")
    kv = dict(rec.diagnostics())
    assert kv["failure_episodes"] == "1" and kv["last_recovery"].startswith(recovery.RETRIM)
    assert [m[0] for m in rec.take_messages()] == ["info"]


def _commands(engine, table):
    """Command values of a table whose "low"/"high" stand for the ends of the range."""
    lim = command_limits(engine)
    ends = {"low": 0, "high": 1}
    return {k: lim[k][ends[v]] if v in ends else v for k, v in table.items()}


def _set(sim, commands):
    for name, value in commands.items():
        sim.set_command(name, value)


def _slam_sim(engine):
    start = _commands(engine, SLAM_FROM)
    cond = Conditions(engine, start["fuel_flow"], start["nozzle_area"],
                      start["lpt_guide_area"], mode=start["mode"])
    return Simulation(engine, "improved", SLAM_STEP_S, cond, TINY_VOLUMES)


def test_in_range_failure_is_retrimmed_at_once_and_steps_on(engine):
    sim = _slam_sim(engine)
    rec = recovery.Recovery(sim)
    slam = _commands(engine, SLAM)
    _set(sim, slam)
    first = _tick(rec, 0.0)
    assert rec.failures == 1 and rec.retrims == 1 and not rec.holding
    # the re-trimmed point is the NR steady state at the held commands
    trim = solve_nr_steady(engine, Conditions(engine, slam["fuel_flow"], slam["nozzle_area"],
                                              slam["lpt_guide_area"], mode=slam["mode"]))
    assert first["nl_rpm"] == pytest.approx(trim[4][AUX.index("nl")], rel=1e-6)
    out = _run(rec, 2.0, 1.0)
    assert rec.failures == 1 and rec.state == recovery.RUNNING
    # no step failed again: the re-trimmed point is a steady operating point and holds
    assert all(r["converged"] and r["reason"] == "" for r in out), out[-1]["reason"]
    assert out[-1]["nl_rpm"] == pytest.approx(first["nl_rpm"], rel=1e-6)


def _model_level(rec, engine):
    """(level, message) of the model status ``/diagnostics`` gives for ``rec`` now."""
    level, msg, _ = limits.model_status(rec.record, *rec.status(), limits.TT4_LIMIT_K,
                                        tuple(engine.design.n_rpm),
                                        recovering=rec.recovering())
    return level, msg


def test_model_status_is_warn_while_the_plant_recovers(engine):
    """After a re-trim the model status is WARN, naming the failure, until ``clean_s`` passes."""
    sim = _slam_sim(engine)
    rec = recovery.Recovery(sim, clean_s=1.0)
    assert _model_level(rec, engine)[0] == OK and rec.recovering() == ""
    _set(sim, _commands(engine, SLAM))
    _tick(rec, 0.0)
    assert rec.state == recovery.RECOVERING
    level, msg = _model_level(rec, engine)
    assert level == WARN and msg.startswith("recovering from the failure at t = ")
    assert recovery.RETRIM in msg and "step failed" in msg
    _run(rec, 0.5, 1.0)
    assert _model_level(rec, engine)[0] == WARN
    _run(rec, 0.6, 2.0)
    level, msg = _model_level(rec, engine)  # still WARN: a surge margin at these commands
    assert rec.state == recovery.RUNNING and rec.recovering() == ""
    assert "recovering" not in msg and "surge margin" in msg


def test_one_error_line_per_episode_and_rate_limited(engine):
    sim = _slam_sim(engine)
    rec = recovery.Recovery(sim, clean_s=0.5, log_gap_s=10.0)
    slam = _commands(engine, SLAM)
    for k in range(3):  # three episodes within 10 s of clock time
        _set(sim, _commands(engine, SLAM_FROM))
        sim.retrim()
        _set(sim, slam)
        _run(rec, 1.0, clock_s=float(k))
    assert rec.episodes == 3 and rec.unlogged == 2
    messages = rec.take_messages()
    assert [m[0] for m in messages] == ["error", "info"]
    held = (f"fuel_flow {slam['fuel_flow']:.6g} kg/s, nozzle_area {slam['nozzle_area']:.6g}"
            f" m^2, lpt_guide_area {slam['lpt_guide_area']:.6g} m^2, mode single_bypass")
    assert f"held commands: {held};" in messages[0][1]  # enough to replay it offline
    assert dict(rec.diagnostics())["last_failure_commands"] == held


@pytest.mark.parametrize("solver", ["improved", "conventional", "nr"])
def test_snapshot_and_restore_round_trip(engine, solver):
    """Back to a snapshot: the same arrays, and the same steps from there on (a fuel cut)."""
    sim = Simulation(engine, solver, cond=Conditions(engine, 1.4))
    sim.advance(20)
    saved = sim.snapshot()
    sim.set_command("fuel_flow", 1.1)

    def run():
        return [(sim.advance(5), sim.st.copy(), sim.ax.copy()) for _ in range(20)]

    first = run()
    sim.restore(saved)
    assert (sim.st == saved[1]).all() and (sim.ax == saved[2]).all()
    again, third = run(), (sim.restore(saved), run())[1]
    # a restore is exact and repeatable; from a restored state the solvers start with fresh
    # Jacobians, so the first run (warm ones) agrees only to the linearised steps' accuracy,
    # not bit for bit: CLM_ImV 1.1e-4 relative in the LPT exit flow over the first 10 ms of
    # the cut (a Jacobian formed at another point), below 4e-6 from then on
    for (s1, st1, ax1), (s2, st2, ax2) in zip(again, third):
        assert s1 == s2 == 0 and (st1 == st2).all() and (ax1 == ax2).all()
    for k, ((_, st1, _), (_, st2, _)) in enumerate(zip(first, again)):
        assert st2 == pytest.approx(st1, rel=2e-4 if k < 2 else 1e-5, abs=1e-9), k
    # the snapshot is a copy: stepping on did not change it
    assert not (saved[1] == sim.st).all()
