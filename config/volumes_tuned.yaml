# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, written by
# scripts/e4_adaptive.py / vce_ros.engine.tuning.adaptive.write_table. Volumes in m^3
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
    I_s: 1.0
    I_d: 1.0
    II: 0.9
    III: 1.5
    IV: 1.5
    V: 3.0
  J_untuned: 5.0
  J_tuned: 5.0
  run_wall_s: 0.07447462499931135
  note: benchmark (reference volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    I_s: 0.9980365624621289
    I_d: 0.9995704394451184
    II: 0.8997765117183392
    III: 1.4992245692139938
    IV: 1.484967153174331
    V: 2.9520342747766213
  J_untuned: 4.999746093717928
  J_tuned: 4.999981614970677
  run_wall_s: 0.03608802999951877
  tuning_wall_s: 46.161167423000734
  lag_nl_ms_untuned: -0.2721610863867241
  lag_nl_ms_tuned: 0.09839911760778364
  lag_nh_ms_untuned: -0.404282560451108
  lag_nh_ms_tuned: -0.20565442299402825
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.005
  volumes_m3:
    I_s: 0.9730017009651516
    I_d: 0.9719759153146219
    II: 0.9032185976890699
    III: 1.4955225052907863
    IV: 1.3897770364494069
    V: 2.997361950531097
  J_untuned: 4.995669019398986
  J_tuned: 4.999795643937041
  run_wall_s: 0.014111812999544782
  tuning_wall_s: 19.74986568500026
  lag_nl_ms_untuned: -1.0894522537538975
  lag_nl_ms_tuned: 0.4279293453102184
  lag_nh_ms_untuned: -1.6200088384072941
  lag_nh_ms_tuned: 0.032996016425368424
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.01
  volumes_m3:
    I_s: 0.9267900608787482
    I_d: 0.9334901874216534
    II: 0.8993493383716742
    III: 1.4877330613200341
    IV: 1.2374074433731386
    V: 2.892633312757177
  J_untuned: 4.975448132758979
  J_tuned: 4.998731955125299
  run_wall_s: 0.007209488000626152
  tuning_wall_s: 11.48871632600003
  lag_nl_ms_untuned: -2.4541101804822496
  lag_nl_ms_tuned: 0.5608693086509575
  lag_nh_ms_untuned: -3.657353774283001
  lag_nh_ms_tuned: -0.1293287827899281
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
