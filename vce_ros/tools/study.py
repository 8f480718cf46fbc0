"""Batch study files: which cases ``vce_sim batch STUDY.yaml`` runs (validated, reproducible).

A study names its factors and how they vary::

    name: fan_wear
    scenario: e2_fuel_cut           # the default of every case (a factor may vary it)
    fixed: {solver: nr}             # the same in every case
    grid:                           # every combination; the last factor varies fastest
      health.fan.efficiency: [0.0, -0.02, -0.04]
    sample:                         # n random points (uniform in each range) x the grid
      n: 10
      seed: 1
      ranges: {ambient.altitude_m: [0.0, 3000.0]}
    table: fan_wear.csv             # .csv or .parquet inside the study's folder (--out
                                    # writes elsewhere)
    keep: failed                    # run files to keep: none, failed, all or case numbers

Factors: ``scenario`` (a file or packaged name), ``solver``, ``step`` (s), ``volumes``
(``reference``, ``adaptive`` or the sizes in m^3), ``ambient.altitude_m``, ``ambient.mach``,
``ambient.isa_deviation_k`` and ``health.<component>.<efficiency|flow>``; an absent
factor takes the scenario's (ambient), the engine's (health) or the solver's (step) own.

Devices and faults (``tools.batch_faults``): ``devices`` (``none``, ``ideal``, ``modelled``;
by default ``modelled`` when the case has faults, else ``none``), ``faults`` (a list of fault
lines as the plant's ``faults`` parameter takes them, or one line) and one fault made of
parts: ``fault.kind``, ``fault.target`` (``sensed/<topic>`` or ``actuators/<command>``),
``fault.value`` (the target's unit; given to the kinds that need one: bias, drift, slow),
``fault.start_s`` and ``fault.end_s`` (s); the numeric parts may be sampled. A scenario's
own fault table is injected too. Every case's lines are checked as the plant checks them.
Cases are numbered 0.. in the order: sample point, then the grid. The same study file gives
the same cases (the sample comes from ``numpy.random.default_rng(seed)``, drawn in the order
the ranges are given).
"""
import itertools
import math
import os

import numpy as np

from vce_ros.engine.health import DELTA, HEALTH_KEYS
from vce_ros.engine.inputs import (InputError, check_choice, check_number, clip, kind_of,
                                   mapping, read_yaml, shown)
from vce_ros.engine.solvers.simulation import MAX_STEP_S, SOLVERS, STEP_RANGE_S
from vce_ros.engine.solvers.steppers import VOLUME_RANGE_M3
from vce_ros.engine.scenario import MAX_DURATION_S
from vce_ros.engine.thermo.atmosphere import AMBIENT
from vce_ros.devices.faults import ACTUATOR_KINDS, SENSOR_KINDS
from vce_ros.plant.offline import DEVICES, devices_for
from vce_ros.plant.scenario_params import check_fault_lines

DEFAULT_SOLVER = "nr"  # of a case whose study names none
KEEP = ("none", "failed", "all")
TABLE_KINDS = (".csv", ".parquet")
MAX_CASES = 100000
MAX_SAMPLE_SEED = 2**32 - 1
# numeric factors: name -> (low, high, unit)
NUMERIC = {"step": (*STEP_RANGE_S, "s")}
NUMERIC.update({f"ambient.{k}": tuple(v) for k, v in AMBIENT.items()})
NUMERIC.update({f"health.{k}": tuple(DELTA) for k in HEALTH_KEYS})
NUMERIC.update({"fault.value": (-1e7, 1e7, "(the target's unit)"),
                "fault.start_s": (0.0, MAX_DURATION_S, "s"),
                "fault.end_s": (0.0, MAX_DURATION_S, "s")})
VALUED = ("bias", "drift", "slow")  # the fault kinds that fault.value is given to
FAULT_KINDS = tuple(dict.fromkeys(SENSOR_KINDS + ACTUATOR_KINDS))
FACTORS = ("scenario", "solver", "volumes", "devices", "faults", "fault.kind",
           "fault.target") + tuple(NUMERIC)


def check_factor(where, name, value):
    """A factor's value, checked (numbers as floats, volumes as a list or a word)."""
    if name in NUMERIC:
        return check_number(f"{where} {name}", value, *NUMERIC[name])
    if name == "solver":
        return check_choice(f"{where} solver", value, SOLVERS)
    if name == "scenario":
        if not isinstance(value, str) or not value:
            raise InputError(f"{where} scenario is {kind_of(value)}; allowed: a scenario file "
                             "or a packaged scenario's name")
        return value
    if name in ("devices", "fault.kind"):
        return check_choice(f"{where} {name}", value, DEVICES if name == "devices"
                            else FAULT_KINDS)
    if name == "faults":
        lines = [value] if isinstance(value, str) else value
        if not isinstance(lines, list) or not all(isinstance(x, str) for x in lines):
            raise InputError(f"{where} faults is {kind_of(value)}; allowed: a fault line or a "
                             "list of them 'KIND TARGET [VALUE] [start_s=T] [end_s=T]'")
        return lines
    if name == "fault.target":
        if not isinstance(value, str) or not value:
            raise InputError(f"{where} fault.target is {kind_of(value)}; allowed: "
                             "sensed/<topic> or actuators/<command>")
        return value
    if name == "volumes":
        if value in ("reference", "adaptive"):
            return value
        if isinstance(value, list) and value:
            return [check_number(f"{where} volumes[{i}]", v, *VOLUME_RANGE_M3, "m^3")
                    for i, v in enumerate(value)]
        raise InputError(f"{where} volumes is {kind_of(value)}; allowed: reference, adaptive "
                         "or a list of sizes in m^3")
    raise InputError(f"{where} factor {shown(name)} unknown; allowed: {', '.join(FACTORS)}")


class Study:
    """A checked study file: ``cases()`` yields the case dicts in order, ``len()`` counts them."""

    def __init__(self, doc, source="<dict>"):
        where = clip(source)
        doc = mapping(doc, f"{where}: study")
        unknown = set(doc) - {"name", "scenario", "engine", "fixed", "grid", "sample", "table",
                              "keep"}
        if unknown:
            raise InputError(f"{where}: key {shown(sorted(unknown)[0])} unknown; allowed: name, "
                             "scenario, engine, fixed, grid, sample, table, keep")
        self.source = source
        self.name = clip(doc.get("name", os.path.basename(str(source))))
        self.base_dir = os.path.dirname(os.path.abspath(source)) if source != "<dict>" else ""
        self.engine = doc.get("engine") or None
        if self.engine is not None and not isinstance(self.engine, str):
            raise InputError(f"{where}: engine is {kind_of(self.engine)}; allowed: a file")
        fixed = {k: check_factor(f"{where}: fixed", k, v)
                 for k, v in mapping(doc.get("fixed") or {}, f"{where}: fixed").items()}
        fixed.setdefault("scenario", check_factor(where + ":", "scenario", doc.get("scenario")))
        self.fixed = fixed
        self.grid = {}
        for k, values in mapping(doc.get("grid") or {}, f"{where}: grid").items():
            if not isinstance(values, list) or not values:
                raise InputError(f"{where}: grid.{k} is {kind_of(values)}; allowed: a list of "
                                 "values")
            self.grid[k] = [check_factor(f"{where}: grid.{k}[{i}]", k, v)
                            for i, v in enumerate(values)]
        self.n_sample, self.seed, self.ranges = self._sample(doc.get("sample"), where)
        self.table = doc.get("table", "")
        if not isinstance(self.table, str) or (self.table and not self.table.endswith(
                TABLE_KINDS)):
            raise InputError(f"{where}: table {shown(self.table)}: a file ending in "
                             f"{' or '.join(TABLE_KINDS)} is required")
        if self.table and not _inside_folder(self.table):
            raise InputError(f"{where}: table {shown(self.table)}: a path inside the study's "
                             "folder is required (relative, no '..' above it; --out writes "
                             "elsewhere)")
        self.keep = self._keep(doc.get("keep", "none"), where)
        if len(self) > MAX_CASES:
            raise InputError(f"{where}: {len(self)} cases; at most {MAX_CASES} are allowed")
        for case in self.cases():  # every combination: a step a solver cannot take is refused
            _check_step(where, case)
            _check_faults(where, case)

    @classmethod
    def load(cls, path):
        """Read and check a study YAML file."""
        return cls(read_yaml(path, "study"), source=str(path))

    @staticmethod
    def _sample(doc, where):
        if doc is None:
            return 1, None, {}
        doc = mapping(doc, f"{where}: sample")
        n = check_number(f"{where}: sample.n", doc.get("n"), 1, MAX_CASES, "cases")
        seed = check_number(f"{where}: sample.seed", doc.get("seed", 0), 0, MAX_SAMPLE_SEED, "")
        if n != int(n) or seed != int(seed):
            raise InputError(f"{where}: sample.n and sample.seed must be whole numbers")
        ranges = {}
        for k, pair in mapping(doc.get("ranges") or {}, f"{where}: sample.ranges").items():
            if k not in NUMERIC:
                raise InputError(f"{where}: sample.ranges.{k}: only numeric factors are sampled;"
                                 f" allowed: {', '.join(NUMERIC)}")
            if not isinstance(pair, list) or len(pair) != 2:
                raise InputError(f"{where}: sample.ranges.{k} is {kind_of(pair)}; allowed: "
                                 "[low, high]")
            low, high = (check_factor(f"{where}: sample.ranges.{k}", k, v) for v in pair)
            if not low <= high:
                raise InputError(f"{where}: sample.ranges.{k} {shown(pair)}: low above high")
            ranges[k] = (low, high)
        if not ranges:
            raise InputError(f"{where}: sample.ranges is empty; allowed: factor: [low, high]")
        return int(n), int(seed), ranges

    @staticmethod
    def _keep(value, where):
        if isinstance(value, list) and all(isinstance(v, int) and not isinstance(v, bool)
                                           and v >= 0 for v in value):
            return frozenset(value)
        return check_choice(f"{where}: keep", value, KEEP)

    def __len__(self):
        return self.n_sample * math.prod(len(v) for v in self.grid.values())

    def cases(self):
        """Yield every case: {"case": i, factor: value, ...} (fixed, then sample, then grid)."""
        rng = np.random.default_rng(self.seed)
        i = 0
        for _ in range(self.n_sample):
            point = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in self.ranges.items()}
            for combo in itertools.product(*self.grid.values()):
                yield dict(self.fixed, **point, **dict(zip(self.grid, combo)), case=i)
                i += 1

    def kept(self, case_number, failed):
        """True when the run file of this case is to be kept."""
        if isinstance(self.keep, frozenset):
            return case_number in self.keep
        return self.keep == "all" or (self.keep == "failed" and failed)


def _inside_folder(path):
    """True when the relative ``path`` stays inside the folder it is relative to."""
    parts = os.path.normpath(path).split(os.sep)
    return not os.path.isabs(path) and parts[0] != ".."


def _check_step(where, case):
    solver = case.get("solver", DEFAULT_SOLVER)
    step = case.get("step")
    if step is not None and step > MAX_STEP_S[solver]:
        raise InputError(f"{where}: case {case['case']}: step {step:g} s outside the allowed "
                         f"{STEP_RANGE_S[0]:g}..{MAX_STEP_S[solver]:g} s of the {solver} "
                         "solver")


def case_faults(case) -> list:
    """The fault lines of a case: its ``faults``, then the line of its ``fault.*`` parts."""
    lines = list(case.get("faults", []))
    if "fault.kind" in case or "fault.target" in case:
        kind, target = case.get("fault.kind", ""), case.get("fault.target", "")
        words = [kind, target]
        if kind in VALUED and "fault.value" in case:
            words.append(repr(case["fault.value"]))
        words += [f"{key[6:]}={case[key]!r}" for key in ("fault.start_s", "fault.end_s")
                  if key in case]
        lines.append(" ".join(words))
    return lines


def _check_faults(where, case):
    """A case's fault lines and devices, as the plant and ``devices_for`` check them."""
    if ("fault.kind" in case) != ("fault.target" in case):
        raise InputError(f"{where}: case {case['case']}: fault.kind and fault.target go "
                         "together (one fault made of parts)")
    lines = case_faults(case)
    try:
        check_fault_lines(lines)
        devices_for(case.get("devices"), lines)
    except InputError as exc:
        raise InputError(f"{where}: case {case['case']}: {exc}") from None
