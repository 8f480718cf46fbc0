"""The run-file format: ROS 2 run files (MCAP, rosbag2's layout) written, read and played.

Modules: runlog (the writer, and the reader's entry points), mcap_records (checked reading of
MCAP records, recover), cdr (direct CDR encoding and decoding of the plant's messages),
sample_frame (a sample's messages in one buffer), outputs (the plant's output and command
messages), qos (the QoS profiles recorded with each channel), command_table (command time
tables of a run file), playlist (what ``vce_replay`` plays), runfile (``vce_sim run --out``).

May import: ``vce_ros.engine``, ``vce_ros.devices``, ``vce_ros.plant``, ROS message packages,
of rclpy only ``rclpy.serialization`` and ``rclpy.qos`` (message bytes and QoS values, no ROS
graph), ``ament_index_python`` (message definitions), and modules of ``runs``.
"""
