"""A scenario stepped offline, with or without the plant's devices (ROS-free).

``ScenarioDriver`` steps a scenario's command tables through an engine ``Simulation``
publish instant by publish instant, exactly as ``vce_plant`` schedules its steps on a
publish tick: at instant ``j`` of period ``period_s`` the steps up to
``floor(j * period_s / step)`` are done (a step longer than the period leaves some instants
without a new step). The scenario's health tables and flight condition apply at each
instant that steps and hold until the next one. ``vce_sim run --out`` writes a run file at
each instant (``runs.runfile``), ``vce_sim batch`` gathers a case's row (``tools.batch``).

Without devices the steps take the scenario's per-step commands. With them
(``OfflineDevices``) the run goes through the live plant's ``devices.device_set.Devices``:
actuators, sensors with their seeded noise, the injected faults. At every instant that steps
the scenario's commands at that instant are the actuators' demands (a command without an
actuator acts at once): the commands held between instants, as ``vce_scenario`` publishes a
scenario at ``--rate-hz`` to a live plant. ``Devices.advance`` stops at every sensor sample
and at every fault start and end, as live. Model time is scenario time, so a fault line's
``start_s`` and ``end_s`` are scenario times, as ``vce_scenario`` plays them.

``DEVICES`` are the offline choices: ``none`` (no devices: the run as without them),
``ideal`` (every actuator and sensor off: the faults act on the true values; an actuator
fault needs a modelled actuator) and ``modelled`` (the devices file, the plant's default).
``devices_for(choice, faults)`` gives the default: ``modelled`` when there are faults to
inject, else ``none``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from vce_ros.engine.inputs import InputError, check_choice
from vce_ros.engine.solvers.flowpath import N_TRACE, U_MSV
from vce_ros.engine.solvers.simulation import run_steps
from vce_ros.engine.solvers.steady import GEOMETRY_INDEX, REHEAT_INDEX
from vce_ros.engine.vocabulary import MODES, NUMERIC_COMMANDS
from vce_ros.devices import device_set as plant_devices
from vce_ros.plant.param_table import DEFAULT_STATIONS
from vce_ros.devices.sensors import state_values
from vce_ros.devices.watchdog import CommandWatchdog

DEVICES = ("none", "ideal", "modelled")
MODE_NAMES = {opening: mode for mode, opening in MODES.items()}  # MSV target -> mode


def devices_for(choice, faults) -> str:
    """The devices of an offline run: ``choice`` checked (None: the default).

    The default is ``modelled`` when there are ``faults``, else ``none``; faults with
    ``none`` are refused (InputError).
    """
    if choice is None:
        return "modelled" if faults else "none"
    choice = check_choice("devices", choice, DEVICES)
    if choice == "none" and faults:
        raise InputError(f"devices none cannot inject the {len(faults)} fault(s) "
                         f"({faults[0]!r}, ...): allowed with faults: ideal, modelled")
    return choice


def device_config(choice: str, devices_file: str = "") -> plant_devices.DeviceConfig:
    """The devices of ``choice`` (``ideal`` or ``modelled``) over a devices file."""
    config = plant_devices.load_config(devices_file)
    return plant_devices.ideal(config, choice == "ideal", choice == "ideal")


class _TracedSteps:
    """What ``Devices`` asks of a ``Recovery`` (``sim``, ``step``), tracing every step.

    A failed step keeps the last good state and the run goes on (as ``run_scenario``).
    """

    def __init__(self, sim, rows):
        self.sim = sim
        self.rows = rows  # (n, N_TRACE): row i is step i of the run

    def step(self, n: int, clock_s: float, inputs=None) -> None:
        sim = self.sim
        if inputs is None:
            inputs = np.tile(sim.cond.u, (n, 1))
        sim.run_inputs(inputs, self.rows[sim.steps:sim.steps + n])


class OfflineDevices:
    """The plant's ``Devices`` around an offline ``Simulation`` (module docstring)."""

    def __init__(self, sim, config, faults=(), stations=DEFAULT_STATIONS):
        self.sim = sim
        self.steps = _TracedSteps(sim, np.zeros((0, N_TRACE)))
        held = {name: float(sim.cond.u[i]) for i, name in enumerate(NUMERIC_COMMANDS)}
        ranges = {name: sim.cond.limits[name][:2] for name in NUMERIC_COMMANDS}
        self.devices = plant_devices.Devices(config, self.steps, held, ranges, stations,
                                             CommandWatchdog())
        self.devices.set_faults(list(faults))

    def trace_into(self, rows) -> None:
        """Trace the steps into ``rows`` (row i = step i of the run)."""
        self.steps.rows = rows

    def command(self, u) -> None:
        """The scenario's commands of one instant (a row of ``Scenario.inputs``)."""
        for i, name in enumerate(NUMERIC_COMMANDS):
            self.devices.command(name, float(u[i]))
        self.devices.command("mode", MODE_NAMES[float(u[U_MSV])])
        for name, i in REHEAT_INDEX.items():  # no actuator models the reheat commands
            self.sim.set_command(name, float(u[i]))
        for name, i in GEOMETRY_INDEX.items():  # nor the variable geometry (NaN: schedule)
            self.sim.set_command(name, None if math.isnan(u[i]) else float(u[i]))

    def follow_ambient(self) -> None:
        """The fuel metering valve's travel follows the fuel range at the flight condition."""
        self.devices.set_range("fuel_flow", self.sim.cond.limits["fuel_flow"][:2])

    def advance(self, n: int) -> None:
        """Integrate ``n`` steps through the actuators, sampling the sensors on the way."""
        self.devices.advance(n, 0.0)

    def sensed(self) -> dict:
        """True topic -> sensed value now (faults applied; a dropped-out channel absent)."""
        return self.devices.sensed()

    def true_values(self) -> dict:
        """True topic -> true value now of every sensed channel (K, Pa, rpm, kg/s, m^2)."""
        sim, sensors = self.sim, self.devices.sensors
        values = state_values(sim.st, sim.ax, sim.cond.u)[sensors.index]
        return dict(zip(sensors.topics, values.tolist()))


class ScenarioDriver:
    """A scenario stepped publish instant by publish instant (module docstring)."""

    def __init__(self, engine, scenario, sim, period_s: float, devices=None):
        self.engine, self.scenario, self.sim = engine, scenario, sim
        self.period_s = float(period_s)
        self.devices = devices
        self.n = run_steps(scenario.duration, sim.step_s)
        self.inputs = scenario.inputs(np.arange(self.n) * sim.step_s, engine)
        self.rows = np.zeros((self.n, N_TRACE))
        if devices is not None:
            devices.trace_into(self.rows)
        self.n_instants = int(math.floor(self.n * sim.step_s / self.period_s + 1e-6))
        self.per_step_s: list[float] = []  # wall s a step, per instant that stepped
        self.done = 0

    def _hold_scenario(self, t: float) -> None:
        """The scenario's health and flight condition at ``t`` (s), held to the next instant."""
        scen, sim = self.scenario, self.sim
        if scen.health_tables:
            sim.set_health(scen.health_at(t, self.engine))
        if scen.ambient_changes:
            sim.set_ambient(**scen.ambient_at(t))
            if self.devices is not None:
                self.devices.follow_ambient()

    def _step_to(self, target: int) -> None:
        done = self.done
        self._hold_scenario(done * self.sim.step_s)
        t0 = time.perf_counter()
        if self.devices is None:
            self.sim.run_inputs(self.inputs[done:target], self.rows[done:target])
        else:
            self.devices.command(self.inputs[done])
            self.devices.advance(target - done)
        self.per_step_s.append((time.perf_counter() - t0) / (target - done))
        self.done = target

    def instants(self):
        """Yield each publish instant ``j`` (0..n_instants) once its steps are done."""
        for j in range(self.n_instants + 1):
            target = min(self.n, int(math.floor(j * self.period_s / self.sim.step_s + 1e-6)))
            if target > self.done:
                self._step_to(target)
            yield j

    def next_commands(self) -> dict:
        """The commands the next steps use (the scenario's at the steps done), by name."""
        u = self.inputs[min(self.done, self.n - 1)]
        out = {name: float(u[i]) for i, name in enumerate(NUMERIC_COMMANDS)}
        out["mode"] = MODE_NAMES[float(u[U_MSV])]
        if self.scenario.has_reheat:
            out.update({name: float(u[i]) for name, i in REHEAT_INDEX.items()})
        out.update({g: float(u[i]) for g, i in GEOMETRY_INDEX.items()
                    if g in self.scenario.tables})
        if self.scenario.ambient_changes:  # the condition the next steps fly at
            out.update(self.scenario.ambient_at(min(self.done, self.n - 1) * self.sim.step_s))
        return out

    def run(self) -> None:
        """Step through every instant (nothing done between them)."""
        for _ in self.instants():
            pass
