# Actuators and sensors of vce_plant (parameter devices_file; '' = this file). A file of
# your own may give only the values it changes: the others keep these defaults. Switch all
# actuators or all sensors off with the parameters actuators:=ideal, sensors:=ideal.
# Reasons for the values: vce_ros/devices/actuators.py and vce_ros/devices/sensors.py.
actuators:
  fuel_flow:                 # fuel metering valve (kg/s)
    enabled: true
    time_constant_s: 0.03    # first-order lag, s (0 = none)
    full_travel_s: 0.2       # rate limit: the whole travel in this time, s (0 = none)
    travel: []               # [lowest, highest] kg/s; [] = fuel_flow_min..fuel_flow_max
  nozzle_area:               # nozzle throat A8 actuators (m^2)
    enabled: true
    time_constant_s: 0.0
    full_travel_s: 2.0
    travel: []               # [] = A8_min..A8_max
  lpt_guide_area:            # LPT guide vane ALT actuators (m^2)
    enabled: true
    time_constant_s: 0.0
    full_travel_s: 1.0
    travel: []               # [] = ALT_min..ALT_max
sensors:
  seed: 1                    # of the Gaussian noise (same seed, same noise)
  sample_period_s: 0.01      # s, rounded to whole model steps (at least one)
  temperature:               # thermocouples on every published Tt (K)
    enabled: true
    time_constant_s: 1.0
    noise_std: 1.0           # K
    quantum: 0.5             # K (0 = no quantisation)
  pressure:                  # transducers on the published Pt and Ps (Pa)
    enabled: true
    time_constant_s: 0.015
    noise_std: 200.0
    quantum: 50.0
  speed:                     # speed pick-ups on nL, nH (rpm)
    enabled: true
    time_constant_s: 0.005
    noise_std: 1.0
    quantum: 0.5
  fuel_flow:                 # fuel flow meter (kg/s)
    enabled: true
    time_constant_s: 0.05
    noise_std: 0.002
    quantum: 0.001
  position:                  # A8 and ALT position transducers (m^2)
    enabled: true
    time_constant_s: 0.005
    noise_std: 0.0001
    quantum: 0.0001
