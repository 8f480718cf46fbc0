#!/usr/bin/env python3
"""Model time a recording plant loses to SIGKILL (a script, not a timed test).

Starts ``vce_plant`` (wall clock, improved model, 1 ms step, 100 Hz, recording) as its own
process, listens to its thrust over DDS, kills it with SIGKILL after a few seconds, then
reads the killed file as it is with ``rosbags``' AnyReader and ``mcap``'s make_reader. The
loss is the last thrust stamp received before the kill minus the last one in the file.
Prints one JSON object: per trial the loss (s) and the messages each reader got, and the
largest loss.

    python scripts/sigkill.py [--trials 5] [--domain 171]
"""
import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader

from vce_ros.nodes.parameters import DEFAULT_NAMESPACE as NS

TOPIC = f"{NS}/thrust"


def stamp_ns(stamp):
    """A header stamp in ns."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def last_recorded_ns(path):
    """(last thrust stamp in the file by AnyReader ns, its thrust messages, mcap messages)."""
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        stamps = [stamp_ns(reader.deserialize(raw, c.msgtype).header.stamp)
                  for c, _, raw in reader.messages(connections=conns)]
    with open(path, "rb") as f:
        total = sum(1 for _ in make_reader(f).iter_messages())
    return max(stamps), len(stamps), total


def trial(executor, last, run_s, folder):
    """One plant started, recorded for run_s of wall time, killed and read back."""
    record = pathlib.Path(folder) / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args", "-p",
                             f"record:={record}"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    end = time.monotonic() + run_s
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
    seen = last[0]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    got, thrust, total = last_recorded_ns(record)
    return {"lost_s": (seen - got) * 1e-9, "rosbags_thrust_messages": thrust,
            "mcap_messages": total}


def main():
    """Run the trials and print the report."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=5, help="plants killed")
    ap.add_argument("--domain", type=int, default=171, help="ROS_DOMAIN_ID of the run")
    args = ap.parse_args()
    os.environ.update(ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    rclpy.init()
    node = rclpy.create_node("sigkill_probe")
    last = [0]
    node.create_subscription(WrenchStamped, TOPIC,
                             lambda m: last.__setitem__(0, stamp_ns(m.header.stamp)), 10)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    trials = []
    for k in range(args.trials):
        with tempfile.TemporaryDirectory() as folder:
            trials.append(trial(executor, last, 8.0 + 1.37 * k, folder))  # kills at any phase
    node.destroy_node()
    rclpy.shutdown()
    print(json.dumps({"trials": trials, "max_lost_s": max(t["lost_s"] for t in trials)},
                     indent=1))


if __name__ == "__main__":
    main()
