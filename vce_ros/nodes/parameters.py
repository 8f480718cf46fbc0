"""The plant's parameters as ROS sees them: descriptors, ``--help`` rows and the command line.

The table itself (names, types, defaults, ranges) is ``plant.param_table.param_specs``; this module
turns it into rcl ``ParameterDescriptor``s for ``vce_plant`` and into the rows of
``vce_plant --help`` and docs/INTERFACE.md.
"""

from __future__ import annotations

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType

from vce_ros.engine.definition import load_engine
from vce_ros.plant import param_table
from vce_ros.plant.node_cli import NodeCli, ParamRow

NODE_NAME = "vce_plant"
DEFAULT_NAMESPACE = "/vce"
_KIND_TYPES = {"double": ParameterType.PARAMETER_DOUBLE,
               "string": ParameterType.PARAMETER_STRING,
               "string_array": ParameterType.PARAMETER_STRING_ARRAY,
               "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY}


_RUNTIME_NOTES = {"restart": "Needs a restart to change.", "initial": "Initial value only.",
                  "apply": "Changeable while running."}


def plant_specs(engine, solver: str = "improved") -> dict[str, param_table.ParamSpec]:
    """The plant's parameter table for an engine and a solver.

    Engine-dependent: design areas, design fuel flow, command ranges; solver-dependent: the
    default step and the labels of the virtual volumes.
    """
    return param_table.param_specs(engine, solver)


def _value_text(value) -> str:
    if isinstance(value, str):
        return value or "''"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value_text(v) for v in value) + "]"
    return f"{value:.6g}"


def parameter_rows(specs=None) -> list[ParamRow]:
    """``--help`` and docs rows of the plant's parameters (packaged engine by default)."""
    specs = plant_specs(load_engine()) if specs is None else specs
    return [ParamRow(s.name, _value_text(s.default), s.allowed(),
                     f"{s.description}. {_RUNTIME_NOTES[s.runtime]}") for s in specs.values()]


CLI = NodeCli("vce_plant", NODE_NAME, DEFAULT_NAMESPACE,
              "The live engine plant: takes commands on cmd/* through its actuators, publishes "
              "the engine's outputs, what its sensors read (sensed/*) and /diagnostics, "
              "optionally records the run to MCAP (docs/INTERFACE.md).",
              tuple(param_table.param_specs()), parameter_rows,
              "vce_plant --ros-args -p solver:=nr -p step:=0.025 -p record:=run.mcap")


def descriptor(spec: param_table.ParamSpec) -> ParameterDescriptor:
    """The rcl ParameterDescriptor of a plant parameter (description, type, range, choices).

    A parameter that no change at run time can reach (``restart``, ``initial``) is
    ``read_only``: set at start (``-p``, a params file, a launch file), refused by rclpy after.
    """
    text = f"{spec.description}. Allowed: {spec.allowed()}."
    if spec.runtime != "apply":
        text += " " + _RUNTIME_NOTES[spec.runtime]
    d = ParameterDescriptor(description=text, type=_KIND_TYPES[spec.kind],
                            read_only=spec.runtime != "apply")
    if spec.kind == "double":
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                     to_value=float(spec.high), step=0.0)]
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    # Numbers may be written as integers in YAML (publish_rate: 100), an empty list has no
    # element type; the plant's own validation (plant.param_table) checks type and range, so
    # doubles and arrays are dynamically typed. The range stays in the descriptor for tools
    # (rqt, ros2 param describe).
    d.dynamic_typing = spec.kind in ("double", "double_array", "string_array")
    return d
