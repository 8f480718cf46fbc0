"""The live plant's parameter table, ROS-free: every parameter, its range and its checks.

- ``ParamSpec`` / ``param_specs()``: the table (names, types, defaults, ranges, what a change
  at run time does), read by the node's descriptors and ``--help`` (``nodes.parameters``).
- ``validate_param()`` / ``validate_config()`` / ``runtime_change_error()`` /
  ``safe_fuel_error()``: messages that name the value and say what is allowed.
- ``command_range()`` / ``initial_ambient()`` and the command tables (units, limits, the
  parameters that bound each command).

Length: one table of some forty parameters with their ranges and reasons, kept whole so that
a parameter is defined in one place.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from vce_ros.engine.components.afterburner import AREA_RATIO_RANGE, WF_AB_MAX_KG_S
from vce_ros.engine.definition import FUEL_FLOW_KG_S, load_engine
from vce_ros.engine.health import DELTA, HEALTH_KEYS, QUANTITIES
from vce_ros.engine.inputs import shown
from vce_ros.engine.solvers.flowpath import STATIONS
from vce_ros.engine.solvers.simulation import solver_volume_labels
from vce_ros.engine.flight import fuel_range_factor
from vce_ros.engine.solvers.steady import FUEL_COMMANDS, command_limits, fuel_range
from vce_ros.engine.solvers.steppers import VOLUME_RANGE_M3
from vce_ros.engine.thermo.atmosphere import AMBIENT, ALTITUDE_M, ISA_DEVIATION_K, MACH
from vce_ros.engine.vocabulary import (AMBIENT_COMMANDS, DEFAULT_STEP, MAX_STEP_S, MODES,
                                       SOLVERS, STEP_RANGE_S)
from vce_ros.plant.command_playback import STOP_WHEN
from vce_ros.plant.limits import OVERSPEED_LIMIT, SURGE_MARGIN_MIN, TT4_LIMIT_K
from vce_ros.plant.trim import TRIM_TARGETS

COMMAND_UNITS = {"fuel_flow": "kg/s", "nozzle_area": "m^2", "lpt_guide_area": "m^2",
                 "altitude_m": "m", "mach": "", "isa_deviation_k": "K",
                 "afterburner_fuel_flow": "kg/s", "nozzle_exit_ratio": "",
                 "cdfs_igv_angle": "rad", "fvabi_area": "m^2", "rvabi_area": "m^2"}
# the flight condition's commands and their ranges (the atmosphere's)
AMBIENT_LIMITS = {name: AMBIENT[name] for name in AMBIENT_COMMANDS}
# the reheat commands' ranges (the engine's at sea-level static, never wider)
RECORD_EXISTING = ("refuse", "overwrite")  # the record_existing parameter's choices
REHEAT_LIMITS = {"afterburner_fuel_flow": (0.0, WF_AB_MAX_KG_S),
                 "nozzle_exit_ratio": AREA_RATIO_RANGE}
# command name -> (min parameter, max parameter, initial-value parameter)
COMMAND_PARAMS = {"fuel_flow": ("fuel_flow_min", "fuel_flow_max", "initial_fuel_flow"),
                  "nozzle_area": ("A8_min", "A8_max", "A8"),
                  "lpt_guide_area": ("ALT_min", "ALT_max", "ALT")}


def command_range(cmd: str, values: dict[str, Any], ambient: dict[str, float]):
    """(low, high) a command is accepted in: its min and max parameters in ``values``.

    Fuel flow's are its sea-level static range, widened to the corrected range at the flight
    condition ``ambient`` (altitude_m, mach, isa_deviation_k; ``steady.fuel_range``).
    """
    pmin, pmax, _ = COMMAND_PARAMS[cmd]
    base = (float(values[pmin]), float(values[pmax]))
    if cmd not in FUEL_COMMANDS:
        return base
    return fuel_range(base, fuel_range_factor(**ambient))[:2]


def initial_ambient(values: dict[str, Any]) -> dict[str, float]:
    """The flight condition the plant starts at, from its parameter ``values``."""
    return {name: float(values[name]) for name in AMBIENT_COMMANDS}


STATION_LABELS = tuple(STATIONS)
DEFAULT_STATIONS = ("2", "21", "13", "224", "3", "4", "6", "163", "65", "7", "8")
CLOCKS = ("wall", "sim")
CLOCK_PUBLISH = ("sample", "step", "none")
SYNCS = ("free", "lockstep")
EXECUTORS = ("events", "single")  # node_main.make_executor
EXECUTOR_TEXT = ("events: rclpy's EventsExecutor (C++, about half the CPU time a message of "
                 "the SingleThreadedExecutor); single: the SingleThreadedExecutor")
VOLUMES_MODES = ("reference", "adaptive")
LOG_TIMES = ("utc", "model")  # a sim-clock run file's log times (parameter log_time)
POLICIES = ("reject", "saturate")
DEVICE_MODES = ("modelled", "ideal")
WATCHDOG_ACTIONS = ("hold", "safe_fuel")




@dataclass(frozen=True)
class ParamSpec:
    """One node parameter: type, default, allowed values and how a runtime change is handled.

    ``kind`` is one of double, string, string_array, double_array. ``runtime`` is ``apply``
    (changed safely while running), ``restart`` (refused: needs a restart) or ``initial`` (an
    initial value only; the running plant takes commands on its command topics).
    """

    name: str
    kind: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    runtime: str = "restart"
    size: int | None = None  # required length of a non-empty array

    def allowed(self) -> str:
        """Human text of the allowed values."""
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.low is not None:
            return f"{self.low:g}..{self.high:g} {self.unit}".rstrip()
        return {"string": "a string", "string_array": "a list of strings",
                "double_array": "a list of numbers"}.get(self.kind, self.kind)


def _ranged(limit) -> dict:
    """A ParamSpec's unit, low and high from an ``engine.inputs.Num`` range."""
    return {"unit": limit.unit, "low": limit.low, "high": limit.high}


def param_specs(engine=None, solver: str = "improved") -> dict[str, ParamSpec]:
    """The parameter table of ``vce_plant`` for an engine (None: the packaged one).

    Engine-dependent: design areas, design fuel flow, command ranges; solver-dependent: the
    default step and the labels of the virtual volumes. The flight condition's ranges are
    the atmosphere's (``engine.thermo.atmosphere``), the fuel parameters' the engine
    file's (``engine.definition.FUEL_FLOW_KG_S``).
    """
    engine = engine or load_engine()
    a8_design, alt_design = engine.prm.a8_design, engine.prm.alt_design
    limits = command_limits(engine)
    volume_names = solver_volume_labels(solver if solver in SOLVERS else "conventional")
    step = DEFAULT_STEP.get(solver, 0.001)
    fl, fh, _ = limits["fuel_flow"]
    al, ah, _ = limits["nozzle_area"]
    gl, gh, _ = limits["lpt_guide_area"]
    fuel = (FUEL_FLOW_KG_S.low, FUEL_FLOW_KG_S.high)
    specs = [
        ParamSpec("solver", "string", "improved", "engine model: improved volumetric dynamics "
                  "(default), conventional volumetric, or nr (Newton-Raphson, the NR node)",
                  choices=SOLVERS),
        ParamSpec("step", "double", step, "model integration step (default "
                  f"{DEFAULT_STEP['improved']:g} s; {DEFAULT_STEP['nr']:g} s for nr; at most "
                  f"{MAX_STEP_S['conventional']:g} s for conventional)", "s", *STEP_RANGE_S),
        ParamSpec("publish_rate", "double", 100.0, "output samples per second: with clock "
                  "wall per second of the wall clock (a timer tick integrates the steps due and "
                  "publishes if model time moved), with clock sim per second of model time (a "
                  "sample every 1/publish_rate of model time, stamped at its step); with sync "
                  "lockstep one exchange per sample", "Hz", 1.0, 1000.0,
                  runtime="apply"),
        ParamSpec("mode", "string", "double_bypass", "initial mode (then cmd/mode)",
                  choices=tuple(MODES), runtime="initial"),
        ParamSpec("altitude_m", "double", 0.0, "initial flight altitude (then "
                  "cmd/altitude_m)", **_ranged(ALTITUDE_M), runtime="initial"),
        ParamSpec("mach", "double", 0.0, "initial flight Mach number (then cmd/mach)",
                  **_ranged(MACH), runtime="initial"),
        ParamSpec("isa_deviation_k", "double", 0.0, "initial ambient temperature deviation "
                  "from ISA (then cmd/isa_deviation_k)", **_ranged(ISA_DEVIATION_K),
                  runtime="initial"),
        ParamSpec("initial_fuel_flow", "double", engine.design_fuel_flow, "initial main fuel "
                  "flow (then cmd/fuel_flow)", "kg/s", *fuel, runtime="initial"),
        ParamSpec("A8", "double", a8_design, "initial nozzle throat area (then "
                  "cmd/nozzle_area)", "m^2", 0.001, 10.0, runtime="initial"),
        ParamSpec("ALT", "double", alt_design, "initial LPT guide vane area (then "
                  "cmd/lpt_guide_area)", "m^2", 0.001, 10.0, runtime="initial"),
        ParamSpec("fuel_flow_min", "double", fl, "lowest accepted cmd/fuel_flow at sea-level "
                  "static (lower in the flight condition's corrected range)", "kg/s", *fuel,
                  runtime="apply"),
        ParamSpec("fuel_flow_max", "double", fh, "highest accepted cmd/fuel_flow at sea-level "
                  "static (higher in ram)", "kg/s", *fuel, runtime="apply"),
        ParamSpec("A8_min", "double", al, "smallest accepted cmd/nozzle_area", "m^2",
                  0.001, 10.0, runtime="apply"),
        ParamSpec("A8_max", "double", ah, "largest accepted cmd/nozzle_area", "m^2",
                  0.001, 10.0, runtime="apply"),
        ParamSpec("ALT_min", "double", gl, "smallest accepted cmd/lpt_guide_area", "m^2",
                  0.001, 10.0, runtime="apply"),
        ParamSpec("ALT_max", "double", gh, "largest accepted cmd/lpt_guide_area", "m^2",
                  0.001, 10.0, runtime="apply"),
        ParamSpec("published_stations", "string_array", list(DEFAULT_STATIONS),
                  "station labels whose total pressure and temperature are published (static "
                  "pressure too for the mixer inlets 13, 224, 6, 163); allowed labels: "
                  + " ".join(STATION_LABELS), runtime="apply"),
        ParamSpec("clock", "string", "wall", "wall: model time follows the wall clock; sim: "
                  "model time runs at real_time_factor x wall (or in lockstep) and is "
                  "published on /clock (clock_publish); publish_rate and diagnostics_period "
                  "are then in model time", choices=CLOCKS),
        ParamSpec("clock_publish", "string", "sample", "with clock sim, when this plant "
                  "publishes /clock: sample (after every output sample), step (after every "
                  "model step too) or none (another node owns /clock; a second publisher is "
                  "warned about)", choices=CLOCK_PUBLISH),
        ParamSpec("sync", "string", "free", "free: model time runs on its own (clock, "
                  "real_time_factor); lockstep: the plant integrates each sample period only "
                  "after the controller's ack on lockstep/ack (or a ~/step request), for a "
                  "deterministic closed loop (needs clock sim; docs/INTERFACE.md, Lockstep)",
                  choices=SYNCS),
        ParamSpec("executor", "string", "events", EXECUTOR_TEXT, choices=EXECUTORS),
        ParamSpec("lockstep_timeout_s", "double", 10.0, "with sync lockstep, wall time "
                  "without the ack after which the plant reports the stall (log line, "
                  "/diagnostics WARN) and goes on waiting", "s", 0.1, 3600.0, runtime="apply"),
        ParamSpec("trim_target", "string", "fuel_flow", "what ~/trim holds steady: fuel_flow "
                  "(trim_value in kg/s), thrust (net thrust, N) or nl (low-shaft speed, rpm), "
                  "solved for the fuel flow by NR at the held areas and mode",
                  choices=tuple(TRIM_TARGETS), runtime="apply"),
        ParamSpec("trim_value", "double", engine.design_fuel_flow, "the value of trim_target "
                  "for ~/trim, in its unit (kg/s, N or rpm)", "", 0.0, 1e6, runtime="apply"),
        ParamSpec("hardware_id", "string", "", "hardware_id of the /diagnostics statuses ('' = "
                  "the node's full name without the leading slash, e.g. vce/vce_plant)"),
        ParamSpec("real_time_factor", "double", 1.0, "model seconds per wall second with "
                  "clock sim; 0 = as fast as possible", "", 0.0, 10000.0, runtime="apply"),
        ParamSpec("record", "string", "", "MCAP file to record the run to ('' = no recording; "
                  "never through a symbolic link, only its own folder is created)"),
        ParamSpec("record_existing", "string", "refuse", "what an existing record file (or "
                  "split part) meets: refuse (the plant does not start) or overwrite",
                  choices=RECORD_EXISTING),
        ParamSpec("record_max_bytes", "double", 0.0, "split the recording: when a finished "
                  "chunk takes the file to this size, NAME_1.mcap, NAME_2.mcap ... follow, each "
                  "a complete MCAP (0 = no split by size)", "bytes", 0.0, 1e12),
        ParamSpec("record_max_duration_s", "double", 0.0, "split the recording when a file's "
                  "messages span this much log time (0 = no split by duration)", "s", 0.0, 1e7),
        ParamSpec("log_time", "string", "utc", "clock sim: the run file's log times: utc "
                  "(the run's start, UTC, plus model time: viewers show the real date) or "
                  "model (model time from 0: two lockstep runs give identical files); header "
                  "stamps are model time either way (metadata log_time_origin_ns)",
                  choices=LOG_TIMES),
        ParamSpec("commands_from", "string", "", "run file (MCAP) whose command topics drive "
                  "the plant at their recorded model times, for a deterministic re-run; the "
                  "cmd/ topics are then not subscribed ('' = take commands from the topics)"),
        ParamSpec("run_duration_s", "double", 0.0, "end the run at this model time: the run "
                  "file is closed and the plant exits 0 (0 = run until stopped)", "s", 0.0, 1e7),
        ParamSpec("stop_when", "string", "never", "commands_end: end the run (as "
                  "run_duration_s) when the commands of commands_from or of a table played on "
                  "~/play are done; never: run until stopped", choices=STOP_WHEN),
        ParamSpec("volumes", "double_array", [], f"virtual volumes {' '.join(volume_names)} "
                  f"(m^3, {len(volume_names)} positive numbers) for the volumetric solvers; "
                  "empty = engine reference", size=len(volume_names)),
        ParamSpec("volumes_mode", "string", "reference", "reference: the volumes parameter or "
                  "the engine's reference volumes; adaptive: the tuned sizes for the step "
                  "(config/volumes_tuned.yaml, interpolated in log step)",
                  choices=VOLUMES_MODES),
        ParamSpec("volumes_table", "string", "", "tuned volumes table YAML that volumes_mode "
                  "adaptive reads ('' = the packaged config/volumes_tuned.yaml)"),
        ParamSpec("engine", "string", "", "engine definition YAML ('' = the packaged engine)"),
        ParamSpec("tt4_limit_k", "double", TT4_LIMIT_K, "combustor exit temperature limit; "
                  "above it /diagnostics reports an over_temperature exceedance with the value",
                  "K", 300.0, 3000.0, runtime="apply"),
        ParamSpec("overspeed_limit", "double", OVERSPEED_LIMIT, "rotor speed limit as a "
                  "fraction of design speed; above it /diagnostics reports an overspeed "
                  "exceedance with the speeds, and converged False", "", 0.5, 2.0,
                  runtime="apply"),
        ParamSpec("surge_margin_min", "double", SURGE_MARGIN_MIN, "surge margin (fraction) "
                  "below which /diagnostics warns", "", -1.0, 1.0, runtime="apply"),
        ParamSpec("diagnostics_period", "double", 1.0, "period of /diagnostics (with clock "
                  "sim in model time)", "s", 0.05,
                  60.0, runtime="apply"),
        ParamSpec("command_policy", "string", "reject", "reject: a command outside its range "
                  "is rejected (the last good value holds); saturate: it is clamped to the "
                  "range, applied and counted (cmd_saturated on /diagnostics); a command that "
                  "is not a finite number is rejected either way", choices=POLICIES,
                  runtime="apply"),
        ParamSpec("actuators", "string", "modelled", "modelled: the accepted commands are the "
                  "demands of the fuel metering valve and the A8 and ALT actuators "
                  "(devices_file), the engine gets their positions; ideal: commands act at "
                  "once", choices=DEVICE_MODES),
        ParamSpec("sensors", "string", "modelled", "modelled: the sensed/ topics are the true "
                  "values through their sensors (devices_file: lags, noise, quantisation); "
                  "ideal: the sensed/ topics carry the true values", choices=DEVICE_MODES),
        ParamSpec("devices_file", "string", "", "actuators and sensors YAML over the packaged "
                  "config/devices.yaml (only the values it changes; '' = the packaged one)"),
        ParamSpec("command_timeout_s", "double", 0.0, "fuel command watchdog: trips when no "
                  "cmd/fuel_flow is accepted for this long of model time, armed by the first "
                  "(0 = off)", "s", 0.0, 3600.0, runtime="apply"),
        ParamSpec("watchdog_action", "string", "hold", "what a watchdog trip does: hold the "
                  "last fuel command, or safe_fuel: command safe_fuel_flow",
                  choices=WATCHDOG_ACTIONS, runtime="apply"),
        ParamSpec("safe_fuel_flow", "double", fl, "fuel flow that watchdog_action safe_fuel "
                  "commands (within fuel_flow_min..fuel_flow_max)", "kg/s", *fuel,
                  runtime="apply"),
        ParamSpec("faults", "string_array", [], "injected faults, one line each: KIND TARGET "
                  "[VALUE] [start_s=T] [end_s=T]; bias, drift, stuck, dropout on "
                  "sensed/<topic>, stuck, slow on actuators/<command> (docs/INTERFACE.md, "
                  "Faults); reported on /diagnostics (faults) and the faults topic",
                  runtime="apply"),
    ] + [ParamSpec(f"health.{key}", "double", float(delta), f"{key.replace('.', ' ')} delta: "
                   "relative change from the new engine (0 = new), published on health",
                   **_ranged(DELTA), runtime="apply")
         for key, delta in zip(HEALTH_KEYS, engine.health.flat)]
    return {s.name: s for s in specs}


def health_from_values(values: dict) -> list:
    """The (5, 2) health table of the ``health.*`` parameter values."""
    deltas = [float(values[f"health.{key}"]) for key in HEALTH_KEYS]
    n = len(QUANTITIES)
    return [deltas[i:i + n] for i in range(0, len(deltas), n)]


def is_number(value: Any) -> bool:
    """True for an int or float that is not a bool (what a double parameter takes)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def validate_param(spec: ParamSpec, value: Any) -> str | None:
    """Check one value against its spec; return the reason it is refused, or None."""
    name = spec.name
    if spec.kind == "double":
        if not is_number(value):
            return f"{name} {shown(value)} is not a number; allowed {spec.allowed()}"
        if not math.isfinite(value) or not spec.low <= value <= spec.high:
            return (f"{name} {shown(value)} {spec.unit} is outside the allowed "
                    f"{spec.allowed()}").replace("  ", " ")
        return None
    if spec.kind == "string":
        if not isinstance(value, str):
            return f"{name} {shown(value)} is not a string; allowed {spec.allowed()}"
        if spec.choices and value not in spec.choices:
            return f"{name} {shown(value)} is unknown; allowed {spec.allowed()}"
        return None
    if spec.kind == "string_array":
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            return f"{name} {shown(value)} is not a list of strings"
        if name == "published_stations":
            bad = [v for v in value if v not in STATION_LABELS]
            if bad:
                return (f"published_stations: unknown station label(s) {', '.join(bad)}; "
                        f"allowed labels: {' '.join(STATION_LABELS)}")
            if len(set(value)) != len(value):
                return f"published_stations {shown(list(value))} lists a station twice"
        return None
    if spec.kind == "double_array":
        if not isinstance(value, (list, tuple)) or not all(is_number(v) for v in value):
            return f"{name} {shown(value)} is not a list of numbers"
        low, high = VOLUME_RANGE_M3
        if spec.size and len(value) and (
                len(value) != spec.size or not all(low <= v <= high for v in value)):
            return (f"{name} {shown(list(value))}: {spec.size} sizes of {low:g}..{high:g} m^3 "
                    "are required, or an empty list for the engine reference volumes")
        return None
    return f"{name}: unsupported parameter kind {spec.kind}"  # pragma: no cover


def validate_config(values: dict[str, Any], specs: dict[str, ParamSpec]) -> list[str]:
    """Check every parameter and the cross-parameter rules; return the reasons (empty = good)."""
    errors = [r for n, s in specs.items() if n in values
              for r in [validate_param(s, values[n])] if r]
    if errors:
        return errors
    for cmd, (pmin, pmax, pinit) in COMMAND_PARAMS.items():
        low, high, init = float(values[pmin]), float(values[pmax]), float(values[pinit])
        unit = COMMAND_UNITS[cmd]
        there = command_range(cmd, values, initial_ambient(values))
        if not low < high:
            errors.append(f"{pmin} ({low:g} {unit}) must be below {pmax} ({high:g} {unit})")
        elif not there[0] <= init <= there[1]:
            wider = "" if there == (low, high) else \
                f" ({there[0]:.4g}..{there[1]:.4g} {unit} at the initial flight condition)"
            errors.append(f"{pinit} {init:g} {unit} is outside the command range "
                          f"{pmin}..{pmax} = {low:g}..{high:g} {unit}{wider}")
    errors += [r for r in [safe_fuel_error(values)] if r]
    if values.get("devices_file") and not os.path.isfile(values["devices_file"]):
        errors.append(f"devices_file {shown(values['devices_file'])}: no such file; give the "
                      "path of a devices YAML or '' for the packaged config/devices.yaml")
    if values.get("volumes_mode") == "adaptive" and list(values.get("volumes") or []):
        errors.append("volumes_mode 'adaptive' takes the tuned volumes for the step "
                      "(config/volumes_tuned.yaml); leave the volumes parameter empty")
    if values.get("engine") and not os.path.isfile(values["engine"]):
        errors.append(f"engine {shown(values['engine'])}: no such file; give the path of an "
                      "engine YAML or '' for the packaged engine")
    if values.get("sync") == "lockstep" and values.get("clock") != "sim":
        errors.append("sync 'lockstep' runs on model time: it needs clock 'sim' (give -p "
                      "clock:=sim)")
    if values.get("commands_from") and not os.path.isfile(values["commands_from"]):
        errors.append(f"commands_from {shown(values['commands_from'])}: no such file; give the "
                      "path of a recorded run (MCAP) or '' to take commands from the cmd/ topics")
    return errors


def safe_fuel_error(values: dict[str, Any]) -> str | None:
    """Reason ``safe_fuel_flow`` is outside the accepted fuel range, or None."""
    if "safe_fuel_flow" not in values:
        return None
    safe, low, high = (float(values[k]) for k in ("safe_fuel_flow", "fuel_flow_min",
                                                   "fuel_flow_max"))
    if low <= safe <= high:
        return None
    return (f"safe_fuel_flow {safe:g} kg/s is outside the command range fuel_flow_min.."
            f"fuel_flow_max = {low:g}..{high:g} kg/s")


def runtime_change_error(name: str, value: Any, values: dict[str, Any],
                         specs: dict[str, ParamSpec],
                         held: dict[str, Any] | None = None) -> str | None:
    """Reason a runtime change of ``name`` to ``value`` is refused, or None if it can apply.

    ``values`` are the current parameter values, ``held`` the commands the plant holds now.
    """
    spec = specs.get(name)
    if spec is None:
        return None  # not ours (e.g. use_sim_time)
    if spec.runtime == "restart":
        return (f"{name} cannot change while vce_plant runs (current value {values.get(name)!r})"
                "; restart the node with the new value")
    if spec.runtime == "initial":
        topic = {"mode": "cmd/mode", "initial_fuel_flow": "cmd/fuel_flow",
                 "A8": "cmd/nozzle_area", "ALT": "cmd/lpt_guide_area"}.get(name, f"cmd/{name}")
        return f"{name} is an initial value only; publish on {topic} to change the running plant"
    reason = validate_param(spec, value)
    if reason:
        return reason
    if name in ("safe_fuel_flow", "fuel_flow_min", "fuel_flow_max"):
        reason = safe_fuel_error(dict(values, **{name: value}))
        if reason:
            return reason
    for cmd, (pmin, pmax, _) in COMMAND_PARAMS.items():
        if name in (pmin, pmax):
            low = float(value if name == pmin else values[pmin])
            high = float(value if name == pmax else values[pmax])
            unit = COMMAND_UNITS[cmd]
            if not low < high:
                return f"{pmin} ({low:g} {unit}) must stay below {pmax} ({high:g} {unit})"
            if held is not None and not low <= held[cmd] <= high:
                return (f"{name} {value:g} {unit}: the held {cmd} command {held[cmd]:g} {unit} "
                        f"would fall outside {low:g}..{high:g} {unit}; command a value inside "
                        "first")
    return None
