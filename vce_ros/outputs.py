"""The plant's output and command messages, built in one place (no node needed).

``vce_plant`` (live) and ``vce_sim run --out`` (offline) both turn an operating-point
``record`` (``Simulation.record()``, see ``engine.steady.operating_point_record``) into the
same stamped messages on the same relative topics (``docs/INTERFACE.md``):

- ``stations/s<label>/total_pressure`` (FluidPressure, Pa), ``.../total_temperature``
  (Temperature, degrees Celsius), ``.../static_pressure`` at the mixer inlets 13, 224, 6, 163;
- ``rotor/low_speed`` and ``rotor/high_speed`` (JointState, velocity in rad/s);
- ``thrust`` (WrenchStamped, force.x N), ``sfc`` (kg/(N h)), ``fuel_flow`` and ``air_flow``
  (kg/s) as Vector3Stamped ``.vector.x``; ``mode`` (String).

``OutputMessages`` owns pre-allocated message objects, so a publish tick only writes numbers
into them (``fill``). ``command_messages`` builds the four command messages, and
``diagnostic_array`` a ``/diagnostics`` array from (name, level, message, key/values).
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from sensor_msgs.msg import FluidPressure, JointState, Temperature
from std_msgs.msg import Float64, String

from vce_ros.plant_core import DEFAULT_STATIONS, MIXER_INLETS, station_token

FRAME_ID = "vce"
RPM_TO_RAD_S = 2.0 * math.pi / 60.0
KELVIN_OFFSET = 273.15
COMMAND_TYPES = {"fuel_flow": Float64, "nozzle_area": Float64, "lpt_guide_area": Float64,
                 "mode": String}
COMMAND_TOPICS = {f"cmd/{c}": t for c, t in COMMAND_TYPES.items()}
DIAGNOSTICS_TOPIC = "/diagnostics"
# relative topic -> type of the outputs that do not depend on the published stations
SCALAR_OUTPUTS = {"rotor/low_speed": JointState, "rotor/high_speed": JointState,
                  "thrust": WrenchStamped, "sfc": Vector3Stamped, "fuel_flow": Vector3Stamped,
                  "air_flow": Vector3Stamped, "mode": String}
COMPONENTS = ("fan", "cdfs", "hpc", "hpt", "lpt")
# co-operating lines: vector.x corrected flow kg/s, .y total pressure ratio, .z corrected rpm
SCALAR_OUTPUTS.update({f"components/{c}/operating_point": Vector3Stamped
                       for c in COMPONENTS})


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


class OutputMessages:
    """Pre-allocated output messages; ``fill`` writes a record into them.

    ``stations`` is the published-stations list (labels as in ``flowpath.STATIONS``);
    ``set_stations`` changes it at run time (the node adds/removes publishers to match).
    """

    def __init__(self, stations=DEFAULT_STATIONS, frame_id: str = FRAME_ID):
        self.frame_id = frame_id
        self.stations: dict[str, list] = {}
        self.nl = JointState(name=["low_shaft"], velocity=[0.0])
        self.nh = JointState(name=["high_shaft"], velocity=[0.0])
        self.thrust = WrenchStamped()
        self.sfc, self.wf, self.w2 = Vector3Stamped(), Vector3Stamped(), Vector3Stamped()
        self.mode = String()
        self.components = {c: Vector3Stamped() for c in COMPONENTS}
        self._scalars = [("rotor/low_speed", self.nl), ("rotor/high_speed", self.nh),
                         ("thrust", self.thrust), ("sfc", self.sfc), ("fuel_flow", self.wf),
                         ("air_flow", self.w2)]
        self._scalars += [(f"components/{c}/operating_point", m)
                          for c, m in self.components.items()]
        for _, m in self._scalars:
            m.header.frame_id = frame_id
        self.set_stations(stations)

    def set_stations(self, stations) -> None:
        """Publish these stations from now on (keeps the message objects of kept ones)."""
        wanted = list(stations)
        old = self.stations
        self.stations = {}
        for label in wanted:
            if label in old:
                self.stations[label] = old[label]
                continue
            entries = []
            for topic, kind in station_topics(label).items():
                msg = kind()
                msg.header.frame_id = self.frame_id
                entries.append((topic, msg))
            self.stations[label] = entries
        self._stamped = [e for entries in self.stations.values() for e in entries]
        self._stamped += self._scalars
        self._all = self._stamped + [("mode", self.mode)]

    def topics(self) -> dict:
        """Relative topic -> message type, in publishing order."""
        return {topic: type(msg) for topic, msg in self._all}

    def fill(self, record: dict, sec: int, nanosec: int, mode: str) -> list:
        """Write ``record`` and the stamp into the messages; returns [(relative topic, msg)].

        The returned list and its messages are reused by the next call.
        """
        st = record["stations"]
        for label, entries in self.stations.items():
            s = st[label]
            entries[0][1].fluid_pressure = s["pt_pa"]
            entries[1][1].temperature = s["tt_k"] - KELVIN_OFFSET
            if len(entries) > 2:
                entries[2][1].fluid_pressure = s["ps_pa"]
        self.nl.velocity = [record["nl_rpm"] * RPM_TO_RAD_S]
        self.nh.velocity = [record["nh_rpm"] * RPM_TO_RAD_S]
        self.thrust.wrench.force.x = record["thrust_n"]
        self.sfc.vector.x = record["sfc_kg_per_n_h"]
        self.wf.vector.x = record["fuel_flow_kg_s"]
        self.w2.vector.x = record["w2_kg_s"]
        for name, msg in self.components.items():
            point = record["components"][name]
            msg.vector.x, msg.vector.y, msg.vector.z = (point["wc_kg_s"], point["pr"],
                                                        point["nc_rpm"])
        self.mode.data = mode
        for _, msg in self._stamped:
            stamp = msg.header.stamp
            stamp.sec = sec
            stamp.nanosec = nanosec
        return self._all


def command_messages(commands: dict) -> list:
    """[(relative topic, msg)] for a dict of commands (fuel_flow, nozzle_area, ..., mode)."""
    out = []
    for cmd, kind in COMMAND_TYPES.items():
        if cmd in commands and commands[cmd] is not None:
            value = str(commands[cmd]) if kind is String else float(commands[cmd])
            out.append((f"cmd/{cmd}", kind(data=value)))
    return out


def diagnostic_array(sec: int, nanosec: int, statuses, frame_id: str = FRAME_ID):
    """DiagnosticArray from [(name, level, message, [(key, value), ...]), ...]."""
    arr = DiagnosticArray()
    arr.header.stamp.sec, arr.header.stamp.nanosec = sec, nanosec
    arr.header.frame_id = frame_id
    for name, level, msg, kv in statuses:
        arr.status.append(DiagnosticStatus(
            level=bytes([level]), name=name, message=msg, hardware_id=frame_id,
            values=[KeyValue(key=k, value=str(x)) for k, x in kv]))
    return arr
