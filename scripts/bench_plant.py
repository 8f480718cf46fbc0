#!/usr/bin/env python3
"""Benchmark the live plant ``vce_plant`` as a separate process over DDS.

Two runs:
  wall: clock wall, 1 ms step, 100 Hz publishing, recording to MCAP, for --seconds;
  sim:  clock sim, real_time_factor 0 (as fast as possible), for --sim-seconds.
Reported (JSON on stdout with --json): real-time factor measured from outside (model time
advance of the published stamps / wall time of reception over the window after start-up),
the plant's own overrun counters from /diagnostics (null at real_time_factor 0, which has
no schedule), CPU % of one core of the plant process
(utime+stime from /proc/<pid>/stat over the window), and the MCAP size. The plant runs with
its defaults (actuators and sensors modelled: all actuator and sensed topics) plus ``-p``
parameters; ``--repeats N`` runs each N times and adds the medians. The plant puts only the
topics somebody subscribes on DDS (all go into its run file): ``--listen-all`` subscribes
every output, actuator and sensed topic of the default stations as well (raw, no
deserialisation here), so that the plant publishes them all; ``--listen-qos sensor_data``
makes those subscriptions best effort.

    .venv/bin/python scripts/bench_plant.py --seconds 60 --json
    .venv/bin/python scripts/bench_plant.py --seconds 30 --sim-seconds 0 --repeats 3 \
        -p 'published_stations:=[...every label...]'
    .venv/bin/python scripts/bench_plant.py --seconds 30 --sim-seconds 0 --repeats 3 --listen-all
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState

from vce_ros.runs.outputs import device_topics, output_topics

DOMAIN_ID = 63
TICKS = os.sysconf("SC_CLK_TCK")
# QoS of the --listen-all subscriptions: a reliable keep-last 100, or rclpy's sensor-data
# profile (best effort), which REP-2003 asks of sensor-data subscribers
LISTEN_QOS = {"reliable": 100, "sensor_data": qos_profile_sensor_data}


def cpu_s(pid):
    """CPU time (utime + stime) of a process, seconds."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


class Watch:
    """Subscriber of the plant's low-speed rotor topic and /diagnostics."""

    def __init__(self, ctx, ns, listen_all=False, listen_qos="reliable"):
        self.node = Node("bench_plant", context=ctx)
        self.exe = SingleThreadedExecutor(context=ctx)
        self.exe.add_node(self.node)
        self.samples = []  # (receive monotonic s, stamp s)
        self.diag = None
        self.node.create_subscription(JointState, f"{ns}/rotor/low_speed", self._speed, 100)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)
        self.received = 0  # messages of the other topics (listen_all)
        others = dict(output_topics(), **device_topics()) if listen_all else {}
        others.pop("rotor/low_speed", None)
        for topic, msg_type in others.items():
            self.node.create_subscription(msg_type, f"{ns}/{topic}", self._count,
                                          LISTEN_QOS[listen_qos], raw=True)

    def _count(self, _raw):
        self.received += 1

    def _speed(self, msg):
        self.samples.append((time.monotonic(),
                             msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9))

    def _diag(self, msg):
        self.diag = {kv.key: kv.value for s in msg.status for kv in s.values}

    def spin(self, seconds):
        """Spin for a number of seconds."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.05)


def stop_child(proc):
    """SIGINT a child (a recording plant finishes its file), SIGKILL it after 20 s."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run(ctx, label, params, seconds, warmup_s, tmp, solver, domain=DOMAIN_ID,
        listen_all=False, listen_qos="reliable"):
    """Start one plant, measure over a window after warm-up, stop it; return the figures."""
    record = tmp / f"{label}.mcap"
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    args = [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args",
            "-p", f"solver:={solver}", "-p", f"record:={record}"]
    for p in params:
        args += ["-p", p]
    log = open(tmp / f"{label}.log", "w")
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env)
    watch = Watch(ctx, "/vce", listen_all, listen_qos)
    try:
        end = time.monotonic() + 60
        while watch.diag is None and time.monotonic() < end and proc.poll() is None:
            watch.spin(0.2)
        if watch.diag is None:
            raise RuntimeError(f"{label}: plant did not start; see {tmp / (label + '.log')}")
        watch.spin(warmup_s)
        d0 = dict(watch.diag)
        n0 = len(watch.samples)
        c0, t0 = cpu_s(proc.pid), time.monotonic()
        watch.spin(seconds)
        c1, t1 = cpu_s(proc.pid), time.monotonic()
        watch.spin(1.2)  # one more diagnostics message covering the window
        d1 = dict(watch.diag)
    finally:
        stop_child(proc)
        log.close()
        watch.node.destroy_node()
    window = [s for s in watch.samples[n0:] if s[0] <= t1]
    (r0, m0), (r1, m1) = window[0], window[-1]
    return {
        "run": label, "solver": solver, "params": params, "window_s": round(t1 - t0, 3),
        "real_time_factor": (m1 - m0) / (r1 - r0),
        "real_time_factor_plant": float(d1["real_time_factor_overall"]),
        "overruns_in_window": (None if _count(d1, "overruns") is None
                               else _count(d1, "overruns") - _count(d0, "overruns")),
        "overruns_total": _count(d1, "overruns"),
        "startup_overruns": _count(d1, "startup_overruns"),
        "slipped_steps": _count(d1, "slipped_steps"),
        "cpu_pct_one_core": 100.0 * (c1 - c0) / (t1 - t0),
        "publish_cost_ms": float(d1["publish_cost_ms"]),
        "mcap_bytes": record.stat().st_size if record.exists() else None,
        "mcap_mb_per_60s": (record.stat().st_size / 1e6 * 60.0 / (t1 - t0 + warmup_s + 2))
        if record.exists() else None,
        "plant_exit_code": proc.returncode, "listen_all": listen_all, "listen_qos": listen_qos,
        "other_messages_received": watch.received,
    }


def _count(diag, key):
    """A scheduler count of /diagnostics; None at real_time_factor 0 (no schedule: n/a)."""
    return None if diag[key].startswith("n/a") else int(diag[key])


def _medians(runs):
    """Median real-time factor (outside and plant), CPU % and overruns of several runs."""
    keys = ("real_time_factor", "real_time_factor_plant", "cpu_pct_one_core",
            "overruns_in_window")
    return {k: statistics.median(r[k] for r in runs) if runs[0][k] is not None else None
            for k in keys} | {"runs": len(runs)}


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="wall-clock run window")
    parser.add_argument("--sim-seconds", type=float, default=5.0, help="as-fast-as-possible run")
    parser.add_argument("--solver", default="improved")
    parser.add_argument("--step", type=float, default=None)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--keep", action="store_true", help="keep the MCAP files")
    parser.add_argument("--domain", type=int, default=DOMAIN_ID, help="ROS_DOMAIN_ID")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each kind")
    parser.add_argument("--listen-all", action="store_true",
                        help="subscribe every output topic (the plant then publishes all)")
    parser.add_argument("--listen-qos", choices=tuple(LISTEN_QOS), default="reliable",
                        help="QoS of those subscriptions: reliable (depth 100) or sensor_data "
                        "(best effort, depth 5: REP-2003's profile for sensor subscribers)")
    parser.add_argument("-p", dest="params", action="append", default=[],
                        metavar="NAME:=VALUE", help="a plant parameter (repeat for more)")
    opts = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=opts.domain)
    step = opts.step or (0.025 if opts.solver == "nr" else 0.001)
    tmp = Path(tempfile.mkdtemp(prefix="bench_plant_"))
    kinds = [("wall", ["clock:=wall"], opts.seconds, 2.0)]
    if opts.sim_seconds > 0:
        kinds.append(("sim_max", ["clock:=sim", "real_time_factor:=0.0"], opts.sim_seconds, 1.0))
    results = []
    try:
        for label, params, seconds, warmup_s in kinds:
            for i in range(opts.repeats):
                results.append(run(ctx, f"{label}_{i}" if opts.repeats > 1 else label,
                                   [f"step:={step}", "publish_rate:=100.0", *params,
                                    *opts.params], seconds, warmup_s, tmp, opts.solver,
                                   opts.domain, opts.listen_all, opts.listen_qos))
    finally:
        rclpy.try_shutdown(context=ctx)
        if not opts.keep:
            for f in tmp.glob("*.mcap"):
                f.unlink()
    medians = {label: _medians([r for r in results if r["run"].startswith(label)])
               for label, *_ in kinds} if opts.repeats > 1 else {}
    if opts.json:
        print(json.dumps({"results": results, "medians": medians, "dir": str(tmp),
                          "load_average": os.getloadavg()}, indent=1))
    else:
        for r in results:
            overruns = ("n/a (no schedule)" if r["overruns_total"] is None else
                        f"{r['overruns_in_window']} in window / {r['overruns_total']} total "
                        f"({r['startup_overruns']} start-up)")
            print(f"{r['run']:8s} {r['solver']} rtf {r['real_time_factor']:.4f} "
                  f"(plant {r['real_time_factor_plant']:.4f}) overruns {overruns}"
                  f"  cpu {r['cpu_pct_one_core']:.1f} %  mcap {r['mcap_bytes']} B "
                  f"(~{r['mcap_mb_per_60s']:.1f} MB/60 s)")
        for label, m in medians.items():
            print(f"median of {m['runs']} {label}: rtf {m['real_time_factor']:.4f} (plant "
                  f"{m['real_time_factor_plant']:.4f})  cpu {m['cpu_pct_one_core']:.1f} %")
        print("listening to every topic" if opts.listen_all else "listening to rotor/low_speed "
              "and /diagnostics", "; load", " ".join(f"{x:.1f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
