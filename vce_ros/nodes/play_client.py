"""A player's side of ``~/play``: hand a command table to a plant, follow it to its end.

``vce_scenario`` and ``vce_replay`` do not publish their commands in time themselves (a
player's clock and the plant's model time drift apart, at any real-time factor): they wait
for the plant (``plant.plant_wait``), publish the whole table once on
``<namespace>/vce_plant/play`` (std_msgs/String, ``CommandTable.to_text``) and follow the
plant's ``~/events``: ``play NAME: ... from model time T0 s to T1 s`` (taken), ``play NAME
done at model time T1 s`` (done), or ``play refused: REASON``. The plant applies each command
at its model time (``plant.command_playback``), so the run is the same at any clock.
"""
from __future__ import annotations

import re
import time

from std_msgs.msg import String

from vce_ros.nodes.event_handlers import QUIET_PUB, QUIET_SUB
from vce_ros.plant.plant_wait import PlantWait
from vce_ros.runs.qos import QOS

STARTED = re.compile(r"^play (?P<name>.*?): \d+ commands .* from model time (?P<t0>[-\d.]+) s")


class PlayClient:
    """One table handed to the plant of ``namespace``; ``state`` tells how far it is.

    ``waiting`` (for the plant), ``sent``, ``playing`` (``start_model_s`` known), ``done``,
    ``failed`` (``error`` says why).
    """

    def __init__(self, node, namespace: str, table_text: str, name: str, wait_s: float,
                 also=(("", lambda: True),)):
        plant = f"{namespace.rstrip('/')}/vce_plant"
        self.node, self.text, self.name = node, table_text, name
        self.pub = node.create_publisher(String, f"{plant}/play", QOS, event_callbacks=QUIET_PUB)
        self.events_topic = f"{plant}/events"
        node.create_subscription(String, self.events_topic, self._on_event, QOS,
                                 event_callbacks=QUIET_SUB)
        self.also = also  # (what, ready) pairs the player needs besides the plant
        self.wait = PlantWait(f"plant subscribed to {self.pub.topic_name}"
                              + "".join(what for what, _ in also), wait_s, time.monotonic())
        node.get_logger().info(self.wait.announcement())
        self.state, self.error, self.start_model_s = "waiting", "", None

    def _ready(self) -> bool:
        return (self.pub.get_subscription_count() > 0
                and self.node.count_publishers(self.events_topic) > 0
                and all(ready() for _, ready in self.also))

    def tick(self) -> str:
        """Advance the hand-over; returns ``state``."""
        if self.state == "waiting":
            went = self.wait.update(self._ready(), time.monotonic())
            if went == "gave_up":
                self._fail(self.wait.failure())
            elif went == "go":
                self.pub.publish(String(data=self.text))
                self.state = "sent"
        elif self.state in ("sent", "playing") and self.pub.get_subscription_count() == 0:
            self._fail(f"the plant left before {self.name} was played to its end")
        return self.state

    def again(self):
        """Hand the same table over once more (``--loop``)."""
        self.pub.publish(String(data=self.text))
        self.state, self.start_model_s = "sent", None

    def _fail(self, text):
        self.state, self.error = "failed", text
        self.node.get_logger().error(text)

    def _on_event(self, msg):
        text = msg.data
        started = STARTED.match(text)
        if started and started["name"] == self.name and self.state == "sent":
            self.state, self.start_model_s = "playing", float(started["t0"])
            self.node.get_logger().info(text)
        elif text.startswith(f"play {self.name} done at") and self.state == "playing":
            self.state = "done"
            self.node.get_logger().info(text)
        elif text.startswith("play refused:") and self.state == "sent":
            self._fail(text)
