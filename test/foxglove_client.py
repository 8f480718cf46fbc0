"""A Foxglove WebSocket protocol client for tests and benchmarks (``websockets``, ``rosbags``).

It speaks the protocol itself (``foxglove.sdk.v1``): JSON control messages, binary message
data (op 1), time (op 2) and service call responses (op 3); the messages are decoded with
the schemas the server advertised (``rosbags``' ros2msg parser and CDR reader), not with the
plant's own classes.
"""
from __future__ import annotations

import json
import struct
import time

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"
OP_MESSAGE, OP_TIME, OP_SERVICE_RESPONSE = 1, 2, 3  # server binary opcodes
OP_CLIENT_MESSAGE, OP_SERVICE_REQUEST = 1, 2  # client binary opcodes


def _msg_name(name):
    """The name rosbags keeps a type under: a service half (pkg/srv/X_Request) as a msg."""
    return name.replace("/srv/", "/msg/")


class FoxgloveClient:
    """One connection: what the server advertised, the messages of the subscriptions."""

    def __init__(self, port, timeout=30.0):
        end = time.monotonic() + timeout
        while True:
            try:
                self.ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                  max_size=None, open_timeout=5)
                break
            except OSError:
                if time.monotonic() > end:
                    raise
                time.sleep(0.2)
        self.info = None
        self.channels = {}  # topic -> advertised channel
        self.services = {}  # name -> advertised service
        self.subscriptions = {}  # subscription id -> topic
        self.messages = {}  # topic -> [(log time ns, payload)]
        self.times = []  # time op timestamps, ns
        self.json = []  # other JSON messages
        self.responses = {}  # call id -> payload
        self.typestore = get_typestore(Stores.EMPTY)
        self._registered = set()

    def pump(self, timeout=0.05):
        """Handle whatever arrives for ``timeout`` s (at most one message waited for)."""
        end = time.monotonic() + timeout
        while True:
            try:
                data = self.ws.recv(timeout=max(0.0, end - time.monotonic()))
            except TimeoutError:
                return
            self._handle(data)

    def _handle(self, data):
        if isinstance(data, str):
            msg = json.loads(data)
            op = msg["op"]
            if op == "serverInfo":
                self.info = msg
            elif op == "advertise":
                self.channels.update({c["topic"]: c for c in msg["channels"]})
            elif op == "advertiseServices":
                self.services.update({s["name"]: s for s in msg["services"]})
            else:
                self.json.append(msg)
            return
        op = data[0]
        if op == OP_MESSAGE:
            sub, log_time = struct.unpack_from("<IQ", data, 1)
            self.messages.setdefault(self.subscriptions[sub], []).append((log_time, data[13:]))
        elif op == OP_TIME:
            self.times.append(struct.unpack_from("<Q", data, 1)[0])
        elif op == OP_SERVICE_RESPONSE:
            _, call, n = struct.unpack_from("<III", data, 1)
            self.responses[call] = data[13 + n:]

    def wait(self, pred, timeout, what):
        """Pump until ``pred()``; AssertionError after ``timeout`` s."""
        end = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > end:
                raise AssertionError(f"timed out after {timeout} s waiting for {what}")
            self.pump()

    def subscribe(self, topics):
        """Subscribe to advertised ``topics`` (their schemas registered for decoding)."""
        subs = []
        for topic in topics:
            channel = self.channels[topic]
            sub = len(self.subscriptions) + 1
            self.subscriptions[sub] = topic
            self.register(channel["schemaName"], channel["schema"])
            subs.append({"id": sub, "channelId": channel["id"]})
        self.send_json({"op": "subscribe", "subscriptions": subs})

    def register(self, name, schema):
        """Register a ros2msg schema (with its dependencies) under ``name`` for decoding."""
        if name not in self._registered:
            self.typestore.register(get_types_from_msg(schema, _msg_name(name)))
            self._registered.add(name)

    def decode(self, name, payload):
        """A CDR payload of type ``name`` (registered) as a rosbags message."""
        return self.typestore.deserialize_cdr(bytes(payload), _msg_name(name))

    def decoded(self, topic):
        """The messages received on ``topic``, decoded with its advertised schema."""
        name = self.channels[topic]["schemaName"]
        return [self.decode(name, p) for _, p in self.messages.get(topic, [])]

    def send_json(self, msg):
        self.ws.send(json.dumps(msg))

    def advertise(self, channel_id, topic, schema_name):
        """Advertise a client channel (cdr)."""
        self.send_json({"op": "advertise", "channels": [
            {"id": channel_id, "topic": topic, "encoding": "cdr", "schemaName": schema_name}]})

    def publish(self, channel_id, payload):
        """A message on an advertised client channel."""
        self.ws.send(struct.pack("<BI", OP_CLIENT_MESSAGE, channel_id) + payload)

    def call_service(self, name, call_id, payload):
        """Send a service call request (cdr) to the advertised service ``name``."""
        service_id = self.services[name]["id"]
        self.ws.send(struct.pack("<BIII", OP_SERVICE_REQUEST, service_id, call_id, 3)
                     + b"cdr" + payload)

    def close(self):
        self.ws.close()
