<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vce_ros</name>
  <version>0.1.0</version>
  <description>Double-bypass variable cycle engine plant (improved volumetric dynamics, conventional volumetric and Newton-Raphson component-level models) as a ROS 2 node, with MCAP run logging and offline tools.</description>
  <maintainer email="dev@vce-ros.invalid">vce_ros developers</maintainer>
  <license>Apache-2.0</license>

  <!-- Every key is a rosdep key: ROS packages and ros/rosdistro rosdep/python.yaml keys, or
       (the -pip keys) rosdep/vce_ros.yaml of this package; README, "rosdep and colcon".
       test/test_packaging.py checks each import of vce_ros, launch/ and test/ against them. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-numba-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-control-pip</exec_depend>
  <!-- vce_sim batch/tune: dask[distributed] for its scheduler option, pyarrow for Parquet -->
  <exec_depend>python3-dask-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <!-- vce_live_view: the Foxglove WebSocket server -->
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <!-- vce_sim fmu: builds the FMI 2.0 co-simulation FMU -->
  <exec_depend>python3-pythonfmu-pip</exec_depend>

  <test_depend>builtin_interfaces</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-pytest-xdist</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-ruff-pip</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>python3-fmpy-pip</test_depend>
  <test_depend>python3-packaging</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
