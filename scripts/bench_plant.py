#!/usr/bin/env python3
"""Benchmark the live plant ``vce_plant`` as a separate process over DDS.

Two runs:
  wall: clock wall, 1 ms step, 100 Hz publishing, recording to MCAP, for --seconds;
  sim:  clock sim, real_time_factor 0 (as fast as possible), for --sim-seconds.
Reported (JSON on stdout with --json): real-time factor measured from outside (model time
advance of the published stamps / wall time of reception over the window after start-up),
the plant's own overrun counters from /diagnostics (null at real_time_factor 0, which has
no schedule), CPU % of one core of the plant process
(utime+stime from /proc/<pid>/stat over the window), and the MCAP size.

    .venv/bin/python scripts/bench_plant.py --seconds 60 --json
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

DOMAIN_ID = 63
TICKS = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    """CPU time (utime + stime) of a process, seconds."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


class Watch:
    """Subscriber of the plant's low-speed rotor topic and /diagnostics."""

    def __init__(self, ctx, ns):
        self.node = Node("bench_plant", context=ctx)
        self.exe = SingleThreadedExecutor(context=ctx)
        self.exe.add_node(self.node)
        self.samples = []  # (receive monotonic s, stamp s)
        self.diag = None
        self.node.create_subscription(JointState, f"{ns}/rotor/low_speed", self._speed, 100)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, 10)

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


def run(ctx, label, params, seconds, warmup_s, tmp, solver):
    """Start one plant, measure over a window after warm-up, stop it; return the figures."""
    record = tmp / f"{label}.mcap"
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    args = [sys.executable, "-m", "vce_ros.plant.node", "--ros-args",
            "-p", f"solver:={solver}", "-p", f"record:={record}"]
    for p in params:
        args += ["-p", p]
    log = open(tmp / f"{label}.log", "w")
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env)
    watch = Watch(ctx, "/vce")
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
        "plant_exit_code": proc.returncode,
    }


def _count(diag, key):
    """A scheduler count of /diagnostics; None at real_time_factor 0 (no schedule: n/a)."""
    return None if diag[key].startswith("n/a") else int(diag[key])


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="wall-clock run window")
    parser.add_argument("--sim-seconds", type=float, default=5.0, help="as-fast-as-possible run")
    parser.add_argument("--solver", default="improved")
    parser.add_argument("--step", type=float, default=None)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--keep", action="store_true", help="keep the MCAP files")
    opts = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    step = opts.step or (0.025 if opts.solver == "nr" else 0.001)
    tmp = Path(tempfile.mkdtemp(prefix="bench_plant_"))
    results = []
    try:
        results.append(run(ctx, "wall", [f"step:={step}", "publish_rate:=100.0", "clock:=wall"],
                           opts.seconds, 2.0, tmp, opts.solver))
        if opts.sim_seconds > 0:
            results.append(run(ctx, "sim_max", [f"step:={step}", "publish_rate:=100.0",
                                                "clock:=sim", "real_time_factor:=0.0"],
                               opts.sim_seconds, 1.0, tmp, opts.solver))
    finally:
        rclpy.try_shutdown(context=ctx)
        if not opts.keep:
            for f in tmp.glob("*.mcap"):
                f.unlink()
    if opts.json:
        print(json.dumps({"results": results, "dir": str(tmp)}, indent=1))
    else:
        for r in results:
            overruns = ("n/a (no schedule)" if r["overruns_total"] is None else
                        f"{r['overruns_in_window']} in window / {r['overruns_total']} total "
                        f"({r['startup_overruns']} start-up)")
            print(f"{r['run']:8s} {r['solver']} rtf {r['real_time_factor']:.4f} "
                  f"(plant {r['real_time_factor_plant']:.4f}) overruns {overruns}"
                  f"  cpu {r['cpu_pct_one_core']:.1f} %  mcap {r['mcap_bytes']} B "
                  f"(~{r['mcap_mb_per_60s']:.1f} MB/60 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
