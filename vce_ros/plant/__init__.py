"""The live plant's logic, ROS-free: what ``vce_plant`` does, unit-tested without a ROS graph.

Modules: param_table (every parameter, its range and checks), command_intake (command checks,
sample-and-hold, rejection bursts), step_timing (steps due on the clock, fast chunks, rate),
lockstep (publish grid, lockstep gate, sample join), limits (exceedances and the model's
status), start (parameter values -> the running model), recovery (stepping and recovery from
failed steps), trim (fuel flow of a target), scenario_params (the parameters a scenario sets),
offline (a scenario stepped offline, with or without devices).

May import: ``vce_ros.engine``, ``vce_ros.devices`` and modules of ``plant``; never rclpy or a
ROS message package.
"""
