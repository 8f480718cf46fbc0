# Generic double-bypass variable cycle engine, F110/F120 thrust class.
# Design point: sea level static ISA, double-bypass, fuel flow 1.588 kg/s (the paper's).
# Figures chosen inside the ranges of MODEL.md section 3; reasons in README "Design point".
name: vce_generic
design:
  altitude_m: 0.0
  mach: 0.0
  isa_deviation_k: 0.0
  fuel_flow_kg_s: 1.588
  fan_inlet_flow_kg_s: 88.0        # W2
  second_bypass_fraction: 0.10     # W13 / W2 (MSV open)
  first_bypass_fraction: 0.26      # W27 / W24 (share of CDFS flow)
  pressure_ratio: {fan: 3.7, cdfs: 1.25, hpc: 6.3}
  efficiency: {fan: 0.86, cdfs: 0.87, hpc: 0.855, hpt: 0.89, lpt: 0.905}
  speed_rpm: {low: 8000.0, high: 13500.0}
  # mixer-inlet Mach numbers of the outer streams at design; the inner-stream areas follow
  # from static pressure balance
  mixer_outer_mach: {front_13: 0.30, rear_163: 0.25}
losses:                             # total pressure recoveries
  inlet: 0.99                       # 0 -> 2
  fan_cdfs_duct: 0.99               # 21 -> 22
  second_bypass: 0.99               # 21 -> 13 (MSV open)
  first_bypass: 0.90                # sigma1 (FVABI inner throttling incl.), 24/27 -> 224
  cdfs_hpc_duct: 0.99               # 24 -> 25
  combustor: 0.95                   # sigma2, 3 -> 4
  hpt_lpt_duct: 0.98                # sigma3, 42 -> 44
  lpt_mixer_duct: 0.99              # sigma4, 5 -> 6
  rear_bypass: 0.97                 # 15 -> 163
  afterburner: 0.96                 # sigma5, 65 -> 7 (dry)
combustor:
  efficiency: 0.99
  fuel_temperature_k: 298.15
shafts:
  inertia_low_kg_m2: 10.0
  inertia_high_kg_m2: 3.0
  mech_efficiency_low: 0.99
  mech_efficiency_high: 0.99
  power_offtake_w: 0.0              # accessories/generator offtake from the high shaft, W
# Air taken from the HPC exit W3 (MODEL.md 3.6, engine/components/bleed.py): a fighter's
# customer bleed (cabin, avionics cooling) and the turbine cooling (Walsh & Fletcher ch. 5, 7)
# (typical shares of a fighter near 1800 K combustor exit: NGV 6 %, HPT rotor 4 %, LPT 2 %)
bleeds:
  customer_bleed_of_w3: 0.01        # overboard, leaves the engine
  hpt_ngv_cooling_of_w3: 0.06       # re-enters ahead of the HPT rotor (does work there)
  hpt_rotor_cooling_of_w3: 0.04     # re-enters behind the HPT rotor (no work)
  lpt_cooling_of_w3: 0.02           # re-enters behind the LPT (no work)
nozzle:
  discharge_coefficient: 0.98
  velocity_coefficient: 0.985
# accepted command ranges: fuel from about idle (nL 42 % of design) to the overspeed region
# (nL 107 % at 1.8 kg/s); nozzle and LPT guide areas as fractions of their design values, as
# far as the maps hold a steady state at every fuel flow and mode in range (at idle a nozzle
# opened further drives the CDFS to a pressure ratio of 1; at design fuel A8 x 1.15 holds)
limits:
  fuel_flow_kg_s: [0.30, 1.80]
  nozzle_area_of_design: [0.80, 1.02]
  lpt_guide_area_of_design: [0.90, 1.10]
  cdfs_igv_angle_rad: [-0.17, 0.79]   # CDFS inlet guide vane, -10 (open) .. 45 deg (closed)
  fvabi_area_of_design: [0.30, 1.72]  # first-bypass inlet of the front mixer (of design;
                                      # 1.72: the whole mixer area a15)
  rvabi_area_of_design: [0.50, 1.60]  # bypass inlet of the rear mixer (of design)
msv:
  rate_per_s: 0.5                   # opening change per second (full travel in 2 s)
# Variable geometry (MODEL.md 3.4, engine/components/geometry.py): the default schedules, design
# (double-bypass) value + (1 - MSV opening) x the single-bypass departure, and the CDFS guide
# vane's map factors: flow x (1 - k_w d), PR - 1 x (1 - k_pr d), efficiency x (1 - k_eta d^2),
# d the angle from the design angle (rad, positive closing)
variable_geometry:
  igv_design_angle_rad: 0.35          # double-bypass setting (20 deg closed): the map's design
  igv_single_bypass_angle_rad: 0.30   # single-bypass, design corrected speed: opened 3 deg
  igv_closing_per_speed_rad: -2.0     # single-bypass closing per unit fall of CDFS corrected
                                      # speed (negative: it opens, the first bypass opening too)
  igv_flow_per_rad: 0.3
  igv_pressure_rise_per_rad: 0.5
  igv_efficiency_per_rad2: 0.3
  fvabi_single_bypass_of_design: 0.62  # first-bypass inlet area in single-bypass mode
  fvabi_opening_per_speed_of_design: 1.5  # its opening per unit fall of fan corrected speed
  rvabi_single_bypass_of_design: 1.5   # rear-mixer bypass inlet area in single-bypass mode
maps:
  fan: ../maps/fan.map
  cdfs: ../maps/cdfs.map
  hpc: ../maps/hpc.map
  hpt: ../maps/hpt.map
  lpt: ../maps/lpt.map
# Gas-path geometry of the ducts that hold the volumes of the volumetric models: flow area
# (m^2) and length (m); each reference volume is area x length. Representative of an
# F110-class engine (the rear part of a compact annular combustor, a short inter-turbine
# duct, the rear section of a 0.8 m afterburner), chosen by this project, not measured; each
# holds a few ms of flow at design (docs/MODEL.md, section 4.3).
geometry:
  fan_cdfs_duct: {area_m2: 0.25, length_m: 0.15}     # I,s   21 -> 22
  first_bypass: {area_m2: 0.10, length_m: 0.90}      # I,d   24 -> 224
  combustor_rear: {area_m2: 0.14, length_m: 0.14}    # II    32 -> 4
  hpt_lpt_duct: {area_m2: 0.15, length_m: 0.12}      # III   43 -> 44
  lpt_mixer_duct: {area_m2: 0.28, length_m: 0.30}    # IV    5 -> 6
  afterburner_rear: {area_m2: 0.50, length_m: 0.50}  # V     67 -> 7
# Virtual volumes (m^3) of the conventional model CLM_V, in the paper's size class (its
# Table 3): with Eq. 12 outflows at the mixers that model needs volumes this large to stay
# stable; they hold 30-150 ms of flow and slow its transients (measured against NR in the
# paper report). The improved model uses the geometric volumes above.
conventional_volumes_m3: {I_s: 1.0, I_d: 1.0, II: 0.9, III: 1.5, IV: 1.5, V: 3.0}
# health deltas (relative to the new engine, 0 = new; C-MAPSS convention), -0.2..+0.05 each;
# optional: an absent component or quantity is 0
health:
  fan: {efficiency: 0.0, flow: 0.0}
  cdfs: {efficiency: 0.0, flow: 0.0}
  hpc: {efficiency: 0.0, flow: 0.0}
  hpt: {efficiency: 0.0, flow: 0.0}
  lpt: {efficiency: 0.0, flow: 0.0}
