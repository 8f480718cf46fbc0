#!/usr/bin/env python3
"""Time the rclpy operations a lockstep exchange is made of, in one process (no load effect).

Each figure is the best of seven batches (us a call), so other work on the machine shows
little: a serialized publish with no subscriber and with one, a subscriber-count lookup
(``PlantNode.look_for_listeners``), and one ``SingleThreadedExecutor.spin_once`` with
nothing ready for a node of the controller's size (five subscriptions, three publishers),
with rclpy's default QoS event handlers and without
(``nodes.event_handlers.QUIET_PUB``/``QUIET_SUB``).
An exchange wakes the two executors at least three times (plant: ack and command;
controller: its inputs), so the spin figure times three is a floor of one exchange.

    .venv/bin/python scripts/bench_rclpy_costs.py --json
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64

from vce_ros.runs.cdr import StampedEncoder, stamp_bytes
from vce_ros.nodes.event_handlers import QUIET_PUB, QUIET_SUB
from vce_ros.runs.qos import QOS

DOMAIN_ID = 67


def best_us(call, n, batches=7):
    """Best over ``batches`` of the mean time of ``n`` calls, us."""
    times = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(n):
            call()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return min(times)


def spin_us(ctx, quiet):
    """One spin_once with nothing ready, five subscriptions and three publishers, us."""
    node = Node(f"bench_spin_{int(quiet)}", context=ctx)
    sub_kw = {"event_callbacks": QUIET_SUB} if quiet else {}
    pub_kw = {"event_callbacks": QUIET_PUB} if quiet else {}
    for i in range(5):
        node.create_subscription(Float64, f"bench_in{i}", lambda _m: None, QOS, **sub_kw)
    for i in range(3):
        node.create_publisher(Float64, f"bench_out{i}", QOS, **pub_kw)
    exe = SingleThreadedExecutor(context=ctx)
    exe.add_node(node)
    try:
        return best_us(lambda: exe.spin_once(timeout_sec=0.0), 300)
    finally:
        exe.shutdown()
        node.destroy_node()


def publish_figures(ctx, other):
    """Publish with no subscriber, with one (another participant), subscriber count; us."""
    node = Node("bench_pub", context=ctx)
    data = StampedEncoder("vce", 3).encode(stamp_bytes(1, 2), 1.0, 2.0, 3.0)
    alone = node.create_publisher(Vector3Stamped, "bench_alone", QOS, event_callbacks=QUIET_PUB)
    heard = node.create_publisher(Vector3Stamped, "bench_heard", QOS, event_callbacks=QUIET_PUB)
    listener = Node("bench_listener", context=other)
    listener.create_subscription(Vector3Stamped, "bench_heard", lambda _m: None, QOS, raw=True)
    end = time.monotonic() + 10.0
    while not heard.get_subscription_count() and time.monotonic() < end:
        time.sleep(0.05)
    try:
        return {"publish_no_subscriber_us": best_us(lambda: alone.publish(data), 2000),
                "publish_one_subscriber_us": best_us(lambda: heard.publish(data), 300),
                "subscription_count_us": best_us(alone.get_subscription_count, 2000)}
    finally:
        listener.destroy_node()
        node.destroy_node()


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--domain", type=int, default=DOMAIN_ID, help="ROS_DOMAIN_ID")
    parser.add_argument("--json", action="store_true")
    opts = parser.parse_args()
    ctx, other = rclpy.Context(), rclpy.Context()
    for c in (ctx, other):
        rclpy.init(context=c, domain_id=opts.domain)
    try:
        out = publish_figures(ctx, other)
        out["spin_once_default_events_us"] = spin_us(ctx, quiet=False)
        out["spin_once_quiet_us"] = spin_us(ctx, quiet=True)
    finally:
        for c in (ctx, other):
            rclpy.try_shutdown(context=c)
    if opts.json:
        print(json.dumps(out, indent=1))
    else:
        for key, value in out.items():
            print(f"{key}: {value:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
