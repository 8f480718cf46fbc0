"""The QoS profiles of vce_ros's topics: one place, every node uses them.

``QOS`` (commands, outputs, /clock, events): reliable, volatile, keep last 10: a late
subscriber gets no history, a slow one the last tenth of a second at 100 Hz. ``ACK_QOS``
(lockstep acks): the same with depth 100, so no ack of a burst is dropped. ``FAULTS_QOS``
(the plant's ``faults`` topic, published on every change): reliable, transient local, keep
last 1, so a subscriber that comes late gets the faults injected now.

``QUIET_PUB`` and ``QUIET_SUB``: no QoS event handlers. rclpy's defaults add two waitables
(incompatible QoS, incompatible type) to every publisher and subscription, which the
executor walks on every wait: a spin of a node of the controller's size costs about 350 us
with them, 240 us without (``scripts/bench_rclpy_costs.py``).
"""
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=10,
                 reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)
ACK_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=100,
                     reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.VOLATILE)
FAULTS_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                        reliability=QoSReliabilityPolicy.RELIABLE,
                        durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
