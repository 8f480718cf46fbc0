"""Command-line tools and reports: ``vce_sim`` and what it runs, no ROS graph.

Modules: cli (``vce_sim``), summaries (its human summaries), tune_cli, linear_cli and warmup
(subcommands), compare (run-file comparison), paper and paper_fidelity (the paper report),
transients (fidelity and robustness studies), batch, batch_faults and study (batch studies),
condition_args and volume_args (argument groups), plots (shared plotting), demo (the main
job; it starts the nodes as processes).

May import: every lower folder (``engine``, ``devices``, ``control``, ``plant``, ``runs``,
``nodes`` for their ``--help`` tables), ROS message packages and modules of ``tools``;
never rclpy.
"""
from vce_ros.engine.blas_threads import one_blas_thread

one_blas_thread()  # before any module of the package loads numpy: one BLAS thread a call
