"""Run files made offline and played back live.

Modules: runfile (``vce_sim run --out``), replay (``vce_replay``).

May import: ``vce_ros.engine``, ``vce_ros.plant`` (core, outputs, runlog, command_table,
node_main: a run file has the plant's messages and layout), rclpy and ROS message packages,
and modules of ``runs``.
"""
