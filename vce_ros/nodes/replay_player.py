"""``vce_replay``: republish the commands (or every topic) of a recorded run, in time.

``vce_replay BAG.mcap [--topics commands|all] [--rate FACTOR] [--loop] [--namespace /vce]
[--wait-s 120]`` [``--ros-args -p use_sim_time:=true``]

Message times are the run file's log times relative to its first replayed message, divided
by ``--rate`` (2 = twice as fast). Time runs on the steady wall clock, or on ``/clock`` with
``use_sim_time`` (then a plant with ``clock:=sim`` at any real-time factor gets the commands
at the model times they were recorded at, to within one of its publish ticks). The recorded
namespace of the topics (e.g. ``/vce``) is replaced by ``--namespace``. The player waits for a
subscriber on ``<namespace>/cmd/fuel_flow`` (with ``--topics all``: on any replayed topic),
plays once or ``--loop``s, and exits 0 when done (1 if nobody subscribed in ``--wait-s``).

The bytes are republished as recorded (CDR), so any message type in the file works.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from vce_ros.engine.inputs import InputError, check_number
from vce_ros.nodes.node_main import spin_until_done
from vce_ros.plant.node_cli import NodeCli, input_error, own_command_line
from vce_ros.plant.plant_wait import WAIT_S, PlantWait, check_wait_s
from vce_ros.runs.playlist import Playlist, load_playlist
from vce_ros.runs.runlog import message_class

QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=50,
                 reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
CLI = NodeCli("vce_replay", "vce_replay", "/",
              "Republish the command topics (or every topic) of a recorded run file in time, "
              "at a rate factor, once or looped, then exit.", (), tuple,
              "vce_replay run.mcap --rate 2 --ros-args -p use_sim_time:=true",
              own_arguments=True)


class Replayer(Node):
    """Plays a ``Playlist`` in time (wall or ``/clock``); ``done`` when finished."""

    def __init__(self, playlist: Playlist, rate: float, loop: bool, wait_topic: str | None,
                 wait_s: float):
        super().__init__("vce_replay")
        self.playlist, self.rate, self.loop = playlist, rate, loop
        self.pubs = {topic: self.create_publisher(message_class(type_name), topic, QOS)
                     for topic, type_name in playlist.topics.items()}
        self.wait_pubs = [self.pubs[wait_topic]] if wait_topic in self.pubs else list(
            self.pubs.values())
        self.sim_time = self.get_parameter("use_sim_time").value
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        what = self.wait_pubs[0].topic_name if len(self.wait_pubs) == 1 else "any replayed topic"
        self.wait = PlantWait(f"subscriber on {what}" + (" and /clock" if self.sim_time
                                                           else ""), wait_s, time.monotonic())
        self.get_logger().info(self.wait.announcement())
        self.t_start = None
        self.index = 0
        self.loops = 0
        self.published = 0
        self.done = False
        self.failed = False

    def now_s(self) -> float:
        """Playback clock: ROS time (``/clock``) with use_sim_time, else the steady clock."""
        if self.sim_time:
            return self.get_clock().now().nanoseconds * 1e-9
        return time.monotonic()

    def ready(self) -> bool:
        """True when a subscriber is there (and, with use_sim_time, a clock)."""
        clock_ok = not self.sim_time or self.get_clock().now().nanoseconds > 0
        return clock_ok and any(p.get_subscription_count() > 0 for p in self.wait_pubs)

    def step(self) -> float:
        """Publish what is due; return seconds (playback clock) until the next message."""
        if self.t_start is None:
            state = self.wait.update(self.ready(), time.monotonic())
            if state == "gave_up":
                self.get_logger().error(self.wait.failure())
                self.done = self.failed = True
            if state != "go":
                return 0.05
            self.t_start = self.now_s()
            self.get_logger().info(
                f"replaying {len(self.playlist.items)} messages on {len(self.pubs)} topics "
                f"over {self.playlist.duration_s:g} s at rate {self.rate:g}"
                + (" (sim time)" if self.sim_time else "") + (", looped" if self.loop else ""))
        items = self.playlist.items
        t = (self.now_s() - self.t_start) * self.rate
        while self.index < len(items) and items[self.index][0] <= t:
            _, topic, _, data = items[self.index]
            self.pubs[topic].publish(data)
            self.index += 1
            self.published += 1
        if self.index >= len(items):
            self.loops += 1
            if not self.loop:
                self.get_logger().info(f"replay finished ({self.published} messages)")
                self.done = True
                return 0.0
            self.index = 0
            self.t_start = self.now_s()
            return 0.0
        return (items[self.index][0] - t) / self.rate


def main(args=None):
    """Console script ``vce_replay``."""
    argv = sys.argv if args is None else args
    code, parser, cli = own_command_line(CLI, argv)
    if code is not None:
        return code
    parser.add_argument("bag", help="run file (MCAP) recorded by vce_plant or vce_sim run")
    parser.add_argument("--topics", choices=("commands", "all"), default="commands",
                        help="replay the command topics or every topic")
    parser.add_argument("--rate", type=float, default=1.0,
                        help="playback rate factor (0.001..1000; 2 = twice as fast)")
    parser.add_argument("--loop", action="store_true", help="play again and again")
    parser.add_argument("--namespace", default="/vce", help="namespace of the target plant")
    parser.add_argument("--wait-s", type=float, default=WAIT_S,
                        help="how long to wait for a subscriber, s (then exit 1)")
    opts = parser.parse_args(cli)
    try:
        check_number("--rate", opts.rate, 0.001, 1000.0, "")
        check_wait_s(opts.wait_s)
        playlist = load_playlist(opts.bag, opts.topics, opts.namespace)
    except InputError as exc:
        return input_error(CLI, exc)
    ns = "/" + opts.namespace.strip("/") if opts.namespace.strip("/") else ""
    wait_topic = f"{ns}/cmd/fuel_flow" if opts.topics == "commands" else None
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # rcl's argument parse errors
        print(f"vce_replay: bad --ros-args: {exc}", file=sys.stderr)
        return 2
    node = Replayer(playlist, opts.rate, opts.loop, wait_topic, opts.wait_s)

    def tick():
        if node.done:
            return None
        wait = node.step()
        if node.done:
            return None
        # with sim time the wait is in model seconds: keep spinning often for /clock
        return min(max(wait, 0.0), 0.002 if node.sim_time else 0.05)

    spin_until_done(node, tick)
    ok = not node.failed
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
