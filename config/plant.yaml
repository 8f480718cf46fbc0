# vce_plant, improved volumetric plant: 1 ms step, 100 Hz publishing, wall clock.
# Every value here is the node's own default (test_plant_core checks it): a starting point
# to edit, not a different configuration.
# vce_plant --ros-args --params-file config/plant.yaml   (or ros2 run vce_ros vce_plant ...)
/**:
  ros__parameters:
    solver: improved
    step: 0.001                # s
    publish_rate: 100.0        # Hz
    clock: wall                # wall | sim (sim publishes /clock)
    real_time_factor: 1.0      # clock sim only; 0 = as fast as possible
    mode: double_bypass        # initial mode; then cmd/mode
    altitude_m: 0.0
    mach: 0.0
    isa_deviation_k: 0.0
    initial_fuel_flow: 1.588   # kg/s; then cmd/fuel_flow
    # A8 and ALT (m^2) default to the engine's design values, and the accepted command ranges
    # (fuel_flow_min/max, A8_min/max, ALT_min/max) to the engine's (docs/INTERFACE.md): set
    # them here to widen or narrow a range
    published_stations: ["2", "21", "13", "224", "3", "4", "6", "163", "65", "7", "8"]
    volumes_mode: reference    # reference (engine volumes) | adaptive (tuned for the step)
    engine: ""                 # "" = packaged engine config/engine/vce_generic.yaml
    record: ""                 # MCAP path, "" = no recording
    tt4_limit_k: 1900.0
    overspeed_limit: 1.05      # fraction of design speed
    surge_margin_min: 0.05
    command_policy: reject     # reject | saturate (clamp to the command range and count)
    actuators: modelled        # modelled (config/devices.yaml) | ideal: commands act at once
    sensors: modelled          # modelled | ideal: the sensed/ topics carry the true values
    devices_file: ""           # actuators and sensors YAML over config/devices.yaml
    command_timeout_s: 0.0     # fuel command watchdog, s of model time (0 = off)
    watchdog_action: hold      # hold | safe_fuel (command safe_fuel_flow)
    safe_fuel_flow: 0.3        # kg/s
