"""The plant's output and command messages, built in one place (no node needed).

``vce_plant`` (live) and ``vce_sim run --out`` (offline) both turn an operating point
(``engine.solvers.point.OperatingPoint``, the values of its record) into the same stamped
messages on the same relative topics (``docs/INTERFACE.md``):

- ``stations/s<label>/total_pressure`` (FluidPressure, Pa), ``.../total_temperature``
  (Temperature, degrees Celsius), ``.../static_pressure`` at the mixer inlets 13, 224, 6, 163;
- ``rotor/low_speed`` and ``rotor/high_speed`` (JointState, velocity in rad/s);
- ``thrust`` (WrenchStamped, force.x N), ``sfc`` (kg/(N h)), ``fuel_flow`` and ``air_flow``
  (kg/s) as Vector3Stamped ``.vector.x``; ``mode`` (String);
- ``health`` (Float64MultiArray, ``health_message``): the health deltas in use.

The live plant also publishes its devices (``device_topics``, ``OutputMessages.frame``):
``actuators/<command>`` (Vector3Stamped: ``.x`` the actuator position the engine gets, ``.y``
its demand, the accepted command) and ``sensed/<topic>``, what a controller reads: the true
topic of the same name seen through its sensor (``vce_ros.devices.sensors``), same type and unit.

``OutputMessages.frame`` writes a sample's CDR (``vce_ros.runs.cdr`` layouts) into one
buffer (``runs.sample_frame``), the same bytes for DDS and the run file.
``command_messages`` builds the four command messages, and
``diagnostic_array`` a ``/diagnostics`` array from (name, level, message, key/values).
"""

from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension, String

from vce_ros.engine.jit import njit
from vce_ros.engine.vocabulary import COMPONENTS
from vce_ros.engine.health import HEALTH_KEYS, QUANTITIES
from vce_ros.runs.cdr import (StampedEncoder, decode_float64, decode_string,
                               encode_float64_multiarray, encode_string)
from vce_ros.engine.vocabulary import NUMERIC_COMMANDS
from vce_ros.engine.solvers.flowpath import (A_FN, A_NH, A_NL, A_SFC, A_WF, N_AUX, N_COLS,
                                             PS, PT, S2, STATIONS, TT, W)
from vce_ros.engine.solvers.steady import MIXER_INLETS
from vce_ros.engine.vocabulary import station_token
from vce_ros.plant.param_table import DEFAULT_STATIONS
from vce_ros.runs.sample_frame import SampleFrame
from vce_ros.devices.sensors import channels

FRAME_ID = "vce"  # the frame id of the default namespace /vce (and of offline run files)
DIAGNOSTICS_FRAME_ID = ""  # as diagnostic_updater leaves it: a status array has no frame


def frame_id(namespace: str) -> str:
    """The frame id of a plant's stamped outputs in ``namespace``.

    The namespace without its outer slashes (``/left`` -> ``left``, ``/vce`` -> ``vce``);
    ``vce`` in the root namespace.
    """
    return namespace.strip("/") or FRAME_ID


RPM_TO_RAD_S = 2.0 * math.pi / 60.0
KELVIN_OFFSET = 273.15
COMMAND_TYPES = {"fuel_flow": Float64, "nozzle_area": Float64, "lpt_guide_area": Float64,
                 "mode": String, "altitude_m": Float64, "mach": Float64,
                 "isa_deviation_k": Float64, "afterburner_fuel_flow": Float64,
                 "nozzle_exit_ratio": Float64, "cdfs_igv_angle": Float64, "fvabi_area": Float64,
                 "rvabi_area": Float64}
COMMAND_TOPICS = {f"cmd/{c}": t for c, t in COMMAND_TYPES.items()}
# command -> reader of its serialized message (the plant subscribes raw)
COMMAND_DECODERS = {c: decode_string if t is String else decode_float64
                    for c, t in COMMAND_TYPES.items()}
DIAGNOSTICS_TOPIC = "/diagnostics"
# relative topic -> type of the outputs that do not depend on the published stations
SCALAR_OUTPUTS = {"rotor/low_speed": JointState, "rotor/high_speed": JointState,
                  "thrust": WrenchStamped, "sfc": Vector3Stamped, "fuel_flow": Vector3Stamped,
                  "air_flow": Vector3Stamped, "mode": String}
SCALAR_OUTPUTS["health"] = Float64MultiArray
# co-operating lines: vector.x corrected flow kg/s, .y total pressure ratio, .z corrected rpm
SCALAR_OUTPUTS.update({f"components/{c}/operating_point": Vector3Stamped
                       for c in COMPONENTS})
ACTUATOR_OUTPUTS = {f"actuators/{c}": Vector3Stamped for c in NUMERIC_COMMANDS}
SENSED = "sensed/"  # prefix of the sensed copy of a true topic
N_SOURCE_STATIONS = len(STATIONS) * N_COLS  # cells of the station table in a frame's source
MAX_LAYOUTS = 16  # sample layouts kept (mode x dropouts); more: start again


def station_topics(label: str) -> dict:
    """Relative topic -> message type of one station's outputs."""
    base = f"stations/{station_token(label)}/"
    out = {base + "total_pressure": FluidPressure, base + "total_temperature": Temperature}
    if label in MIXER_INLETS:
        out[base + "static_pressure"] = FluidPressure
    return out


def output_topics(stations=DEFAULT_STATIONS) -> dict:
    """Relative topic -> message type of every output for a published-stations list."""
    out = {}
    for label in stations:
        out.update(station_topics(label))
    out.update(SCALAR_OUTPUTS)
    return out


def is_device_topic(topic: str) -> bool:
    """True for an actuator or sensed topic (``actuators/...``, ``sensed/...``), any namespace.

    Readers that find a true output by the end of its name (``rotor/low_speed``) skip these.
    """
    padded = "/" + topic
    return "/" + SENSED in padded or "/actuators/" in padded


def device_topics(stations=DEFAULT_STATIONS) -> dict:
    """Relative topic -> message type of the actuator and sensed topics."""
    true = dict(output_topics(stations), **ACTUATOR_OUTPUTS)
    out = dict(ACTUATOR_OUTPUTS)
    out.update({SENSED + topic: true[topic] for topic, _, _ in channels(stations)})
    return out


class OutputMessages:
    """The serialized output messages of one publish tick (``frame``).

    ``stations`` is the published-stations list (labels as in ``flowpath.STATIONS``);
    ``set_stations`` changes it at run time (the node adds/removes publishers to match).
    Messages are CDR-encoded directly (``vce_ros.runs.cdr``), the same bytes for DDS and the
    run file.
    """

    def __init__(self, stations=DEFAULT_STATIONS, frame_id: str = FRAME_ID):
        self.frame_id = frame_id
        self._one = {1: StampedEncoder(frame_id, 2), 3: StampedEncoder(frame_id, 3),
                     6: StampedEncoder(frame_id, 6)}
        self._low = StampedEncoder(frame_id, 1, ("low_shaft",))
        self._high = StampedEncoder(frame_id, 1, ("high_shaft",))
        self._layouts = {}  # (mode, actuators, sensed topics) -> _layout
        self.set_stations(stations)

    def set_stations(self, stations) -> None:
        """Publish these stations from now on."""
        self.stations = list(stations)
        # (topic prefix, station table row, has a static pressure) of each published station
        self._station_rows = [(f"stations/{station_token(label)}/", STATIONS.index(label),
                               label in MIXER_INLETS) for label in self.stations]
        self._topics = {}
        for label in self.stations:
            self._topics.update(station_topics(label))
        self._topics.update(SCALAR_OUTPUTS)
        self._layouts = {}

    def topics(self) -> dict:
        """Relative topic -> message type, in publishing order."""
        return dict(self._topics)

    def frame(self, point, sec: int, nanosec: int, mode: str, devices=None) -> SampleFrame:
        """The sample of an ``OperatingPoint`` stamped (sec, nanosec), written into its frame.

        The outputs (``topics()``) with the values of the point's record, read from its
        arrays; with ``devices`` (``devices.device_set.DeviceValues``: the actuators' position and
        demand, the sensed values in the record's unit, K, Pa, rpm, kg/s, m^2, dropouts left
        out) the device topics after them (``device_topics``). The frame (``SampleFrame``) is
        reused while its layout holds: read it before the next call.
        """
        actuators, acts, sensed, sensed_values = devices if devices is not None else (
            (), (), (), ())
        key = (mode, actuators, sensed)
        layout = self._layouts.get(key)
        if layout is None:
            if len(self._layouts) >= MAX_LAYOUTS:
                self._layouts.clear()
            layout = self._layouts[key] = self._layout(mode, actuators, sensed)
        frame, index, converted, scale, offset = layout
        source = np.concatenate((point.st.ravel(), point.ax, point.component_values.ravel(),
                                 point.health_values, acts, sensed_values))
        frame.fill(gathered(source, index, converted, scale, offset), sec, nanosec)
        return frame

    def _layout(self, mode: str, actuators, sensed):
        """(frame, source index, converted, scale, offset) of one sample layout (``frame``).

        The source vector is the station table (flat), the aux array, the component points
        (``component_array`` order), the health deltas, the actuator (position, demand)
        pairs, the sensed values; a message's variable value is ``source[index]``, times
        ``scale`` plus ``offset`` where a unit changes (the positions ``converted``).
        """
        messages, sources = [], []
        comps = N_SOURCE_STATIONS + N_AUX
        health = comps + 3 * len(COMPONENTS)
        acts = health + len(HEALTH_KEYS)
        sens = acts + 2 * len(actuators)

        def stamped(topic, encoder, *values):
            template, first = encoder.template()
            messages.append((topic, template, [first + 8 * j for j in range(len(values))], True))
            sources.extend(values)

        scalar, vec, wrench = self._one[1], self._one[3], self._one[6]
        for base, row, has_ps in self._station_rows:
            cell = row * N_COLS
            stamped(base + "total_pressure", scalar, (cell + PT, 1.0, 0.0))
            stamped(base + "total_temperature", scalar, (cell + TT, 1.0, -KELVIN_OFFSET))
            if has_ps:
                stamped(base + "static_pressure", scalar, (cell + PS, 1.0, 0.0))
        aux = N_SOURCE_STATIONS
        stamped("rotor/low_speed", self._low, (aux + A_NL, RPM_TO_RAD_S, 0.0))
        stamped("rotor/high_speed", self._high, (aux + A_NH, RPM_TO_RAD_S, 0.0))
        stamped("thrust", wrench, (aux + A_FN, 1.0, 0.0))
        stamped("sfc", vec, (aux + A_SFC, 1.0, 0.0))
        stamped("fuel_flow", vec, (aux + A_WF, 1.0, 0.0))
        stamped("air_flow", vec, (S2 * N_COLS + W, 1.0, 0.0))
        for k, name in enumerate(COMPONENTS):
            stamped(f"components/{name}/operating_point", vec,
                    *((comps + 3 * k + j, 1.0, 0.0) for j in range(3)))
        messages.append(("mode", encode_string(mode), [], False))
        template = encode_float64_multiarray(health_message((0.0,) * len(HEALTH_KEYS)))
        first = len(template) - 8 * len(HEALTH_KEYS)  # the data end the message
        messages.append(("health", template, [first + 8 * j for j in range(len(HEALTH_KEYS))],
                         False))
        sources += [(health + j, 1.0, 0.0) for j in range(len(HEALTH_KEYS))]
        for k, name in enumerate(actuators):
            stamped(f"actuators/{name}", vec, (acts + 2 * k, 1.0, 0.0),
                    (acts + 2 * k + 1, 1.0, 0.0))
        for k, topic in enumerate(sensed):
            value = sens + k
            if topic.endswith("temperature"):
                stamped(SENSED + topic, scalar, (value, 1.0, -KELVIN_OFFSET))
            elif topic.endswith("pressure"):
                stamped(SENSED + topic, scalar, (value, 1.0, 0.0))
            elif topic.startswith("rotor/"):
                shaft = self._low if topic == "rotor/low_speed" else self._high
                stamped(SENSED + topic, shaft, (value, RPM_TO_RAD_S, 0.0))
            else:
                stamped(SENSED + topic, vec, (value, 1.0, 0.0))
        index, scale, offset = (np.array(column) for column in zip(*sources))
        converted = np.flatnonzero((scale != 1.0) | (offset != 0.0))
        return (SampleFrame(messages), index.astype(np.intp), converted, scale[converted],
                offset[converted])


@njit(cache=True)
def gathered(source, index, converted, scale, offset) -> np.ndarray:
    """``source[index]``, times ``scale`` plus ``offset`` at the positions ``converted``.

    The other values are copied bit for bit.
    """
    out = source[index]
    for k, i in enumerate(converted):
        out[i] = out[i] * scale[k] + offset[k]
    return out


def health_message(values) -> Float64MultiArray:
    """Health deltas (``engine.health.HEALTH_KEYS`` order) as a 5 x 2 Float64MultiArray.

    Rows: the components fan, cdfs, hpc, hpt, lpt; columns: efficiency, flow (relative
    changes from the new engine, 0 = new); the dimension labels name them.
    """
    dims = [MultiArrayDimension(label="component:" + ",".join(COMPONENTS),
                                size=len(COMPONENTS), stride=len(HEALTH_KEYS)),
            MultiArrayDimension(label="delta:" + ",".join(QUANTITIES), size=len(QUANTITIES),
                                stride=len(QUANTITIES))]
    msg = Float64MultiArray(data=[float(v) for v in values])
    msg.layout.dim = dims
    return msg


def command_messages(commands: dict) -> list:
    """[(relative topic, msg)] for a dict of commands (fuel_flow, nozzle_area, ..., mode)."""
    out = []
    for cmd, kind in COMMAND_TYPES.items():
        if cmd in commands and commands[cmd] is not None:
            value = str(commands[cmd]) if kind is String else float(commands[cmd])
            out.append((f"cmd/{cmd}", kind(data=value)))
    return out


def diagnostic_array(sec: int, nanosec: int, statuses, hardware_id: str = FRAME_ID):
    """DiagnosticArray from [(name, level, message, [(key, value), ...]), ...]."""
    arr = DiagnosticArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec = sec, nanosec
    arr.header.frame_id = DIAGNOSTICS_FRAME_ID
    for name, level, msg, kv in statuses:
        arr.status.append(DiagnosticStatus(
            level=bytes([level]), name=name, message=msg, hardware_id=hardware_id,
            values=[KeyValue(key=k, value=str(x)) for k, x in kv]))
    return arr
