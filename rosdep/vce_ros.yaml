# rosdep keys of the vce_ros dependencies that ros/rosdistro's rosdep/python.yaml does not
# have (pip packages; the versions are requirements.txt's). numba has an apt key there
# (python3-numba), but Debian bookworm's and Ubuntu noble's packages predate numba 0.60.
# Add this file to rosdep's sources (README, "rosdep and colcon"):
#   echo "yaml file://$PWD/rosdep/vce_ros.yaml" | \
#     sudo tee /etc/ros/rosdep/sources.list.d/50-vce-ros.list && rosdep update
python3-numba-pip:
  debian:
    pip:
      packages: [numba]
  ubuntu:
    pip:
      packages: [numba]
python3-mcap-pip:
  debian:
    pip:
      packages: [mcap]
  ubuntu:
    pip:
      packages: [mcap]
python3-control-pip:
  debian:
    pip:
      packages: [control]
  ubuntu:
    pip:
      packages: [control]
python3-dask-distributed-pip:
  debian:
    pip:
      packages: [dask, distributed]
  ubuntu:
    pip:
      packages: [dask, distributed]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-foxglove-sdk-pip:
  debian:
    pip:
      packages: [foxglove-sdk]
  ubuntu:
    pip:
      packages: [foxglove-sdk]
python3-pythonfmu-pip:
  debian:
    pip:
      packages: [pythonfmu]
  ubuntu:
    pip:
      packages: [pythonfmu]
python3-fmpy-pip:
  debian:
    pip:
      packages: [fmpy]
  ubuntu:
    pip:
      packages: [fmpy]
