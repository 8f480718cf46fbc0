"""Two engines side by side, one plant per namespace (/left and /right).

ros2 launch vce_ros two_engines.launch.py
Each plant has its own topics, services and parameters under its namespace and its own
frame id (``left``, ``right``: the namespace without its slashes); both run on the wall
clock (on clock sim a single node may own /clock), their /diagnostics statuses are told
apart by the node names (hardware_id left/vce_plant, right/vce_plant).
"""
from launch import LaunchDescription
from launch.substitutions import PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

ENGINES = ("left", "right")


def generate_launch_description():
    """One vce_plant per engine namespace, each with the packaged plant.yaml."""
    plant_yaml = PathJoinSubstitution([FindPackageShare("vce_ros"), "config", "plant.yaml"])
    return LaunchDescription([
        Node(package="vce_ros", executable="vce_plant", name="vce_plant",
             namespace=f"/{engine}", output="screen",
             parameters=[plant_yaml])
        for engine in ENGINES])
