#!/usr/bin/env python3
"""Benchmark the lockstep closed loop: ``vce_plant`` and ``vce_speed_controller`` in lockstep.

Two processes over DDS (``sync: lockstep`` on both, clock sim, improved model at --step, one
exchange per sample at --rate Hz of model time, recording). A third process measures the
real-time factor: model time advanced / wall time over a window after start-up, and the CPU
time (utime + stime) each of the two spends per exchange over it; it reads the model time
from ``/diagnostics`` (once per model second), or with ``--watch clock`` from every
exchange's ``/clock``, which wakes it at each exchange and so slows the loop it measures
(by a fifth on two cores). Repeated --runs times; the medians are reported (JSON with
--json), with the load. No controller-side timing enters the loop: how fast it goes is what
the two processes give.
``--executor`` sets both nodes' ``executor`` parameter (default ``events``, theirs). For
scale, ``--floor`` also times, between two processes, a bare rclpy ping-pong (std_msgs/UInt64
there and back) in SingleThreadedExecutors and in EventsExecutors, and a bare lockstep
exchange in EventsExecutors: the controller's two sensed inputs and /clock out, its
command and ack back, pre-built messages and no work on either side. No lockstep exchange
can be quicker than that.

    .venv/bin/python scripts/bench_lockstep.py --runs 3 --seconds 10 --floor --json
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState, Temperature
from std_msgs.msg import Float64, UInt64, UInt64MultiArray

from bench_plant import cpu_s, stop_child  # scripts/ is on the path of a script run from it
from vce_ros.runs.cdr import StampedEncoder, encode_ack, encode_clock, encode_float64, stamp_bytes
from vce_ros.plant.param_table import DEFAULT_STATIONS, EXECUTORS
from vce_ros.plant.lockstep import ACK_TOPIC
from vce_ros.nodes.node_main import make_executor
from vce_ros.nodes.event_handlers import QUIET_PUB, QUIET_SUB
from vce_ros.runs.qos import QOS

DOMAIN_ID = 66
START_TIMEOUT_S = 120.0


class ModelTimeWatch:
    """The model time (s) of the plant's newest ``/clock`` or ``/diagnostics`` message.

    ``latest``: (model time, monotonic s when it came, CPU time in s of ``pids`` then).

    ``/diagnostics`` (once per second of model time) measures without a listener on every
    exchange's ``/clock``: a third process woken at each exchange takes a core from the two
    of the loop (``--watch clock`` shows how much).
    """

    def __init__(self, ctx, topic):
        self.node = Node("bench_lockstep", context=ctx)
        self.exe = SingleThreadedExecutor(context=ctx)
        self.exe.add_node(self.node)
        self.pids = []
        self.latest = (-1.0, time.monotonic(), [])
        if topic == "clock":
            self.node.create_subscription(Clock, "/clock", lambda m: self._at(m.clock), 10)
        else:
            self.node.create_subscription(DiagnosticArray, "/diagnostics",
                                          lambda m: self._at(m.header.stamp), 10)

    def _at(self, stamp):
        self.latest = (stamp.sec + stamp.nanosec * 1e-9, time.monotonic(),
                       [cpu_s(pid) for pid in self.pids])

    def spin_until(self, pred, timeout_s):
        """Spin until ``pred()`` or the timeout; returns pred()."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not pred():
            self.exe.spin_once(timeout_sec=0.05)
        return pred()

    def close(self):
        """Destroy the node."""
        self.node.destroy_node()


CPU_KEYS = ("plant_cpu_us_per_exchange", "controller_cpu_us_per_exchange")
PING_COUNT = 3000  # timed round trips (after 200 untimed ones)
# --floor: (kind, executor) -> key of the figure; a ping-pong of std_msgs/UInt64 in either
# executor, and a bare lockstep exchange (``exchange_floor``) in the events executor
FLOORS = {("ping", "single"): "ping_pong_round_trip_us",
          ("ping", "events"): "ping_pong_events_round_trip_us",
          ("exchange", "events"): "bare_exchange_us"}
# the bare exchange: the plant's sensed inputs of a controller that has closed the loop (nL
# and Tt4) and /clock out, the controller's command and ack back; relative topic -> type
SENSED_INPUTS = {"sensed/stations/s4/total_temperature": Temperature,
                 "sensed/rotor/low_speed": JointState}


def exchange_inputs():
    """[(topic, type, serialized message)]: what a plant sample sends a controller."""
    stamp = stamp_bytes(1, 0)
    data = {JointState: StampedEncoder("vce", 1, ("low_shaft",)).encode(stamp, 800.0),
            Temperature: StampedEncoder("vce", 2).encode(stamp, 1200.0, 0.0)}
    return [(t, kind, data[kind]) for t, kind in SENSED_INPUTS.items()] + [
        ("/clock", Clock, encode_clock(1, 0))]


def echo(ctx, kind, executor):
    """The far end of a floor: ``ping`` back on ``pong`` plus one, or a bare controller.

    The bare controller answers every two sensed inputs with ``cmd/fuel_flow`` and the
    ack, as ``vce_speed_controller`` does (raw in, serialized out), without a control law.
    """
    node = Node("bench_echo", context=ctx)
    if kind == "ping":
        pub = node.create_publisher(UInt64, "pong", 10)
        node.create_subscription(UInt64, "ping",
                                 lambda m: pub.publish(UInt64(data=m.data + 1)), 10)
    else:
        cmd = node.create_publisher(Float64, "cmd/fuel_flow", QOS, event_callbacks=QUIET_PUB)
        ack = node.create_publisher(UInt64MultiArray, ACK_TOPIC, QOS, event_callbacks=QUIET_PUB)
        seen = [0]

        def on_input(_data):
            seen[0] += 1
            if seen[0] % len(SENSED_INPUTS) == 0:
                cmd.publish(encode_float64(1.3))
                ack.publish(encode_ack(seen[0], 1))

        for topic, msg_type in SENSED_INPUTS.items():
            node.create_subscription(msg_type, topic, on_input, QOS, event_callbacks=QUIET_SUB,
                                     raw=True)
    exe = make_executor(executor, ctx)
    exe.add_node(node)
    while ctx.ok():
        exe.spin_once(timeout_sec=0.25)


def floor_us(ctx, tmp, domain, kind, executor):
    """Median over three series of the round trip of a floor (``FLOORS``) between processes, us.

    Both ends spin the named executor.
    """
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    log = open(tmp / f"echo_{kind}_{executor}.log", "w")
    proc = subprocess.Popen([sys.executable, __file__, "--echo", kind, "--executor", executor,
                             "--domain", str(domain)],
                            stdout=log, stderr=subprocess.STDOUT, env=env)
    node = Node("bench_ping", context=ctx)
    exe = make_executor(executor, ctx)
    exe.add_node(node)
    got = []
    if kind == "ping":
        outs = [(node.create_publisher(UInt64, "ping", 10), None)]
        replies = [(UInt64, "pong")]
    else:
        outs = [(node.create_publisher(msg_type, topic, QOS, event_callbacks=QUIET_PUB), data)
                for topic, msg_type, data in exchange_inputs()]
        replies = [(Float64, "cmd/fuel_flow"), (UInt64MultiArray, ACK_TOPIC)]
    for msg_type, topic in replies:
        node.create_subscription(msg_type, topic, got.append, QOS, event_callbacks=QUIET_SUB,
                                 raw=kind == "exchange")
    try:
        end = time.monotonic() + START_TIMEOUT_S
        while not (all(p.get_subscription_count() for p, _ in outs[:len(SENSED_INPUTS)])
                   and all(node.count_publishers(t) for _, t in replies)):
            exe.spin_once(timeout_sec=0.1)
            if time.monotonic() > end:
                raise RuntimeError(f"the echo process did not start; see {tmp}")
        exe.spin_once(timeout_sec=1.0)
        series = []
        for _ in range(3):
            t0 = None
            for k in range(200 + PING_COUNT):
                if k == 200:
                    t0 = time.perf_counter()
                n = len(got) + len(replies)
                for pub, data in outs:
                    pub.publish(UInt64(data=k) if data is None else data)
                while len(got) < n:
                    exe.spin_once(timeout_sec=1.0)
            series.append((time.perf_counter() - t0) / PING_COUNT * 1e6)
    finally:
        node.destroy_node()
        stop_child(proc)
        log.close()
    return statistics.median(series)


def one_run(ctx, opts, tmp, label):
    """Start plant and controller, measure over the window, stop both; return the figures."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(opts.domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    record = tmp / f"{label}.mcap"
    plant_args = [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args",
                  "-p", "clock:=sim", "-p", "sync:=lockstep", "-p", f"step:={opts.step}",
                  "-p", f"publish_rate:={opts.rate}", "-p", "initial_fuel_flow:=1.3365",
                  "-p", f"executor:={opts.executor}",
                  *(["-p", f"record:={record}"] if opts.record else []),
                  "-p", f"published_stations:={json.dumps(opts.stations.split(','))}"]
    ctl_args = [sys.executable, "-m", "vce_ros.nodes.speed_controller", "--ros-args",
                "-p", "sync:=lockstep", "-p", "nl_demand_rpm:=8000.0",
                "-p", f"executor:={opts.executor}"]
    logs = [open(tmp / f"{label}_{n}.log", "w") for n in ("plant", "controller")]
    procs = [subprocess.Popen(a, stdout=log, stderr=subprocess.STDOUT, env=env)
             for a, log in zip((plant_args, ctl_args), logs)]
    watch = ModelTimeWatch(ctx, opts.watch)
    watch.pids = [p.pid for p in procs]
    try:
        if not watch.spin_until(lambda: watch.latest[0] > 0.5, START_TIMEOUT_S):
            raise RuntimeError(f"{label}: the loop did not start; see {tmp}")
        m0, t0, c0 = watch.latest
        watch.spin_until(lambda: False, opts.seconds)
        m1, t1, c1 = watch.latest
    finally:
        watch.close()
        for p in reversed(procs):
            stop_child(p)
        for log in logs:
            log.close()
    exchanges = (m1 - m0) * opts.rate
    plant_us, ctl_us = (1e6 * (b - a) / exchanges for a, b in zip(c0, c1))
    return {"run": label, "real_time_factor": (m1 - m0) / (t1 - t0), "model_s": m1 - m0,
            "plant_cpu_us_per_exchange": plant_us, "controller_cpu_us_per_exchange": ctl_us,
            "wall_s": t1 - t0, "exchanges_per_s": (m1 - m0) * opts.rate / (t1 - t0),
            "mcap_bytes": record.stat().st_size if record.exists() else None}


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3, help="repeated runs (median)")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall window per run")
    parser.add_argument("--step", type=float, default=0.001, help="model step, s")
    parser.add_argument("--rate", type=float, default=100.0, help="exchanges per model s")
    parser.add_argument("--no-record", dest="record", action="store_false",
                        help="the plant records no run file")
    parser.add_argument("--stations", default=",".join(DEFAULT_STATIONS),
                        help="published stations of the plant (comma-separated labels)")
    parser.add_argument("--floor", action="store_true",
                        help="also time a bare rclpy ping-pong between two processes")
    parser.add_argument("--executor", choices=EXECUTORS, default="events",
                        help="the executor of plant and controller")
    parser.add_argument("--watch", choices=("diagnostics", "clock"), default="diagnostics",
                        help="the topic the model time is read from")
    parser.add_argument("--domain", type=int, default=DOMAIN_ID, help="ROS_DOMAIN_ID")
    parser.add_argument("--echo", choices=("ping", "exchange"), help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true")
    opts = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=opts.domain)
    if opts.echo:
        try:
            echo(ctx, opts.echo, opts.executor)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return 0
    tmp = Path(tempfile.mkdtemp(prefix="bench_lockstep_"))
    try:
        runs = [one_run(ctx, opts, tmp, f"run{i}") for i in range(opts.runs)]
        floors = {key: floor_us(ctx, tmp, opts.domain, kind, executor)
                  for (kind, executor), key in FLOORS.items()} if opts.floor else {}
    finally:
        rclpy.try_shutdown(context=ctx)
        for f in tmp.glob("*.mcap"):
            f.unlink()
    out = {"step_s": opts.step, "rate_hz": opts.rate, "record": opts.record,
           "executor": opts.executor, "watch": opts.watch,
           "stations": opts.stations,
           "real_time_factor_median": statistics.median(r["real_time_factor"] for r in runs),
           "exchanges_per_s_median": statistics.median(r["exchanges_per_s"] for r in runs),
           **{f"{k}_median": statistics.median(r[k] for r in runs) for k in CPU_KEYS},
           "load_average": os.getloadavg(),
           **{key: floors.get(key) for key in FLOORS.values()}, "runs": runs}
    if opts.json:
        print(json.dumps(out, indent=1))
    else:
        each = ", ".join(f"{r['real_time_factor']:.1f}" for r in runs)
        print(f"lockstep plant + vce_speed_controller, step {opts.step:g} s, {opts.rate:g} Hz: "
              f"real-time factor median {out['real_time_factor_median']:.1f} "
              f"({each}), {out['exchanges_per_s_median']:.0f} exchanges/s; CPU a exchange: "
              f"plant {out['plant_cpu_us_per_exchange_median']:.0f} us, controller "
              f"{out['controller_cpu_us_per_exchange_median']:.0f} us; load "
              + " ".join(f"{x:.1f}" for x in out["load_average"]))
        for (kind, executor), key in FLOORS.items() if floors else ():
            what = "ping-pong round trip" if kind == "ping" else "bare lockstep exchange"
            print(f"{what}, {executor} executors: {floors[key]:.0f} us (at most "
                  f"{1e6 / floors[key] / opts.rate:.1f} x real time at {opts.rate:g} Hz)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
