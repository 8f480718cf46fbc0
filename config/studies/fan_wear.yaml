# vce_sim batch config/studies/fan_wear.yaml --out fan_wear.csv
# Fan efficiency loss from 0 to 4 % on the E3 fuel ramp, NR and CLM_ImV: thrust, Tt4, SFC.
name: fan_wear
scenario: e3_fuel_ramp
grid:
  health.fan.efficiency: [0.0, -0.01, -0.02, -0.03, -0.04]
  solver: [nr, improved]
table: fan_wear.csv
keep: none
