"""Property test: every declared plant parameter and command, in range and out (hypothesis).

In its declared range a value starts the plant (``plant.start.start_model``, the node's own
start path without ROS) or is accepted at run time; outside it is refused with a reason
that names it; never another exception. Two real ``vce_plant`` starts check the boundary
of the altitude, where the declared range used to exceed the atmosphere's.

The trim (``engine.solvers.steady``) finds no steady starting point outside the operating
envelope (the atmosphere's ranges are wider) nor where the initial fuel flow is far from the
flight condition's (the design fuel flow is too hot at 11 km): there, and for the initial
commands, the refusal "no steady starting point" with its hint (the envelope's Mach range,
or the fuel flow to start on) is the one other outcome allowed, a reason, not a traceback.
"""
import math
import signal
import subprocess
import sys
import time

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.vocabulary import GEOMETRY_COMMANDS
from vce_ros.engine.thermo.atmosphere import ALTITUDE_M
from vce_ros.engine import vocabulary
from vce_ros.plant import command_intake, param_table
from vce_ros.plant.start import ConfigError, start_model
from ros_helpers import child_env, domain

ENGINE = load_engine()
SPECS = param_table.param_specs(ENGINE)
DEFAULTS = {n: s.default for n, s in SPECS.items()}
NUMBERS = sorted(n for n, s in SPECS.items() if s.kind == "double")
CHOICES = sorted(n for n, s in SPECS.items() if s.choices)
# parameters whose value moves the steady starting point (the trim may find none there)
TRIMMED = {"altitude_m", "mach", "isa_deviation_k", "initial_fuel_flow", "A8", "ALT"}
# parameters in a cross rule with others (min < max, min <= initial <= max, and
# fuel_flow_min <= safe_fuel_flow <= fuel_flow_max)
CROSSED = {p for trio in param_table.COMMAND_PARAMS.values() for p in trio} | {"safe_fuel_flow"}
NO_TRIM = "no steady starting point"
FAST = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.too_slow])


def _start(**changes):
    """start_model at the defaults with ``changes``: None when started, else the reason."""
    values = dict(DEFAULTS, **changes)
    try:
        start_model(ENGINE, values, SPECS)
    except ConfigError as exc:
        return str(exc)
    return None


def test_declared_ranges_are_the_models():
    """The flight condition's ranges are the atmosphere's; the A8 default the engine's."""
    assert (SPECS["altitude_m"].low, SPECS["altitude_m"].high) == (ALTITUDE_M.low,
                                                                  ALTITUDE_M.high)
    assert SPECS["A8"].default == ENGINE.prm.a8_design
    assert SPECS["ALT"].default == ENGINE.prm.alt_design
    assert SPECS["initial_fuel_flow"].default == ENGINE.design_fuel_flow
    assert _start() is None


@FAST
@given(st.data())
def test_every_number_in_its_range_starts(data):
    name = data.draw(st.sampled_from(NUMBERS))
    spec = SPECS[name]
    value = data.draw(st.floats(spec.low, spec.high), label=name)
    reason = _start(**{name: value})
    if reason is None:
        return
    allowed = (name in TRIMMED and NO_TRIM in reason) or (name in CROSSED and name in reason)
    assert allowed, f"{name} = {value!r} (in {spec.allowed()}) refused: {reason}"


@FAST
@given(st.data())
def test_every_number_outside_its_range_is_refused_with_a_reason(data):
    name = data.draw(st.sampled_from(NUMBERS))
    spec = SPECS[name]
    value = data.draw(st.one_of(st.floats(max_value=spec.low, exclude_max=True),
                                st.floats(min_value=spec.high, exclude_min=True),
                                st.sampled_from([math.nan, math.inf, "1.0", True, None])),
                      label=name)
    reason = _start(**{name: value})
    assert reason is not None and reason.startswith(name), (name, value, reason)
    assert "outside the allowed" in reason or "is not a number" in reason, reason


@FAST
@given(st.data())
def test_every_choice_starts_and_any_other_text_is_refused(data):
    name = data.draw(st.sampled_from(CHOICES))
    spec = SPECS[name]
    choice = data.draw(st.sampled_from(spec.choices))
    changes = {name: choice}
    if name == "solver":
        changes["step"] = vocabulary.DEFAULT_STEP[choice]
    if name == "sync":
        changes["clock"] = "sim"  # lockstep runs on model time
    assert _start(**changes) is None, (name, choice)
    other = data.draw(st.text(max_size=12).filter(lambda t: t not in spec.choices))
    reason = _start(**{name: other})
    assert reason is not None and reason.startswith(f"{name} ") and "allowed" in reason


def test_the_trim_envelope_is_refused_by_reason_and_the_near_part_starts():
    for changes in ({"altitude_m": ALTITUDE_M.low}, {"altitude_m": 3000.0},
                    {"mach": 1.2}, {"isa_deviation_k": -60.0}, {"isa_deviation_k": 60.0}):
        assert _start(**changes) is None, changes
    reason = _start(altitude_m=ALTITUDE_M.high)
    assert reason is not None and NO_TRIM in reason and "\n" not in reason



def test_no_steady_start_says_where_the_envelope_is_or_what_fuel_runs_there():
    """Refused outside the envelope with its Mach range; inside, with the fuel to start on.

    At 11 km, Mach 0.9 the design fuel flow has no steady state (too hot); the refusal gives
    the dry Tt4 schedule's fuel flow there, and the plant starts on it.
    """
    reason = _start(altitude_m=12000.0, initial_fuel_flow=0.5)
    assert NO_TRIM in reason and "outside the operating envelope" in reason
    assert "Mach 0.47..2.00 at this altitude" in reason
    reason = _start(altitude_m=11000.0, mach=0.9)
    assert NO_TRIM in reason and "\n" not in reason
    fuel = float(reason.split("runs on ")[1].split(" kg/s")[0])
    assert 0.3 < fuel < ENGINE.design_fuel_flow
    assert _start(altitude_m=11000.0, mach=0.9, initial_fuel_flow=fuel) is None


def test_the_fuel_range_at_the_initial_flight_condition_is_the_corrected_one():
    """At 18 km, Mach 0.8 the plant starts on fuel below fuel_flow_min (sea level's).

    The Tt4 schedule's fuel flow there; the plant accepts fuel down to the corrected
    minimum, and says so when below it.
    """
    reason = _start(altitude_m=18000.0, mach=0.8)
    fuel = float(reason.split("runs on ")[1].split(" kg/s")[0])
    assert fuel < DEFAULTS["fuel_flow_min"]
    values = dict(DEFAULTS, altitude_m=18000.0, mach=0.8, initial_fuel_flow=fuel)
    started = start_model(ENGINE, values, SPECS)
    low, high = started.intake.limits["fuel_flow"]
    assert low < fuel and high == DEFAULTS["fuel_flow_max"]
    assert started.sim.cond.limits["fuel_flow"][:2] == (low, high)
    reason = _start(altitude_m=18000.0, mach=0.8, initial_fuel_flow=0.5 * low)
    assert reason.startswith("initial_fuel_flow") and "at the initial flight condition" in reason

@FAST
@given(st.data())
def test_every_command_in_range_is_accepted_at_run_time(data):
    started = start_model(ENGINE, dict(DEFAULTS), SPECS)
    intake = started.intake
    name = data.draw(st.sampled_from(vocabulary.COMMANDS))
    if name == "mode":
        value = data.draw(st.sampled_from(tuple(vocabulary.MODES)))
    else:
        low, high = intake.limits[name]
        value = data.draw(st.floats(low, high), label=name)
    accepted, reason, _ = intake.offer(name, value, 0.0)
    assert accepted and reason == "", (name, value, reason)
    assert intake.take_pending()[name] == value


@FAST
@given(st.data())
def test_every_command_outside_its_range_is_refused_with_a_reason(data):
    limits = {c: (SPECS[p].default, SPECS[q].default) for c, (p, q, _)
              in param_table.COMMAND_PARAMS.items()}
    limits.update({c: (r.low, r.high) for c, r in param_table.AMBIENT_LIMITS.items()})
    limits.update(param_table.REHEAT_LIMITS)
    engine_limits = command_limits(load_engine())
    limits.update({c: engine_limits[c][:2] for c in GEOMETRY_COMMANDS})
    intake = command_intake.CommandIntake(limits=limits, held={c: 1.0 for c in vocabulary.COMMANDS})
    name = data.draw(st.sampled_from(vocabulary.COMMANDS))
    if name == "mode":
        value = data.draw(st.text(max_size=12).filter(lambda t: t not in vocabulary.MODES))
    else:
        low, high = intake.limits[name]
        value = data.draw(st.one_of(st.floats(max_value=low, exclude_max=True),
                                    st.floats(min_value=high, exclude_min=True),
                                    st.sampled_from([math.nan, "1", None])), label=name)
    accepted, reason, _ = intake.offer(name, value, 0.0)
    assert not accepted and reason.startswith(name) and "allowed" in reason, reason


@FAST
@given(st.data())
def test_every_run_time_change_in_range_applies_and_outside_is_refused(data):
    runtime = sorted(n for n in NUMBERS if SPECS[n].runtime == "apply")
    name = data.draw(st.sampled_from(runtime))
    spec = SPECS[name]
    inside = data.draw(st.floats(spec.low, spec.high), label=name)
    reason = param_table.runtime_change_error(name, inside, dict(DEFAULTS), SPECS)
    assert reason is None or (name in CROSSED and name in reason), (name, inside, reason)
    outside = data.draw(st.one_of(st.floats(max_value=spec.low, exclude_max=True),
                                  st.floats(min_value=spec.high, exclude_min=True)))
    reason = param_table.runtime_change_error(name, outside, dict(DEFAULTS), SPECS)
    assert reason and name in reason, (name, outside, reason)


def _plant(tmp_path, *params, until=None, timeout=180):
    """Run vce_plant with ``params``; (exit code, output). Stopped with SIGINT at ``until``."""
    log = tmp_path / f"plant_{len(list(tmp_path.iterdir()))}.log"
    cmd = [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args"]
    with open(log, "w") as out:
        proc = subprocess.Popen(cmd + [x for p in params for x in ("-p", p)], stdout=out,
                                stderr=subprocess.STDOUT, env=child_env(domain(21)))
        end = time.monotonic() + timeout
        while proc.poll() is None and time.monotonic() < end:
            if until and until in log.read_text():
                proc.send_signal(signal.SIGINT)
                break
            time.sleep(0.2)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode, log.read_text()


def test_plant_process_at_the_altitude_boundary(tmp_path):
    """Just above the atmosphere's top: exit 2 and one line; the bottom corner starts."""
    code, out = _plant(tmp_path, f"altitude_m:={ALTITUDE_M.high + 1.0}")
    assert code == 2 and "Traceback" not in out, out
    assert "altitude_m" in out and f"{ALTITUDE_M.high:g}" in out, out
    code, out = _plant(tmp_path, f"altitude_m:={ALTITUDE_M.low}", "isa_deviation_k:=60.0",
                       until="plant, step")
    assert code == 0 and "Traceback" not in out and "plant, step" in out, out
