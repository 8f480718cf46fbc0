"""The QoS profiles of vce_ros's topics: one place, every node and run file uses them.

``QOS`` (commands, outputs, /clock, events): reliable, volatile, keep last 10: a late
subscriber gets no history, a slow one the last tenth of a second at 100 Hz. ``ACK_QOS``
(lockstep acks): the same with depth 100, so no ack of a burst is dropped. ``FAULTS_QOS``
(the plant's ``faults`` topic, published on every change): reliable, transient local, keep
last 1, so a subscriber that comes late gets the faults injected now.

Value types only (``rclpy.qos``, no ROS graph): a run file records them as each channel's
``offered_qos_profiles``. The nodes' event handlers are ``nodes.event_handlers``.
"""
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=10,
                 reliability=QoSReliabilityPolicy.RELIABLE,
                 durability=QoSDurabilityPolicy.VOLATILE)
ACK_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=100,
                     reliability=QoSReliabilityPolicy.RELIABLE,
                     durability=QoSDurabilityPolicy.VOLATILE)
FAULTS_QOS = QoSProfile(history=QoSHistoryPolicy.KEEP_LAST, depth=1,
                        reliability=QoSReliabilityPolicy.RELIABLE,
                        durability=QoSDurabilityPolicy.TRANSIENT_LOCAL)
