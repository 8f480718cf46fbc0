"""The plant on the simulated clock and a scenario played into it.

ros2 launch vce_ros plant_scenario.launch.py scenario:=e3_fuel_ramp.yaml rtf:=5.0
(``scenario``: a file name in the package's config/scenarios; ``record``: an MCAP path or
'' for none). The plant ends the run when the scenario's commands are done.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """vce_plant (clock sim, stop_when commands_end) and vce_scenario in /vce."""
    scenario = PathJoinSubstitution([FindPackageShare("vce_ros"), "config", "scenarios",
                                     LaunchConfiguration("scenario")])
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="e2_fuel_cut.yaml",
                              description="scenario file in config/scenarios"),
        DeclareLaunchArgument("rtf", default_value="1.0",
                              description="real-time factor of model time (0 = flat out)"),
        DeclareLaunchArgument("record", default_value="",
                              description="MCAP run file ('' = no recording)"),
        Node(package="vce_ros", executable="vce_plant", name="vce_plant", namespace="/vce",
             output="screen",
             parameters=[PathJoinSubstitution([FindPackageShare("vce_ros"), "config",
                                               "plant.yaml"]),
                         {"clock": "sim",
                          "real_time_factor": LaunchConfiguration("rtf"),
                          "stop_when": "commands_end",
                          "record": LaunchConfiguration("record")}]),
        Node(package="vce_ros", executable="vce_scenario", name="vce_scenario",
             namespace="/vce", output="screen", arguments=[scenario],
             parameters=[{"use_sim_time": True}]),
    ])
