"""A full disk stops the recording, never the plant, and leaves a file every reader opens.

``vce_plant`` runs as its own process under a file size limit (``RLIMIT_FSIZE``, with
SIGXFSZ ignored: a write past it fails with EFBIG, as one on a full disk fails with ENOSPC).
It must go on to the end of its run (exit 0), say once that the recording stopped, and leave
a run file that ``mcap``'s reader, ``rosbags`` and the project's reader all open, with the
messages its last line says it kept.
"""
import re
import resource
import signal
import subprocess
import sys

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from ros_helpers import child_env, domain, start, stop
from vce_ros.runs.mcap_records import read_messages

DOMAIN_ID = domain(108)
LIMIT_BYTES = 600_000


def _limited():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT_BYTES, LIMIT_BYTES))


@pytest.mark.parametrize("sync", ["free", "lockstep"])
def test_a_full_disk_stops_the_recording_not_the_plant(tmp_path, sync):
    """As fast as possible, and in lockstep (its chunks written by the run log's thread)."""
    record = tmp_path / "full.mcap"
    log = tmp_path / "plant.log"
    controller = None
    if sync == "lockstep":
        controller = start(tmp_path, "controller", "vce_speed_controller", DOMAIN_ID,
                           params=("sync:=lockstep", "nl_demand_rpm:=8000.0"))
    try:
        with open(log, "w") as out:
            proc = subprocess.run(
                [sys.executable, "-m", "vce_ros.nodes.plant_node", "--ros-args", "-p",
                 "clock:=sim", "-p", "real_time_factor:=0.0", "-p", "run_duration_s:=20.0",
                 "-p", f"sync:={sync}", "-p", "initial_fuel_flow:=1.3365",
                 "-p", f"record:={record}"], stdout=out, stderr=subprocess.STDOUT,
                env=child_env(DOMAIN_ID), preexec_fn=_limited, timeout=300)
    finally:
        if controller is not None:
            stop(controller)
    text = log.read_text()
    assert proc.returncode == 0, text[-3000:]
    assert "run ends: run_duration_s 20 s of model time reached" in text
    assert len(re.findall(r"recording stopped at model time", text)) == 1
    kept = int(re.search(r"run recorded to .* \((\d+) messages\); recording stopped early: "
                         r"File too large", text).group(1))
    assert 0 < record.stat().st_size <= LIMIT_BYTES
    with open(record, "rb") as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == kept
    with AnyReader([record]) as reader:
        assert sum(1 for _ in reader.messages()) == kept
    assert sum(1 for _ in read_messages(record)) == kept
