"""No QoS event handlers on vce_ros's publishers and subscriptions (``QUIET_PUB``, ``QUIET_SUB``).

rclpy's defaults add two waitables (incompatible QoS, incompatible type) to every publisher
and subscription, which the executor walks on every wait: a spin of a node of the
controller's size costs about 350 us with them, 240 us without
(``scripts/bench_rclpy_costs.py``).
"""
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks

QUIET_PUB = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUB = SubscriptionEventCallbacks(use_default_callbacks=False)
