"""The improved volumetric plant beside the Newton-Raphson plant, for comparison.

ros2 launch vce_ros nr_beside_improved.launch.py
/improved runs the improved volumetric dynamics (config/plant.yaml), /nr the Newton-Raphson
model (config/plant.yaml, then config/nr_plant.yaml: its 25 ms step); command both the same
way (e.g. /improved/cmd/fuel_flow and /nr/cmd/fuel_flow) and plot their outputs together.
"""
from launch import LaunchDescription
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """vce_plant in /improved and in /nr."""
    config = [FindPackageShare("vce_ros"), "config"]
    plant_yaml = PathJoinSubstitution([*config, "plant.yaml"])
    nr_yaml = PathJoinSubstitution([*config, "nr_plant.yaml"])
    return LaunchDescription([
        Node(package="vce_ros", executable="vce_plant", name="vce_plant",
             namespace="/improved", output="screen", parameters=[plant_yaml]),
        Node(package="vce_ros", executable="vce_plant", name="vce_plant", namespace="/nr",
             output="screen", parameters=[plant_yaml, nr_yaml]),
    ])
