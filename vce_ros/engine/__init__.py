"""Engine model: plain Python + numba, no ROS imports."""
