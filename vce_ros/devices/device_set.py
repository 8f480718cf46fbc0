"""The plant's devices around the model, ROS-free: configuration and stepping.

``load_config(path)`` reads the actuators and sensors YAML (``config/devices.yaml``, the
packaged defaults; a file of one's own gives only what it changes) and checks every value:
a bad one is an ``InputError`` of one line naming the file, the dotted key, the value and
what is allowed.

``Devices`` steps the model for the node through its actuators
(``vce_ros.devices.actuators``), samples the sensors (``vce_ros.devices.sensors``) at their
instants and runs the fuel command watchdog (``vce_ros.devices.watchdog``): ``command()``
takes an accepted command, ``advance(n)`` integrates n steps, stopping at each sensor sample
and at the watchdog's deadline, so both fall on the same model step however the publish
ticks fall. Injected faults (``vce_ros.devices.faults``) start and end at whole model steps
too: ``set_faults()`` takes the parameter's list, ``sensed()`` gives the sensed values with
them, and a stuck or slow actuator fault freezes or slows its actuator.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from vce_ros.engine.inputs import InputError, check_number, read_yaml, shown
from vce_ros.engine.resources import config_path
from vce_ros.engine.solvers.steady import COMMAND_INDEX
from vce_ros.devices.actuators import ACTUATED, ActuatorConfig, Actuators
from vce_ros.devices.faults import FaultSet, parse_faults
from vce_ros.devices.sensors import KIND_UNITS, KINDS, SensorConfig, Sensors, state_values
from vce_ros.devices.watchdog import CommandWatchdog

PACKAGED = config_path("devices.yaml")
ACTUATOR_NAMES = tuple(COMMAND_INDEX)  # the commands of actuator_states, in its order
LONGEST_S = 3600.0  # s, the longest time constant or travel time accepted
NUMBERS = {"time_constant_s": (0.0, LONGEST_S, "s"), "full_travel_s": (0.0, LONGEST_S, "s"),
           "noise_std": (0.0, 1e7, ""), "quantum": (0.0, 1e7, ""),
           "sample_period_s": (1e-4, 10.0, "s"), "seed": (0, 2**32 - 1, "")}


class DeviceValues(NamedTuple):
    """A sample's device values, as ``OutputMessages.frame`` takes them.

    ``actuators`` (command names) with ``actuator_values`` (position, demand of each, flat),
    the ``sensed`` true topics with ``sensed_values`` (the kind units; dropouts left out).
    """

    actuators: tuple
    actuator_values: np.ndarray
    sensed: tuple
    sensed_values: np.ndarray


@dataclass(frozen=True)
class DeviceConfig:
    """Actuator settings by command, sensor settings by kind, sensor sampling and seed."""

    actuators: dict
    sensors: dict
    sample_period_s: float
    seed: int


def _merge(base: dict, over: dict, where: str, key: str = "") -> dict:
    """``base`` with ``over``'s values; a key ``base`` lacks is an InputError."""
    out = dict(base)
    for name, value in over.items():
        dotted = f"{key}.{name}" if key else name
        if name not in base:
            near = difflib.get_close_matches(name, list(base), n=1, cutoff=0.0)
            raise InputError(f"{where}: unknown key {dotted!r}; did you mean "
                             f"{(key + '.' if key else '') + near[0]!r}?")
        if isinstance(base[name], dict):
            if not isinstance(value, dict):
                raise InputError(f"{where}: {dotted} {shown(value)} is not a mapping; allowed "
                                 f"keys: {', '.join(base[name])}")
            out[name] = _merge(base[name], value, where, dotted)
        else:
            out[name] = value
    return out


def _leaf(name: str, value, where: str, unit: str = ""):
    """One checked value of a devices file (bool, number or travel pair)."""
    label = f"{where}: {name}"
    short = name.rsplit(".", 1)[-1]
    if short == "enabled":
        if not isinstance(value, bool):
            raise InputError(f"{label} {shown(value)} is not true or false")
        return value
    if short == "travel":
        if value == [] or value is None:
            return ()
        if not isinstance(value, list) or len(value) != 2:
            raise InputError(f"{label} {shown(value)}: allowed [] (the accepted command "
                             f"range) or [lowest, highest] {unit}")
        pair = tuple(check_number(f"{label}[{i}]", v, 1e-6, 100.0, unit)
                     for i, v in enumerate(value))
        if not pair[0] < pair[1]:
            raise InputError(f"{label} {shown(value)}: the lowest must be below the highest")
        return pair
    low, high, num_unit = NUMBERS[short]
    if short == "seed" and (isinstance(value, bool) or not isinstance(value, int)):
        raise InputError(f"{label} {shown(value)} is not a whole number; allowed 0..{high}")
    return check_number(label, value, low, high, num_unit or unit)


def _config(cls, section: dict, where: str, key: str, unit: str):
    return cls(**{f.name: _leaf(f"{key}.{f.name}", section[f.name], where, unit)
                  for f in fields(cls)})


def load_config(path: str = "") -> DeviceConfig:
    """The devices of a YAML file over the packaged defaults ('' = the defaults alone)."""
    doc = read_yaml(PACKAGED, "devices file")
    where = path or PACKAGED
    if path:
        doc = _merge(doc, read_yaml(path, "devices file"), path)
    acts, sens = doc["actuators"], doc["sensors"]
    units = {"fuel_flow": "kg/s", "nozzle_area": "m^2", "lpt_guide_area": "m^2"}
    actuators = {name: _config(ActuatorConfig, acts[name], where, f"actuators.{name}",
                               units[name]) for name in ACTUATED}
    sensors = {kind: _config(SensorConfig, sens[kind], where, f"sensors.{kind}",
                             KIND_UNITS[kind]) for kind in KINDS}
    return DeviceConfig(actuators, sensors,
                        _leaf("sensors.sample_period_s", sens["sample_period_s"], where),
                        int(_leaf("sensors.seed", sens["seed"], where)))


def ideal(config: DeviceConfig, actuators: bool, sensors: bool) -> DeviceConfig:
    """``config`` with every actuator (``actuators`` True) or sensor switched off."""
    acts = {n: ActuatorConfig(False) if actuators else c for n, c in config.actuators.items()}
    sens = {k: SensorConfig(False) if sensors else c for k, c in config.sensors.items()}
    return DeviceConfig(acts, sens, config.sample_period_s, config.seed)


class Devices:
    """Actuators, sensors and the watchdog around a ``Recovery``-stepped model."""

    def __init__(self, config: DeviceConfig, recovery, held: dict, command_ranges: dict,
                 stations, watchdog: CommandWatchdog):
        self.recovery = recovery
        self.sim = recovery.sim
        self.step_s = self.sim.step_s
        self.held = held  # the intake's held commands (the watchdog's safe fuel goes in)
        self.actuators = Actuators(config.actuators, held, command_ranges)
        self.sensors = Sensors(config.sensors, config.sample_period_s, config.seed,
                               self.step_s)
        self.sensors.set_channels(stations, self._values())
        self.watchdog = watchdog
        self.faults = FaultSet()
        self.messages: list[tuple[str, str]] = []  # (level, text) for the node to log

    def parse_faults(self, texts) -> list:
        """The fault lines checked against these channels and actuators (InputError if bad)."""
        return parse_faults(texts, {topic: kind for topic, kind, _ in self.sensors.channels},
                            self.actuators.fault_kinds())

    def set_faults(self, texts) -> None:
        """Inject these faults from now on (a fault given again keeps its onset)."""
        self.faults.replace(self.parse_faults(texts), self.model_s)
        self._update_faults()
        self.actuators.set_faults(self.faults.actuator)  # a fault left out ends too

    def _update_faults(self) -> None:
        """Start and end the faults due now; the actuators follow."""
        if self.faults.next_change_s > self.model_s + 1e-12:
            return  # none due: no sensed values to take
        if self.faults.update(self.model_s, self.sensors.sensed(self._values())):
            self.actuators.set_faults(self.faults.actuator)

    def _values(self):
        """The model's state as the sensors index it (the last good state while holding)."""
        sim = self.sim
        return state_values(sim.st, sim.ax, sim.cond.u)

    @property
    def model_s(self) -> float:
        """Model time of the steps done."""
        return self.sim.steps * self.step_s

    def command(self, name: str, value) -> None:
        """Apply an accepted command: to its actuator, else at once (feeds the watchdog)."""
        if name == "fuel_flow":
            text = self.watchdog.fed(self.model_s)
            if text:
                self.messages.append(("info", text))
        self._apply(name, value)

    def _apply(self, name: str, value) -> None:
        if not self.actuators.command(name, value):
            self.sim.set_command(name, value)

    def set_range(self, name: str, command_range: tuple) -> None:
        """The accepted range of a command changed (parameters ``..._min``, ``..._max``)."""
        self.actuators.set_range(name, command_range)

    def set_stations(self, stations) -> None:
        """Sense these stations from now on."""
        self.sensors.set_channels(stations, self._values())

    def _next_stop(self, end: int) -> int:
        """The step count of the next sensor sample or watchdog deadline, at most ``end``."""
        stop = end
        if self.sensors.any_enabled:
            stop = min(stop, self.sensors.next_sample_step(self.sim.steps))
        for deadline in (self.watchdog.deadline_s, self.faults.next_change_s):
            if deadline < math.inf:
                stop = min(stop, max(self.sim.steps + 1,
                                     int(math.ceil(deadline / self.step_s - 1e-9))))
        return stop

    def advance(self, n: int, clock_s: float) -> None:
        """Integrate ``n`` steps through the actuators; sample, check the watchdog on the way."""
        sim = self.sim
        end = sim.steps + n
        while sim.steps < end:
            k = self._next_stop(end) - sim.steps
            self.recovery.step(k, clock_s,
                               self.actuators.inputs(sim.cond.u, k, self.step_s))
            if self.sensors.any_enabled and self.sensors.due(sim.steps):
                self.sensors.sample(self._values())
            self._update_faults()
            text = self.watchdog.check(self.model_s)
            if text:
                self.messages.append(("warning", text))
                if self.watchdog.action == "safe_fuel":
                    self.held["fuel_flow"] = self.watchdog.safe_fuel_flow
                    self._apply("fuel_flow", self.watchdog.safe_fuel_flow)

    def actuator_values(self) -> np.ndarray:
        """Position and demand of each command of ``ACTUATOR_NAMES``, flat (its unit)."""
        u = self.sim.cond.u
        out = []
        for name, index in COMMAND_INDEX.items():
            act = self.actuators.items.get(name)
            out += (u[index], act.demand if act else u[index])
        return np.array(out)

    def actuator_states(self) -> dict:
        """Command -> (position, demand) of the three numeric commands."""
        pairs = self.actuator_values().reshape(-1, 2).tolist()
        return {name: tuple(pair) for name, pair in zip(ACTUATOR_NAMES, pairs)}

    def frame_values(self) -> DeviceValues:
        """The actuators' and sensors' values to publish now, as a sample frame takes them."""
        topics, values = self.faults.apply_sensed_values(
            self.sensors.topics, self.sensors.sensed_values(self._values()), self.model_s)
        return DeviceValues(ACTUATOR_NAMES, self.actuator_values(), topics, values)

    def sensed(self) -> dict:
        """True topic -> sensed value to publish now (injected faults applied; dropouts absent)."""
        return self.faults.apply_sensed(self.sensors.sensed(self._values()), self.model_s)

    def take_messages(self) -> list[tuple[str, str]]:
        """Log lines due (level, text), then cleared."""
        out, self.messages = self.messages, []
        return out

    def diagnostics(self) -> list[tuple[str, str]]:
        """Key/values of the actuators, sensors and watchdog for ``/diagnostics``."""
        return (self.actuators.diagnostics() + self.sensors.diagnostics()
                + self.watchdog.diagnostics())
