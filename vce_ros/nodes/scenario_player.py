"""``vce_scenario``: play a scenario file into a plant at its model times.

``vce_scenario SCENARIO.yaml [--rate-hz 100] [--namespace /vce] [--wait-s 120] [--engine
ENGINE.yaml]`` [``--ros-args -p use_sim_time:=true``]. The scenario is read by the shared
loader (``Scenario.load``) with the engine's command ranges, so it refuses what ``vce_sim run``
refuses (exit code 2, one line on stderr). Its commands (``cmd/fuel_flow`` and, when the
scenario has them, ``cmd/nozzle_area``, ``cmd/lpt_guide_area``, reheat, geometry, the flight
condition of a flight profile, and ``cmd/mode``) are sampled every ``1/rate_hz`` of scenario
time (``CommandTable.from_scenario``) and handed to the plant as one table on ``~/play``
(``nodes.play_client``); the plant applies each at its model time from the sample boundary it
took the table at, at any clock and real-time factor and in lockstep. The player exits 0 when
the plant says the table is done. A scenario's health tables and fault table are played
through the plant's parameters (``health.*``, ``faults``; ``vce_ros.plant.scenario_params``)
on the player's clock from the table's start (with ``use_sim_time``: ``/clock`` against the
model time the plant took the table at): the player then waits for the plant's parameter
service too, and a change the plant refuses is an error line and exit code 1.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from vce_ros.engine.definition import load_engine
from vce_ros.engine.inputs import InputError, check_number
from vce_ros.engine.resources import packaged_scenarios
from vce_ros.engine.scenario import Scenario
from vce_ros.nodes.node_main import spin_until_done
from vce_ros.plant.node_cli import (NodeCli, add_player_arguments, check_player_arguments,
                                    input_error, own_command_line)
from vce_ros.nodes.play_client import PlayClient
from vce_ros.runs.command_table import CommandTable
from vce_ros.plant.scenario_params import ParameterSchedule

CLI = NodeCli("vce_scenario", "vce_scenario", "/vce",
              "Play a scenario file into the plant: its command time table is handed to the "
              "plant, which applies each command at its model time (cmd/fuel_flow, "
              "cmd/nozzle_area, cmd/lpt_guide_area, cmd/mode, ...); its health and fault "
              "tables go through the plant's parameters; exit when it was played.",
              (), tuple, "vce_scenario config/scenarios/e2_fuel_cut.yaml --ros-args "
              "-p use_sim_time:=true", own_arguments=True)


class ScenarioPlayer(Node):
    """Hands one scenario to the plant and follows it; ``done`` when it was played."""

    def __init__(self, scenario: Scenario, rate_hz: float, namespace: str, wait_s: float):
        super().__init__("vce_scenario", namespace=namespace)
        self.scenario = scenario
        self.schedule = ParameterSchedule(scenario)
        self.params = None if self.schedule.empty else AsyncParameterClient(
            self, f"{namespace.rstrip('/')}/vce_plant")
        self.waiting = set()  # parameter requests not answered yet
        self.refused = 0
        self.done = False
        self.sim_time = self.get_parameter("use_sim_time").value
        also = ([(" and its parameter service", self.params.services_are_ready)]
                if self.params else []) + (
            [(" and /clock", lambda: self.get_clock().now().nanoseconds > 0)]
            if self.sim_time else [])
        table = CommandTable.from_scenario(scenario, rate_hz)
        self.client = PlayClient(self, namespace, table.to_text(scenario.name), scenario.name,
                                 wait_s, also)
        self._t0 = None  # the player's clock at the table's start
        self._timer = self.create_timer(0.01, self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _now_s(self):
        if self.sim_time:
            return self.get_clock().now().nanoseconds * 1e-9
        return time.monotonic()

    def _tick(self):
        state = self.client.tick()
        if state == "playing" and self._t0 is None:
            self._t0 = (self.client.start_model_s if self.sim_time else time.monotonic())
        if self._t0 is not None:
            tq = self.scenario.duration if state == "done" else min(
                self._now_s() - self._t0, self.scenario.duration)
            if self.params is not None:
                self._set_parameters(max(tq, 0.0))
        if state == "failed" or (state == "done" and not self.waiting):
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
                        help="commands per second of scenario time, Hz (0.1..1000)")
    add_player_arguments(parser, "namespace of the plant",
                         "how long to wait for the plant, s (then exit 1)")
    parser.add_argument("--engine", default=None,
                        help="engine YAML whose command ranges the scenario must keep "
                        "(default: the packaged config/engine/vce_generic.yaml)")
    opts = parser.parse_args(cli)
    try:
        check_number("--rate-hz", opts.rate_hz, 0.1, 1000.0, "Hz")
        check_player_arguments(opts)
        scenario = Scenario.load(opts.scenario, load_engine(opts.engine))
        ParameterSchedule(scenario)  # its fault lines checked as the plant checks them
    except InputError as exc:
        return input_error(CLI, exc)
    rclpy.init(args=argv)
    node = ScenarioPlayer(scenario, opts.rate_hz, opts.namespace, opts.wait_s)
    spin_until_done(node, lambda: None if node.done else 0.1)
    ok = node.client.state == "done" and not node.refused
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
