# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, written by
# scripts/e4_adaptive.py / vce_ros.engine.adaptive.write_table. Volumes in m^3
# (order I_s, I_d, II, III, IV, V), J of Eq. 20 against the 1 ms benchmark,
# run_wall_s: wall time of the 10 s run, lags in ms at 50 % of the speed
# change against the benchmark (+ = later). adaptive_volumes() interpolates
# linearly in log(step) on log(volume) between rows.
benchmark:
  solver: improved
  step_s: 0.001
  scenario: config/scenarios/e4_deceleration.yaml
labels:
- I_s
- I_d
- II
- III
- IV
- V
rows:
- step_s: 0.001
  volumes_m3:
    I_s: 0.5
    I_d: 0.5
    II: 0.3
    III: 0.5
    IV: 0.5
    V: 1.0
  J_untuned: 5.0
  J_tuned: 5.0
  run_wall_s: 0.07332036500019967
  note: benchmark (reference volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    I_s: 0.49720859956128144
    I_d: 0.4883557543986179
    II: 0.3359670340755569
    III: 0.5017589431147002
    IV: 0.5064639730051801
    V: 1.0340851073908666
  J_untuned: 4.996299692811316
  J_tuned: 4.99964437855842
  run_wall_s: 0.035869225000169536
  tuning_wall_s: 48.222874262000005
  lag_nl_ms_untuned: -0.32044368577999194
  lag_nl_ms_tuned: 3.446105019628831
  lag_nh_ms_untuned: -0.4874763074889099
  lag_nh_ms_tuned: 3.1574877975137916
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.005
  volumes_m3:
    I_s: 0.48062287741354126
    I_d: 0.4610461997879371
    II: 0.44154636966834504
    III: 0.5071445935131094
    IV: 0.538321940789641
    V: 0.9777691599546517
  J_untuned: 4.956994496670475
  J_tuned: 4.995425734137006
  run_wall_s: 0.01633189099993615
  tuning_wall_s: 24.214035655000316
  lag_nl_ms_untuned: -1.2835419628038913
  lag_nl_ms_tuned: 13.990113844741359
  lag_nh_ms_untuned: -1.9551474983694472
  lag_nh_ms_tuned: 12.913893255785736
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.01
  volumes_m3:
    I_s: 0.6410535127618697
    I_d: 0.44501341443461256
    II: 0.6654385804666773
    III: 0.5448275005375446
    IV: 0.707147840865793
    V: 0.9169992813081352
  J_untuned: 4.664847248670143
  J_tuned: 4.972385998225782
  run_wall_s: 0.007817471999715053
  tuning_wall_s: 15.133443727999747
  lag_nl_ms_untuned: -2.8946925977297866
  lag_nl_ms_tuned: 36.8710202839746
  lag_nh_ms_untuned: -4.418765071106945
  lag_nh_ms_tuned: 26.54089818562788
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
