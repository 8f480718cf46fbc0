#!/usr/bin/env python3
"""Long runs of the live plant with random commands (a script, not a timed test).

Starts ``vce_plant`` (improved model, 1 ms step, 100 Hz, recording) as its own process and
drives it from this one over DDS with random valid commands, each command drawn as the low
end, the high end or a uniform value of its accepted range (so every extreme comes up), the
mode at random, held for a random 0.5..5 s of model time. Two kinds of run:

- ``--model-hours H``: clock sim at ``real_time_factor: 0`` until H hours of model time;
- ``--wall-minutes M``: clock wall (model time follows the wall clock) for M minutes.

It reports, as one JSON object: model and wall time; frozen intervals (wall seconds in
which /clock or the output stamps did not advance while the plant ran); non-finite values
on the outputs it listens to (rotor speeds, thrust, SFC, fuel and air flow, Tt4); the
plant's resident memory (VmRSS) at the start and end and its growth per hour of wall time
(least squares over the samples after a 2-minute warm-up); the plant's own counts from its
last /diagnostics (capped ticks, slipped steps, failure episodes, re-trims); and the
commands sent. Ctrl-C or SIGTERM ends the run early with the report of what ran (and says
so: ``interrupted``). Run files are split every ``--split-s`` of log time and all but the newest
two parts deleted as the run goes, so a long run does not fill the disk.

    python scripts/soak.py --model-hours 1 --out out/soak
    python scripts/soak.py --wall-minutes 5 --out out/wall5
"""
from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import random
import signal
import subprocess
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rosgraph_msgs.msg import Clock

from vce_ros.engine.definition import load_engine
from vce_ros.engine.solvers.steady import command_limits
from vce_ros.engine.vocabulary import MODES
from vce_ros.nodes.parameters import DEFAULT_NAMESPACE as NS
from vce_ros.runs.outputs import (COMMAND_TYPES, DIAGNOSTICS_TOPIC, command_messages,
                                   output_topics)

QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
# output topic -> the value checked for finiteness (the plant's message types)
OUTPUTS = {"rotor/low_speed": lambda m: m.velocity[0],
           "rotor/high_speed": lambda m: m.velocity[0],
           "thrust": lambda m: m.wrench.force.x,
           "sfc": lambda m: m.vector.x,
           "fuel_flow": lambda m: m.vector.x,
           "air_flow": lambda m: m.vector.x,
           "stations/s4/total_temperature": lambda m: m.temperature}
DIAG_KEYS = ("model_time_s", "model_steps", "ticks", "overruns", "late_ticks", "capped_ticks",
             "slipped_steps", "failure_episodes", "failed_chunks", "retrims", "recovery_state",
             "last_failure_cause", "last_failure_commands", "last_recovery")
WARMUP_S = 120.0


def rss_kb(pid: int) -> int:
    """Resident memory of a process, kB (VmRSS of /proc/PID/status)."""
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for pid {pid}")


def growth_per_hour(samples):
    """Least-squares slope of (wall s, kB) samples in kB per hour (nan with < 2 samples)."""
    if len(samples) < 2:
        return math.nan
    n = len(samples)
    mt = sum(t for t, _ in samples) / n
    mk = sum(k for _, k in samples) / n
    den = sum((t - mt) ** 2 for t, _ in samples)
    return 3600.0 * sum((t - mt) * (k - mk) for t, k in samples) / den if den else math.nan


class Driver:
    """This process's node: random commands out, clock, outputs and diagnostics in."""

    def __init__(self, domain_id: int, limits, seed: int):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node("soak_driver", context=self.ctx)
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)
        self.limits, self.rng = limits, random.Random(seed)
        self.pubs = {f"cmd/{c}": self.node.create_publisher(t, f"{NS}/cmd/{c}", QOS)
                     for c, t in COMMAND_TYPES.items()}
        self.clock_s, self.stamp_s, self.diag = -1.0, -1.0, {}
        self.non_finite: dict[str, int] = {}
        self.received = 0
        self.sent = {"commands": 0, "low": 0, "high": 0, "inside": 0}
        self.node.create_subscription(Clock, "/clock", self._on_clock, QOS)
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diag, QOS)
        types = output_topics()
        for topic, get in OUTPUTS.items():
            self.node.create_subscription(types[topic], f"{NS}/{topic}",
                                          lambda m, t=topic, g=get: self._on_output(t, m, g),
                                          QOS)

    def _on_clock(self, msg):
        self.clock_s = msg.clock.sec + 1e-9 * msg.clock.nanosec

    def _on_diag(self, msg):
        for status in msg.status:
            self.diag.update({kv.key: kv.value for kv in status.values if kv.key in DIAG_KEYS})

    def _on_output(self, topic, msg, get):
        self.received += 1
        if topic == "rotor/low_speed":
            self.stamp_s = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if not math.isfinite(get(msg)):
            self.non_finite[topic] = self.non_finite.get(topic, 0) + 1

    def send_random(self):
        """One random command set: each value low end, high end or inside; a random mode."""
        commands = {}
        for cmd, (lo, hi, _) in self.limits.items():
            kind = self.rng.choice(("low", "high", "inside"))
            commands[cmd] = {"low": lo, "high": hi, "inside": self.rng.uniform(lo, hi)}[kind]
            self.sent[kind] += 1
        commands["mode"] = self.rng.choice(tuple(MODES))
        for topic, msg in command_messages(commands):
            self.pubs[topic].publish(msg)
        self.sent["commands"] += 1

    def close(self):
        """Destroy the node and its context."""
        self.node.destroy_node()
        self.exe.shutdown()
        rclpy.try_shutdown(context=self.ctx)


def start_plant(args, out: pathlib.Path, domain_id: int):
    """``vce_plant`` as its own process, log to out/plant.log."""
    params = ["solver:=improved", "step:=0.001", "publish_rate:=100.0",
              f"record:={out / 'soak.mcap'}", "record_existing:=overwrite",  # a rerun: anew
              f"record_max_duration_s:={args.split_s}"]
    params += (["clock:=sim", "real_time_factor:=0.0"] if args.model_hours else ["clock:=wall"])
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    log = open(out / "plant.log", "w")
    cmd = [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args"]
    cmd += [x for p in params for x in ("-p", p)]
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)


def prune_parts(out: pathlib.Path, keep: int = 2):
    """Delete all but the newest ``keep`` split parts of the run file; how many went."""
    parts = sorted(out.glob("soak*.mcap"), key=lambda p: p.stat().st_mtime)
    for p in parts[:-keep]:
        p.unlink()
    return max(0, len(parts) - keep)


def run(args) -> dict:
    """The soak; returns the report."""
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    limits = command_limits(load_engine())
    plant = start_plant(args, out, args.domain)
    drv = Driver(args.domain, limits, args.seed)
    rep = {"kind": "model_hours" if args.model_hours else "wall_minutes"}
    try:
        end = time.monotonic() + 120
        while drv.clock_s < 0 and drv.stamp_s < 0 and time.monotonic() < end:
            drv.exe.spin_once(timeout_sec=0.05)
            if plant.poll() is not None:
                raise SystemExit(f"vce_plant exited: {(out / 'plant.log').read_text()[-2000:]}")
        rep.update(soak_loop(args, plant, drv, out))
    finally:
        if plant.poll() is None:
            plant.send_signal(signal.SIGINT)
            plant.wait(timeout=60)
        drv.close()
    log = (out / "plant.log").read_text()
    rep["plant_exit_code"] = plant.returncode
    rep["tracebacks"] = log.count("Traceback")
    rep["error_lines"] = log.count("[ERROR]")
    return rep


def soak_loop(args, plant, drv, out) -> dict:
    """Drive until the model-time or wall-time target; measure as it goes."""
    t0 = time.monotonic()
    wall_end = t0 + 60.0 * args.wall_minutes if args.wall_minutes else math.inf
    model_end = 3600.0 * args.model_hours if args.model_hours else math.inf
    rss = [(0.0, rss_kb(plant.pid))]
    frozen, stalled, last_time, last_move = 0, False, -1.0, t0
    next_cmd, next_rss, next_prune = -math.inf, t0 + 10.0, t0 + 30.0
    pruned, interrupted = 0, False
    while True:
        try:
            drv.exe.spin_once(timeout_sec=0.01)
        except KeyboardInterrupt:  # Ctrl-C or SIGTERM: report what ran
            interrupted = True
            break
        now = time.monotonic()
        model = max(drv.clock_s, drv.stamp_s)  # /clock (sim) or the output stamps (wall)
        if plant.poll() is not None or now >= wall_end or drv.clock_s >= model_end:
            break
        if model > last_time:
            last_time, last_move, stalled = model, now, False
        elif not stalled and now - last_move > 1.0:
            frozen, stalled = frozen + 1, True
        if model >= next_cmd:
            drv.send_random()
            next_cmd = model + drv.rng.uniform(0.5, 5.0)
        if now >= next_rss:
            rss.append((now - t0, rss_kb(plant.pid)))
            next_rss = now + 10.0
        if now >= next_prune:
            pruned += prune_parts(out)
            next_prune = now + 30.0
    wall = time.monotonic() - t0
    late = [(t, k) for t, k in rss if t >= WARMUP_S]
    return {"wall_s": round(wall, 1), "model_s": drv.diag.get("model_time_s"),
            "interrupted": interrupted,
            "frozen_intervals": frozen, "non_finite_outputs": drv.non_finite,
            "output_messages_checked": drv.received,
            "rss_kb_start": rss[0][1], "rss_kb_end": rss[-1][1],
            "rss_growth_kb_per_wall_hour": round(growth_per_hour(late), 1),
            "rss_samples": len(rss), "run_file_parts_deleted": pruned,
            "commands": drv.sent, "plant_diagnostics": drv.diag}


def main(argv=None):
    """Parse the arguments, run, print the report as JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    kind = ap.add_mutually_exclusive_group(required=True)
    kind.add_argument("--model-hours", type=float, help="hours of model time at rtf 0")
    kind.add_argument("--wall-minutes", type=float, help="minutes of wall time, clock wall")
    ap.add_argument("--out", default="out/soak", help="folder for the run file and the log")
    ap.add_argument("--split-s", type=float, default=600.0, help="run-file part length, s")
    ap.add_argument("--domain", type=int, default=150, help="ROS_DOMAIN_ID of the run")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random commands")
    args = ap.parse_args(argv)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    print(json.dumps(run(args), indent=1))


if __name__ == "__main__":
    main()
