"""vce_ros: variable cycle engine plant for ROS 2."""

__version__ = "0.1.0"
