"""Control laws, ROS-free: the example nL speed controller's law (unit-tested without ROS).

Modules: law (PI on nL, min-selected Tt4 and acceleration limiters, bumpless start). Its node
``vce_speed_controller`` is ``vce_ros.nodes.speed_controller``.

May import: the standard library, numpy and modules of ``control``; never rclpy or a ROS
message package.
"""
