"""Random command sequences for the ROS-free plant core, and the property the core must keep.

Used by ``test_plant_fuzz.py`` (bounded, in CI) and ``scripts/fuzz_commands.py`` (>= 10,000).
The core is what a ``vce_plant`` tick runs: ``CommandIntake`` validates and holds the
commands, the engine's ``Simulation`` takes them, ``Recovery`` steps it. ``CASES``
(hypothesis) draws one case: the command ranges (the engine's, or widened below and above
them as an operator may with ``fuel_flow_min``, ``A8_min``, ... so that the model fails where
no steady state exists) and a sequence of bursts of commands (NaN, inf, huge, negative and
in-range values, the range ends, garbage mode strings, mode flapping), each followed by ticks
with the commands held. ``check_sequence`` runs one and asserts the property: nothing raises,
model time goes on by every tick's steps, what is published is finite, the held commands stay
in range, every received command is accepted or rejected, and the design command brings the
design state back within 5 s of model time (an ``AssertionError`` if not).
"""
import math

from hypothesis import strategies as st

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.vocabulary import NUMERIC_COMMANDS
from vce_ros.engine import vocabulary
from vce_ros.plant import command_intake
from vce_ros.plant.recovery import Recovery

ENGINE = load_engine()
LIMITS = command_limits(ENGINE)
DESIGN = {"fuel_flow": ENGINE.design_fuel_flow, "nozzle_area": ENGINE.prm.a8_design,
          "lpt_guide_area": ENGINE.prm.alt_design, "mode": "double_bypass"}
TICK_S = 0.01  # a 100 Hz tick ...
TICK_STEPS = 10  # ... at the 1 ms step
DESIGN_TICKS = 500  # 5 s of model time at the design command

# factors on the engine's range ends (low, high) of each numeric command
WIDEN = {"fuel_flow": ((1.0, 0.5, 0.25), (1.0, 1.25, 1.5)),
         "nozzle_area": ((1.0, 0.6, 0.3), (1.0, 1.5, 2.0)),
         "lpt_guide_area": ((1.0, 0.8), (1.0, 1.2))}
RANGES = st.fixed_dictionaries({
    cmd: st.tuples(st.sampled_from(low), st.sampled_from(high)).map(
        lambda f, cmd=cmd: (LIMITS[cmd][0] * f[0], LIMITS[cmd][1] * f[1]))
    for cmd, (low, high) in WIDEN.items()})


def sequences(ranges):
    """Bursts of commands, each then held for 1..80 ticks, with ``ranges``' ends among them."""
    number = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.integers(-10**30, 10**30),
                       st.sampled_from([v for lo, hi in ranges.values() for v in (lo, hi)]),
                       st.floats(0.0, 2.0))
    command = st.one_of(
        st.tuples(st.sampled_from(NUMERIC_COMMANDS), number),
        st.tuples(st.just("mode"), st.one_of(st.sampled_from(tuple(vocabulary.MODES)),
                                             st.text(max_size=20), st.none(), st.floats())))
    return st.lists(st.tuples(st.lists(command, max_size=30), st.integers(1, 80)),
                    min_size=1, max_size=12)


CASES = RANGES.flatmap(lambda ranges: st.tuples(st.just(ranges), sequences(ranges)))


def plant_core(ranges):
    """A fresh core at the design point taking commands in ``ranges``, as the node sets it up."""
    sim = Simulation(ENGINE, "improved")
    for cmd, (low, high) in ranges.items():
        sim.cond.limits[cmd] = (low, high, LIMITS[cmd][2])
    intake = command_intake.CommandIntake(limits=dict(ranges), held=dict(DESIGN))
    return sim, intake, Recovery(sim)


def tick(sim, intake, rec, clock_s):
    """What the node's timer does: take the pending commands, step, check the tick."""
    pending = intake.take_pending()
    for cmd, value in pending.items():
        sim.set_command(cmd, value)
    if pending:
        rec.commands_changed(clock_s)
    before = sim.steps
    rec.step(TICK_STEPS, clock_s)
    rec.end_tick(clock_s)
    assert sim.steps == before + TICK_STEPS
    assert rec.point.finite
    return rec.record


def check_sequence(ranges, sequence):
    """Run a sequence of (burst, ticks held) on a fresh core; assert the property.

    Returns the number of failure episodes the core went through (and recovered from).
    """
    sim, intake, rec = plant_core(ranges)
    clock_s = 0.0
    for burst, hold in sequence:
        for cmd, value in burst:
            intake.offer(cmd, value, clock_s)
        for _ in range(hold):
            clock_s += TICK_S
            tick(sim, intake, rec, clock_s)
    for cmd, (lo, hi) in ranges.items():
        assert lo <= intake.held[cmd] <= hi and math.isfinite(intake.held[cmd])
    assert intake.held["mode"] in vocabulary.MODES
    assert sum(intake.received.values()) == sum(len(b) for b, _ in sequence)
    for cmd, value in DESIGN.items():
        assert intake.offer(cmd, value, clock_s)[0]
    for _ in range(DESIGN_TICKS):
        clock_s += TICK_S
        record = tick(sim, intake, rec, clock_s)
    assert abs(record["nl_rpm"] / ENGINE.design.n_rpm[0] - 1) < 1e-3, (record["nl_rpm"],
                                                                        rec.diagnostics())
    assert not rec.holding
    return rec.episodes
