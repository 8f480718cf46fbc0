"""The plant's ``/diagnostics`` (diagnostic_updater style): loop, model, commands, faults.

``plant_diagnostics(node, ...)`` reads a ``PlantNode``'s state (its scheduler, recovery,
command intake, devices); the statuses are named ``vce_plant: loop`` and so on, with the
node's hardware_id.
"""

from __future__ import annotations

from vce_ros.engine.components.geometry import FVABI_CAP, capped
from vce_ros.engine.vocabulary import GEOMETRY_COMMANDS
from vce_ros.engine import vocabulary
from vce_ros.plant import limits
from vce_ros.runs.cdr import encode_diagnostics
from vce_ros.runs.outputs import DIAGNOSTICS_FRAME_ID

# scheduler counts of /diagnostics that only a schedule (real_time_factor > 0) gives
SCHEDULE_COUNTS = ("overruns", "startup_overruns", "late_ticks", "capped_ticks",
                   "slipped_steps")
UNSCHEDULED = "n/a: real_time_factor 0 runs as fast as possible, no schedule to overrun"
LOCKSTEP_NA = "n/a: lockstep (no wall-clock value in a deterministic run)"
WALL_KEYS = ("real_time_factor", "real_time_factor_overall", "tick_cost_max_ms",
             "publish_cost_ms")
OVERRUN_CLEAR_S = 10.0  # s of model time without an overrun that clears the loop WARN


def loop_status(node):
    """Level, message and key/values of the stepping loop for /diagnostics.

    With sync lockstep the wall-clock figures are left out (the run file stays the same
    from run to run); an overrun WARN clears after OVERRUN_CLEAR_S of model time
    without one.
    """
    v, sched = node.values, node.sched
    unscheduled = node.fast or node.lockstep
    kv = [
        ("solver", node.solver), ("step_s", f"{node.step_s:g}"),
        ("clock", v["clock"]), ("sync", v["sync"]),
        ("publish_rate_hz", f"{v['publish_rate']:g}"),
        ("real_time_factor", f"{node.rtf_window:.4f}"),
        ("real_time_factor_overall", f"{node.meter.overall:.4f}"),
        ("real_time_factor_target", "max" if unscheduled else f"{sched.rtf:g}"),
        ("model_time_s", f"{sched.model_time_s:.3f}"), ("model_steps", str(sched.steps)),
        ("ticks", str(sched.ticks)),
        *((key, (LOCKSTEP_NA if node.lockstep else UNSCHEDULED) if unscheduled
           else str(getattr(sched, key))) for key in SCHEDULE_COUNTS),
        ("max_steps_per_tick", str(sched.max_due)),
        ("tick_cost_max_ms", f"{1e3 * node.tick_cost_max_s:.3f}"),
        ("publish_cost_ms", f"{1e3 * node.publish_cost_s:.3f}"),
        ("volumes_m3", " ".join(f"{x:g}" for x in node.volumes_m3)),
        ("recording", str(node.runlog.path) if node.runlog else ""),
        ("paused", str(node.paused)),
    ]
    node.tick_cost_max_s = 0.0
    if node.lockstep:
        kv = [(k, LOCKSTEP_NA if k in WALL_KEYS else x) for k, x in kv]
        level, msg, extra = node.controls.lockstep_status()
        kv += extra
    elif node.fast:
        level, msg = vocabulary.OK, "as fast as possible (real_time_factor 0)"
    else:
        late = sched.overruns - sched.startup_overruns
        recent = node.overrun_warn.update(late, node.sim.time_s)
        level = vocabulary.WARN if recent else vocabulary.OK
        msg = (f"{late} overruns after start-up" + (
            f", the last within {OVERRUN_CLEAR_S:g} s of model time" if recent else
            f", none in the last {OVERRUN_CLEAR_S:g} s of model time") if late
            else "on time") + (f" ({sched.startup_overruns} during start-up)"
                               if sched.startup_overruns else "")
    other = node.controls.other_clock_publishers()
    if other:
        level = max(level, vocabulary.WARN)
        msg += f"; /clock has another publisher: {', '.join(other)}"
        kv.append(("other_clock_publishers", " ".join(other)))
    error = node.runlog.error if node.runlog else ""
    if error:  # the model runs on; what is lost is said
        level = vocabulary.ERROR
        msg += f"; recording stopped: {error}"
        kv += [("recording_error", error), ("recording_dropped", str(node.runlog.dropped))]
    return level, msg, kv


def commands_status(intake, devices, geometry):
    """Level, message and key/values of the commands (``CommandIntake``, ``Devices``).

    ``geometry``: the record's geometry in effect; a geometry command held at another value
    (the FVABI capped, ``components.geometry.capped``) gives ``<cmd>_in_effect`` and a WARN.
    """
    c_kv = []
    for cmd in vocabulary.COMMANDS:
        c_kv.append((f"{cmd}_held", f"{intake.held[cmd]}"))
        c_kv.append((f"{cmd}_received", str(intake.received[cmd])))
        c_kv.append((f"{cmd}_rejected", str(intake.rejected[cmd])))
        if cmd in intake.last_reason:
            c_kv.append((f"{cmd}_last_rejection", intake.last_reason[cmd]))
        c_kv.append((f"{cmd}_saturated", str(intake.saturated[cmd])))
        if cmd in intake.last_saturation:
            c_kv.append((f"{cmd}_last_saturation", intake.last_saturation[cmd]))
    total = intake.total_rejected()
    c_kv.append(("rejected_total", str(total)))
    c_kv += [("saturated_total", str(sum(intake.saturated.values()))),
             ("command_policy", intake.policy), *devices.diagnostics()]
    held_at = capped({cmd: intake.held[cmd] for cmd in GEOMETRY_COMMANDS}, geometry)
    c_kv += [(f"{cmd}_in_effect", f"{used:.6g}") for cmd, (_, used) in held_at.items()]
    tripped = devices.watchdog.tripped
    c_level = vocabulary.WARN if tripped or held_at or any(
        g.active for g in intake.gates.values()) else vocabulary.OK
    c_msg = ("command watchdog tripped; " if tripped else "") + "".join(
        f"cmd/{cmd} {value:g} held at {used:.6g} ({FVABI_CAP}); "
        for cmd, (value, used) in held_at.items()) + (
        f"{total} commands rejected" if total else "all commands accepted")
    return c_level, c_msg, c_kv


def plant_diagnostics(node, sec, nanosec):
    """The plant's /diagnostics, serialized (``cdr.encode_diagnostics``).

    Its loop, model, commands and faults statuses, stamped (sec, nanosec).
    """
    v = node.values
    loop_level, loop_msg, loop_kv = loop_status(node)
    m_level, m_msg, m_kv = limits.model_status(
        node.record, *node.recovery.status(), float(v["tt4_limit_k"]),
        tuple(node.engine.design.n_rpm), float(v["overspeed_limit"]),
        float(v["surge_margin_min"]), node.recovery.recovering())
    m_kv += node.recovery.diagnostics()
    rec = node.record
    m_kv += [("nl_rpm", f"{rec['nl_rpm']:.2f}"), ("nh_rpm", f"{rec['nh_rpm']:.2f}"),
             ("thrust_n", f"{rec['thrust_n']:.2f}"),
             ("msv_opening", f"{rec['msv_opening']:.4f}"), ("mode", node.sim.cond.mode)]
    c_level, c_msg, c_kv = commands_status(node.intake, node.devices,
                                            node.record["geometry"])
    name = node.get_name()  # diagnostic_updater style: "vce_plant: loop"
    hardware_id = v["hardware_id"] or node.get_fully_qualified_name().lstrip("/")
    f_level, f_msg, f_kv = node.devices.faults.status()
    return encode_diagnostics(sec, nanosec, DIAGNOSTICS_FRAME_ID, [
        (f"{name}: loop", loop_level, loop_msg, hardware_id, loop_kv),
        (f"{name}: model", m_level, m_msg, hardware_id, m_kv),
        (f"{name}: commands", c_level, c_msg, hardware_id, c_kv),
        (f"{name}: faults", f_level, f_msg, hardware_id, f_kv)])
