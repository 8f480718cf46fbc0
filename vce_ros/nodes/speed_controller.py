"""``vce_speed_controller``: closed-loop nL speed control of ``vce_plant`` over DDS (an example).

A thin rclpy shell around ``vce_ros.control.law.SpeedController`` (PI on nL, min-selected
with a Tt4 limiter, acceleration/deceleration and range limits on fuel flow, back-calculation
anti-windup). Default namespace ``/vce`` (the plant's; ``--ros-args -r __ns:=/other``).

Subscribes ``sensed/rotor/low_speed`` (sensor_msgs/JointState, rad/s),
``sensed/stations/s4/total_temperature`` (sensor_msgs/Temperature, deg C), ``sensed/fuel_flow``
(geometry_msgs/Vector3Stamped, the plant's applied fuel flow, for a bumpless start; dropped
once the loop is closed): what the plant's sensors read, as a real control would; with
``inputs: truth`` the true topics of the same names without ``sensed/``. And the demand
``cmd/nl_demand`` (std_msgs/Float64, rpm).
Publishes ``cmd/fuel_flow`` (std_msgs/Float64, kg/s) every ``1/rate_hz`` s of ROS time
(so with ``use_sim_time`` it runs on the plant's ``/clock``), and ``controller/active``
(std_msgs/String: which loop or limit sets the fuel flow: speed, tt4, accel, decel, wf_min,
wf_max). Parameters: ``nl_demand_rpm`` (initial demand; 0 = hold the speed found at start),
``rate_hz``, the gains and limits of ``control.law.ControlConfig`` (changeable at runtime),
``sync``, ``inputs``, ``executor``.

With ``sync: lockstep`` (a plant with ``sync: lockstep``, docs/INTERFACE.md "Lockstep") there
is no timer: the law runs once per plant sample, when nL, Tt4 (and, for the first sample,
the fuel flow) with the same header stamp are in (``plant.lockstep.SampleJoin``), with dt
the stamp difference; it publishes ``cmd/fuel_flow`` and then the ack ``[stamp ns, 1]``
(``[stamp ns, 0]`` on the first sample, which only starts the loop) on ``lockstep/ack``. A
sample the plant sends again gets the same answer again.
"""

from __future__ import annotations

import dataclasses
import math
import struct
import sys

import rclpy
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import JointState, Temperature
from std_msgs.msg import Float64, String, UInt64MultiArray

from vce_ros.control.law import ControlConfig, SpeedController
from vce_ros.runs.cdr import (decode_first_double, decode_joint_velocity, decode_stamp_ns,
                               encode_ack, encode_float64)
from vce_ros.plant.param_table import EXECUTORS, EXECUTOR_TEXT, SYNCS
from vce_ros.plant.lockstep import ACK_TOPIC, SampleJoin
from vce_ros.engine.inputs import check_number
from vce_ros.nodes.declared_only import DeclaredOnly
from vce_ros.nodes.node_main import spin_node
from vce_ros.plant.node_cli import NodeCli, ParamRow
from vce_ros.nodes.event_handlers import QUIET_PUB, QUIET_SUB
from vce_ros.runs.qos import QOS

NODE_NAME = "vce_speed_controller"
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
# parameter -> (description, low, high); the defaults come from ControlConfig
GAINS = {
    "kp": ("speed loop proportional gain, kg/s per rpm", 0.0, 1.0),
    "ki": ("speed loop integral gain, kg/s per rpm s", 0.0, 1.0),
    "tt4_limit_k": ("Tt4 (combustor exit total temperature) limit, K", 300.0, 3000.0),
    "tt4_kp": ("Tt4 limiter proportional gain, kg/s per K", 0.0, 1.0),
    "tt4_ki": ("Tt4 limiter integral gain, kg/s per K s", 0.0, 10.0),
    "accel_limit": ("largest fuel flow increase rate, kg/s^2", 1e-3, 100.0),
    "decel_limit": ("largest fuel flow decrease rate, kg/s^2", 1e-3, 100.0),
    "wf_min": ("lowest fuel flow command, kg/s", 0.0, 10.0),
    "wf_max": ("highest fuel flow command, kg/s", 0.0, 10.0),
    "tracking_time_s": ("anti-windup back-calculation time constant, speed loop, s", 1e-4, 100.0),
    "tt4_tracking_time_s": ("anti-windup back-calculation time constant, Tt4 loop, s", 1e-4,
                            100.0),
}
# parameter -> (description, low, high, default) of the node itself (not the law's gains)
NODE_PARAMS = {
    "nl_demand_rpm": ("initial nL demand, rpm (0 = hold the speed found at start; then "
                      "cmd/nl_demand)", 0.0, 20000.0, 0.0),
    "rate_hz": ("control rate, Hz of ROS time (needs a restart; with sync lockstep the "
                "plant's publish_rate)", 1.0, 1000.0, 100.0),
}
SYNC_ROW = ParamRow("sync", "free", "one of 'free', 'lockstep'",
                    "free: run on a timer of ROS time; lockstep: once per plant sample, then "
                    "ack it on lockstep/ack (needs a restart)")
# inputs parameter -> prefix of the measured topics (the demand is cmd/nl_demand either way)
INPUT_PREFIXES = {"sensed": "sensed/", "truth": ""}
EXECUTOR_ROW = ParamRow("executor", "events", "one of 'events', 'single'",
                        EXECUTOR_TEXT + " (needs a restart)")
INPUTS_ROW = ParamRow("inputs", "sensed", "one of 'sensed', 'truth'",
                      "sensed: read the plant's sensed/ topics (what its sensors read, as a "
                      "real control would); truth: the true topics, the engine's exact "
                      "values (needs a restart)")
MEASURED = {"nl": "rotor/low_speed", "tt4": "stations/s4/total_temperature",
            "wf": "fuel_flow"}


RESTART_ONLY = "rate_hz"  # read_only: set at start only


def _descriptor(text, low, high, read_only=False):
    return ParameterDescriptor(description=f"{text} ({low:g}..{high:g})", dynamic_typing=True,
                               read_only=read_only, floating_point_range=[FloatingPointRange(
                                   from_value=float(low), to_value=float(high), step=0.0)])


def parameter_table():
    """Every parameter as name -> (description, low, high, default)."""
    defaults = ControlConfig()
    table = {name: (text, low, high, getattr(defaults, name))
             for name, (text, low, high) in GAINS.items()}
    table.update(NODE_PARAMS)
    return table


def parameter_rows():
    """``--help`` and docs rows of the controller's parameters."""
    return [ParamRow(name, f"{default:g}", f"{low:g}..{high:g}", text)
            for name, (text, low, high, default) in parameter_table().items()] + [
                SYNC_ROW, INPUTS_ROW, EXECUTOR_ROW]


CLI = NodeCli(NODE_NAME, NODE_NAME, "/vce",
              "Example PI fuel controller on nL for vce_plant: subscribes sensed/rotor/low_speed, "
              "sensed/stations/s4/total_temperature, sensed/fuel_flow (inputs:=truth: the true "
              "topics) and cmd/nl_demand (rpm), publishes cmd/fuel_flow (kg/s) and "
              "controller/active.",
              (*parameter_table(), SYNC_ROW.name, INPUTS_ROW.name, EXECUTOR_ROW.name),
              parameter_rows,
              "vce_speed_controller --ros-args -p use_sim_time:=true -p nl_demand_rpm:=7200.0")


class SpeedControllerNode(DeclaredOnly, Node):
    """Measurements in, ``cmd/fuel_flow`` out at a fixed rate of ROS time."""

    def __init__(self):
        super().__init__(NODE_NAME, namespace="/vce")
        values = {name: float(self.declare_parameter(
            name, default, _descriptor(text, low, high, read_only=name == RESTART_ONLY)).value)
            for name, (text, low, high, default) in parameter_table().items()}
        for name, (_, low, high, _) in parameter_table().items():
            check_number(name, values[name], low, high, "")  # rcl does not check overrides
        self.sync = self.declare_parameter("sync", "free", ParameterDescriptor(
            description=SYNC_ROW.description, read_only=True)).value
        if self.sync not in SYNCS:
            raise ValueError(f"sync {self.sync!r} unknown; allowed: {', '.join(SYNCS)}")
        self.executor_kind = self.declare_parameter("executor", "events", ParameterDescriptor(
            description=EXECUTOR_ROW.description, read_only=True)).value
        if self.executor_kind not in EXECUTORS:
            raise ValueError(f"executor {self.executor_kind!r} unknown; allowed: "
                             f"{', '.join(EXECUTORS)}")
        self.inputs = self.declare_parameter("inputs", "sensed", ParameterDescriptor(
            description=INPUTS_ROW.description, read_only=True)).value
        if self.inputs not in INPUT_PREFIXES:
            raise ValueError(f"inputs {self.inputs!r} unknown; allowed: "
                             f"{', '.join(INPUT_PREFIXES)}")
        prefix = INPUT_PREFIXES[self.inputs]
        self.demand = values.pop("nl_demand_rpm")
        self.rate_hz = values.pop("rate_hz")
        self.config = ControlConfig(**values)  # ValueError on a bad combination
        self.law = SpeedController(self.config)
        self.nl = self.tt4 = self.wf_plant = None
        self.started = False
        self.last_t = None
        self.pub = self.create_publisher(Float64, "cmd/fuel_flow", QOS,
                                         event_callbacks=QUIET_PUB)
        self.pub_active = self.create_publisher(String, "controller/active", QOS,
                                                event_callbacks=QUIET_PUB)
        self._subs = {name: self.create_subscription(
            msg_type, prefix + MEASURED[name], callback, QOS, event_callbacks=QUIET_SUB,
            raw=True) for name, msg_type, callback in (("nl", JointState, self._on_nl),
                                                       ("tt4", Temperature, self._on_tt4),
                                                       ("wf", Vector3Stamped, self._on_wf))}
        self.create_subscription(Float64, "cmd/nl_demand", self._on_demand, QOS,
                                 event_callbacks=QUIET_SUB)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.join = SampleJoin(("nl", "tt4", "wf"))
        self._answer = (-1, [])  # (stamp ns, [(publisher, message)]) of the last sample answered
        if self.sync == "lockstep":
            self.pub_ack = self.create_publisher(UInt64MultiArray, ACK_TOPIC, QOS,
                                                 event_callbacks=QUIET_PUB)
        else:
            self.timer = self.create_timer(1.0 / self.rate_hz, self._tick)
        self._last_active = None
        self.get_logger().info(
            f"speed controller at {self.rate_hz:g} Hz (ROS time"
            + (", sim" if self.get_parameter("use_sim_time").value else "") + "), Tt4 limit "
            f"{self.config.tt4_limit_k:g} K; waiting for "
            f"{self.resolve_topic_name(prefix + MEASURED['nl'])}")

    # ------------------------------------------------------------------ inputs
    # the measured inputs arrive serialized (raw) and are read with runs.cdr's decoders,
    # and the commands go out serialized: no Python message is built in an exchange
    def _on_nl(self, data):
        got = self._read("nl", decode_joint_velocity, data)
        if got is not None and got[0] is not None:
            self.nl = got[0] * RAD_S_TO_RPM
            self._joined("nl", got[1])

    def _on_tt4(self, data):
        got = self._read("tt4", decode_first_double, data)
        if got is not None:
            self.tt4 = got[0] + 273.15
            self._joined("tt4", got[1])

    def _on_wf(self, data):
        got = self._read("wf", decode_first_double, data)
        if got is not None and not self.started:  # read for the bumpless start only
            self.wf_plant = got[0]
            self._joined("wf", got[1])

    def _read(self, name, decode, data):
        """(``decode(data)``, stamp ns), or None (dropped, said once) if it cannot be read.

        The stamp is read first: ``decode_stamp_ns`` checks the encapsulation.
        """
        try:
            stamp_ns = decode_stamp_ns(data)
            return decode(data), stamp_ns
        except (ValueError, struct.error, IndexError) as exc:
            self.get_logger().warning(f"dropped a {name} message that is not little-endian "
                                      f"CDR of its type ({exc})", once=True)
            return None

    def _joined(self, name, stamp_ns):
        """Lockstep: note the input's stamp (ns); run the law once all three share a new one.

        A sample that comes again (the plant did not get the whole answer: its
        subscriptions had not matched ours yet, say) is answered again with the same
        messages; an older one is ignored.
        """
        if self.sync != "lockstep":
            return
        self.join.put(name, stamp_ns)
        t_ns = self.join.ready()
        if t_ns is None or t_ns < self._answer[0]:
            return
        if t_ns == self._answer[0]:
            self.get_logger().warning(
                f"the plant sent the sample of t = {t_ns * 1e-9:.3f} s again: answering it "
                f"again ({self.join.repeats} repeated samples so far)", throttle_duration_sec=5.0)
            for pub, data in self._answer[1]:
                pub.publish(data)
            return
        command = self._control(t_ns * 1e-9)  # published there
        sent = [] if command is None else [(self.pub, command)]
        ack = encode_ack(t_ns, len(sent))
        self.pub_ack.publish(ack)
        self._answer = (t_ns, sent + [(self.pub_ack, ack)])

    def _stop_reading_fuel_flow(self):
        """The loop is closed: the fuel flow input is no longer read, so unsubscribe it.

        A lockstep sample is then complete with nL and Tt4, and a plant that sees no
        subscriber on the fuel flow topic stops sending it.
        """
        self.join.drop("wf")
        self.destroy_subscription(self._subs.pop("wf"))

    def _on_demand(self, msg):
        value = msg.data
        if not (math.isfinite(value) and 0.0 <= value <= 20000.0):
            self.get_logger().warning(f"cmd/nl_demand {value!r} rejected (0..20000 rpm)")
            return
        if value != self.demand:
            self.get_logger().info(f"nL demand {value:g} rpm")
        self.demand = value

    def _check_parameters(self, params):
        values = dataclasses.asdict(self.config)
        for p in params:
            if p.name in GAINS:
                if not isinstance(p.value, (int, float)) or isinstance(p.value, bool):
                    return SetParametersResult(successful=False, reason=f"{p.name}: a number")
                values[p.name] = float(p.value)
            elif p.name == "nl_demand_rpm":
                self.demand = float(p.value)
        try:
            config = ControlConfig(**values)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.config = self.law.config = config
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ loop
    def _tick(self):
        self._control(self.get_clock().now().nanoseconds * 1e-9)

    def _control(self, now):
        """One control period at ``now`` s; the fuel command sent (serialized), or None."""
        if self.nl is None or self.wf_plant is None:
            return None
        if not self.started:  # bumpless: start from the plant's fuel flow and speed
            self.law.reset(self.wf_plant)
            if self.demand <= 0.0:
                self.demand = self.nl
            self.started = True
            self._stop_reading_fuel_flow()
            self.last_t = now
            self.get_logger().info(f"closing the loop at nL {self.nl:.1f} rpm, fuel "
                                   f"{self.wf_plant:.4f} kg/s, demand {self.demand:g} rpm")
            return None
        dt = now - self.last_t
        if dt <= 0.0:
            return None
        self.last_t = now
        command = encode_float64(self.law.update(dt, self.demand, self.nl, self.tt4))
        self.pub.publish(command)
        if self.law.active != self._last_active:
            self._last_active = self.law.active
            self.pub_active.publish(String(data=self.law.active))
        return command


def main(args=None):
    """Console script ``vce_speed_controller``."""
    return spin_node(SpeedControllerNode, NODE_NAME,
                     (ValueError, rclpy.exceptions.ParameterException), argv=args, cli=CLI)


if __name__ == "__main__":
    sys.exit(main())
