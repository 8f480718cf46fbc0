# E7-like reheat cycle (this project's): at sea level static, design fuel, the afterburner lights at 1 s (a step to minimum reheat in 50 ms), ramps to max reheat (Tt7 at the 2050 K limit, engine.reheat.max_reheat) from 1.5 to 2.5 s with the C-D nozzle opening to full expansion, holds, and is cancelled at 4.5 s (fuel off in 0.5 s, nozzle back to convergent).
# The throat A8 follows the reheat schedule (afterburner.throat_schedule), so the fan's
# operating point holds throughout.
name: E7_reheat
duration_s: 7.0
mode: double_bypass
commands:
  fuel_flow: [[0.0, 1.588]]
  afterburner_fuel_flow: [[0.0, 0.0], [1.0, 0.0], [1.05, 0.5], [1.5, 0.5], [2.5, 3.489], [4.5, 3.489], [5.0, 0.0]]
  nozzle_exit_ratio: [[0.0, 1.0], [1.5, 1.0], [2.5, 1.250], [4.5, 1.250], [5.0, 1.0]]
