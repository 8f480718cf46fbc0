"""The live plant ``vce_plant`` and the pieces every node and run file shares.

Modules: core (ROS-free plant logic), limits (exceedances of an operating point), recovery
(ROS-free stepping and recovery from failed steps), node (the ``vce_plant`` node), outputs
(output and command messages) and cdr (their CDR encoding), runlog and mcap_records (run-file
writer and reader), command_table (command tables from a run file), node_main (the main of
every node), scenario_player (``vce_scenario``).

May import: ``vce_ros.engine``, rclpy and ROS message packages, and modules of ``plant``.
The run log lives here (not in ``runs``) because the plant node writes run files itself.
"""
