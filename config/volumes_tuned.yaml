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
  run_wall_s: 0.09388128699993104
  note: benchmark (geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.03616447004081754
    III: 0.018
    V: 0.25
  J_untuned: 4.957270466915443
  J_tuned: 4.978376942094327
  run_wall_s: 0.047623482999370026
  tuning_wall_s: 49.222880705000534
  lag_nl_ms_untuned: 1.6160846221242586
  lag_nl_ms_tuned: 3.53051633232937
  lag_nh_ms_untuned: -2.688642066294822
  lag_nh_ms_tuned: -1.2487159357272848
  nr_rmse_pct_untuned: 0.04294357746460398
  nr_rmse_pct_tuned: 0.05234952543756323
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.005
  volumes_m3:
    II: 0.09378179264754692
    III: 0.018
    V: 0.25
  J_untuned: 4.767025446310274
  J_tuned: 4.89396268373298
  run_wall_s: 0.023424918000273465
  tuning_wall_s: 19.21168115599994
  lag_nl_ms_untuned: 6.463749368428751
  lag_nl_ms_tuned: 15.021547448351491
  lag_nh_ms_untuned: -10.631456649117021
  lag_nh_ms_tuned: -4.099208284443101
  nr_rmse_pct_untuned: 0.0908719268741246
  nr_rmse_pct_tuned: 0.1342008862027009
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.01
  volumes_m3:
    II: 0.20513888413345424
    III: 0.018
    V: 0.25
  J_untuned: 4.6004295261062955
  J_tuned: 4.749587457771367
  run_wall_s: 0.013239662000160024
  tuning_wall_s: 10.256125793000137
  lag_nl_ms_untuned: 14.543543503081402
  lag_nl_ms_tuned: 35.87129752192686
  lag_nh_ms_untuned: -23.440312764227087
  lag_nh_ms_tuned: -6.723806082328476
  nr_rmse_pct_untuned: 0.17117535448484317
  nr_rmse_pct_tuned: 0.2814612210364376
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.02
  volumes_m3:
    II: 0.27952842400528816
    III: 0.018
    V: 0.25
  J_untuned: 4.159632268140249
  J_tuned: 4.440157350668054
  run_wall_s: 0.0064485299999432755
  tuning_wall_s: 9.01691054999992
  lag_nl_ms_untuned: 30.725528271539737
  lag_nl_ms_tuned: 60.52725504935097
  lag_nh_ms_untuned: -47.263288535978496
  lag_nh_ms_tuned: -22.668083944130444
  nr_rmse_pct_untuned: 0.3332219628311843
  nr_rmse_pct_tuned: 0.4839304376401822
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
- step_s: 0.025
  volumes_m3:
    II: 0.34665390905207183
    III: 0.018
    V: 0.25063975868425975
  J_untuned: 3.9920274478268416
  J_tuned: 4.306360694970422
  run_wall_s: 0.005433770999843546
  tuning_wall_s: 4.813008613999955
  lag_nl_ms_untuned: 38.841801345487866
  lag_nl_ms_tuned: 76.23443102702554
  lag_nh_ms_untuned: -58.13963451777471
  lag_nh_ms_tuned: -26.430195828496927
  nr_rmse_pct_untuned: 0.4149120372658982
  nr_rmse_pct_tuned: 0.6041425098593025
  pso:
    particles: 24
    iterations: 40
    seed: 1
    evaluations: 984
