"""``vce_live_view``: the plant live in Foxglove, over the Foxglove WebSocket protocol.

A companion node (``foxglove-sdk``'s server in its process) for one plant (parameter
``plant``, default ``/vce/vce_plant``); open ``ws://HOST:PORT`` in Foxglove (README, Live
view in Foxglove) with the layout ``config/foxglove/vce_plant_layout.json``:

- every topic the plant publishes is a channel, ``cdr`` with its ``ros2msg`` schema (the run
  files' definitions, ``runs.runlog.message_definition``); while a client subscribes to
  any, the view subscribes the plant's ``~/live_frame`` (``runs.live_frame``: every output,
  actuator and sensed topic of a sample in one message, one publish a sample for the
  plant), and each other followed topic on its own; the plant's serialized messages are
  handed on as they are, never decoded or encoded again;
- their log time is the header stamp (model time on a sim clock), else the last ``/clock``;
  the time capability carries model time: each ``/clock`` of a sim-clock plant is broadcast;
- the plant's parameters (get, set, subscribe: ``/parameter_events`` keeps a copy current);
- the plant's std_srvs services (``~/reset``, ``~/trim``, ``~/pause``, ``~/step``);
- client publishing on the plant's command topics (``cmd/*``, ``cdr``): a Publish panel
  drives the engine (each message goes onto DDS as the client serialized it).

The plant is looked for every second (it may start later or again).
"""
from __future__ import annotations

import importlib
import struct
import sys
import threading
import time

import foxglove
from foxglove.websocket import Capability
from rclpy.node import Node
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import UInt8MultiArray

from vce_ros.engine.inputs import InputError, check_number, shown
from vce_ros.nodes.event_handlers import QUIET_SUB
from vce_ros.nodes.node_main import spin_node
from vce_ros.nodes.plant_parameters import PlantParameters, wait_for
from vce_ros.plant.node_cli import NodeCli, ParamRow
from vce_ros.plant.param_table import EXECUTORS
from vce_ros.runs import live_frame
from vce_ros.runs.cdr import decode_stamp_ns
from vce_ros.runs.mcap_records import message_class
from vce_ros.runs.qos import QOS
from vce_ros.runs.runlog import message_definition, service_definitions

NODE_NAME = "vce_live_view"
LOOK_PERIOD_S = 1.0  # wall s between looks at the plant's topics and services
FOLLOW_PERIOD_S = 0.05  # wall s between looks at the clients' (un)subscriptions
# the bridged topics' and /parameter_events' readers: reliable, 1 s of 100 Hz samples queued
# (a view process starved for a moment loses nothing)
BRIDGE_QOS = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE,
                        durability=QoSDurabilityPolicy.VOLATILE)
BACKLOG_MESSAGES = 16384  # outgoing messages queued per client (about 2 s of every topic)
ROWS = (ParamRow("plant", "/vce/vce_plant", "a node name", "the plant to serve"),
        ParamRow("host", "127.0.0.1", "an address", "address the WebSocket server binds to "
                 "(0.0.0.0: every interface)"),
        ParamRow("port", "8765", "0..65535", "TCP port of the WebSocket server (0: any free)"),
        ParamRow("executor", "events", "one of 'events', 'single'",
                 "the executor that spins the node (as vce_plant's)"))
CLI = NodeCli("vce_live_view", NODE_NAME, "/vce",
              "Serve a plant live to Foxglove over its WebSocket protocol: its topics (cdr, "
              "ros2msg schemas), model time, parameters, services, and client publishing on "
              "its command topics (docs/INTERFACE.md, Live view).",
              tuple(r.name for r in ROWS), lambda: list(ROWS),
              "vce_live_view --ros-args -p port:=8765")


def _schema(name, text):
    return foxglove.Schema(name=name, encoding="ros2msg", data=text.encode())


def _stamp_of_clock(data):
    """Model time (ns) of a serialized rosgraph_msgs/Clock (4-byte CDR header, sec, nanosec)."""
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class LiveView(Node):
    """Bridges one plant to a Foxglove WebSocket server (module docstring)."""

    def __init__(self):
        super().__init__(NODE_NAME, namespace="/vce")
        values = {r.name: self.declare_parameter(r.name, r.default if r.name != "port"
                                                 else int(r.default)).value for r in ROWS}
        if values["executor"] not in EXECUTORS:
            raise InputError(f"executor {shown(values['executor'])} is unknown; allowed one "
                             "of " + ", ".join(repr(e) for e in EXECUTORS))
        self.executor_kind = values["executor"]
        self.plant = values["plant"]
        port = int(check_number("port", values["port"], 0, 65535, ""))
        self.context_fg = foxglove.Context()
        self.channels = {}  # topic -> foxglove channel
        self.types = {}  # topic -> message class
        self.stamped = {}  # topic -> whether its messages start with a Header
        self.followers = {}  # topic -> client subscriptions
        self.subscriptions_dds = {}  # topic -> raw DDS subscription (while followed)
        self.pending = []  # (topic, +1 or -1) from the server's thread
        self.bridged_services = set()
        self.publishers_fg = {}  # (client id, client channel id) -> raw DDS publisher
        self.commands = {}  # command topic -> message type name (the plant subscribes it)
        self.log_time_ns = None  # the last /clock of the plant (None: wall clock)
        self.frame_topic = self.plant + live_frame.TOPIC[1:]  # the plant's ~/live_frame
        self.frame_offered = False  # the plant publishes it (else one subscription a topic)
        self.frame_topics = set()  # topics seen in a live frame: followed through it
        self.frame_reader = live_frame.FrameReader()
        self.last_own = {}  # topic -> log time (ns) of the last message of its own subscription
        self.handover = {}  # topic -> that time, while the live frame has not passed it
        self.frame_sub = None
        self.lock = threading.Lock()
        self.params = PlantParameters(self, self.plant, BRIDGE_QOS,
                                      lambda values: self.server.publish_parameter_values(values))
        try:
            self.server = foxglove.start_server(
                name=f"vce_live_view {self.plant}", host=values["host"], port=port,
                capabilities=[Capability.Time, Capability.Parameters, Capability.Services,
                              Capability.ClientPublish],
                supported_encodings=["cdr"], server_listener=_Listener(self),
                context=self.context_fg, message_backlog_size=BACKLOG_MESSAGES)
        except RuntimeError as exc:  # the address is taken or not this machine's
            raise InputError(f"host {shown(values['host'])} port {port}: the WebSocket "
                             f"server cannot listen there ({exc}); allowed a free port of "
                             "an address of this machine (port 0: any free one)") from None
        self.create_timer(LOOK_PERIOD_S, self.look_for_plant)
        self.create_timer(FOLLOW_PERIOD_S, self._apply_follows)
        self.get_logger().info(f"Foxglove WebSocket server on ws://{values['host']}:"
                               f"{self.server.port} for {self.plant}")
        self.look_for_plant()

    # ------------------------------------------------------------------ topics
    def look_for_plant(self):
        """Bridge the plant's new topics and services; load its parameters once it is there."""
        ns, _, name = self.plant.rpartition("/")
        try:
            published = self.get_publisher_names_and_types_by_node(name, ns or "/")
            subscribed = self.get_subscriber_names_and_types_by_node(name, ns or "/")
            services = self.get_service_names_and_types_by_node(name, ns or "/")
        except Exception:  # rclpy's NodeNameNonExistentError: the plant is not there (yet)
            return
        for topic, types in published:
            if topic == self.frame_topic:
                self.frame_offered = True
            elif topic not in self.channels and not topic.startswith("/rosout") \
                    and topic != "/parameter_events":
                self._bridge_topic(topic, types[0])
        self.commands.update({topic: types[0] for topic, types in subscribed
                              if "/cmd/" in topic})
        new = [(s, t[0]) for s, t in services
               if t[0].startswith("std_srvs/") and s not in self.bridged_services]
        if new:
            self.server.add_services([self._service(s, t) for s, t in new])
            self.bridged_services |= {s for s, _ in new}
        self.params.look()

    def _bridge_topic(self, topic, type_name):
        """Advertise ``topic`` as a channel; DDS is subscribed while a client subscribes."""
        msg_type = message_class(type_name)
        self.channels[topic] = foxglove.Channel(
            topic, message_encoding="cdr",
            schema=_schema(type_name, message_definition(msg_type)), context=self.context_fg)
        self.types[topic] = msg_type
        self.stamped[topic] = next(iter(msg_type.get_fields_and_field_types())) == "header"
        if topic == "/clock":  # model time for the time capability, followed or not
            self.subscriptions_dds[topic] = self._subscribe(topic)

    def _subscribe(self, topic):
        return self.create_subscription(self.types[topic], topic, self._forwarder(topic),
                                        BRIDGE_QOS, raw=True, event_callbacks=QUIET_SUB)

    def _forwarder(self, topic):
        """The raw DDS callback of ``topic``: its bytes onto the channel, at their time.

        The log time is the header stamp of a stamped message (read from its CDR), the last
        ``/clock`` (or the wall clock) of the others; ``/clock`` is also broadcast as the
        server's time.
        """
        log = self.channels[topic].base.log
        if topic == "/clock":
            def forward(data):
                self.log_time_ns = t_ns = _stamp_of_clock(data)
                self.server.broadcast_time(t_ns)
                log(data, t_ns, None)
        else:
            def forward(data):
                if topic not in self.frame_topics:  # else the live frame brings it
                    self.last_own[topic] = t_ns = self._log_time(topic, data)
                    log(data, t_ns, None)
        return forward

    def _on_frame(self, data):
        """A ``~/live_frame``: its followed topics onto their channels, at their log times.

        A topic seen in a frame for the first time drops its own DDS subscription; until
        the frames pass the last message that subscription brought, theirs are not handed
        on again (no message twice).
        """
        try:
            messages = self.frame_reader.messages(data)
        except ValueError as exc:
            self.get_logger().warning(f"{self.frame_topic}: {exc}; frame skipped",
                                      throttle_duration_sec=10.0)
            return
        for topic, payload in messages:
            if topic not in self.frame_topics:
                self.frame_topics.add(topic)
                if topic in self.subscriptions_dds and topic != "/clock":
                    self.destroy_subscription(self.subscriptions_dds.pop(topic))
                    self.handover[topic] = self.last_own.get(topic, -1)
            if self.followers.get(topic, 0) > 0 and topic in self.channels:
                t_ns = self._log_time(topic, payload)
                if topic in self.handover:
                    if t_ns <= self.handover[topic]:
                        continue
                    del self.handover[topic]
                self.channels[topic].base.log(bytes(payload), t_ns, None)

    def _log_time(self, topic, payload):
        """The log time (ns) of a message: its header stamp, else the last /clock."""
        if self.stamped[topic]:
            return decode_stamp_ns(payload)
        return self.log_time_ns or time.time_ns()

    def follow(self, topic, delta):
        """A client subscribed (+1) or unsubscribed (-1) ``topic``: queued for the executor."""
        with self.lock:
            self.pending.append((topic, delta))

    def _apply_follows(self):
        """Subscribe DDS for a topic's first client subscription, drop it after its last."""
        with self.lock:
            pending, self.pending = self.pending, []
        for topic, delta in pending:
            count = self.followers.get(topic, 0) + delta
            self.followers[topic] = count
            if count > 0 and topic not in self.subscriptions_dds \
                    and topic not in self.frame_topics:
                self.subscriptions_dds[topic] = self._subscribe(topic)
            elif count <= 0 and topic in self.subscriptions_dds and topic != "/clock":
                self.destroy_subscription(self.subscriptions_dds.pop(topic))
        self._follow_frames(any(n > 0 for n in self.followers.values()))

    def _follow_frames(self, wanted):
        """Subscribe the plant's ``~/live_frame`` while any topic is followed (if offered)."""
        if wanted and self.frame_offered and self.frame_sub is None:
            self.frame_sub = self.create_subscription(
                UInt8MultiArray, self.frame_topic, self._on_frame, BRIDGE_QOS, raw=True,
                event_callbacks=QUIET_SUB)
        elif not wanted and self.frame_sub is not None:
            self.destroy_subscription(self.frame_sub)
            self.frame_sub = None

    # ------------------------------------------------------------------ services
    def _service(self, name, type_name):
        request_text, response_text = service_definitions(type_name)
        package, _, short = type_name.split("/")
        srv_type = getattr(importlib.import_module(f"{package}.srv"), short)
        client = self.create_client(srv_type, name)
        schema = foxglove.ServiceSchema(
            type_name,
            request=foxglove.MessageSchema(encoding="cdr", schema=_schema(
                type_name + "_Request", request_text)),
            response=foxglove.MessageSchema(encoding="cdr", schema=_schema(
                type_name + "_Response", response_text)))

        def handler(request):
            msg = deserialize_message(request.payload, srv_type.Request)
            return serialize_message(wait_for(client.call_async(msg), f"service {name}"))

        return foxglove.Service(name, schema=schema, handler=handler)

    # ------------------------------------------------------------------ client publishing
    def advertise(self, client, channel):
        """A client channel on a command topic of the plant becomes a raw DDS publisher."""
        if channel.topic not in self.commands or channel.encoding != "cdr":
            self.get_logger().warning(f"Foxglove: client channel {channel.topic!r} "
                                      f"({channel.encoding}) refused: allowed the plant's "
                                      f"command topics (cdr): {', '.join(sorted(self.commands))}")
            return
        msg_type = message_class(self.commands[channel.topic])
        self.publishers_fg[(client.id, channel.id)] = self.create_publisher(
            msg_type, channel.topic, QOS)

    def unadvertise(self, client, channel_id):
        """Drop the publisher of a client channel."""
        pub = self.publishers_fg.pop((client.id, channel_id), None)
        if pub is not None:
            self.destroy_publisher(pub)

    def client_message(self, client, channel_id, data):
        """A client's message on an advertised command channel, onto DDS as it came."""
        pub = self.publishers_fg.get((client.id, channel_id))
        if pub is not None:
            pub.publish(bytes(data))

    def close(self):
        """Stop the WebSocket server."""
        self.server.stop()


class _Listener(foxglove.websocket.ServerListener):
    """The WebSocket server's callbacks, handed to the ``LiveView``."""

    def __init__(self, view):
        self.view = view

    def on_subscribe(self, client, channel):
        self.view.follow(channel.topic, +1)

    def on_unsubscribe(self, client, channel):
        self.view.follow(channel.topic, -1)

    def on_get_parameters(self, client, param_names, request_id=None):
        return self.view.params.get(param_names)

    def on_set_parameters(self, client, parameters, request_id=None):
        return self.view.params.set(parameters)

    def on_client_advertise(self, client, channel):
        self.view.advertise(client, channel)

    def on_client_unadvertise(self, client, client_channel_id):
        self.view.unadvertise(client, client_channel_id)

    def on_message_data(self, client, client_channel_id, data):
        self.view.client_message(client, client_channel_id, data)


def main(args=None):
    """Console script ``vce_live_view``."""
    return spin_node(LiveView, NODE_NAME, (), LiveView.close, args, CLI)


if __name__ == "__main__":
    sys.exit(main())
