"""``vce_plant``: the live engine plant as a ROS 2 node (default namespace ``/vce``).

One steady-clock timer; every tick takes the held commands, integrates all model steps that
are due (``plant.step_timing.StepScheduler``; ``plant.recovery.Recovery`` steps the model and
recovers from a failed step) and publishes the outputs: with ``clock: wall`` once a tick (at
``publish_rate``), with ``clock: sim`` a sample at every ``1/publish_rate`` of model time
(``plant.lockstep.PublishGrid``), ``/diagnostics`` likewise. With ``sync: lockstep`` there is
no stepping timer: each period goes when the controller's ack lets it
(``nodes.services.PlantControls``, which also has the services). Topics and parameters:
``docs/INTERFACE.md`` (``vce_plant --help`` lists the parameters); the ROS-free logic lives
in ``vce_ros.plant`` (parameter table, command intake, step timing, lockstep, start,
recovery), the ``/diagnostics`` statuses in ``vce_ros.nodes.diagnostics``.

Length: one rclpy Node class (parameters, publishers, timer, run log, commands_from)
whose methods share the node's state; its logic is in ``vce_ros.plant``, its parameter
descriptors in nodes/parameters.py, its /diagnostics in nodes/diagnostics.py.
"""

from __future__ import annotations

import datetime
import math
import struct
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import (SetParametersResult)
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterException)
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import String, UInt8MultiArray

from vce_ros import __version__
from vce_ros.engine.definition import load_engine, portable_path
from vce_ros.engine.inputs import InputError, shown
from vce_ros.engine.kernel_cache import COMPILE_S, cold_solvers
from vce_ros.plant import param_table, step_timing
from vce_ros.runs.cdr import encode_clock
from vce_ros.runs import live_frame
from vce_ros.runs.command_table import CommandTable
from vce_ros.nodes.diagnostics import OVERRUN_CLEAR_S, plant_diagnostics
from vce_ros.plant.command_playback import CommandPlayback
from vce_ros.plant.lockstep import PublishGrid, RecentWarn
from vce_ros.nodes.declared_only import DeclaredOnly
from vce_ros.nodes.node_main import spin_node
from vce_ros.nodes.parameters import CLI, DEFAULT_NAMESPACE, NODE_NAME, descriptor, plant_specs
from vce_ros.runs.outputs import (COMMAND_DECODERS, COMMAND_TYPES, OutputMessages, frame_id,
                                   device_topics)
from vce_ros.runs.runlog import FLUSH_PERIOD_S, RunLog
from vce_ros.nodes.services import PlantControls
from vce_ros.plant.start import ConfigError, start_model
from vce_ros.nodes.event_handlers import QUIET_PUB, QUIET_SUB
from vce_ros.runs.qos import FAULTS_QOS, QOS

# watchdog parameter -> CommandWatchdog attribute (changed while running)
WATCHDOG_PARAMS = {"command_timeout_s": "timeout_s", "watchdog_action": "action",
                   "safe_fuel_flow": "safe_fuel_flow"}
LISTENERS_PERIOD_S = 0.25  # wall s between looks at which output topics have subscribers


class PlantNode(DeclaredOnly, Node):
    """The live plant: commands in, stamped outputs and diagnostics out, optional MCAP log."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, namespace=DEFAULT_NAMESPACE, **kwargs)
        self.build()

    def build(self):
        """Declare the parameters, load the engine and trim, make the publishers and the timer.

        The constructor's work; the managed plant (``nodes.lifecycle_plant``) does it on
        configure.
        """
        self.runlog = None
        self._timer = None

        self.values: dict = {}
        engine_path = self._declare_one(param_table.ParamSpec(
            "engine", "string", "", "engine definition YAML ('' = the packaged engine)"))
        try:
            self.engine = load_engine(engine_path or None)
        except InputError as exc:
            raise ConfigError(f"engine {shown(engine_path)} cannot be loaded: {exc}") from None
        solver = self._declare_one(param_table.param_specs()["solver"])
        self.specs = plant_specs(self.engine, solver)
        for spec in self.specs.values():
            if spec.name not in self.values:
                self._declare_one(spec)
        v = self.values
        if cold_solvers([v["solver"]]):
            self.get_logger().info(
                f"compiling the {v['solver']} model's numba kernels before the first step "
                f"(once after an install or an edit; about {COMPILE_S} s on two cores; "
                "'vce_sim warmup' does it ahead)")
        started = start_model(self.engine, v, self.specs)
        self.solver = v["solver"]
        self.step_s = float(v["step"])
        self.sim_clock = v["clock"] == "sim"
        self.lockstep = v["sync"] == "lockstep"
        self.executor_kind = v["executor"]
        self.paused = False
        self.sim, self.recovery, self.intake = started.sim, started.recovery, started.intake
        self.devices = started.devices
        self.volumes_note = started.volumes_note
        if self.volumes_note:
            self.get_logger().warning(self.volumes_note)
        self.volumes_m3 = [float(x) for x in self.sim.volumes]

        # time bases: clock_s = steady seconds since start; wall epoch of clock_s = 0
        self._t0 = time.monotonic()
        self._epoch_ns = time.time_ns()
        period = 1.0 / float(v["publish_rate"])
        rtf = float(v["real_time_factor"]) if self.sim_clock else 1.0
        self.fast = self.sim_clock and rtf == 0.0
        self.sched = step_timing.StepScheduler(self.step_s, self._timer_period_s(),
                                        rtf if rtf > 0 else 1.0)
        self.grid = PublishGrid(self.step_s, period)  # samples on model time (clock sim)
        self.diag_grid = PublishGrid(self.step_s, float(v["diagnostics_period"]))
        self.flush_grid = PublishGrid(self.step_s, FLUSH_PERIOD_S)
        self._next_diag_step = self._next_flush_step = 0
        self.overrun_warn = RecentWarn(OVERRUN_CLEAR_S)
        self.chunker = step_timing.FastChunker()
        self.meter = step_timing.RateMeter()
        self.rtf_window = math.nan
        self._next_diag = None
        self.publish_cost_s = 0.0
        self._last_stamp_ns = None  # of the outputs last published
        self.tick_cost_max_s = 0.0

        self._make_publishers()
        self.finished = False  # the run ended (run_duration_s, stop_when): spin_node returns
        self._said_record_error = False
        self.playback = CommandPlayback(self.step_s, float(v["run_duration_s"]),
                                        v["stop_when"])
        self._subs = {}  # with commands_from the commands come from a run file instead
        for cmd, msg_type in ({} if v["commands_from"] else COMMAND_TYPES).items():
            self._subs[cmd] = self.create_subscription(
                msg_type, f"cmd/{cmd}", lambda data, c=cmd: self._on_command(c, data), QOS,
                event_callbacks=QUIET_SUB, raw=True)
        if v["record"]:
            self._open_log(v["record"])
        if v["commands_from"]:
            self._commands_from(v["commands_from"])
        else:
            self._play_sub = self.create_subscription(String, "~/play", self._on_play, QOS,
                                                      event_callbacks=QUIET_SUB)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.controls = PlantControls(self)
        if not self.lockstep:
            self._timer = self.create_timer(self._timer_period_s(), self._tick,
                                            clock=self._steady)
        self.get_logger().info(
            f"{self.solver} plant, step {self.step_s:g} s, {v['publish_rate']:g} Hz, clock "
            f"{v['clock']}" + (f" x{rtf:g}" if self.sim_clock else "")
            + (f", recording to {v['record']}" if v["record"] else "")
            + (", lockstep on lockstep/ack" if self.lockstep else ""))
        if self.lockstep:
            self._sample(0.0)  # the outputs of t = 0: the first exchange starts

    # ------------------------------------------------------------------ parameters
    @property
    def record(self):
        """The operating point published: the recovery's last good (or held) record."""
        return self.recovery.record

    def _declare_one(self, spec: param_table.ParamSpec):
        try:
            value = self.declare_parameter(spec.name, spec.default, descriptor(spec)).value
        except (InvalidParameterValueException, InvalidParameterTypeException,
                ParameterException) as exc:
            reason = str(exc).split("Reason: ")[-1]
            raise ConfigError(f"parameter {spec.name}: {reason}; allowed {spec.allowed()}"
                              ) from None
        if spec.kind == "double" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if spec.kind == "string_array" and not value:
            value = []  # an empty list arrives as an empty byte array
        if spec.kind == "double_array" and isinstance(value, (bytes, list, tuple)):
            value = [float(x) for x in value] if all(
                param_table.is_number(x) for x in value) else list(value)
        reason = param_table.validate_param(spec, value)
        if reason:
            raise ConfigError(reason)
        self.values[spec.name] = value
        return value

    def _check_parameters(self, params) -> SetParametersResult:
        held = self.intake.held
        pending = dict(self.values)
        for p in params:
            value = p.value
            if p.name in self.specs and self.specs[p.name].kind == "double" and isinstance(
                    value, int) and not isinstance(value, bool):
                value = float(value)
            reason = param_table.runtime_change_error(p.name, value, pending, self.specs, held)
            if not reason and p.name == "faults":
                reason = self._fault_error(value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            pending[p.name] = value
        return SetParametersResult(successful=True)

    def _fault_error(self, value) -> str | None:
        """Reason a ``faults`` list is refused, or None."""
        try:
            self.devices.parse_faults(list(value or []))
        except InputError as exc:
            return str(exc)
        return None

    def _apply_parameters(self, params) -> None:
        clock_s = time.monotonic() - self._t0
        for p in params:
            if p.name not in self.specs:
                continue
            value = p.value
            if self.specs[p.name].kind == "double":
                value = float(value)
            self.values[p.name] = value
            if p.name == "publish_rate":
                self.grid = PublishGrid(self.step_s, 1.0 / value)
                self._restart_timer()
            elif p.name == "diagnostics_period":
                self.diag_grid = PublishGrid(self.step_s, value)
                self._next_diag_step = self.diag_grid.next_after(self.sim.steps)
            elif p.name == "real_time_factor" and self.sim_clock:
                if value == 0.0:
                    self.fast = True
                else:
                    if self.fast:
                        self.sched.rtf = value
                        self.sched.reanchor(clock_s)
                    else:
                        self.sched.set_rtf(value, clock_s)
                    self.fast = False
                self._restart_timer()
            elif p.name == "published_stations":
                self._make_station_publishers()
                self.devices.set_stations(value)
            elif p.name in WATCHDOG_PARAMS:
                setattr(self.devices.watchdog, WATCHDOG_PARAMS[p.name], value)
            elif p.name == "faults":
                self.devices.set_faults(list(value or []))
            elif p.name == "command_policy":
                self.intake.policy = value
            elif p.name.startswith("health."):
                self.sim.set_health(param_table.health_from_values(self.values))
            else:
                for cmd, (pmin, pmax, _) in param_table.COMMAND_PARAMS.items():
                    if p.name in (pmin, pmax):
                        self._set_command_range(cmd)
        self.get_logger().info("parameters changed: " + ", ".join(
            f"{p.name}={p.value!r}" for p in params))

    def _timer_period_s(self) -> float:
        """Wall period of the stepping timer, s.

        A publish period of the wall clock, or with clock sim the wall time of one
        model-time sample (1 ms .. 0.1 s).
        """
        period = 1.0 / float(self.values["publish_rate"])
        rtf = float(self.values["real_time_factor"])
        if not self.sim_clock or rtf == 0.0:
            return period
        return min(0.1, max(1e-3, period / rtf))

    def _restart_timer(self) -> None:
        self.sched.set_period(self._timer_period_s())
        if self._timer is not None:
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(self._timer_period_s(), self._tick,
                                            clock=self._steady)

    # ------------------------------------------------------------------ publishers
    def recorded_publisher(self, msg_type, topic):
        """A publisher on ``topic`` whose messages the run file records too.

        Without rclpy's default QoS event handlers (``nodes.event_handlers.QUIET_PUB``).
        """
        pub = self.create_publisher(msg_type, topic, QOS, event_callbacks=QUIET_PUB)
        if self.runlog is not None:
            self.runlog.add_topic(pub.topic_name, msg_type, QOS)
        return pub

    def _make_publishers(self):
        self.outputs = OutputMessages(self.values["published_stations"],
                                      frame_id(self.get_namespace()))
        self._out_pubs = {}  # relative topic -> publisher (vce_ros.runs.outputs builds the msgs)
        # every output of a sample in one message, for a viewer (never in the run file)
        self.pub_live = self.create_publisher(UInt8MultiArray, live_frame.TOPIC, QOS,
                                              event_callbacks=QUIET_PUB)
        self._make_station_publishers()
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", QOS,
                                              event_callbacks=QUIET_PUB)
        self.pub_faults = self.create_publisher(String, "faults", FAULTS_QOS)
        self._fault_changes = 0
        self.pub_clock = self.create_publisher(ClockMsg, "/clock", QOS,
                                               event_callbacks=QUIET_PUB) if (
            self.sim_clock and self.values["clock_publish"] != "none") else None
        self._clock_cdr = encode_clock(0, 0)  # the /clock last published, serialized
        self._clock_topic = None if self.pub_clock is None else self.pub_clock.topic_name

    def _make_station_publishers(self):
        """Match the output publishers to ``published_stations`` (start-up and runtime)."""
        self.outputs.set_stations(self.values["published_stations"])
        wanted = dict(self.outputs.topics(), **device_topics(self.values["published_stations"]))
        for topic in [t for t in self._out_pubs if t not in wanted]:
            self.destroy_publisher(self._out_pubs.pop(topic))
        for topic, msg_type in wanted.items():
            if topic not in self._out_pubs:
                self._out_pubs[topic] = self.recorded_publisher(msg_type, topic)
        # full names for the run file (Publisher.topic_name asks rcl on every call)
        self._out_names = {t: p.topic_name for t, p in self._out_pubs.items()}
        self._live_headers = {}  # SampleFrame -> its ~/live_frame header (these names)
        self.look_for_listeners()

    def look_for_listeners(self):
        """Note the output topics that have subscribers now; only those go out on DDS.

        Called every LISTENERS_PERIOD_S of wall time (and before a lockstep republish): a
        publish costs 2-4 us even with nobody listening (scripts/bench_rclpy_costs.py), and
        most of the sixty output topics have nobody. The run file gets every topic.
        """
        self._listened = {t for t, p in self._out_pubs.items() if p.get_subscription_count()}
        self._live_listened = self.pub_live.get_subscription_count() > 0
        self._next_listen_s = time.monotonic() - self._t0 + LISTENERS_PERIOD_S
        self._sent = {}  # SampleFrame -> [(message index, publisher)] of the listened topics

    def _listened_in(self, frame):
        """[(message index, publisher)] of ``frame``'s topics that have subscribers now."""
        sent = self._sent.get(frame)
        if sent is None:
            sent = self._sent[frame] = [(i, self._out_pubs[t]) for i, t in
                                        enumerate(frame.topics) if t in self._listened]
        return sent

    def _all_output_topics(self):
        return list(self._out_pubs.values())

    # ------------------------------------------------------------------ logging
    def _open_log(self, path):

        metadata = {
            "node": self.get_fully_qualified_name(), "package_version": __version__,
            "solver": self.solver, "step_s": self.step_s, "volumes_m3": self.volumes_m3,
            "volumes_mode": self.values["volumes_mode"],
            "engine_path": portable_path(self.engine.path),
            "engine_sha256": self.engine.sha256, "engine_name": self.engine.name,
            "clock": self.values["clock"],
            "started_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(),
            "parameters": {k: (list(x) if isinstance(x, (list, tuple)) else x)
                           for k, x in self.values.items()},
        }
        offset_ns = self._epoch_ns if self.sim_clock and self.values["log_time"] == "utc" \
            else 0
        if self.sim_clock:
            metadata["log_time_origin_ns"] = offset_ns
            metadata["time_origin"] = ("log time = log_time_origin_ns + model time (ns); "
                                       "header stamps are model time")
        if self.lockstep and not offset_ns:  # no wall-clock value: two runs, the same bytes
            del metadata["started_utc"]
        try:
            self.runlog = RunLog(path, metadata, log_time_offset_ns=offset_ns,
                                 flush_period_s=math.inf if self.lockstep else FLUSH_PERIOD_S,
                                 max_bytes=int(self.values["record_max_bytes"]),
                                 max_duration_s=float(self.values["record_max_duration_s"]),
                                 background=self.lockstep,
                                 overwrite=self.values["record_existing"] == "overwrite",
                                 option="-p record_existing:=overwrite")
        except OSError as exc:
            raise ConfigError(f"record {shown(path)} cannot be written: "
                              f"{exc.strerror or exc}") from None
        except InputError as exc:
            raise ConfigError(f"parameter record: {exc}") from None
        for pub in self._all_output_topics():
            self.runlog.add_topic(pub.topic_name, pub.msg_type, QOS)
        self.runlog.add_topic(self.pub_diag.topic_name, DiagnosticArray, QOS)
        if self.pub_clock is not None:
            self.runlog.add_topic(self.pub_clock.topic_name, ClockMsg, QOS)
        for cmd, sub in self._subs.items():
            self.runlog.add_topic(sub.topic_name, COMMAND_TYPES[cmd], QOS)
        self._cmd_topics = {cmd: sub.topic_name for cmd, sub in self._subs.items()}

    def close_log(self):
        """Finish the MCAP file (idempotent); called on shutdown."""
        if self.runlog is not None and not self.runlog.closed:
            self.runlog.close()
            log = self.runlog
            parts = f" in {len(log.paths)} files" if len(log.paths) > 1 else ""
            text = f"run recorded to {log.path} ({log.message_count} messages{parts})" + (
                f"; recording stopped early: {log.error}, {log.dropped} messages not written"
                if log.error else "")
            if self.context.ok():
                self.get_logger().info(text)
            else:  # after Ctrl-C/SIGTERM the context is gone: /rosout cannot take it
                print(f"[INFO] [{NODE_NAME}]: {text}", file=sys.stderr, flush=True)

    # ------------------------------------------------------------------ commands
    def _on_command(self, cmd, data):
        """A command message as received (serialized: read here, recorded as it came)."""
        now_s = self.sim.time_s if self.lockstep else time.monotonic() - self._t0
        try:
            value = COMMAND_DECODERS[cmd](data)
        except (ValueError, struct.error, UnicodeDecodeError) as exc:  # rejected, not recorded
            value, data = f"<not a CDR {COMMAND_TYPES[cmd].__name__}: {exc}>", None
        held_by_table = self.playback.refusal(cmd)
        ok, reason, warn = self.intake.offer(cmd, value, now_s) if not held_by_table else \
            self.intake.refuse(cmd, held_by_table, now_s)
        if warn:
            held = self.intake.held[cmd]
            what = "saturated" if ok else "rejected"
            self.get_logger().warning(
                f"{what} cmd/{cmd}: {reason}; keeping {held!r} (further {what} commands in "
                "this burst are counted on /diagnostics, not logged)")
        if self.runlog is not None and data is not None:
            self.runlog.write_serialized(self._cmd_topics[cmd], data, self._stamp_ns())
        if self.lockstep:
            self.controls.gate.command()
            self.run_lockstep()

    def _commands_from(self, path):
        """Cursor over a run file's command table (``commands_from``); logs those topics too."""
        try:
            table = CommandTable.from_run_file(path)
        except InputError as exc:
            raise ConfigError(f"commands_from {shown(path)} cannot be used: {exc}") from None
        if self.runlog is not None:
            ns = self.get_namespace().rstrip("/")
            self._cmd_topics = {cmd: f"{ns}/cmd/{cmd}" for cmd in COMMAND_TYPES}
            for cmd, topic in self._cmd_topics.items():
                self.runlog.add_topic(topic, COMMAND_TYPES[cmd], QOS)
        self.get_logger().info(
            f"commands_from {path}: {sum(len(t) for t in table.times.values())} commands "
            f"({', '.join(table.commands)}) over {table.duration_s:g} s of model time; the "
            "cmd/ topics are not subscribed")
        self.playback.load(table, str(path), 0)

    def _on_play(self, msg):
        """A command table handed over on ``~/play``: played from the next sample boundary."""
        try:
            table = CommandTable.from_text(msg.data)
        except InputError as exc:
            self._event(f"play refused: {exc}", warn=True)
            return
        steps = self.sim.steps
        start = steps if not self.sim_clock or self.grid.next_after(steps - 1) == steps \
            else self.grid.next_after(steps)
        if self.runlog is not None:
            for cmd in table.commands:
                if cmd not in self._cmd_topics:  # not subscribed (commands_from): add it
                    self._cmd_topics[cmd] = f"{self.get_namespace().rstrip('/')}/cmd/{cmd}"
                    self.runlog.add_topic(self._cmd_topics[cmd], COMMAND_TYPES[cmd], QOS)
        self._event(self.playback.load(table, table.source, start))

    def _event(self, text, warn=False):
        """One line on ``~/events`` (and in the run file) and in the log."""
        self.controls.publish_event(text)
        (self.get_logger().warning if warn else self.get_logger().info)(text)

    def _table_command(self, cmd, value):
        """Apply one command of the ``commands_from`` table now (validated like a topic's)."""
        ok, reason, warn = self.intake.offer(cmd, value, time.monotonic() - self._t0)
        self.intake.pending.pop(cmd, None)
        if ok:
            self.devices.command(cmd, self.intake.held[cmd])
            self.recovery.commands_changed(time.monotonic() - self._t0)
        elif warn:
            self.get_logger().warning(f"commands_from: rejected {cmd} {shown(value)}: {reason}")
        if self.runlog is not None:
            self.runlog.write(self._cmd_topics[cmd], COMMAND_TYPES[cmd](data=value),
                              self._stamp_ns(self.sim.steps * self.step_s))

    # ------------------------------------------------------------------ loop
    def _stamp_ns(self, model_s=None):
        """Header/log time of a model time: model time itself (sim) or the wall time (wall)."""
        model_s = self.sched.model_time_s if model_s is None else model_s
        if self.sim_clock:
            return int(round(model_s * 1e9))
        return self._epoch_ns + int(round(self.sched.clock_of_model(model_s) * 1e9))

    def _step_model(self, clock_s, tick_start):
        """Integrate the due steps (``Recovery`` handles a failed one; time always goes on)."""
        if self.fast:
            budget = max(0.3, 0.95 - self.publish_cost_s * self.values["publish_rate"])
            deadline = tick_start + budget * self.sched.period_s
            done = 0
            if self.recovery.holding:  # nothing to integrate: the steps stepping would take
                done = max(1, int((deadline - tick_start) / self.chunker.cost_s))
                self._advance(done, clock_s)
            while not (self.recovery.holding or self.finished) and \
                    time.perf_counter() < deadline:
                now = time.perf_counter()
                # to a sample boundary: a chunk ending between samples costs one more
                # integration call (a third more of them, unrounded)
                end = self.grid.first_at_or_after(self.sim.steps + self.chunker.chunk(
                    deadline - now))
                n = end - self.sim.steps
                self._advance(n, clock_s)
                done += n
                self.chunker.observe(n, time.perf_counter() - now)
            self.sched.fast_tick(done)
            return
        n = self.sched.due(clock_s)
        if n:
            self._advance(n, clock_s)

    def _advance(self, n, clock_s):
        """Integrate n steps; with clock sim a sample at every boundary of the publish grid."""
        if not self.sim_clock:
            self._integrate(n, clock_s)
            return
        every_step = self.values["clock_publish"] == "step"
        while n > 0 and not self.finished:
            to_next = self.grid.steps_to_next(self.sim.steps)
            k = 1 if every_step else min(n, to_next)
            self._integrate(k, clock_s)
            n -= k
            if k == to_next:
                self._sample(clock_s)
            elif every_step:  # clock_publish step: /clock between samples too
                self._publish_clock(*self._stamp_parts(self.sim.steps * self.step_s))

    def _integrate(self, n, clock_s):
        """Integrate n steps; with ``commands_from``, stopping to apply each recorded command."""
        sim, playback, step = self.sim, self.playback, self.devices.advance
        if playback.next_step() is None:
            step(n, clock_s)
            return
        end = sim.steps + n
        while sim.steps < end:
            for cmd, value, _ in playback.due(sim.steps):
                self._table_command(cmd, value)
            nxt = playback.next_step()
            step((end if nxt is None else min(end, nxt)) - sim.steps, clock_s)

    def _apply_pending(self, clock_s):
        """Hand the commands accepted since the last period to the model."""
        pending = self.intake.take_pending()
        for cmd, value in pending.items():
            try:
                self.devices.command(cmd, value)
            except ValueError as exc:  # limits are kept in sync; defensive only
                self.get_logger().warning(f"command {cmd} {value!r} not applied: {exc}")
        if pending:
            self.recovery.commands_changed(clock_s)
        if any(cmd in param_table.AMBIENT_LIMITS for cmd in pending):
            self._set_command_range("fuel_flow")  # widened to the corrected range there

    def _set_command_range(self, cmd):
        """The accepted range of ``cmd`` from its parameters at the flight condition now."""
        low, high = param_table.command_range(cmd, self.values, self.sim.cond.ambient)
        self.intake.limits[cmd] = (low, high)
        self.sim.cond.limits[cmd] = (low, high, param_table.COMMAND_UNITS[cmd])
        self.devices.set_range(cmd, (low, high))

    def _end_tick(self, clock_s):
        self.recovery.end_tick(clock_s)
        if self.runlog is not None and self.runlog.error and not self._said_record_error:
            self._said_record_error = True
            self.get_logger().error(
                f"recording stopped at model time {self.sim.time_s:.3f} s: "
                f"{self.runlog.error}; the run file is whole up to its last chunk (every "
                "reader opens it); the plant runs on (/diagnostics: recording_dropped)")
        if self.devices.faults.changes != self._fault_changes:
            self._publish_faults()
        for level, text in self.recovery.take_messages() + self.devices.take_messages():
            if level == "error":
                self.get_logger().error(text)
            elif level == "warning":
                self.get_logger().warning(text)
            else:
                self.get_logger().info(text)

    def advance_period(self):
        """Integrate one sample period now (lockstep exchange, ``~/step``) and publish it."""
        clock_s = time.monotonic() - self._t0
        self._apply_pending(clock_s)
        n = self.grid.steps_to_next(self.sim.steps)
        self.sched.fast_tick(n)
        self._advance(n, clock_s)

    def run_lockstep(self):
        """Integrate the periods the lockstep gate lets go (none while paused)."""
        while not (self.paused or self.finished) and self.controls.gate.take():
            self.advance_period()

    def set_paused(self, paused):
        """Pause or resume model time (clock sim); a resumed schedule starts from now."""
        if self.paused and not paused and not self.fast:
            self.sched.reanchor(time.monotonic() - self._t0)
        self.paused = bool(paused)
        if self.lockstep:
            self.run_lockstep()

    def publish_recorded(self, pub, msg):
        """Publish ``msg`` and record it at the current model time's stamp.

        Its channel is added to the run file with its first message.
        """
        pub.publish(msg)
        if self.runlog is not None:
            self.runlog.add_topic(pub.topic_name, type(msg), pub.qos_profile)
            self.runlog.write(pub.topic_name, msg, self._stamp_ns())

    def republish_sample(self):
        """The last sample's outputs and /clock again, on DDS only (lockstep start-up)."""
        t_ns = self._last_stamp_ns or 0
        self.look_for_listeners()
        self._send_frame(self._sample_frame(*divmod(t_ns, 1_000_000_000)))
        if self.pub_clock is not None:
            self.pub_clock.publish(self._clock_cdr)

    def _tick(self):
        clock_s = time.monotonic() - self._t0
        if clock_s >= self._next_listen_s:
            self.look_for_listeners()
        if self.paused or self.finished:
            return
        tick_start = time.perf_counter()
        if self.sim_clock and self._last_stamp_ns is None:
            self._sample(clock_s)  # the sample at t = 0
        self._apply_pending(clock_s)
        self._step_model(clock_s, tick_start)
        self._end_tick(clock_s)
        t_pub = time.perf_counter()
        if not self.sim_clock:  # with clock sim the samples went out at their steps
            self._publish(clock_s)
            self._check_end()
        t_end = time.perf_counter()
        self.publish_cost_s = 0.8 * self.publish_cost_s + 0.2 * (t_end - t_pub)
        self.tick_cost_max_s = max(self.tick_cost_max_s, t_end - tick_start)

    def _publish_faults(self):
        """The injected faults and their states on ``faults`` (and in the run file) now."""
        self._fault_changes = self.devices.faults.changes
        text = self.devices.faults.record(self.sim.steps * self.step_s)
        self.publish_recorded(self.pub_faults, String(data=text))
        self.get_logger().info(f"faults: {self.devices.faults.status()[1]}")

    def _publish(self, clock_s):
        """Outputs and /clock when model time moved since the last tick; diagnostics when due.

        A tick that integrated no step (the first one, or one whose whole budget went before
        a step, as under a heavy load at ``real_time_factor: 0``) publishes nothing new:
        no two output messages carry the same stamp.
        """
        t_ns = self._stamp_ns()
        sec, nanosec = divmod(t_ns, 1_000_000_000)
        if t_ns != self._last_stamp_ns:
            self._last_stamp_ns = t_ns
            self._publish_outputs(t_ns, sec, nanosec)
        self._publish_diagnostics(clock_s, t_ns, sec, nanosec)

    def _stamp_parts(self, model_s):
        t_ns = self._stamp_ns(model_s)
        return (t_ns, *divmod(t_ns, 1_000_000_000))

    def _sample(self, clock_s):
        """Clock sim: the sample at the current step (outputs, /clock, diagnostics when due)."""
        self._end_tick(clock_s)
        t_ns, sec, nanosec = self._stamp_parts(self.sim.steps * self.step_s)
        self._last_stamp_ns = t_ns
        self._publish_outputs(t_ns, sec, nanosec)
        if self.lockstep:
            self.controls.gate.published(t_ns)
        self._publish_diagnostics(clock_s, t_ns, sec, nanosec)
        if self.lockstep:
            if self.runlog is not None and self.sim.steps >= self._next_flush_step:
                # chunks on model time: the same file every run; compressed and written by
                # the run log's writer thread while the controller takes its turn
                self.runlog.flush(wait=False)
                self._next_flush_step = self.flush_grid.next_after(self.sim.steps)
        self._check_end()

    def _check_end(self):
        """Say when a played table is done; end the run when a stop rule says so."""
        done = self.playback.done(self.sim.steps)
        if done:
            self._event(done)
        reason = self.playback.stop_reason(self.sim.steps)
        if reason and not self.finished:
            self.finished = True
            self._event(f"run ends: {reason}; the run file is closed, exit 0")

    def _publish_outputs(self, t_ns, sec, nanosec):
        """The output topics (and /clock on clock sim) at stamp t_ns, then into the run file.

        All of DDS first: in lockstep the controller's turn starts while the file is written.
        The same serialized bytes go on DDS and into the run file.
        """
        frame = self._sample_frame(sec, nanosec)
        self._send_frame(frame)
        clock = self._send_clock(sec, nanosec)
        if self.runlog is not None:
            self.runlog.write_frame(frame, t_ns, self._out_names.__getitem__)
            if clock is not None:
                self.runlog.write_serialized(self._clock_topic, clock, t_ns)

    def _send_frame(self, frame):
        """A filled frame on DDS: its listened topics, and ``~/live_frame`` when listened."""
        for i, pub in self._listened_in(frame):
            pub.publish(frame.payload(i))
        if self._live_listened:
            header = self._live_headers.get(frame)
            if header is None:
                header = self._live_headers[frame] = live_frame.layout_header(
                    [self._out_names[t] for t in frame.topics], frame.starts, frame.ends)
            self.pub_live.publish(live_frame.encode(header, frame.buffer))

    def _sample_frame(self, sec, nanosec):
        """The outputs and the devices stamped (sec, nanosec), in their ``SampleFrame``."""
        return self.outputs.frame(self.recovery.point, sec, nanosec, self.sim.cond.mode,
                                  self.devices.frame_values())

    def _send_clock(self, sec, nanosec):
        """/clock at (sec, nanosec) on DDS; its serialized message (None: no /clock here).

        Clock sim publishes /clock unless ``clock_publish`` is none.
        """
        if self.pub_clock is None:
            return None
        self._clock_cdr = data = encode_clock(sec, nanosec)
        self.pub_clock.publish(data)
        return data

    def _publish_clock(self, t_ns, sec, nanosec):
        """/clock at t_ns (clock sim, unless clock_publish is none), into the run file too."""
        data = self._send_clock(sec, nanosec)
        if data is not None and self.runlog is not None:
            self.runlog.write_serialized(self._clock_topic, data, t_ns)

    def _diagnostics_due(self, clock_s):
        """True when /diagnostics is due.

        Every ``diagnostics_period`` of clock time (the first after 0.1 s), or with clock
        sim of model time (the first with the first sample).
        """
        if self._next_diag is None:  # first tick: start the real-time-factor window
            self.meter.sample(clock_s, self.sched.model_time_s)
            self._next_diag = clock_s + min(0.1, float(self.values["diagnostics_period"]))
        if self.sim_clock:
            due = self.sim.steps >= self._next_diag_step
            if due:
                self._next_diag_step = self.diag_grid.next_after(self.sim.steps)
            return due
        due = clock_s >= self._next_diag
        if due:
            self._next_diag = clock_s + float(self.values["diagnostics_period"])
        return due

    def _publish_diagnostics(self, clock_s, t_ns, sec, nanosec):
        """/diagnostics when due (``_diagnostics_due``), into the run file too."""
        if self._diagnostics_due(clock_s):
            self.rtf_window = self.meter.sample(clock_s, self.sched.model_time_s)
            self.publish_diagnostics_now(t_ns, sec, nanosec)
            now_s = self.sim.time_s if self.lockstep else clock_s
            for cmd, n in self.intake.ended_bursts(now_s).items():
                self.get_logger().warning(f"cmd/{cmd}: a burst of {n} rejected commands ended")

    def publish_diagnostics_now(self, t_ns=None, sec=None, nanosec=None):
        """Publish (and record) /diagnostics stamped t_ns (default: the last sample's)."""
        if t_ns is None:
            t_ns = self._last_stamp_ns or 0
            sec, nanosec = divmod(t_ns, 1_000_000_000)
        data = plant_diagnostics(self, sec, nanosec)
        self.pub_diag.publish(data)
        if self.runlog is not None:
            self.runlog.write_serialized(self.pub_diag.topic_name, data, t_ns)


def main(args=None):
    """Console script ``vce_plant``."""
    return spin_node(PlantNode, NODE_NAME, (), PlantNode.close_log, args, CLI)


if __name__ == "__main__":
    sys.exit(main())
