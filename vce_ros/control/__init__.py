"""Closed-loop control: the speed control law and its node ``vce_speed_controller``.

Modules: law (ROS-free), node.

May import: ``vce_ros.engine``, ``vce_ros.plant`` (``node_main``), rclpy and ROS message
packages, and modules of ``control``.
"""
