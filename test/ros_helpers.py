"""Helpers for tests that run vce_ros executables as real processes over DDS.

Every test module picks its own ROS_DOMAIN_ID (``domain``); discovery stays on localhost.
Children are started with their output in a log file under the test's tmp dir and always
killed in teardown (``stop``). ``Listener`` is a test-process node on its own context.
"""
from __future__ import annotations

import contextlib
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64

from vce_ros.tools.demo import lock_domain, message_class
from vce_ros.runs.outputs import is_device_topic
from vce_ros.runs.runlog import read_messages, read_run_metadata

QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
LATEST = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE,
                    durability=QoSDurabilityPolicy.VOLATILE)
# a topic whose every message a Listener keeps: a reader history deep enough that a test
# process starved of the CPU for seconds (a loaded CI host) loses none of a plant's 50-100 Hz
KEPT = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE,
                  durability=QoSDurabilityPolicy.VOLATILE)
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
MAX_DOMAIN_ID = 232  # Fast DDS: the highest domain id whose ports fit in 16 bits
MODULES = {"vce_plant": "vce_ros.nodes.plant_node",
           "vce_plant_managed": "vce_ros.nodes.lifecycle_plant",
           "vce_live_view": "vce_ros.nodes.live_view",
           "vce_scenario": "vce_ros.nodes.scenario_player",
           "vce_replay": "vce_ros.nodes.replay_player", "vce_speed_controller": "vce_ros.nodes.speed_controller"}


HELD_DOMAINS = []  # the domain locks of this test process, held until it exits


def domain(base_id):
    """The ROS_DOMAIN_ID of a test module: its base id plus VCE_TEST_DOMAIN_OFFSET (default 0).

    Two checkouts that run their suites at once with different offsets do not hear each other.
    The id's domain lock is taken (``demo.lock_domain``), so a demo started meanwhile picks
    another.
    """
    offset = int(os.environ.get("VCE_TEST_DOMAIN_OFFSET", "0"))
    if not 0 <= base_id + offset <= MAX_DOMAIN_ID:
        raise ValueError(f"VCE_TEST_DOMAIN_OFFSET {offset} gives ROS_DOMAIN_ID "
                         f"{base_id + offset}; DDS allows 0..{MAX_DOMAIN_ID} (its UDP ports)")
    HELD_DOMAINS.append(lock_domain(base_id + offset))
    return base_id + offset


def child_env(domain_id):
    """Environment of a child process on its own domain, localhost discovery."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
                ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")


def start(tmp_path, name, executable, domain_id, args=(), params=()):
    """Start an executable (by console-script name) as ``python -m module``; log to a file."""
    out = open(tmp_path / f"{name}.log", "w")
    cmd = [sys.executable, "-m", MODULES[executable], *args]
    if params:
        cmd += ["--ros-args"] + [x for p in params for x in ("-p", p)]
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT,
                            env=child_env(domain_id))
    proc.log_path, proc.log_file, proc.name = tmp_path / f"{name}.log", out, name
    return proc


def stop(proc, sig=signal.SIGINT, timeout=15):
    """Stop a child (SIGINT by default, so a recording plant closes its file), then reap."""
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    if not proc.log_file.closed:
        proc.log_file.close()


def wait_exit(proc, timeout):
    """Wait for a child to finish by itself; its return code (AssertionError on timeout)."""
    try:
        return proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise AssertionError(f"{proc.name} did not finish in {timeout} s:\n"
                             + proc.log_path.read_text()[-3000:]) from None


@contextlib.contextmanager
def running_plant(proc, lis):
    """Yield ``proc`` once the plant runs (``Listener.wait_for_plant``); close both after."""
    try:
        lis.wait_for_plant((proc,))
        yield proc
    finally:
        lis.close()
        stop(proc)


def held_text(diagnostics, cmd):
    """What the commands status of a /diagnostics message holds for ``cmd`` ("": not there)."""
    for status in (diagnostics.status if diagnostics is not None else ()):
        if status.name.endswith(": commands"):
            for kv in status.values:
                if kv.key == f"{cmd}_held":
                    return kv.value
    return ""


def held_value(diagnostics, cmd):
    """``held_text`` of a numeric command as a float (NaN: not there)."""
    return float(held_text(diagnostics, cmd) or "nan")


class Listener:
    """Latest message per topic (and, optionally, every message) in the test process."""

    def __init__(self, domain_id, topics, publish=None, name="test_listener", keep=()):
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node(name, context=self.ctx)
        self.exe = SingleThreadedExecutor(context=self.ctx)
        self.exe.add_node(self.node)
        self.last, self.all = {}, {t: [] for t in keep}
        for topic, msg_type in topics.items():
            self.node.create_subscription(msg_type, topic, lambda m, t=topic: self._store(t, m),
                                          KEPT if topic in self.all else LATEST)
        self._now = None  # the newest /clock (``clock_s``)
        if "/clock" in self.all:  # kept, /clock is read in order: "now" from a reader of the
            # newest only, else a starved process's "now" is seconds behind the plant's
            self.node.create_subscription(topics["/clock"], "/clock", self._store_now, LATEST)
        self.pubs = {t: self.node.create_publisher(c, t, QOS)
                     for t, c in (publish or {}).items()}
        self.clients = {}  # service name -> its client (``call``)

    def _store(self, topic, msg):
        self.last[topic] = msg
        if topic in self.all:
            self.all[topic].append(msg)

    def _store_now(self, msg):
        self._now = msg

    def spin_until(self, pred, timeout, what="condition", procs=()):
        """Spin until ``pred()``; AssertionError after ``timeout`` s or if a child died."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.exe.spin_once(timeout_sec=0.02)
            if pred():
                return
            for p in procs:
                if p.poll() is not None:
                    raise AssertionError(f"{p.name} exited ({p.returncode}) while waiting for "
                                         f"{what}:\n" + p.log_path.read_text()[-3000:])
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def forget(self, quiet_s=0.3):
        """Drop every queued sample (of stopped publishers too): the next wait sees new ones.

        Clears ``last`` and ``all``; returns once no sample came for ``quiet_s`` (at most 5 s). Without it, the last
        /clock of a stopped plant, still queued in the reader, would satisfy a wait meant for
        the next plant at once.
        """
        end, quiet = time.monotonic() + 5.0, time.monotonic() + quiet_s
        while time.monotonic() < min(end, quiet):
            self.last.clear()
            self._now = None
            self.exe.spin_once(timeout_sec=0.02)
            if self.last or self._now is not None:
                quiet = time.monotonic() + quiet_s
        self.last.clear()
        self._now = None
        for kept in self.all.values():
            kept.clear()

    def wait_for_plant(self, procs, timeout=60.0):
        """Spin until a sim-clock plant runs: /clock moves, /diagnostics came, commands match."""
        self.spin_until(lambda: self.clock_s() > 0 and "/diagnostics" in self.last
                        and all(p.get_subscription_count() for p in self.pubs.values()),
                        timeout, "plant topics", procs)

    def send_held(self, topic, value, procs=(), timeout=20.0):
        """Publish Float64 ``value`` on ``topic`` (.../cmd/NAME) until the plant holds it.

        The plant's commands status on /diagnostics says what it holds (``NAME_held``); a
        reliable writer's first message can be lost while the plant's reader has not yet
        matched it (discovery under load), so the message goes again each second.
        """
        cmd = topic.rsplit("/", 1)[1]
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.pubs[topic].publish(Float64(data=float(value)))
            try:
                self.spin_until(lambda: held_value(self.last.get("/diagnostics"), cmd)
                                == pytest.approx(float(value)), 1.0, f"{cmd} held", procs)
                return
            except AssertionError as exc:
                if "exited" in str(exc):
                    raise
        raise AssertionError(f"the plant did not take {topic} {value} in {timeout} s")

    def wait_model_s(self, dt, procs, what="model time"):
        """Spin until /clock has moved on by ``dt`` s."""
        target = self.clock_s() + dt
        self.spin_until(lambda: self.clock_s() >= target, 60.0, what, procs)

    def set_parameter(self, node, name, value, timeout=10.0):
        """Set one parameter of node ``node`` (fully qualified); the SetParametersResult.

        ``value``: a float (double) or a str (string).
        """
        client = self.node.create_client(SetParameters, f"{node}/set_parameters")
        try:
            kind = (("double_value", ParameterType.PARAMETER_DOUBLE) if isinstance(value, float)
                    else ("string_value", ParameterType.PARAMETER_STRING))
            pv = ParameterValue(type=kind[1], **{kind[0]: value})
            assert client.wait_for_service(timeout_sec=timeout), f"{node} parameter service"
            fut = client.call_async(SetParameters.Request(
                parameters=[ParameterMsg(name=name, value=pv)]))
            self.spin_until(fut.done, timeout, f"set {name}")
            return fut.result().results[0]
        finally:
            self.node.destroy_client(client)

    def clock_s(self):
        """The newest /clock time (s) this process has, -1 before the first."""
        msg = self._now if "/clock" in self.all else self.last.get("/clock")
        return -1.0 if msg is None else msg.clock.sec + msg.clock.nanosec * 1e-9

    def call(self, srv_type, name, request, timeout=20.0, procs=(), resend_s=None):
        """Call the service ``name`` and spin until its response (AssertionError on timeout).

        The client of each service is kept: a new one's first response can be lost when the
        server answers before it has discovered the client's reader (a loaded machine).
        ``resend_s``: send the request again after that many seconds without an answer (a
        query only: never a call that changes something).
        """
        client = self.clients.get(name)
        if client is None:
            client = self.clients[name] = self.node.create_client(srv_type, name)
        self.spin_until(client.service_is_ready, timeout, f"service {name}", procs)
        futures, sent = [client.call_async(request)], [time.monotonic()]

        def answered():  # and the request sent again when ``resend_s`` is due
            if resend_s is not None and time.monotonic() - sent[0] >= resend_s:
                futures.append(client.call_async(request))
                sent[0] = time.monotonic()
            return any(f.done() for f in futures)

        self.spin_until(answered, timeout, f"response of {name}", procs)
        return next(f for f in futures if f.done()).result()

    def set_parameters(self, node_name, values, timeout=20.0, procs=()):
        """Set parameters of a node (name -> float, str or list of str); the results."""
        kinds = {float: (ParameterType.PARAMETER_DOUBLE, "double_value"),
                 str: (ParameterType.PARAMETER_STRING, "string_value"),
                 list: (ParameterType.PARAMETER_STRING_ARRAY, "string_array_value")}
        params = []
        for name, value in values.items():
            kind, field = kinds[type(value)]
            params.append(ParameterMsg(name=name, value=ParameterValue(type=kind,
                                                                       **{field: value})))
        return self.call(SetParameters, f"{node_name}/set_parameters",
                         SetParameters.Request(parameters=params), timeout, procs).results

    def close(self):
        """Destroy the node and shut its context down."""
        self.node.destroy_node()
        self.exe.shutdown()
        rclpy.try_shutdown(context=self.ctx)


def _value(topic, msg):
    if topic.endswith("rotor/low_speed") or topic.endswith("rotor/high_speed"):
        return msg.velocity[0] * RAD_S_TO_RPM
    if topic.endswith("total_temperature"):
        return msg.temperature + 273.15
    if hasattr(msg, "fluid_pressure"):
        return msg.fluid_pressure
    if hasattr(msg, "wrench"):
        return msg.wrench.force.x
    if hasattr(msg, "vector"):
        return msg.vector.x
    if hasattr(msg, "data"):
        return msg.data
    return None


def held_command(cmd_times, cmd_values, times, initial=0.0):
    """The command in force at each of ``times`` (s): the last value received, else ``initial``."""
    held = np.concatenate(([initial], np.asarray(cmd_values, dtype=float)))
    return held[np.searchsorted(np.asarray(cmd_times), np.asarray(times), side="right")]


def command_progress(held, span):
    """Share of ``span`` the held command moved around each interior sample (two intervals).

    A player starved on a loaded machine jumps its profile on: bounds on a step between two
    samples then follow what the command really did.
    """
    return np.abs(held[2:] - held[:-2]) / span


def log_time_origin_ns(path):
    """Log time of model time 0 of a sim-clock run file (its metadata), 0 for the others."""
    return int(read_run_metadata(path).get("log_time_origin_ns", 0))


def bag_series(path, suffixes):
    """Time series ``{suffix: (times_s, values)}`` of topics ending in ``suffixes``.

    Times are model times in s (log times less ``log_time_origin_ns``); values: rpm for rotor speeds, K for temperatures, Pa, N, or the
    vector.x / data of the message.
    """
    out = {s: ([], []) for s in suffixes}
    origin = log_time_origin_ns(path)
    matched = {}  # topic -> the suffixes it holds, looked up once a topic
    for schema, channel, message in read_messages(path):
        topic = channel.topic
        found = matched.get(topic)
        if found is None:
            found = matched[topic] = [s for s in suffixes if topic.endswith(s) and (
                is_device_topic(s) or not is_device_topic(topic))]
        if not found:
            continue
        value = _value(topic, deserialize_message(message.data, message_class(schema.name)))
        for s in found:
            out[s][0].append((message.log_time - origin) * 1e-9)
            out[s][1].append(value)
    return out
