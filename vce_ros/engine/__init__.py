"""Engine model: plain Python + numba, no ROS imports.

Lives here: ``thermo`` (gas properties, gas dynamics, atmosphere), ``components`` (combustor,
nozzle, turbomachines, shafts, mixer, volumes), ``maps`` (map tables and the map generator),
``solvers`` (flow path, NR, volumetric, steady state, simulation driver), ``tuning`` (adaptive
volumes, co-operating lines, PSO), and at this level ``definition`` (engine YAML, design
point), ``scenario`` (scenario files), ``jit`` (numba's njit, a cheaper numba start) and
``cache_files`` (cache files written whole).

May import: the standard library, numpy, numba, yaml and other modules of ``vce_ros.engine``;
never rclpy, a ROS message package or any other part of ``vce_ros``.
"""
