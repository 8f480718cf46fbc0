# Paper experiment E3: fuel 1.2 -> 1.588 kg/s linearly over 0.5 s, starting at 3 s.
name: E3_fuel_ramp
duration_s: 6.0
ambient: {altitude_m: 0.0, mach: 0.0, isa_deviation_k: 0.0}
mode: double_bypass
commands:
  fuel_flow: [[0.0, 1.2], [3.0, 1.2], [3.5, 1.588], [6.0, 1.588]]
