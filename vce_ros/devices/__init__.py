"""The plant's devices around the model, ROS-free: what a control's hardware adds.

Modules: actuators (fuel metering valve, A8 and ALT actuators between commands and engine),
sensors (lags, noise and quantisation of what a controller reads), faults (injected faults on
the sensed and actuated paths), watchdog (the fuel command watchdog), device_set (their
configuration file and stepping together).

May import: ``vce_ros.engine`` and modules of ``devices``; never rclpy or a ROS message package.
"""
