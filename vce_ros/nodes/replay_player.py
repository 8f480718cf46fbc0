"""``vce_replay``: play the commands (or republish every topic) of a recorded run.

``vce_replay BAG.mcap [--topics commands|all] [--rate FACTOR] [--loop] [--namespace /vce]
[--wait-s 120]`` [``--ros-args -p use_sim_time:=true``]

``--topics commands`` (the default): the run file's command table (``CommandTable``, model
times), its first command at t = 0 and times divided by ``--rate``, is handed to the plant of
``--namespace`` on ``~/play`` (``nodes.play_client``); the plant applies each command at its
model time, so the replay is the recorded run again at any clock, real-time factor or in
lockstep (compared from the first command on, as ``vce_sim compare`` does). ``--loop`` hands
it over again each time it is done. The player exits 0 when the plant says it is done.

``--topics all``: every message is republished as recorded (CDR bytes, so any type works) at
its log time relative to the first, divided by ``--rate``, on the steady wall clock or on
``/clock`` with ``use_sim_time``; the recorded namespace of the topics is replaced by
``--namespace``. This is for viewers and other subscribers: its timing is the player's clock
(to within a tick), not a plant's model time. It waits for a subscriber on any replayed topic.

Exit code 1 if nothing was there to play to within ``--wait-s``.
"""

from __future__ import annotations

import os
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from vce_ros.engine.inputs import InputError, check_number
from vce_ros.nodes.node_main import spin_until_done
from vce_ros.nodes.play_client import PlayClient
from vce_ros.plant.node_cli import (NodeCli, add_player_arguments, check_player_arguments,
                                    input_error, own_command_line)
from vce_ros.plant.plant_wait import PlantWait
from vce_ros.runs.command_table import CommandTable
from vce_ros.runs.playlist import Playlist, load_playlist
from vce_ros.runs.runlog import message_class

QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=50,
                 reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
CLI = NodeCli("vce_replay", "vce_replay", "/",
              "Play the commands of a recorded run file into a plant at their model times "
              "(or republish every topic in time), at a rate factor, once or looped, then "
              "exit.", (), tuple,
              "vce_replay run.mcap --rate 2 --ros-args -p use_sim_time:=true",
              own_arguments=True)


class Replayer(Node):
    """Republishes every topic of a ``Playlist`` in time (wall or ``/clock``; ``--topics all``).

    ``done`` when finished.
    """

    def __init__(self, playlist: Playlist, rate: float, loop: bool, wait_s: float):
        super().__init__("vce_replay")
        self.playlist, self.rate, self.loop = playlist, rate, loop
        self.pubs = {topic: self.create_publisher(message_class(type_name), topic, QOS)
                     for topic, type_name in playlist.topics.items()}
        self.wait_pubs = list(self.pubs.values())
        self.sim_time = self.get_parameter("use_sim_time").value
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.wait = PlantWait("subscriber on any replayed topic" + (
            " and /clock" if self.sim_time else ""), wait_s, time.monotonic())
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


def play_commands(table, opts):
    """Hand ``table`` to the plant (again with ``--loop``) until done; the exit code."""
    node = Node("vce_replay")
    client = PlayClient(node, "/" + opts.namespace.strip("/"), table.to_text(
        os.path.basename(opts.bag)), os.path.basename(opts.bag), opts.wait_s)

    def tick():
        state = client.tick()
        if state == "done" and opts.loop:
            client.again()
        return None if state in ("done", "failed") else 0.01

    spin_until_done(node, tick)
    return 0 if client.state == "done" else 1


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
    add_player_arguments(parser, "namespace of the target plant", "how long to wait for the "
                         "plant (--topics all: a subscriber), s (then exit 1)")
    opts = parser.parse_args(cli)
    try:
        check_number("--rate", opts.rate, 0.001, 1000.0, "")
        check_player_arguments(opts)
        if opts.topics == "commands":
            table = CommandTable.from_run_file(opts.bag).shifted(opts.rate)
        else:
            playlist = load_playlist(opts.bag, opts.topics, opts.namespace)
    except InputError as exc:
        return input_error(CLI, exc)
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # rcl's argument parse errors
        print(f"vce_replay: bad --ros-args: {exc}", file=sys.stderr)
        return 2
    if opts.topics == "commands":
        return play_commands(table, opts)
    node = Replayer(playlist, opts.rate, opts.loop, opts.wait_s)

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
