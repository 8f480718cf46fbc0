"""vce_ros: variable cycle engine plant for ROS 2.

Folders, lowest first (a module imports only from its own folder or a lower one; enforced by
``test/test_layout.py``): ``engine`` (ROS-free model) < ``plant`` (the live plant node, its
messages and run-file writer) < ``runs`` and ``control`` < ``tools`` (``vce_sim`` and reports).
"""

__version__ = "0.1.0"
