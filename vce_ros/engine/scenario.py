"""Scenario files: name, duration, ambient, initial mode, piecewise-linear command tables.

An ambient entry (``altitude_m``, ``mach``, ``isa_deviation_k``) is a number or a table
``[[t_s, value], ...]`` (a flight profile: climb, acceleration), linear between its points;
the fuel table is checked against the fuel range at the flight condition of each of its
points (``solvers.steady.fuel_range``).

Also health tables (``health: {fan: {efficiency: [[t_s, delta], ...]}}``, a degradation
profile; deltas as in ``engine.health``): a component quantity without a table keeps the
engine file's delta. And a fault table (``faults: ["bias sensed/rotor/low_speed 50
start_s=1 end_s=3", ...]``): lines of the live plant's ``faults`` parameter
(``vce_ros.devices.faults``; times from the scenario's start), which ``vce_scenario`` plays
through the plant's parameters and the offline runs inject through the plant's devices
(``vce_ros.plant.offline``); here only checked to be a list of texts.

``Scenario.load(path, engine)`` is the shared loader of scenario files (``vce_sim run``,
``bench``, ``tune``, ``vce_scenario``): a safe YAML read, then every field checked, and with
an engine every table value against the engine's command ranges, so that all of them refuse
the same files with the same ``InputError``.
"""
import numpy as np

from vce_ros.engine.inputs import (InputError, check_choice, check_number, clip, kind_of,
                                   mapping, read_yaml)
from vce_ros.engine.health import DELTA, QUANTITIES
from vce_ros.engine.resources import scenario_file
from vce_ros.engine.flight import fuel_range_factor
from vce_ros.engine.solvers.flowpath import N_U, U_MSV
from vce_ros.engine.solvers.steady import (FUEL_COMMANDS, INPUT_INDEX, Conditions, command_limits,
                                           fuel_range)
from vce_ros.engine.vocabulary import (COMPONENTS, GEOMETRY_COMMANDS, MODES, NUMERIC_COMMANDS,
                                       REHEAT_COMMANDS)
from vce_ros.engine.thermo.atmosphere import AMBIENT

MAX_DURATION_S = 3600.0
MAX_TABLE_POINTS = 10_000  # [t_s, value] points of one table (a 100 Hz table of 100 s)
MAX_FAULT_LINE = 200  # characters of a fault line


def _points(value, where, least=1):
    """A table as (times, values) of a list of [t_s, value] pairs; InputError unless it is one."""
    if not isinstance(value, list) or len(value) < least or not all(
            isinstance(p, list) and len(p) == 2 for p in value):
        raise InputError(f"{where} is {kind_of(value)}; allowed: [[t_s, value], ...], at least "
                         f"{least} pair")
    if len(value) > MAX_TABLE_POINTS:
        raise InputError(f"{where} has {len(value)} points; at most {MAX_TABLE_POINTS} are "
                         "allowed")
    times = [check_number(f"{where}[{i}] time:", p[0], 0.0, MAX_DURATION_S, "s")
             for i, p in enumerate(value)]
    if any(b < a for a, b in zip(times, times[1:])):
        raise InputError(f"{where}: times must not decrease")
    return times, [p[1] for p in value]


def _checked(source, name, times, values, limits_at=None):
    """Table of command ``name`` as a float array, every value checked against its range.

    ``limits_at(t)``: name -> (lowest, highest, unit), the engine's command ranges at the
    scenario's flight condition at time t (s); without it a value must be a finite number >=
    0 (an angle any finite number). The tables are linear between their points, so the points
    decide.
    """
    unchecked = (-np.inf if name == "cdfs_igv_angle" else 0.0, np.inf, "")

    def checked(t, v):
        low, high, unit = unchecked if limits_at is None else limits_at(t)[name]
        return check_number(f"{clip(source)}: commands.{name} at t = {t:.4g} s:", v, low, high,
                            unit)
    return np.array([(t, checked(t, v)) for t, v in zip(times, values)], dtype=float)


def _ambient_table(value, where, limit):
    """An ambient entry (a number, or a [[t_s, value], ...] table) as an (n, 2) table."""
    if not isinstance(value, list):
        return np.array([[0.0, check_number(where, value, *limit)]])
    times, values = _points(value, where)
    return np.array([(t, check_number(f"{where} at t = {t:.4g} s:", v, *limit))
                     for t, v in zip(times, values)], dtype=float)


class Scenario:
    """A command time table; ``at(t)`` gives (fuel kg/s, A8 m^2 or None, ALT or None, mode)."""

    def __init__(self, doc, source="<dict>", engine=None):
        self.source = source
        doc = mapping(doc, f"{clip(source)}: scenario")
        name = doc.get("name", source)
        if not isinstance(name, (str, int, float)) or isinstance(name, bool):
            raise InputError(f"{clip(source)}: name is {kind_of(name)}; allowed: a text")
        self.name = clip(name)
        self.duration = check_number(f"{clip(source)}: duration_s", doc.get("duration_s", 10.0),
                                     0.001, MAX_DURATION_S, "s")
        amb = mapping(doc.get("ambient") or {}, f"{clip(source)}: ambient")
        self.ambient_tables = {key: _ambient_table(amb.get(key, 0.0),
                                                   f"{clip(source)}: ambient.{key}", limit)
                               for key, limit in AMBIENT.items()}
        for key, value in self.ambient_at(0.0).items():
            setattr(self, key, value)
        self.mode = check_choice(f"{clip(source)}: mode", doc.get("mode", "double_bypass"),
                                 tuple(MODES))
        cmds = mapping(doc.get("commands") or {}, f"{clip(source)}: commands")
        self._checked_limits = None if engine is None else command_limits(engine)
        limits_at = None if engine is None else self._limits_at(self._checked_limits)
        self.tables = {}
        for name in NUMERIC_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS:
            if name in cmds:
                times, values = _points(cmds[name], f"{clip(source)}: commands.{name}")
                self.tables[name] = _checked(source, name, times, values, limits_at)
        if "fuel_flow" not in self.tables:
            raise InputError(f"{clip(source)}: commands.fuel_flow is required")
        where = f"{clip(source)}: commands.mode"
        times, modes = _points(cmds.get("mode", []), where, least=0)
        self.mode_table = [(t, check_choice(f"{where} at t = {t:g} s", m, tuple(MODES)))
                           for t, m in zip(times, modes)]
        self.health_tables = _health_tables(doc.get("health"), clip(source))
        self.fault_lines = _fault_lines(doc.get("faults"), clip(source))

    @classmethod
    def load(cls, path, engine=None):
        """Read and check a scenario YAML file (with ``engine``: also its command ranges).

        ``path``: a file, or the name of a packaged scenario (``e2_fuel_cut``).
        """
        path = scenario_file(path)
        return cls(read_yaml(path, "scenario"), source=str(path), engine=engine)

    def _limits_at(self, limits):
        """T -> the command ranges ``limits`` (sea level) at the flight condition at t."""
        def at(t):
            factor = fuel_range_factor(**self.ambient_at(t))
            return dict(limits, **{name: fuel_range(limits[name][:2], factor, limits[name][2])
                                   for name in FUEL_COMMANDS})
        return at

    @property
    def ambient_changes(self):
        """True when an ambient table holds more than one value (the condition moves)."""
        return any(len(set(tab[:, 1])) > 1 for tab in self.ambient_tables.values())

    def hold_ambient(self, key, value):
        """Fly at ``key`` (an ``AMBIENT`` name) = ``value`` throughout (a study's factor)."""
        where = f"{clip(self.source)}: ambient.{key}"
        self.ambient_tables = dict(self.ambient_tables,
                                   **{key: _ambient_table(value, where, AMBIENT[key])})
        setattr(self, key, float(self.ambient_tables[key][0, 1]))

    def ambient_at(self, t):
        """Flight condition at time t (s): {altitude_m, mach, isa_deviation_k}, linear."""
        return {key: float(np.interp(t, tab[:, 0], tab[:, 1]))
                for key, tab in self.ambient_tables.items()}

    def value(self, name, t):
        """Command ``name`` at time t (s), linear between table points; None if absent."""
        tab = self.tables.get(name)
        if tab is None:
            return None
        return float(np.interp(t, tab[:, 0], tab[:, 1]))

    @property
    def has_reheat(self) -> bool:
        """True when the scenario has an afterburner or nozzle-exit table."""
        return any(name in self.tables for name in REHEAT_COMMANDS)

    def inputs(self, times, engine):
        """Per-step command array (n, ``N_U``) in the columns of ``flowpath.U_*``.

        Fuel kg/s, A8 m^2, ALT m^2, MSV target opening, afterburner fuel kg/s, A9/A8, then
        the variable geometry (guide vane rad, FVABI and RVABI areas m^2). Absent commands
        hold the engine's design areas, no reheat and a convergent nozzle, absent geometry
        its default schedule (NaN); the tables are checked against the engine's command
        ranges first.
        """
        limits = command_limits(engine)
        if limits != self._checked_limits:  # not yet checked against these ranges
            for name, tab in self.tables.items():
                _checked(self.source, name, tab[:, 0], tab[:, 1], self._limits_at(limits))
        defaults = {"nozzle_area": engine.prm.a8_design, "lpt_guide_area": engine.prm.alt_design,
                    "afterburner_fuel_flow": 0.0, "nozzle_exit_ratio": 1.0}
        out = np.full((len(times), N_U), np.nan)
        for name in NUMERIC_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS:
            tab = self.tables.get(name)
            out[:, INPUT_INDEX[name]] = (defaults.get(name, np.nan) if tab is None
                                         else np.interp(times, tab[:, 0], tab[:, 1]))
        out[:, U_MSV] = [MODES[self.mode_at(t)] for t in times]  # names checked at load
        return out

    def start_conditions(self, engine):
        """The operating point at t = 0: ambient, the tables' first commands and mode."""
        return Conditions(engine, self.value("fuel_flow", 0.0), self.value("nozzle_area", 0.0),
                          self.value("lpt_guide_area", 0.0), self.mode_at(0.0),
                          self.altitude_m, self.mach, self.isa_deviation_k,
                          self.value("afterburner_fuel_flow", 0.0) or 0.0,
                          self.value("nozzle_exit_ratio", 0.0) or 1.0,
                          **{g: self.value(g, 0.0) for g in GEOMETRY_COMMANDS})

    def health_at(self, t, engine):
        """Health deltas (5, 2) at time t (s): the tables, linear, over ``engine.health``."""
        out = engine.health.copy()
        for (i, j), tab in self.health_tables.items():
            out[i, j] = np.interp(t, tab[:, 0], tab[:, 1])
        return out

    def mode_at(self, t):
        """Commanded mode at time t (s)."""
        mode = self.mode
        for t_switch, m in self.mode_table:
            if t >= t_switch:
                mode = m
        return mode


def _health_tables(doc, source):
    """{(component row, quantity column): (n, 2) table} of a scenario's ``health`` mapping."""
    tables = {}
    for comp, quantities in mapping(doc or {}, f"{source}: health").items():
        check_choice(f"{source}: health component", comp, COMPONENTS)
        for qty, value in mapping(quantities or {}, f"{source}: health.{comp}").items():
            check_choice(f"{source}: health.{comp} quantity", qty, QUANTITIES)
            where = f"{source}: health.{comp}.{qty}"
            times, values = _points(value, where)
            tables[COMPONENTS.index(comp), QUANTITIES.index(qty)] = np.array(
                [(t, check_number(f"{where} at t = {t:.4g} s:", v, *DELTA))
                 for t, v in zip(times, values)], dtype=float)
    return tables


def _fault_lines(doc, source):
    """The fault lines of a scenario (a list of texts; their syntax is the plant's)."""
    lines = [] if doc is None else doc
    if not isinstance(lines, list) or not all(isinstance(x, str) for x in lines):
        raise InputError(f"{source}: faults is {kind_of(doc)}; allowed: a list of texts "
                         "'KIND TARGET [VALUE] [start_s=T] [end_s=T]'")
    return [clip(x, MAX_FAULT_LINE) for x in lines]
