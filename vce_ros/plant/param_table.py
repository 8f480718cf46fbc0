"""ROS-free logic of the live plant node ``vce_plant`` (unit-tested without a ROS graph).

The node (``vce_ros.plant.node``) is a thin rclpy shell around these pieces:

- ``ParamSpec`` / ``param_specs()`` / ``validate_param()`` / ``validate_config()`` /
  ``runtime_change_error()``: the parameter table, and messages that say what is allowed.
- ``check_command()`` / ``CommandIntake``: validation of the four commands, sample-and-hold
  (the latest accepted value waits in ``pending`` until the next model step takes it),
  rejection counts per command and "warn once per burst" (``BurstGate``).
- ``StepScheduler``: how many model steps are due on a publish tick so that model time follows
  the clock (times a real-time factor) without drift; per-tick cap and overrun counting.
- ``FastChunker``: chunk sizes for ``real_time_factor: 0`` (as fast as possible in a budget).
- ``RateMeter``: real-time-factor estimate over a window.
- ``model_status()``: the model part of ``/diagnostics`` (convergence, surge margins, off-map,
  limit exceedances from ``plant.limits``) as a level, a message and key/value pairs.

Length: the node's whole ROS-free logic in one place (parameter table and validation,
command intake, step scheduling, diagnostics), so plant/node.py stays a thin rclpy shell.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

from vce_ros.engine.components.afterburner import AREA_RATIO_RANGE, WF_AB_MAX_KG_S
from vce_ros.engine.definition import FUEL_FLOW_KG_S, load_engine
from vce_ros.engine.health import DELTA, HEALTH_KEYS, QUANTITIES
from vce_ros.engine.inputs import shown
from vce_ros.engine.solvers.flowpath import STATIONS
from vce_ros.engine.solvers.simulation import solver_volume_labels
from vce_ros.engine.flight import fuel_range_factor
from vce_ros.engine.solvers.steady import FUEL_COMMANDS, command_limits, fuel_range
from vce_ros.engine.thermo.atmosphere import AMBIENT, ALTITUDE_M, ISA_DEVIATION_K, MACH
from vce_ros.engine.vocabulary import (AMBIENT_COMMANDS, COMMANDS, DEFAULT_STEP, MAX_STEP_S, MODES,
                                       SOLVERS, STEP_RANGE_S)
from vce_ros.plant import limits
from vce_ros.plant.limits import OVERSPEED_LIMIT, SURGE_MARGIN_MIN, TT4_LIMIT_K
from vce_ros.plant.trim import TRIM_TARGETS

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}
COMMAND_UNITS = {"fuel_flow": "kg/s", "nozzle_area": "m^2", "lpt_guide_area": "m^2",
                 "altitude_m": "m", "mach": "", "isa_deviation_k": "K",
                 "afterburner_fuel_flow": "kg/s", "nozzle_exit_ratio": "",
                 "cdfs_igv_angle": "rad", "fvabi_area": "m^2", "rvabi_area": "m^2"}
# the flight condition's commands and their ranges (the atmosphere's)
AMBIENT_LIMITS = {name: AMBIENT[name] for name in AMBIENT_COMMANDS}
# the reheat commands' ranges (the engine's at sea-level static, never wider)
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
BURST_GAP_S = 1.0  # a burst of rejections ends after this long without one
POLICIES = ("reject", "saturate")
DEVICE_MODES = ("modelled", "ideal")
WATCHDOG_ACTIONS = ("hold", "safe_fuel")


def station_token(label: str) -> str:
    """Topic name token of a station: ROS names may not start a token with a digit (s13)."""
    return "s" + label


# --------------------------------------------------------------------------- parameters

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
        ParamSpec("record", "string", "", "MCAP file to record the run to ('' = no recording)"),
        ParamSpec("record_max_bytes", "double", 0.0, "split the recording: when a finished "
                  "chunk takes the file to this size, NAME_1.mcap, NAME_2.mcap ... follow, each "
                  "a complete MCAP (0 = no split by size)", "bytes", 0.0, 1e12),
        ParamSpec("record_max_duration_s", "double", 0.0, "split the recording when a file's "
                  "messages span this much log time (0 = no split by duration)", "s", 0.0, 1e7),
        ParamSpec("commands_from", "string", "", "run file (MCAP) whose command topics drive "
                  "the plant at their recorded model times, for a deterministic re-run; the "
                  "cmd/ topics are then not subscribed ('' = take commands from the topics)"),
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
        if spec.size and len(value) and (
                len(value) != spec.size or not all(math.isfinite(v) and v > 0 for v in value)):
            return (f"{name} {shown(list(value))}: {spec.size} positive finite sizes in m^3 are "
                    "required, or an empty list for the engine reference volumes")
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


# --------------------------------------------------------------------------- commands

def check_command(name: str, value: Any, low: float = -math.inf, high: float = math.inf) -> str:
    """Return '' when a command value is acceptable, else the reason (cheap; never raises).

    Numbers below 0 are refused except for the flight condition (altitude down to -500 m,
    a cold day's negative ISA deviation) and the CDFS guide vane angle (opened past 0).
    """
    if name == "mode":
        if value in MODES:
            return ""
        return f"mode {shown(value)} unknown; allowed: {', '.join(MODES)}"
    unit = COMMAND_UNITS.get(name, "")
    if not is_number(value):
        return f"{name} {shown(value)} is not a number; allowed {low:g}..{high:g} {unit}"
    if not math.isfinite(value):
        return f"{name} {shown(value)} is not finite; allowed {low:g}..{high:g} {unit}"
    if value < 0 and name not in AMBIENT_LIMITS and name != "cdfs_igv_angle":
        return f"{name} {value:g} {unit} is negative; allowed {low:g}..{high:g} {unit}"
    if not low <= value <= high:
        return f"{name} {value:g} {unit} is outside the allowed {low:g}..{high:g} {unit}"
    return ""


class BurstGate:
    """Warn once per burst: a burst ends after ``gap_s`` without an event."""

    __slots__ = ("active", "count", "gap_s", "last")

    def __init__(self, gap_s: float = BURST_GAP_S):
        self.gap_s = gap_s
        self.last = -math.inf
        self.active = False
        self.count = 0  # events in the current burst

    def event(self, now_s: float) -> bool:
        """Register an event; True if it starts a new burst (the caller warns)."""
        new = now_s - self.last > self.gap_s
        if new:
            self.count = 0
        self.last = now_s
        self.active = True
        self.count += 1
        return new

    def ended(self, now_s: float) -> int:
        """If the current burst has just ended, return its event count once; else 0."""
        if self.active and now_s - self.last > self.gap_s:
            self.active = False
            return self.count
        return 0


@dataclass
class CommandIntake:
    """Validated, sample-and-hold commands with rejection bookkeeping.

    ``offer()`` is what a subscription callback calls: it validates, stores the latest accepted
    value in ``pending`` (the next model step takes it with ``take_pending()``) and counts
    rejections. ``held`` is the last accepted value of every command.
    """

    limits: dict[str, tuple[float, float]]
    held: dict[str, Any]
    gap_s: float = BURST_GAP_S
    policy: str = "reject"  # or saturate: an out-of-range number is clamped and counted
    pending: dict[str, Any] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    saturated: dict[str, int] = field(default_factory=dict)
    received: dict[str, int] = field(default_factory=dict)
    last_reason: dict[str, str] = field(default_factory=dict)
    last_saturation: dict[str, str] = field(default_factory=dict)
    gates: dict[str, BurstGate] = field(default_factory=dict)

    def __post_init__(self):
        for name in COMMANDS:
            self.rejected.setdefault(name, 0)
            self.saturated.setdefault(name, 0)
            self.received.setdefault(name, 0)
            self.gates.setdefault(name, BurstGate(self.gap_s))

    def offer(self, name: str, value: Any, now_s: float) -> tuple[bool, str, bool]:
        """Take one received command; return (accepted, reason, warn_now).

        Accepted with a reason: saturated (policy ``saturate``), the clamped value applied.
        """
        self.received[name] += 1
        low, high = self.limits.get(name, (-math.inf, math.inf))
        reason = check_command(name, value, low, high)
        if reason and self.policy == "saturate" and name != "mode" and is_number(
                value) and math.isfinite(value):
            self.saturated[name] += 1
            value = min(max(float(value), low), high)
            self.last_saturation[name] = f"{reason}: clamped to {value:g} {COMMAND_UNITS[name]}"
            self.pending[name] = self.held[name] = value
            return True, self.last_saturation[name], self.gates[name].event(now_s)
        if not reason:
            self.pending[name] = value
            self.held[name] = value
            return True, "", False
        self.rejected[name] += 1
        self.last_reason[name] = reason
        return False, reason, self.gates[name].event(now_s)

    def take_pending(self) -> dict[str, Any]:
        """Commands accepted since the last call (latest value each), then cleared."""
        pending, self.pending = self.pending, {}
        return pending

    def ended_bursts(self, now_s: float) -> dict[str, int]:
        """Commands whose rejection burst ended now, with the burst's rejection count."""
        out = {}
        for name, gate in self.gates.items():
            n = gate.ended(now_s)
            if n:
                out[name] = n
        return out

    def total_rejected(self) -> int:
        """Rejected commands over all topics."""
        return sum(self.rejected.values())


# --------------------------------------------------------------------------- scheduling

class StepScheduler:
    """Model steps due per publish tick so that model time tracks ``rtf`` x clock time.

    Model time is ``steps * step_s``; ``due(clock_s)`` (clock seconds on a steady clock)
    returns how many steps to integrate now and counts them as done. The first call anchors
    model time 0 to that clock time. Target step counts are computed from the anchor (not
    accumulated per tick), so there is no drift. A tick may integrate at most ``cap`` steps
    (``max_catchup_periods`` publish periods worth); beyond that the backlog is dropped (model
    time slips, ``slipped_steps``) instead of spiralling. A tick is an overrun when its due
    steps exceeded the cap or it came later than ``late_factor`` periods after the previous one.
    At ``real_time_factor: 0`` there is no schedule: ``fast_tick`` counts the ticks and steps.
    """

    def __init__(self, step_s: float, period_s: float, rtf: float = 1.0,
                 max_catchup_periods: float = 5.0, late_factor: float = 2.0,
                 startup_s: float = 2.0):
        if step_s <= 0 or period_s <= 0 or rtf <= 0:
            raise ValueError("step_s, period_s and rtf must be positive")
        self.step_s = float(step_s)
        self.period_s = float(period_s)
        self.rtf = float(rtf)
        self.max_catchup_periods = float(max_catchup_periods)
        self.late_factor = float(late_factor)
        self.steps = 0
        self.ticks = 0
        self.overruns = 0
        self.startup_overruns = 0
        self.startup_s = float(startup_s)
        self.start_clock: float | None = None
        self.late_ticks = 0
        self.capped_ticks = 0
        self.slipped_steps = 0
        self.max_due = 0
        self.anchor_clock: float | None = None
        self.anchor_steps = 0
        self.prev_clock: float | None = None

    @property
    def cap(self) -> int:
        """Most steps one tick integrates."""
        return max(1, int(math.ceil(self.max_catchup_periods * self.period_s * self.rtf
                                    / self.step_s - 1e-9)))

    @property
    def model_time_s(self) -> float:
        """Model time of the steps done."""
        return self.steps * self.step_s

    def target_steps(self, clock_s: float) -> int:
        """Steps that should be done by ``clock_s``."""
        exact = (clock_s - self.anchor_clock) * self.rtf / self.step_s
        return self.anchor_steps + int(math.floor(exact + 1e-6))

    def due(self, clock_s: float) -> int:
        """Steps to integrate on the tick at ``clock_s`` (counted as done)."""
        self.ticks += 1
        if self.anchor_clock is None:
            self.anchor_clock = self.prev_clock = self.start_clock = clock_s
            self.anchor_steps = self.steps
            return 0
        overrun = False
        if clock_s - self.prev_clock > self.late_factor * self.period_s:
            self.late_ticks += 1
            overrun = True
        self.prev_clock = clock_s
        n = max(0, self.target_steps(clock_s) - self.steps)
        self.max_due = max(self.max_due, n)
        if n > self.cap:
            self.capped_ticks += 1
            overrun = True
            self.slipped_steps += n - self.cap
            n = self.cap
            self.reanchor(clock_s, self.steps + n)
        self.overruns += overrun
        if overrun and clock_s - self.start_clock < self.startup_s:
            self.startup_overruns += 1
        self.steps += n
        return n

    def fast_tick(self, steps: int) -> None:
        """Count a tick at ``real_time_factor: 0`` that integrated ``steps`` (no schedule)."""
        self.ticks += 1
        self.steps += steps
        self.max_due = max(self.max_due, steps)

    def reanchor(self, clock_s: float, steps: int | None = None) -> None:
        """Tie model step count ``steps`` (default: those done) to clock time ``clock_s``."""
        self.anchor_clock = clock_s
        self.anchor_steps = self.steps if steps is None else steps

    def set_rtf(self, rtf: float, clock_s: float) -> None:
        """Change the real-time factor from ``clock_s`` on (continuous model time)."""
        if rtf <= 0:
            raise ValueError("rtf must be positive")
        if self.anchor_clock is not None:
            self.reanchor(clock_s)
        self.rtf = float(rtf)

    def set_period(self, period_s: float) -> None:
        """Change the publish period (the cap and the lateness test follow)."""
        self.period_s = float(period_s)

    def clock_of_model(self, model_time_s: float) -> float:
        """Clock time (s) that corresponds to a model time under the current anchor."""
        anchor = 0.0 if self.anchor_clock is None else self.anchor_clock
        return anchor + (model_time_s - self.anchor_steps * self.step_s) / self.rtf


class FastChunker:
    """Chunk size for running as fast as possible within a time budget per tick.

    Keeps an exponential average of the cost of one model step and proposes chunks that take
    about ``fraction`` of the remaining budget (at least 1 step).
    """

    def __init__(self, fraction: float = 0.25, initial_cost_s: float = 20e-6,
                 max_chunk: int = 100_000):
        self.fraction = fraction
        self.cost_s = initial_cost_s
        self.max_chunk = max_chunk

    def chunk(self, remaining_s: float) -> int:
        """Steps to run next with ``remaining_s`` of budget left."""
        return int(min(self.max_chunk, max(1.0, self.fraction * remaining_s / self.cost_s + 1e-9)))

    def observe(self, steps: int, elapsed_s: float) -> None:
        """Update the step-cost estimate from one chunk."""
        if steps > 0 and elapsed_s > 0:
            self.cost_s = 0.7 * self.cost_s + 0.3 * elapsed_s / steps


class RateMeter:
    """Real-time factor = model seconds per clock second, over the last window and overall."""

    def __init__(self):
        self.first: tuple[float, float] | None = None
        self.last: tuple[float, float] | None = None
        self.window: float = math.nan

    def sample(self, clock_s: float, model_s: float) -> float:
        """Add a sample; return the factor since the previous sample (nan on the first)."""
        if self.first is None:
            self.first = (clock_s, model_s)
        elif clock_s > self.last[0]:
            self.window = (model_s - self.last[1]) / (clock_s - self.last[0])
        self.last = (clock_s, model_s)
        return self.window

    @property
    def overall(self) -> float:
        """Factor since the first sample (nan until two samples)."""
        if self.first is None or self.last[0] <= self.first[0]:
            return math.nan
        return (self.last[1] - self.first[1]) / (self.last[0] - self.first[0])


# --------------------------------------------------------------------------- diagnostics

def model_status(record: dict | None, ok: bool, reason: str, tt4_limit_k: float,
                 design_speeds_rpm: tuple[float, float],
                 overspeed_limit: float = OVERSPEED_LIMIT,
                 surge_margin_min: float = SURGE_MARGIN_MIN
                 ) -> tuple[int, str, list[tuple[str, str]]]:
    """Level, message and key/values of the model for ``/diagnostics``.

    ERROR when the model is not stepping (``ok`` False: outputs hold the last good state),
    WARN on any exceedance of ``plant.limits.exceedances`` (each with its value), OK
    otherwise. ``converged`` is False off the maps, past a surge line or overspeed.
    """
    if record is None:
        return ERROR, "no operating point", []
    found = limits.exceedances(record, design_speeds_rpm, overspeed_limit, tt4_limit_k,
                               surge_margin_min)
    problems = [text for texts in found.values() for text in texts]
    kv = [("converged", str(limits.converged(ok, found))),
          ("status", "ok" if ok else reason or "failed"),
          ("residual", f"{record.get('residual', math.nan):.3g}"),
          ("tt4_k", f"{record['stations']['4']['tt_k']:.1f}"),
          ("tt4_limit_k", f"{tt4_limit_k:.1f}")]
    for key, label, i in limits.SPOOLS:
        kv.append((f"{label}_pct_design", f"{100 * record[key] / design_speeds_rpm[i]:.2f}"))
    kv += [(f"surge_margin_{comp}", f"{sm:.4f}") for comp, sm in record["surge_margins"].items()]
    kv += [("surge", ",".join(record.get("surge", [])) or "none"),
           ("lean_limit", str(bool(record.get("lean_limit")))),
           ("off_map", ",".join(record.get("off_map", [])) or "none"),
           ("nozzle_choked", str(bool(record.get("nozzle_choked")))),
           ("overspeed", "; ".join(found["overspeed"]) or "none"),
           ("over_temperature", "; ".join(found["over_temperature"]) or "none"),
           ("limit_exceedances", "; ".join(problems) or "none")]
    if not ok:
        return ERROR, f"model step failed: {reason or 'failed'}", kv
    if problems:
        return WARN, "; ".join(problems), kv
    return OK, "converged, within limits", kv
