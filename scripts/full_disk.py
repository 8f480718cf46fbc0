#!/usr/bin/env python3
"""A wall-clock plant recording onto a full disk: real-time factor, what the file keeps.

    sudo .venv/bin/python scripts/full_disk.py [--size 1m] [--seconds 20] [--repeats 3]

Mounts a tmpfs of ``--size`` (root only: the one way to get ENOSPC here) and runs
``vce_plant`` (improved, 1 ms, 100 Hz, wall clock, recording onto it) through
``bench_plant.run``; the disk fills within the first seconds. Reports per run and as medians:
the real-time factor measured from outside over the window, the overruns in it, the
plant's exit code,
messages the plant says it kept, what ``mcap``'s reader and ``rosbags`` read from the file,
and the log time from the last message to the plant's "recording stopped" (what was lost
beyond the messages not written after the error).
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import rclpy
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_plant import run  # noqa: E402 (the script folder is put on the path first)

KEPT = re.compile(r"run recorded to .* \((\d+) messages\); recording stopped early: (.*?), "
                  r"(\d+) messages not written")
STOPPED = re.compile(r"recording stopped at model time ([0-9.]+) s")


def one_run(ctx, label, folder, disk, seconds, domain):
    """One plant, its log in ``folder`` and its run file on the full ``disk``; its figures."""
    record = disk / f"{label}.mcap"
    figures = run(ctx, label, ["clock:=wall", "publish_rate:=100.0", f"record:={record}"],
                  seconds, 2.0, folder, "improved", domain)
    log = (folder / f"{label}.log").read_text()
    kept = KEPT.search(log)
    with open(record, "rb") as f:
        read_mcap = [m.log_time for _, _, m in make_reader(f).iter_messages()]
    with AnyReader([record]) as reader:
        read_rosbags = sum(1 for _ in reader.messages())
    stopped = STOPPED.search(log)
    return {"run": label, "real_time_factor": figures["real_time_factor"],
            "overruns_in_window": figures["overruns_in_window"],
            "plant_exit_code": figures["plant_exit_code"],
            "kept_says": int(kept.group(1)) if kept else None,
            "error": kept.group(2) if kept else None,
            "not_written": int(kept.group(3)) if kept else None,
            "mcap_reads": len(read_mcap), "rosbags_reads": read_rosbags,
            "stopped_at_model_s": float(stopped.group(1)) if stopped else None,
            "last_message_s": (max(read_mcap) - min(read_mcap)) * 1e-9 if read_mcap else None,
            "file_bytes": record.stat().st_size}


def main():
    """Command line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", default="1m", help="tmpfs size (mount -o size=...)")
    parser.add_argument("--seconds", type=float, default=20.0, help="measured window, s")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--domain", type=int, default=64, help="ROS_DOMAIN_ID")
    opts = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="full_disk_"))
    disk = folder / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={opts.size}", "tmpfs",
                              str(disk)], capture_output=True, text=True)
    if mounted.returncode != 0:
        print(f"full_disk: cannot mount a tmpfs (root only): {mounted.stderr.strip()}",
              file=sys.stderr)
        return 2
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=opts.domain)
    try:
        runs = []
        for i in range(opts.repeats):
            runs.append(one_run(ctx, f"full_{i}", folder, disk, opts.seconds, opts.domain))
            for f in disk.glob("*"):
                f.unlink()
    finally:
        rclpy.try_shutdown(context=ctx)
        subprocess.run(["umount", str(disk)], check=False)
    medians = {k: statistics.median(r[k] for r in runs)
               for k in ("real_time_factor", "overruns_in_window")}
    print(json.dumps({"size": opts.size, "logs": str(folder), "runs": runs,
                      "medians": medians}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
