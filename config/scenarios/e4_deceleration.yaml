# Paper experiment E4 (this project's definition): fuel 1.588 -> 0.988 kg/s over 2 s from 1 s.
name: E4_deceleration
duration_s: 10.0
ambient: {altitude_m: 0.0, mach: 0.0, isa_deviation_k: 0.0}
mode: double_bypass
commands:
  fuel_flow: [[0.0, 1.588], [1.0, 1.588], [3.0, 0.988], [10.0, 0.988]]
