# Paper experiment E1: steady states at 30 % ... 100 % of the design fuel flow in 5 % steps.
# Used by `vce_sim paper`/`vce_sim steady --sweep`; as a scenario it holds each level 10 s.
name: E1_steady_sweep
duration_s: 150.0
ambient: {altitude_m: 0.0, mach: 0.0, isa_deviation_k: 0.0}
mode: double_bypass
sweep_fuel_fraction: [0.30, 0.35, 0.40, 0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.75, 0.80,
                      0.85, 0.90, 0.95, 1.00]
design_fuel_flow_kg_s: 1.588
commands:
  fuel_flow: [[0.0, 0.4764], [150.0, 1.588]]
