# vce_sim batch config/studies/degradation_sample.yaml --out degradation.parquet
# 100 engines of random wear (a C-MAPSS-like spread) at random flight conditions, E2, NR.
# Every component's efficiency and flow deltas drawn uniformly; seed 14.
name: degradation_sample
scenario: e2_fuel_cut
fixed: {solver: nr}
sample:
  n: 100
  seed: 14
  ranges:
    ambient.altitude_m: [0.0, 6000.0]
    ambient.mach: [0.0, 0.6]
    health.fan.efficiency: [-0.03, 0.0]
    health.fan.flow: [-0.03, 0.0]
    health.hpc.efficiency: [-0.03, 0.0]
    health.hpc.flow: [-0.03, 0.0]
    health.hpt.efficiency: [-0.03, 0.0]
    health.hpt.flow: [0.0, 0.02]
    health.lpt.efficiency: [-0.03, 0.0]
table: degradation.parquet
keep: failed
