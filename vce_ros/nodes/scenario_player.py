"""``vce_scenario``: publish a scenario file's command time table on the plant's command topics.

``vce_scenario SCENARIO.yaml [--rate-hz 100] [--namespace /vce] [--wait-s 120] [--engine
ENGINE.yaml]`` [``--ros-args -p use_sim_time:=true``]. The scenario is read by the shared
loader (``Scenario.load``) with the engine's command ranges, so it refuses what ``vce_sim run``
refuses (exit code 2, one line on stderr). Time runs from the start of playback: wall (steady)
time, or ``/clock`` with ``use_sim_time`` (playback starts at the first clock message). The
player waits for the plant's ``cmd/fuel_flow`` subscription before it starts, publishes
``cmd/fuel_flow`` (and ``cmd/nozzle_area``, ``cmd/lpt_guide_area`` when the scenario has them,
and ``cmd/mode``; ``cmd/altitude_m``, ``cmd/mach``, ``cmd/isa_deviation_k`` when its ambient
is a flight profile) every tick, and exits after the scenario's duration. A scenario's health
tables and fault table are played through the plant's parameters (``health.*``, ``faults``;
``vce_ros.plant.scenario_params``): the player then waits for the plant's parameter service
too, and a change the plant refuses is an error line and exit code 1.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import Float64, String

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError, check_number
from vce_ros.engine.resources import packaged_scenarios
from vce_ros.engine.scenario import Scenario
from vce_ros.engine.vocabulary import (AMBIENT_COMMANDS, GEOMETRY_COMMANDS, NUMERIC_COMMANDS,
                                       REHEAT_COMMANDS)
from vce_ros.nodes.node_main import spin_until_done
from vce_ros.plant.node_cli import NodeCli, input_error, own_command_line
from vce_ros.runs.qos import QOS
from vce_ros.plant.plant_wait import WAIT_S, PlantWait, check_wait_s
from vce_ros.plant.scenario_params import ParameterSchedule

CLI = NodeCli("vce_scenario", "vce_scenario", "/vce",
              "Publish a scenario file's command time table on the plant's command topics "
              "(cmd/fuel_flow, cmd/nozzle_area, cmd/lpt_guide_area, cmd/mode) and play its "
              "health and fault tables through the plant's parameters, then exit.",
              (), tuple, "vce_scenario config/scenarios/e2_fuel_cut.yaml --ros-args "
              "-p use_sim_time:=true", own_arguments=True)


class ScenarioPlayer(Node):
    """Publishes one scenario in time, then sets ``done``."""

    def __init__(self, scenario: Scenario, rate_hz: float, namespace: str, wait_s: float):
        super().__init__("vce_scenario", namespace=namespace)
        self.scenario = scenario
        self.schedule = ParameterSchedule(scenario)
        self.params = None if self.schedule.empty else AsyncParameterClient(
            self, f"{namespace.rstrip('/')}/vce_plant")
        self.waiting = set()  # parameter requests not answered yet
        self.refused = 0
        self.done = False
        self.wait_s = wait_s
        self.pubs = {name: self.create_publisher(Float64, f"cmd/{name}", QOS)
                     for name in NUMERIC_COMMANDS + REHEAT_COMMANDS + GEOMETRY_COMMANDS
                     if name in scenario.tables}
        # a flight profile: its condition on the flight-condition topics too
        self.ambient_pubs = {name: self.create_publisher(Float64, f"cmd/{name}", QOS)
                             for name in AMBIENT_COMMANDS if scenario.ambient_changes}
        self.pub_mode = self.create_publisher(String, "cmd/mode", QOS)
        self.sim_time = self.get_parameter("use_sim_time").value
        self._t0 = None
        self._wait = PlantWait(f"plant subscribed to {self.pubs['fuel_flow'].topic_name}"
                               + (" and its parameter service" if self.params else "")
                               + (" and /clock" if self.sim_time else ""), wait_s,
                               time.monotonic())
        self.get_logger().info(self._wait.announcement())
        self._last_mode = None
        self._timer = self.create_timer(1.0 / rate_hz, self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _now_s(self):
        if self.sim_time:
            return self.get_clock().now().nanoseconds * 1e-9
        return time.monotonic()

    def _tick(self):
        if self._t0 is None:
            subscribed = self.pubs["fuel_flow"].get_subscription_count() > 0
            clock_ok = not self.sim_time or self.get_clock().now().nanoseconds > 0
            if self.params is not None:
                subscribed = subscribed and self.params.services_are_ready()
            state = self._wait.update(subscribed and clock_ok, time.monotonic())
            if state == "gave_up":
                self.get_logger().error(self._wait.failure("" if clock_ok else " / no /clock"))
                self.done = True
            if state != "go":
                return
            self._t0 = self._now_s()
            self.get_logger().info(f"playing {self.scenario.name} "
                                   f"({self.scenario.duration:g} s)")
        t = self._now_s() - self._t0
        tq = min(t, self.scenario.duration)
        for name, pub in self.pubs.items():
            pub.publish(Float64(data=self.scenario.value(name, tq)))
        ambient = self.scenario.ambient_at(tq)
        for name, pub in self.ambient_pubs.items():
            pub.publish(Float64(data=ambient[name]))
        self._set_parameters(tq)
        mode = self.scenario.mode_at(tq)
        self.pub_mode.publish(String(data=mode))
        if mode != self._last_mode:
            self.get_logger().info(f"t = {tq:.3f} s: mode {mode}")
            self._last_mode = mode
        if t >= self.scenario.duration and not self.waiting:
            self.get_logger().info(f"{self.scenario.name} finished")
            self.done = True

    def _set_parameters(self, t):
        """Send the plant the health and fault parameters due at scenario time ``t`` (s)."""
        changes = self.schedule.due(t)
        if not changes:
            return
        params = [Parameter(name, Parameter.Type.STRING_ARRAY if name == "faults" else
                            Parameter.Type.DOUBLE, value) for name, value in changes.items()]
        future = self.params.set_parameters(params)
        self.waiting.add(future)
        future.add_done_callback(lambda f, c=changes, at=t: self._answered(f, c, at))
        if "faults" in changes:
            self.get_logger().info(f"t = {t:.3f} s: faults {changes['faults']}")

    def _answered(self, future, changes, t):
        self.waiting.discard(future)
        for name, result in zip(changes, future.result().results):
            if not result.successful:
                self.refused += 1
                self.get_logger().error(f"t = {t:.3f} s: the plant refused {name} = "
                                        f"{changes[name]!r}: {result.reason}")


def main(args=None):
    """Console script ``vce_scenario``."""
    argv = sys.argv if args is None else args
    code, parser, cli = own_command_line(CLI, argv)
    if code is not None:
        return code
    parser.add_argument("scenario", help="scenario YAML file, or the name of a packaged one "
                        f"({', '.join(packaged_scenarios())})")
    parser.add_argument("--rate-hz", type=float, default=100.0,
                        help="publish rate, Hz (0.1..1000)")
    parser.add_argument("--namespace", default="/vce", help="namespace of the plant")
    parser.add_argument("--wait-s", type=float, default=WAIT_S,
                        help="how long to wait for the plant, s (then exit 1)")
    parser.add_argument("--engine", default=None,
                        help="engine YAML whose command ranges the scenario must keep "
                        "(default: the packaged config/engine/vce_generic.yaml)")
    opts = parser.parse_args(cli)
    try:
        check_number("--rate-hz", opts.rate_hz, 0.1, 1000.0, "Hz")
        check_wait_s(opts.wait_s)
        scenario = Scenario.load(opts.scenario, load_engine(opts.engine))
        ParameterSchedule(scenario)  # its fault lines checked as the plant checks them
    except InputError as exc:
        return input_error(CLI, exc)
    rclpy.init(args=argv)
    node = ScenarioPlayer(scenario, opts.rate_hz, opts.namespace, opts.wait_s)
    spin_until_done(node, lambda: None if node.done else 0.1)
    ok = node._t0 is not None and not node.refused
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
