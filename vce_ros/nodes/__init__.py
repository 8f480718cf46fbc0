"""Every rclpy node and player of vce_ros: the only package that talks to a ROS graph.

Modules: plant_node (``vce_plant``), speed_controller (``vce_speed_controller``),
scenario_player (``vce_scenario``), replay_player (``vce_replay``), node_main (the console-script
main of every node: command line, init, spin, shutdown), parameters (descriptors and
``--help`` of the plant's parameters), services (the plant's services and lockstep wiring),
diagnostics (the plant's ``/diagnostics``), event_handlers (no QoS event handlers),
dds_threads (Fast DDS's event threads at a low priority), type_support (message type supports
without ROS's code generator, which importing this package sets up), log_callers (rclpy's
loggers without source reading, which importing node_main sets up).

May import: rclpy and ROS message packages, every lower folder (``engine``, ``devices``,
``control``, ``plant``, ``runs``) and modules of ``nodes``; the nodes drive the ROS-free logic,
never the other way.
"""
from vce_ros.engine.blas_threads import one_blas_thread
from vce_ros.nodes.type_support import without_code_generator

one_blas_thread()  # before any module of the package loads numpy: one BLAS thread a node or player
without_code_generator()  # before any message's type support loads
