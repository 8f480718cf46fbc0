# Paper experiment E2: fuel 1.588 -> 0.988 kg/s linearly within 25 ms, starting at 1 s.
name: E2_fuel_cut
duration_s: 6.0
ambient: {altitude_m: 0.0, mach: 0.0, isa_deviation_k: 0.0}
mode: double_bypass
commands:
  fuel_flow: [[0.0, 1.588], [1.0, 1.588], [1.025, 0.988], [6.0, 0.988]]
