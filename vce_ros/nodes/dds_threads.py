"""Fast DDS's timed-event threads at a low priority in vce_ros's nodes (Linux).

Fast DDS wakes its event thread (``dds.ev.<participant>``) on reliable writes and reads, for
heartbeat and ACKNACK timers: some five times an exchange in a lockstep controller, each
wake-up preempting the node's own thread when both run at the same priority, and once per
write in a live plant with reliable subscribers on its sixty-odd topics. At nice 19 the
thread runs when a core is free and handles a burst of timer updates together
(docs/INTERFACE.md "Lockstep"). ``spin_node`` applies it once the node is made.
"""
from __future__ import annotations

import os
import re

from vce_ros.engine.inputs import InputError, shown

# the nice value (0..19) of Fast DDS's timed-event threads in vce_ros's nodes: environment
# variable VCE_DDS_EVENT_NICE (0 leaves them at the node's priority)
DDS_EVENT_NICE_ENV, DDS_EVENT_NICE = "VCE_DDS_EVENT_NICE", 19


def dds_event_nice() -> int:
    """The nice value ``VCE_DDS_EVENT_NICE`` asks for (default 19); InputError if bad."""
    text = os.environ.get(DDS_EVENT_NICE_ENV, str(DDS_EVENT_NICE))
    if not re.fullmatch(r"\d{1,2}", text.strip()) or int(text) > 19:
        raise InputError(f"{DDS_EVENT_NICE_ENV} {shown(text)}: a whole number 0 ... 19")
    return int(text)


def quiet_dds_event_threads(nice: int) -> int:
    """Lower this process's Fast DDS timed-event threads (``dds.ev.*``) to ``nice``.

    Linux (``/proc/self/task``) with Fast DDS only (threads found by name); returns the
    threads changed.
    """
    if not nice or not os.path.isdir("/proc/self/task"):
        return 0
    changed = 0
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                if not f.read().startswith("dds.ev"):
                    continue
            os.setpriority(os.PRIO_PROCESS, int(tid), nice)  # per thread on Linux
            changed += 1
        except OSError:  # the thread ended meanwhile
            continue
    return changed
