# vce_sim batch config/studies/envelope.yaml --out envelope.csv
# The E3 fuel ramp over the flight envelope (altitude x Mach x ISA deviation), CLM_NR.
# Where the engine trims and runs through, and its surge margins there.
name: envelope
scenario: e3_fuel_ramp
fixed: {solver: nr}
grid:
  ambient.altitude_m: [0.0, 3000.0, 6000.0, 9000.0, 12000.0]
  ambient.mach: [0.0, 0.4, 0.8, 1.2]
  ambient.isa_deviation_k: [-15.0, 0.0, 15.0]
table: envelope.csv
keep: failed
