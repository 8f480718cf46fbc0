"""The FMI 2.0 co-simulation slave of the engine (``vce_sim fmu`` builds its FMU around it).

``EngineSlave`` is a ``pythonfmu`` slave over ``plant.cosim.CoSimulation``: the FMU's
variables are ``plant.cosim.VARIABLES`` (parameters solver, step_s, engine_file and the
health deltas; the commands as inputs; speeds, thrust, SFC, the default stations' total
pressures and temperatures, surge margins and a status as outputs), each with its SI unit
declared in the model description. The FMU's slave module (written by ``tools.fmu``)
subclasses it with the build's defaults in ``build`` (the parameters' and inputs' start
values).

Leaving initialization trims the engine at the inputs set then (``CoSimulation``); a bad
parameter or input (step 0, an unknown solver, an engine file that cannot be read, no trim)
makes it fail with one logged error line naming the value and what is allowed, and the host
gets fmi2Error (no crash). Every communication step must be a whole number of model steps
(else fmi2Error with a logged line); a failed model step keeps the last good state (status 1,
a logged warning).
"""

from __future__ import annotations

import ctypes
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from vce_ros.engine.definition import load_engine
from vce_ros.engine.health import HEALTH_KEYS
from vce_ros.engine.inputs import InputError
from vce_ros.plant.cosim import INPUTS, OUTPUTS, PARAMETERS, UNITS, VARIABLES, CoSimulation

KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
CAST = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
VARIABILITY = {"Real": Fmi2Variability.continuous, "Integer": Fmi2Variability.discrete,
               "Boolean": Fmi2Variability.discrete, "String": Fmi2Variability.discrete}
# the model description's elements before ModelVariables, in the schema's order
HEAD = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
        "DefaultExperiment")
# pythonfmu's FMI library (0.7.0) releases Python objects it does not own: the slave
# module's namespace once per instantiation (it runs the module's text again each time), and
# the slave, its class and its log queue a second time at fmi2FreeInstance after a callback
# raised. Each of these gets one reference here that nobody holds, so it is never freed while
# still in use (it lives until the process ends).


def hold_namespace(namespace: dict) -> None:
    """The reference the library takes from the slave module's namespace, at each run of it."""
    _add_references(namespace)


def _add_references(*objects) -> None:
    """One more reference to each object, held by nobody (for a release the library repeats)."""
    for obj in objects:
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))


class EngineSlave(Fmi2Slave):
    """The engine as an FMI 2.0 co-simulation slave (module docstring)."""

    author = "vce_ros developers"
    description = ("Double-bypass variable cycle engine, transient model (improved volumetric "
                   "dynamics by default); needs a Python with vce_ros on the host")
    build: dict = {}  # variable name -> start value (the FMU's slave module sets it)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = dict(self.build)  # parameters and inputs, by name
        self.outs = {v.name: CAST[v.kind](0) for v in OUTPUTS}
        self.plant: CoSimulation | None = None
        self.refusal = "the engine is not initialized (fmi2ExitInitializationMode)"
        for var, causality in ([(v, Fmi2Causality.parameter) for v in PARAMETERS]
                               + [(v, Fmi2Causality.input) for v in INPUTS]):
            self._register(var, causality, self.values)
        for var in OUTPUTS:
            self._register(var, Fmi2Causality.output, self.outs)
        self.reals = {vr: var.getter for vr, var in self.vars.items() if isinstance(var, Real)}

    def _register(self, var, causality, store: dict) -> None:
        """Declare ``var`` read from (and for a parameter or input written to) ``store``."""
        kind, name = var.kind, var.name
        variability = (Fmi2Variability.fixed if causality == Fmi2Causality.parameter
                       else VARIABILITY[kind])
        setter = None if causality == Fmi2Causality.output else (
            lambda value, name=name, cast=CAST[kind]: store.__setitem__(name, cast(value)))
        self.register_variable(KINDS[kind](
            name, causality=causality, variability=variability, description=var.description,
            getter=lambda name=name: store[name], setter=setter), nested=False)

    def exit_initialization_mode(self):
        """Trim the engine at the inputs set now; a logged error line if it cannot."""
        values = self.values
        try:
            engine = load_engine(values["engine_file"] or None)
            health = np.array([values[f"health.{k}"] for k in HEALTH_KEYS]).reshape(5, 2)
            self.plant = CoSimulation(engine, values["solver"], values["step_s"], values,
                                      health)
        except (InputError, ValueError) as exc:
            self.refusal = f"the engine cannot start: {exc}"
            self.log(self.refusal, Fmi2Status.error)
            _add_references(self, type(self), self.log_queue)
            raise RuntimeError(self.refusal) from None
        self.refusal = ""
        self.outs.update(self.plant.outputs())

    def do_step(self, current_time: float, step_size: float) -> bool:
        """One communication step; False (fmi2Discard, a logged line) when it is refused."""
        try:
            if self.refusal:
                raise InputError(self.refusal)
            lines = self.plant.do_step(step_size, self.values)
        except InputError as exc:
            self.log(str(exc), Fmi2Status.error)
            return False
        for line in lines:
            self.log(line, Fmi2Status.warning)
        self.outs.update(self.plant.outputs())
        return True

    def get_real(self, vrs):
        """The values of Real variables (pythonfmu's, without its per-variable type checks)."""
        return [self.reals[vr]() for vr in vrs]

    def terminate(self):
        """The end of the simulation: no more steps."""
        self.refusal = "the simulation has ended (fmi2Terminate)"

    def to_xml(self, model_options=None) -> Element:
        """The model description, with the units and the initial unknowns declared."""
        root = super().to_xml(model_options or {})
        units = {v.name: v.unit for v in VARIABLES if v.unit}
        for node in root.find("ModelVariables"):
            unit = units.get(node.get("name"))
            if unit:
                node.find("Real").set("unit", unit)
        root.insert(_head_index(root, "UnitDefinitions"), unit_definitions(set(units.values())))
        structure = root.find("ModelStructure")
        initial = SubElement(structure, "InitialUnknowns")
        for node in structure.find("Outputs"):
            SubElement(initial, "Unknown", index=node.get("index"))
        return root


def _head_index(root: Element, tag: str) -> int:
    """Where element ``tag`` goes among the model description's children (``HEAD`` order)."""
    before = HEAD[:HEAD.index(tag)]
    return sum(1 for child in root if child.tag in before)


def unit_definitions(names) -> Element:
    """``<UnitDefinitions>`` of the unit ``names`` (``plant.cosim.UNITS``: SI base units)."""
    node = Element("UnitDefinitions")
    for name in sorted(names):
        base = {k: repr(v) if k == "factor" else str(v) for k, v in UNITS[name].items()}
        SubElement(SubElement(node, "Unit", name=name), "BaseUnit", base)
    return node
