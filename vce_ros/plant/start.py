"""The plant's model start, ROS-free: checked parameter values -> the running model.

``start_model`` is what ``vce_plant`` does with its parameter values before it makes any
publisher: the cross-parameter checks, the flight condition and initial commands, the
virtual volumes, the steady starting point (the trim) and the step recovery. Anything it
cannot start with is a ``ConfigError`` (an ``InputError``: one line, exit code 2) that says
why; the property test (``test/test_plant_params.py``) drives it over every parameter.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

from vce_ros.engine.inputs import InputError
from vce_ros.engine.solvers.simulation import Simulation
from vce_ros.engine.solvers.steady import Conditions
from vce_ros.engine.tuning.adaptive import adaptive_lookup, load_table
from vce_ros.plant import core
from vce_ros.plant.recovery import Recovery


class ConfigError(InputError):
    """A parameter value (or the engine at those values) that the plant cannot start with."""


@dataclass
class ModelStart:
    """The started model: simulation, its step recovery and the command intake."""

    sim: Simulation
    recovery: Recovery
    intake: core.CommandIntake
    volumes_note: str  # why the tuned table's volumes are not exactly the step's ('' = they are)


def start_model(engine, values: dict, specs: dict[str, core.ParamSpec]) -> ModelStart:
    """Start the model at the parameter ``values`` (every spec's value); ConfigError if not."""
    errors = core.validate_config(values, specs)
    if errors:
        raise ConfigError("; ".join(errors))
    v = values
    solver, step = v["solver"], float(v["step"])
    try:
        cond = Conditions(engine, engine.design_fuel_flow, mode=v["mode"],
                          altitude_m=float(v["altitude_m"]), mach=float(v["mach"]),
                          isa_deviation_k=float(v["isa_deviation_k"]))
        limits = {}
        for cmd, (pmin, pmax, pinit) in core.COMMAND_PARAMS.items():
            low, high = float(v[pmin]), float(v[pmax])
            limits[cmd] = (low, high)
            cond.limits[cmd] = (low, high, core.COMMAND_UNITS[cmd])
            cond.set(cmd, float(v[pinit]))
        volumes, note = list(v["volumes"]) or None, ""
        if v["volumes_mode"] == "adaptive" and solver != "nr":
            volumes, note = adaptive_lookup(step, load_table(v["volumes_table"] or None))
        sim = Simulation(engine, solver, step, cond, volumes, core.health_from_values(v))
        # compile (or load from numba's cache) the stepping code before the clock starts, on
        # a throwaway copy, so the first tick does not stall for a JIT compile
        Simulation(engine, solver, step, copy.deepcopy(cond), volumes).advance(1)
        recovery = Recovery(sim)
    except ConfigError:
        raise
    except (InputError, ValueError) as exc:
        raise ConfigError(f"the plant cannot start at these parameters: {exc}") from None
    held = {c: float(v[core.COMMAND_PARAMS[c][2]]) for c in core.NUMERIC_COMMANDS}
    held["mode"] = v["mode"]
    return ModelStart(sim, recovery, core.CommandIntake(limits=limits, held=held), note)
