"""The engine as a co-simulation slave (ROS-free): what the FMU of ``vce_sim fmu`` steps.

``CoSimulation`` holds one ``engine.solvers.simulation.Simulation``, trimmed at its initial
inputs (the NR steady state there, as the plant and ``vce_sim run`` start). A communication
step of ``h`` seconds applies the inputs set at its start (each through
``Simulation.set_command``, checked against the command's range as the plant checks a
topic's command) and integrates the ``h / step`` model steps it holds with those inputs held
(``Simulation.advance_inputs``, the per-step loop of ``vce_sim run``): the commands a live
plant gets from ``vce_scenario`` at ``1 / h`` Hz, so the outputs after each communication
step are those of ``vce_sim run --devices ideal --publish-rate 1/h`` at the same instant.
A communication step that is not a whole number of model steps is refused (InputError).

An input outside its range is not taken: the last accepted value holds and ``status`` says
``limit`` until an accepted value comes. A failed model step keeps the last good state and
time goes on (as ``vce_sim run``): ``status`` says ``recovering`` for that communication step.

``VARIABLES`` (``Variable``: name, type, unit, description) is the interface the FMU declares:
parameters, inputs and outputs, in SI units (temperatures in K, rotor speeds in rad/s as on
the ROS topics). ``input_starts(engine)`` gives the inputs' start values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vce_ros.engine.health import HEALTH_KEYS
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.solvers.flowpath import (A_FG, A_FN, A_NH, A_NL, A_OFFCDFS, A_OFFFAN,
                                             A_OFFHPC, A_OFFHPT, A_OFFLPT, A_SFC, A_SMCDFS,
                                             A_SMFAN, A_SMHPC, N_COLS, PT, S4, STATIONS, TT)
from vce_ros.engine.solvers.simulation import Simulation, check_solver
from vce_ros.engine.solvers.steady import COMMAND_INDEX, REHEAT_INDEX, Conditions
from vce_ros.engine.vocabulary import (AMBIENT_COMMANDS, GEOMETRY_COMMANDS, MODES,
                                       NUMERIC_COMMANDS, REHEAT_COMMANDS, SOLVERS,
                                       station_token)
from vce_ros.plant import limits
from vce_ros.plant.offline import MODE_NAMES
from vce_ros.plant.param_table import DEFAULT_STATIONS

CONVERGED, RECOVERING, LIMIT = 0, 1, 2  # the ``status`` output
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
STEP_TOLERANCE = 1e-6  # model steps: how far from a whole number a communication step may be
COMMANDED = "_commanded"  # suffix of a variable-geometry command's switch input


@dataclass(frozen=True)
class Variable:
    """One variable of the FMU: ``kind`` Real, Integer, Boolean or String; ``unit`` SI."""

    name: str
    kind: str
    unit: str
    description: str


UNITS = {"kg/s": {"kg": 1, "s": -1}, "m2": {"m": 2}, "m": {"m": 1}, "rad": {"rad": 1},
         "K": {"K": 1}, "N": {"kg": 1, "m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
         "Pa": {"kg": 1, "m": -1, "s": -2}, "s": {"s": 1},
         # kg/(N h) = s/m / 3600 in base units
         "kg/(N.h)": {"m": -1, "s": 1, "factor": 1.0 / 3600.0}}
COMMAND_UNITS = {"fuel_flow": "kg/s", "nozzle_area": "m2", "lpt_guide_area": "m2",
                 "afterburner_fuel_flow": "kg/s", "nozzle_exit_ratio": "",
                 "cdfs_igv_angle": "rad", "fvabi_area": "m2", "rvabi_area": "m2",
                 "altitude_m": "m", "mach": "", "isa_deviation_k": "K"}
COMMAND_TEXT = {"fuel_flow": "main fuel flow", "nozzle_area": "nozzle throat area A8",
                "lpt_guide_area": "LPT guide vane area ALT",
                "afterburner_fuel_flow": "afterburner fuel flow",
                "nozzle_exit_ratio": "nozzle exit-to-throat area ratio A9/A8 (1: convergent)",
                "cdfs_igv_angle": "CDFS inlet guide vane angle", "fvabi_area": "FVABI area",
                "rvabi_area": "RVABI area", "altitude_m": "altitude",
                "mach": "flight Mach number", "isa_deviation_k": "deviation from ISA temperature"}
REAL_INPUTS = NUMERIC_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS + AMBIENT_COMMANDS
PARAMETERS = (
    Variable("solver", "String", "", "engine model: " + ", ".join(SOLVERS)),
    Variable("step_s", "Real", "s", "model step (communication steps are whole multiples)"),
    Variable("engine_file", "String", "", "engine YAML (empty: the packaged engine)"),
) + tuple(Variable(f"health.{key}", "Real", "", f"health delta of the {key.split('.')[0]} "
                   f"map's {key.split('.')[1]} (relative change from new, 0 = new)")
          for key in HEALTH_KEYS)
INPUTS = tuple(Variable(name, "Real", COMMAND_UNITS[name], COMMAND_TEXT[name])
               for name in REAL_INPUTS) + (
    Variable("mode", "Integer", "", "MSV demand: 1 double_bypass, 0 single_bypass"),
) + tuple(Variable(name + COMMANDED, "Boolean", "", f"true: {COMMAND_TEXT[name]} follows its "
                   "input; false: its default schedule") for name in GEOMETRY_COMMANDS)
SURGE_MARGINS = ("fan", "cdfs", "hpc")


def station_variables(stations=DEFAULT_STATIONS) -> tuple:
    """The station outputs: total pressure (Pa) and temperature (K) of each station."""
    out = ()
    for label in stations:
        base = f"stations.{station_token(label)}."
        out += (Variable(base + "total_pressure", "Real", "Pa", f"station {label} total pressure"),
                Variable(base + "total_temperature", "Real", "K",
                         f"station {label} total temperature"))
    return out


OUTPUTS = (
    Variable("rotor.low_speed", "Real", "rad/s", "low-pressure spool speed"),
    Variable("rotor.high_speed", "Real", "rad/s", "high-pressure spool speed"),
    Variable("thrust.net", "Real", "N", "net thrust"),
    Variable("thrust.gross", "Real", "N", "gross thrust"),
    Variable("sfc", "Real", "kg/(N.h)", "specific fuel consumption"),
) + station_variables() + tuple(
    Variable(f"surge_margin.{c}", "Real", "", f"{c} surge margin (fraction)")
    for c in SURGE_MARGINS) + (
    Variable("status", "Integer", "", "0 converged, 1 recovering (a model step failed in the "
             "last communication step: last good state kept), 2 limit (an input refused, or "
             "overspeed, over-temperature, surge or off the maps)"),)
VARIABLES = PARAMETERS + INPUTS + OUTPUTS
OUTPUT_NAMES = tuple(v.name for v in OUTPUTS[:-1])  # the Real outputs, in order
SPEEDS_ETC = np.array([A_NL, A_NH, A_FN, A_FG, A_SFC])  # aux entries of the first outputs
SPEED_SCALE = np.array([RPM_TO_RAD_S, RPM_TO_RAD_S, 1.0, 1.0, 1.0])
STATION_CELLS = np.array([STATIONS.index(label) * N_COLS + col for label in DEFAULT_STATIONS
                          for col in (PT, TT)])  # flat station-table cells, OUTPUTS order
# aux entries of the status: the surge margins (the last outputs), nL, nH, the off-map flags
LIMITED = np.array([A_SMFAN, A_SMCDFS, A_SMHPC, A_NL, A_NH, A_OFFFAN, A_OFFCDFS, A_OFFHPC,
                    A_OFFHPT, A_OFFLPT])


def input_starts(engine) -> dict:
    """Input name -> start value: the engine's design commands at sea-level static ISA.

    The geometry inputs start at the middle of their range, switched off (on schedule).
    """
    cond = Conditions(engine, engine.design_fuel_flow)
    index = {**COMMAND_INDEX, **REHEAT_INDEX}
    out = {name: float(cond.u[i]) for name, i in index.items()}
    out.update({name: float(sum(cond.limits[name][:2]) / 2) for name in GEOMETRY_COMMANDS})
    out.update({name + COMMANDED: False for name in GEOMETRY_COMMANDS})
    out.update(cond.ambient)
    out["mode"] = int(MODES["double_bypass"])
    return out


def command_value(inputs: dict, name: str):
    """The value of command ``name`` the inputs ask for (geometry off: None; mode: its name)."""
    if name == "mode":
        opening = float(inputs["mode"])
        if opening not in MODE_NAMES:
            raise InputError(f"mode {shown(inputs['mode'])}: allowed 1 (double_bypass), "
                             "0 (single_bypass)")
        return MODE_NAMES[opening]
    if name in GEOMETRY_COMMANDS and not inputs[name + COMMANDED]:
        return None
    return float(inputs[name])


class CoSimulation:
    """One engine stepped a communication step at a time (module docstring)."""

    def __init__(self, engine, solver: str, step_s: float, inputs: dict, health=None):
        check_solver(solver)
        self.inputs = dict(inputs)
        values = {name: command_value(inputs, name) for name in
                  ("mode",) + REAL_INPUTS}
        ambient = {name: values.pop(name) for name in AMBIENT_COMMANDS}
        values = {k: v for k, v in values.items() if v is not None}
        cond = Conditions(engine, values.pop("fuel_flow"), **ambient, **values)
        self.sim = Simulation(engine, solver, step_s, cond, health=health)
        self.overspeed_rpm = [limits.OVERSPEED_LIMIT * n for n in engine.design.n_rpm]
        self.applied = {name: command_value(inputs, name) for name in ("mode",) + REAL_INPUTS}
        self.refused: dict[str, str] = {}  # input -> why its last value was not taken
        self.recovering = False

    def steps_in(self, h: float) -> int:
        """Model steps in a communication step of ``h`` s; InputError unless a whole number."""
        step = self.sim.step_s
        n = round(h / step)
        if n < 1 or abs(h / step - n) > STEP_TOLERANCE:
            raise InputError(f"communication step {shown(h)} s is not a whole number of model "
                             f"steps of {step:g} s; allowed: k x {step:g} s, k = 1, 2, ...")
        return n

    def _apply_inputs(self) -> list[str]:
        """Apply the inputs that changed; returns the lines of those newly refused."""
        lines = []
        for name in ("mode",) + REAL_INPUTS:
            try:
                value = command_value(self.inputs, name)
                if value != self.applied[name]:
                    self.sim.set_command(name, value)
                    self.applied[name] = value
                self.refused.pop(name, None)
            except InputError as exc:
                if self.refused.get(name) != str(exc):
                    lines.append(f"{exc}; the last accepted value holds")
                self.refused[name] = str(exc)
        return lines

    def do_step(self, h: float, inputs: dict) -> list[str]:
        """Integrate one communication step of ``h`` s at ``inputs``; returns lines to log.

        InputError (nothing done) when ``h`` is not a whole number of model steps.
        """
        n = self.steps_in(h)
        self.inputs.update(inputs)
        lines = self._apply_inputs()
        sim = self.sim
        failures = sim.failures
        sim.advance_inputs(np.tile(sim.cond.u, (n, 1)))
        self.recovering = sim.failures > failures
        if self.recovering:
            lines.append(f"model step failed at t = {sim.time_s:.6f} s: {sim.reason()}; the "
                         "last good state is kept")
        return lines

    def outputs(self) -> dict:
        """Output name -> value now (``OUTPUTS``; SI units, temperatures K, speeds rad/s)."""
        st, ax = self.sim.st, self.sim.ax
        values = np.concatenate((ax[SPEEDS_ETC] * SPEED_SCALE, st.ravel()[STATION_CELLS],
                                 ax[LIMITED]))
        out = dict(zip(OUTPUT_NAMES, values.tolist()))
        out["status"] = self._status(values[-len(LIMITED):].tolist(), float(st[S4, TT]))
        return out

    def _status(self, limited: list, tt4_k: float) -> int:
        """``CONVERGED``, ``RECOVERING`` or ``LIMIT`` from the ``LIMITED`` values and Tt4.

        A limit as in ``plant.limits``: an input refused, Tt4 above ``TT4_LIMIT_K``, a spool
        above ``OVERSPEED_LIMIT`` x design speed, past a surge line or off a map.
        """
        if self.recovering:
            return RECOVERING
        sm_fan, sm_cdfs, sm_hpc, nl, nh, *off_map = limited
        if (self.refused or min(sm_fan, sm_cdfs, sm_hpc) < 0.0 or max(off_map) > 0.5
                or nl > self.overspeed_rpm[0] or nh > self.overspeed_rpm[1]
                or tt4_k > limits.TT4_LIMIT_K):
            return LIMIT
        return CONVERGED
