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
  run_wall_s: 0.09969424799965054
  note: benchmark (geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.060209317931952645
    III: 0.018
    V: 0.25
  J_untuned: 4.957270333174246
  J_tuned: 4.987813006084482
  run_wall_s: 0.05338338299998213
  tuning_wall_s: 49.724228061000304
  lag_nl_ms_untuned: 1.6160846227104564
  lag_nl_ms_tuned: 6.306447094260204
  lag_nh_ms_untuned: -2.688642066291491
  lag_nh_ms_tuned: 0.842344180526089
  nr_rmse_pct_untuned: 0.04294357746446839
  nr_rmse_pct_tuned: 0.06702209914900235
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.005
  volumes_m3:
    II: 0.14027383257576154
    III: 0.018
    V: 0.25
  J_untuned: 4.767024892909316
  J_tuned: 4.91105725455366
  run_wall_s: 0.022539074999713193
  tuning_wall_s: 20.819922877999943
  lag_nl_ms_untuned: 6.463749368879945
  lag_nl_ms_tuned: 20.366514418233894
  lag_nh_ms_untuned: -10.63145664889853
  lag_nh_ms_tuned: -8.00600739037094e-05
  nr_rmse_pct_untuned: 0.09087192687307799
  nr_rmse_pct_tuned: 0.1639713777181182
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.01
  volumes_m3:
    II: 0.27958166686622016
    III: 0.018
    V: 0.25
  J_untuned: 4.600429259256515
  J_tuned: 4.773946446821357
  run_wall_s: 0.012620064000202547
  tuning_wall_s: 11.39517593399978
  lag_nl_ms_untuned: 14.5435435033483
  lag_nl_ms_tuned: 44.358686763730674
  lag_nh_ms_untuned: -23.44031276426928
  lag_nh_ms_tuned: 0.0004630002692351809
  nr_rmse_pct_untuned: 0.1711753544833071
  nr_rmse_pct_tuned: 0.33043788316340184
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.02
  volumes_m3:
    II: 0.5197288350215922
    III: 0.018
    V: 0.25
  J_untuned: 4.159631613518208
  J_tuned: 4.494476150139701
  run_wall_s: 0.009182887999941158
  tuning_wall_s: 6.77606985400007
  lag_nl_ms_untuned: 30.72552827141628
  lag_nl_ms_tuned: 87.54765004528942
  lag_nh_ms_untuned: -47.26328853635997
  lag_nh_ms_tuned: -0.002237370392954574
  nr_rmse_pct_untuned: 0.3332219628311728
  nr_rmse_pct_tuned: 0.637712269239967
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.025
  volumes_m3:
    II: 0.6218964664987233
    III: 0.018
    V: 0.25
  J_untuned: 3.99202698001625
  J_tuned: 4.37571673341294
  run_wall_s: 0.005397731000357453
  tuning_wall_s: 7.661095869000292
  lag_nl_ms_untuned: 38.84180134525694
  lag_nl_ms_tuned: 106.93479069016743
  lag_nh_ms_untuned: -58.139634518234786
  lag_nh_ms_tuned: 0.00452129927763778
  nr_rmse_pct_untuned: 0.41491203726585324
  nr_rmse_pct_tuned: 0.778975756923834
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
