"""vce_ros: variable cycle engine plant for ROS 2.

Folders, lowest first (a module imports only from its own folder or a lower one; enforced by
``test/test_layout.py``): ``engine`` (the ROS-free model) < ``devices`` and ``control``
(actuators, sensors, faults; the speed law) < ``plant`` (the live plant's ROS-free logic) <
``runs`` (the run-file format) < ``nodes`` (every rclpy node; the only folder that talks to a
ROS graph) < ``tools`` (``vce_sim`` and its reports) < ``docgen`` (the generated docs).
"""

__version__ = "0.1.0"
