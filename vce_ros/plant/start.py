"""The plant's model start, ROS-free: checked parameter values -> the running model.

``start_model`` is what ``vce_plant`` does with its parameter values before it makes any
publisher: the cross-parameter checks, the flight condition and initial commands, the
virtual volumes, the steady starting point (the trim), the step recovery and the devices
around the model (actuators, sensors, watchdog: ``devices.device_set``). Anything it
cannot start with is a ``ConfigError`` (an ``InputError``: one line, exit code 2) that says
why; the property test (``test/test_plant_params.py``) drives it over every parameter.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

from vce_ros.engine.inputs import InputError
from vce_ros.engine import envelope
from vce_ros.engine.solvers.simulation import NoSteadyStart, Simulation
from vce_ros.engine.solvers.flowpath import U_WF
from vce_ros.engine.solvers.steady import REHEAT_INDEX, Conditions
from vce_ros.engine.tuning.adaptive import adaptive_lookup, load_table
from vce_ros.engine.vocabulary import GEOMETRY_COMMANDS, NUMERIC_COMMANDS, REHEAT_COMMANDS
from vce_ros.plant import command_intake, param_table
from vce_ros.devices import device_set as devices
from vce_ros.plant.recovery import Recovery
from vce_ros.devices.watchdog import CommandWatchdog


class ConfigError(InputError):
    """A parameter value (or the engine at those values) that the plant cannot start with."""


@dataclass
class ModelStart:
    """The started model: simulation, its step recovery, the command intake, the devices."""

    sim: Simulation
    recovery: Recovery
    intake: command_intake.CommandIntake
    devices: devices.Devices
    volumes_note: str  # why the tuned table's volumes are not exactly the step's ('' = they are)


def start_model(engine, values: dict, specs: dict[str, param_table.ParamSpec]) -> ModelStart:
    """Start the model at the parameter ``values`` (every spec's value); ConfigError if not."""
    errors = param_table.validate_config(values, specs)
    if errors:
        raise ConfigError("; ".join(errors))
    v = values
    solver, step = v["solver"], float(v["step"])
    try:
        cond = Conditions(engine, engine.design_fuel_flow, mode=v["mode"],
                          altitude_m=float(v["altitude_m"]), mach=float(v["mach"]),
                          isa_deviation_k=float(v["isa_deviation_k"]))
        limits = {}
        for cmd, (_, _, pinit) in param_table.COMMAND_PARAMS.items():
            limits[cmd] = param_table.command_range(cmd, v, cond.ambient)
            cond.limits[cmd] = (*limits[cmd], param_table.COMMAND_UNITS[cmd])
            cond.set(cmd, float(v[pinit]))
        for cmd, limit in param_table.AMBIENT_LIMITS.items():
            limits[cmd] = (limit.low, limit.high)
        limits.update(param_table.REHEAT_LIMITS)
        limits.update({cmd: cond.limits[cmd][:2] for cmd in GEOMETRY_COMMANDS})
        volumes, note = list(v["volumes"]) or None, ""
        table = load_table(v["volumes_table"]) if v["volumes_table"] else None  # used or not
        if v["volumes_mode"] == "adaptive" and solver != "nr":
            volumes, note = adaptive_lookup(step, table or load_table())
        sim = Simulation(engine, solver, step, cond, volumes, param_table.health_from_values(v))
        # compile (or load from numba's cache) the stepping code before the clock starts, on
        # a throwaway copy, so the first tick does not stall for a JIT compile
        Simulation(engine, solver, step, copy.deepcopy(cond), volumes).advance(1)
        recovery = Recovery(sim)
    except ConfigError:
        raise
    except NoSteadyStart as exc:
        raise ConfigError(f"the plant cannot start at these parameters: {exc}; "
                          + start_hint(engine, cond)) from None
    except (InputError, ValueError) as exc:
        raise ConfigError(f"the plant cannot start at these parameters: {exc}") from None
    held = {c: float(v[param_table.COMMAND_PARAMS[c][2]]) for c in NUMERIC_COMMANDS}
    held["mode"] = v["mode"]
    held.update({c: float(v[c]) for c in param_table.AMBIENT_LIMITS})
    held.update({c: float(cond.u[REHEAT_INDEX[c]]) for c in REHEAT_COMMANDS})
    held.update({c: float("nan") for c in GEOMETRY_COMMANDS})  # on the default schedule
    intake = command_intake.CommandIntake(limits=limits, held=held, policy=v["command_policy"])
    return ModelStart(sim, recovery, intake, start_devices(v, recovery, held, limits), note)


def start_devices(values: dict, recovery: Recovery, held: dict, limits: dict):
    """The actuators, sensors and watchdog at the parameter ``values``; ConfigError if not."""
    v = values
    try:
        config = devices.load_config(v["devices_file"])
    except InputError as exc:
        raise ConfigError(f"devices_file: {exc}") from None
    config = devices.ideal(config, v["actuators"] == "ideal", v["sensors"] == "ideal")
    for name, act in config.actuators.items():
        if act.enabled and act.travel and not act.travel[0] <= held[name] <= act.travel[1]:
            raise ConfigError(f"the initial {name} {held[name]:g} is outside its actuator's "
                              f"travel {act.travel[0]:g}..{act.travel[1]:g} (devices_file)")
    watchdog = CommandWatchdog(float(v["command_timeout_s"]), v["watchdog_action"],
                               float(v["safe_fuel_flow"]))
    out = devices.Devices(config, recovery, held, limits, v["published_stations"], watchdog)
    try:
        out.set_faults(list(v["faults"]))
    except InputError as exc:
        raise ConfigError(str(exc)) from None
    return out


def start_hint(engine, cond):
    """Why the trim may find no steady state at ``cond``: the envelope, or the fuel there.

    Outside the documented operating envelope (``engine.envelope``), the Mach numbers it
    has at that altitude; inside, the fuel flow of the dry Tt4 schedule there (kg/s).
    """
    alt, mach = cond.ambient["altitude_m"], cond.ambient["mach"]
    low, high = envelope.mach_range(alt)
    if not envelope.inside(alt, mach):
        where = (f"Mach {low:.2f}..{high:.2f} at this altitude"
                 if alt <= envelope.ALTITUDE_MAX_M and low <= high
                 else f"up to {envelope.ALTITUDE_MAX_M:g} m")
        return (f"altitude {alt:g} m, Mach {mach:g} is outside the operating envelope "
                f"({where}; README, The flight envelope)")
    try:
        trimmed, _ = envelope.trim_tt4(engine, alt, mach, cond.ambient["isa_deviation_k"],
                                       cond.mode)
    except InputError:
        return f"the dry Tt4 schedule has no steady state at altitude {alt:g} m, Mach {mach:g}"
    return (f"at altitude {alt:g} m, Mach {mach:g} the dry Tt4 schedule runs on "
            f"{trimmed.u[U_WF]:.4g} kg/s of fuel (initial_fuel_flow)")
