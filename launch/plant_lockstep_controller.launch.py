"""The plant and the example speed controller closing the loop in lockstep.

ros2 launch vce_ros plant_lockstep_controller.launch.py nl_demand_rpm:=7200.0
Each sample period of model time is integrated once the controller has answered it
(docs/INTERFACE.md, Lockstep): deterministic, as fast as the two processes go.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """vce_plant (clock sim, sync lockstep) and vce_speed_controller (sync lockstep) in /vce."""
    return LaunchDescription([
        DeclareLaunchArgument("nl_demand_rpm", default_value="7200.0",
                              description="the controller's initial nL demand, rpm"),
        DeclareLaunchArgument("run_duration_s", default_value="20.0",
                              description="model time the plant runs for, s (0 = no end)"),
        DeclareLaunchArgument("record", default_value="",
                              description="MCAP run file ('' = no recording)"),
        Node(package="vce_ros", executable="vce_plant", name="vce_plant", namespace="/vce",
             output="screen",
             parameters=[{"clock": "sim", "sync": "lockstep",
                          "run_duration_s": LaunchConfiguration("run_duration_s"),
                          "record": LaunchConfiguration("record")}]),
        Node(package="vce_ros", executable="vce_speed_controller",
             name="vce_speed_controller", namespace="/vce", output="screen",
             parameters=[{"use_sim_time": True, "sync": "lockstep",
                          "nl_demand_rpm": LaunchConfiguration("nl_demand_rpm")}]),
    ])
