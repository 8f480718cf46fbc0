# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, written by
# scripts/e4_adaptive.py / vce_ros.engine.tuning.adaptive.write_table. Volumes in m^3
# (order II, III, V), J of Eq. 20 against the 1 ms benchmark, run_wall_s:
# wall time of the 10 s run, lags in ms at 50 % of the speed change against
# the benchmark (+ = later), nr_rmse_pct: nL + nH RMSE % against CLM_NR at
# 1 ms. adaptive_volumes() interpolates linearly in log(step) on log(volume).
benchmark:
  solver: improved
  step_s: 0.001
  scenario: config/scenarios/e4_deceleration.yaml
labels:
- II
- III
- V
rows:
- step_s: 0.001
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.25
  J_untuned: 5.0
  J_tuned: 5.0
  run_wall_s: 0.10247351399993931
  note: benchmark (geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.039924658027265046
    III: 0.0020000000000000005
    V: 0.17592306943304253
  J_untuned: 4.9572703192720375
  J_tuned: 4.993673064833144
  run_wall_s: 0.05263747399976637
  tuning_wall_s: 44.43882445600002
  lag_nl_ms_untuned: 1.616084622141134
  lag_nl_ms_tuned: 4.136541825207729
  lag_nh_ms_untuned: -2.6886420659606447
  lag_nh_ms_tuned: 1.0935111892187432
  nr_rmse_pct_untuned: 0.04294357747655784
  nr_rmse_pct_tuned: 0.05188222558017192
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.005
  volumes_m3:
    II: 0.1174253511757395
    III: 0.0020000000000000005
    V: 0.0020000000000000005
  J_untuned: 4.767024875115472
  J_tuned: 4.926388795720635
  run_wall_s: 0.02184167299992623
  tuning_wall_s: 19.411841590000222
  lag_nl_ms_untuned: 6.463749368601057
  lag_nl_ms_tuned: 18.7965156215264
  lag_nh_ms_untuned: -10.631456648638293
  lag_nh_ms_tuned: 0.9887999153612714
  nr_rmse_pct_untuned: 0.09087192772834787
  nr_rmse_pct_tuned: 0.15113608242663823
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.01
  volumes_m3:
    II: 0.2477921495269211
    III: 0.0020002755618810705
    V: 0.002147937982429849
  J_untuned: 4.600429163940168
  J_tuned: 4.790685211477137
  run_wall_s: 0.012008056000013312
  tuning_wall_s: 10.193036066999866
  lag_nl_ms_untuned: 14.54354350293574
  lag_nl_ms_tuned: 41.7754630685101
  lag_nh_ms_untuned: -23.44031276410785
  lag_nh_ms_tuned: -0.0012571901983893241
  nr_rmse_pct_untuned: 0.17117535467457073
  nr_rmse_pct_tuned: 0.3115480523478821
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.02
  volumes_m3:
    II: 0.4924890417869604
    III: 0.002037895145317355
    V: 0.0020141325445157897
  J_untuned: 4.159631592189464
  J_tuned: 4.51100782728678
  run_wall_s: 0.006614328000068781
  tuning_wall_s: 7.600657816999956
  lag_nl_ms_untuned: 30.72552827128394
  lag_nl_ms_tuned: 85.50799883071569
  lag_nh_ms_untuned: -47.26328853625117
  lag_nh_ms_tuned: -0.006381982630587757
  nr_rmse_pct_untuned: 0.33322196272315413
  nr_rmse_pct_tuned: 0.621894654877562
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.025
  volumes_m3:
    II: 0.5295129654186336
    III: 0.0020000000000000005
    V: 0.0020000000000000005
  J_untuned: 3.992026832217123
  J_tuned: 4.382855593005911
  run_wall_s: 0.00538083799983724
  tuning_wall_s: 6.562816754000323
  lag_nl_ms_untuned: 38.841801345101956
  lag_nl_ms_tuned: 97.7022386540356
  lag_nh_ms_untuned: -58.13963451796367
  lag_nh_ms_tuned: -6.390803978397752
  nr_rmse_pct_untuned: 0.4149120373058566
  nr_rmse_pct_tuned: 0.7205485635076567
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
