# vce_plant as the NR node (Newton-Raphson component-level model): 25 ms step, 100 Hz.
# Only what differs from plant.yaml; give it after plant.yaml, whose values it overrides
# (rcl reads params files in order, the later file wins):
# vce_plant --ros-args --params-file config/plant.yaml --params-file config/nr_plant.yaml
/**:
  ros__parameters:
    solver: nr
    step: 0.025                # s
