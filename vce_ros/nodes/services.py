"""The plant's services and lockstep wiring (rclpy glue over ``plant.lockstep``, ``plant.trim``).

``PlantControls`` gives ``vce_plant`` (docs/INTERFACE.md, "Services" and "Lockstep"):

- ``~/reset`` (std_srvs/Trigger): the initial commands (parameters initial_fuel_flow, A8, ALT,
  mode) and their steady state (the start's trim); model time goes on.
- ``~/trim`` (std_srvs/Trigger): the steady state with ``trim_target`` = ``trim_value``
  (fuel flow, net thrust or nL; NR solves the fuel flow), from now on.
- ``~/pause`` (std_srvs/SetBool, clock sim): true stops model time, false resumes it.
- ``~/step`` (std_srvs/Trigger, clock sim): one sample period now, while paused or in
  lockstep (without waiting for the ack).
- ``~/events`` (std_msgs/String): one line per reset or trim, recorded in the run file at
  its model time (the mark of the run file).
- with ``sync: lockstep`` the ack subscription ``lockstep/ack`` and a wall-clock watch: until
  the first ack, and while stalled, the sample waited on is republished (DDS only, so a
  controller that starts later, or again, gets it); a wait longer than
  ``lockstep_timeout_s`` is reported once (log line and a /diagnostics WARN) and the plant
  goes on waiting.
"""
from __future__ import annotations

import struct
import time

from rclpy.clock import Clock, ClockType
from std_msgs.msg import String, UInt64MultiArray
from std_srvs.srv import SetBool, Trigger

from vce_ros.engine.vocabulary import NUMERIC_COMMANDS
from vce_ros.engine import vocabulary
from vce_ros.plant import param_table
from vce_ros.runs.cdr import decode_uint64_array
from vce_ros.plant.lockstep import ACK_TOPIC, LockstepGate
from vce_ros.nodes.event_handlers import QUIET_SUB
from vce_ros.runs.qos import ACK_QOS, QOS
from vce_ros.plant.trim import TRIM_TARGETS, trim_fuel_flow

WATCH_PERIOD_S = 0.25  # wall s between lockstep watch checks


def _reply(response, ok, text):
    response.success, response.message = bool(ok), text
    return response


class PlantControls:
    """Services, events and the lockstep gate of one ``PlantNode`` (module docstring)."""

    def __init__(self, node):
        self.node = node
        self.gate = LockstepGate()
        self.stalls = 0
        self.stalled = False
        self._progress = (-1, time.monotonic())  # (exchanges, wall time they were seen)
        self._clock_warned_for = []  # the other /clock publishers last warned about
        self.pub_events = node.create_publisher(String, "~/events", QOS)
        node.create_service(Trigger, "~/reset", self._on_reset)
        node.create_service(Trigger, "~/trim", self._on_trim)
        node.create_service(SetBool, "~/pause", self._on_pause)
        node.create_service(Trigger, "~/step", self._on_step)
        if node.lockstep:
            node.create_subscription(UInt64MultiArray, ACK_TOPIC, self._on_ack, ACK_QOS,
                                     event_callbacks=QUIET_SUB, raw=True)
            node.create_timer(WATCH_PERIOD_S, self._watch,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ------------------------------------------------------------------ lockstep
    def _on_ack(self, data):
        """A lockstep ack as received (serialized std_msgs/UInt64MultiArray)."""
        try:
            values = decode_uint64_array(data)
        except (ValueError, struct.error) as exc:
            self.node.get_logger().warning(
                f"{ACK_TOPIC}: dropped a message that is not a CDR UInt64MultiArray ({exc})")
            return
        if len(values) != 2:
            self.node.get_logger().warning(
                f"{ACK_TOPIC}: {len(values)} numbers; an ack is [t_ns, command count]")
            return
        if self.gate.ack(*values):
            self.node.run_lockstep()

    def _watch(self):
        gate, now = self.gate, time.monotonic()
        self.node.look_for_listeners()
        if gate.exchanges != self._progress[0]:
            self._progress = (gate.exchanges, now)
            self.stalled = False
        if not gate.first_ack or self.stalled:
            self.node.republish_sample()
        timeout = float(self.node.values["lockstep_timeout_s"])
        if not self.stalled and not self.node.paused and now - self._progress[1] > timeout:
            self.stalled = True
            self.stalls += 1
            self.node.get_logger().warning(
                f"lockstep: nothing for {timeout:g} s (lockstep_timeout_s); waiting for "
                f"{gate.waiting_for()} (is the controller running?)")
            self.node.publish_diagnostics_now()

    def lockstep_status(self):
        """Level, message and key/values of the lockstep exchange (model-time facts only)."""
        gate = self.gate
        kv = [("lockstep_exchanges", str(gate.exchanges)),
              ("lockstep_stale_acks", str(gate.stale_acks)),
              ("lockstep_stalls", str(self.stalls)),
              ("lockstep_waiting_for", gate.waiting_for() if gate.t_ns is not None else "")]
        if self.stalled:
            timeout = float(self.node.values["lockstep_timeout_s"])
            return vocabulary.WARN, (f"lockstep stalled: nothing within lockstep_timeout_s = "
                               f"{timeout:g} s; waiting for {gate.waiting_for()}"), kv
        return vocabulary.OK, f"lockstep, {gate.exchanges} exchanges", kv

    def other_clock_publishers(self):
        """Other nodes that publish /clock while this plant does.

        Warned in the log when they change: discovery may name a node only after it is seen
        (``_NODE_NAME_UNKNOWN_``), and the warning then repeats with its name.
        """
        node = self.node
        if node.pub_clock is None:
            return []
        me = (node.get_name(), node.get_namespace())
        others = sorted(f"{i.node_namespace.rstrip('/')}/{i.node_name}"
                        for i in node.get_publishers_info_by_topic("/clock")
                        if (i.node_name, i.node_namespace) != me)
        if others and others != self._clock_warned_for:
            self._clock_warned_for = others
            node.get_logger().warning(
                f"/clock has another publisher ({', '.join(others)}): model times will mix; "
                "give the other plants clock_publish:=none")
        return others

    # ------------------------------------------------------------------ services
    def _restart(self, commands, what):
        """Hold ``commands`` and start from their steady state; returns (ok, text).

        Done, it is marked on ``~/events`` (and so in the run file).
        """
        node = self.node
        acts, stuck = node.devices.actuators, []
        for cmd, value in commands.items():
            position = acts.place(cmd, value)  # a stuck actuator stays stuck: the fault is true
            node.sim.set_command(cmd, position)
            if cmd in acts.items and acts.items[cmd].frozen:
                stuck.append(f"{cmd} actuator stuck at {position:.6g} (an injected fault)")
            node.intake.held[cmd] = value
            node.intake.pending.pop(cmd, None)
        t = node.sim.time_s
        if not node.recovery.retrim_now():
            return False, f"{what}: no steady state at {node.sim.cond.held_text()}"
        rec = node.recovery.record
        text = (f"{what} at t = {t:.3f} s: {node.sim.cond.held_text()}; nL "
                f"{rec['nl_rpm']:.1f} rpm, thrust {rec['thrust_n']:.1f} N"
                + "".join(f"; {s}" for s in stuck))
        self.publish_event(text)
        node.get_logger().info(text)
        return True, text

    def publish_event(self, text):
        """One line on ``~/events``, recorded in the run file at the current model time."""
        self.node.publish_recorded(self.pub_events, String(data=text))

    def _on_reset(self, request, response):
        v = self.node.values
        commands = {c: float(v[param_table.COMMAND_PARAMS[c][2]]) for c in NUMERIC_COMMANDS}
        commands.update(afterburner_fuel_flow=0.0, nozzle_exit_ratio=1.0)  # dry, convergent
        commands["mode"] = v["mode"]
        return _reply(response, *self._restart(commands, "reset to the initial trim"))

    def _on_trim(self, request, response):
        node = self.node
        target, value = node.values["trim_target"], float(node.values["trim_value"])
        fuel, reason = trim_fuel_flow(node.engine, node.sim.cond, target, value)
        if fuel is None:
            return _reply(response, False, f"trim refused: {reason}")
        what = f"trim to {target} {value:g} {TRIM_TARGETS[target]} (fuel flow {fuel:.6g} kg/s)"
        return _reply(response, *self._restart({"fuel_flow": fuel}, what))

    def _on_pause(self, request, response):
        node = self.node
        if not node.sim_clock:
            return _reply(response, False, "pause needs clock sim (with clock wall model time "
                          "follows the wall clock)")
        node.set_paused(request.data)
        return _reply(response, True, ("paused" if request.data else "running")
                      + f" at t = {node.sim.time_s:.6f} s")

    def _on_step(self, request, response):
        node = self.node
        if not node.sim_clock:
            return _reply(response, False, "step needs clock sim")
        if node.paused:
            self.gate.skip()
            node.advance_period()
        elif node.lockstep:
            self.gate.step()
            node.run_lockstep()
        else:
            return _reply(response, False, "the plant is running: pause it first (~/pause) "
                          "or run it with sync lockstep")
        return _reply(response, True, f"t = {node.sim.time_s:.6f} s")
