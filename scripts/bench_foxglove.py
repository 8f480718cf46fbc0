#!/usr/bin/env python3
"""Benchmark the Foxglove live view: messages a client gets, and the plant's CPU cost.

Each repeat runs the plant (clock sim, real_time_factor 1.0, publish_rate 100 Hz) twice for
``--seconds`` of measuring window after ``--warmup`` s: alone, then with ``vce_live_view``
and a Foxglove WebSocket client (``test/foxglove_client.py``) subscribed to every channel
(``--layout-only``: the topics of the packaged layout). Reported (JSON on stdout):

- ``received_share``: the client's messages of the stamped topics at the sample rate (all
  but ``/diagnostics``) whose header stamps fall in the window's model time (the server's
  time messages at its ends), over what the plant publishes there (100 per second a topic);
  ``worst_topic_share`` the lowest of one topic;
- ``plant_cpu_pct``: CPU % of one core of the plant process (utime+stime of
  /proc/<pid>/stat over the window), alone and with the view, and their difference;
  ``view_cpu_pct`` the live view's;
- the medians over ``--repeats`` runs.

    .venv/bin/python scripts/bench_foxglove.py --seconds 60 --repeats 3
"""
from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from bench_plant import cpu_s, stop_child  # noqa: E402 (scripts/, beside this one)
from foxglove_client import FoxgloveClient  # noqa: E402

DOMAIN_ID = 113
RATE_HZ = 100.0
PLANT = ["-m", "vce_ros.nodes.plant_node", "--ros-args", "-p", "clock:=sim",
         "-p", "real_time_factor:=1.0", "-p", f"publish_rate:={RATE_HZ}"]
VIEW = ["-m", "vce_ros.nodes.live_view", "--ros-args"]


def _start(args, log):
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN_ID),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen([sys.executable, *args], stdout=log, stderr=subprocess.STDOUT,
                            env=env)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _layout_topics():
    from vce_ros.runs.live_layout import layout_json

    text = layout_json()
    return lambda topic: f'"{topic}.' in text or f'"{topic}"' in text


def alone(tmp, seconds, warmup):
    """CPU % of one core of a plant nobody listens to, over the window."""
    with open(tmp / "alone.log", "w") as log:
        plant = _start(PLANT, log)
        try:
            time.sleep(warmup)
            c0, t0 = cpu_s(plant.pid), time.monotonic()
            time.sleep(seconds)
            return 100.0 * (cpu_s(plant.pid) - c0) / (time.monotonic() - t0)
        finally:
            stop_child(plant)


def viewed(tmp, seconds, warmup, layout_only):
    """The plant with the live view and a client: shares received and the CPU figures."""
    port = _free_port()
    with open(tmp / "plant.log", "w") as plog, open(tmp / "view.log", "w") as vlog:
        plant = _start(PLANT, plog)
        view = _start(VIEW + ["-p", f"port:={port}"], vlog)
        client = None
        try:
            client = FoxgloveClient(port)
            client.wait(lambda: "/vce/thrust" in client.channels and len(client.channels) > 40,
                        60.0, "the plant's channels")
            client.pump(2.0)  # the rest of the advertisements
            wanted = _layout_topics() if layout_only else (lambda topic: True)
            stamped = [t for t, c in client.channels.items()  # at the sample rate
                       if wanted(t) and _stamped(c["schema"]) and t != "/diagnostics"]
            client.subscribe([t for t in client.channels if wanted(t)])
            client.pump(warmup)
            c0, v0, t0 = cpu_s(plant.pid), cpu_s(view.pid), time.monotonic()
            model0 = client.times[-1]
            client.pump(seconds)
            c1, v1, t1 = cpu_s(plant.pid), cpu_s(view.pid), time.monotonic()
            model1 = client.times[-1]
            client.pump(1.0)
        finally:
            if client is not None:
                client.close()
            stop_child(view)
            stop_child(plant)
    return _shares(client, stamped, model0, model1) | {
        "plant_cpu_pct": 100.0 * (c1 - c0) / (t1 - t0),
        "view_cpu_pct": 100.0 * (v1 - v0) / (t1 - t0), "topics": len(stamped)}


def _stamped(schema):
    """True when a ros2msg schema's first field is its header."""
    fields = [line for line in schema.split("\n") if line.strip() and not line.startswith("#")]
    return fields[0].split()[:2] == ["std_msgs/Header", "header"]


def _shares(client, topics, start_ns, end_ns):
    """Received share of the stamped topics over the model-time window [start, end)."""
    expected = round((end_ns - start_ns) * 1e-9 * RATE_HZ)
    counts = {t: len({ts for ts, _ in client.messages.get(t, []) if start_ns <= ts < end_ns})
              for t in topics}
    return {"window_model_s": (end_ns - start_ns) * 1e-9,
            "received_share": sum(counts.values()) / (expected * len(topics)),
            "worst_topic_share": min(counts.values()) / expected}


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="measuring window, s")
    parser.add_argument("--warmup", type=float, default=5.0, help="s before the window")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--layout-only", action="store_true",
                        help="subscribe the packaged layout's topics only")
    args = parser.parse_args()
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            base = alone(Path(tmp), args.seconds, args.warmup)
            run = viewed(Path(tmp), args.seconds, args.warmup, args.layout_only)
            run |= {"plant_alone_cpu_pct": base,
                    "plant_cpu_increase_pct": run["plant_cpu_pct"] - base}
            print(json.dumps(run), file=sys.stderr, flush=True)
            runs.append(run)
    keys = [k for k in runs[0] if isinstance(runs[0][k], float)]
    print(json.dumps({"runs": runs, "medians": {k: statistics.median(r[k] for r in runs)
                                                 for k in keys},
                      "seconds": args.seconds, "layout_only": args.layout_only}, indent=2))


if __name__ == "__main__":
    main()
