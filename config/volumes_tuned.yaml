# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, the project
# setting (volumes by linearly implicit Euler), written by
# scripts/e4_adaptive.py / vce_ros.engine.tuning.adaptive.write_table. Volumes in m^3
# (order II, III, V), J of Eq. 20 against the 1 ms benchmark, run_wall_s:
# wall time of the 10 s run, lags in ms at 50 % of the speed change against
# the benchmark (+ = later), nr_rmse_pct: nL + nH RMSE % against CLM_NR at
# 1 ms. adaptive_volumes() interpolates linearly in log(step) on log(volume).
# tuned_with: fingerprints of the engine and the model code it was tuned with
# (engine.tuning.fingerprint); regenerate with scripts/e4_adaptive.py OUTDIR.
benchmark:
  solver: improved
  step_s: 0.001
  scenario: config/scenarios/e4_deceleration.yaml
  setting: project
  volume_update: linearly implicit Euler
tuned_with:
  engine_sha256: 2e7338ecbbd57f3d1da9cba281c4556dd061de20dc7b9b654bfe5b205797ac2e
  model_code_sha256: 8186058992fa0bef1af6046f4b8aa1762c6ad90016931baf1444ed8b75f34c44
objective:
  maximised: J (Eq. 20) - lag_weight_per_ms (|nL lag| + |nH lag|) ms - nr_weight_per_pct
    (nL + nH RMSE against CLM_NR at 1 ms) %
  lag_weight_per_ms: 0.005
  nr_weight_per_pct: 0.5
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
  run_wall_s: 0.06722362099935708
  note: benchmark (the geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.3554952970389128
  J_untuned: 4.999836938585314
  J_tuned: 4.99926425291549
  run_wall_s: 0.03505399599998782
  tuning_wall_s: 12.985640534000595
  objective_untuned: 4.977446110553417
  objective_tuned: 4.983914518729673
  lag_nl_ms_untuned: 1.1969315702637928
  lag_nl_ms_tuned: 0.6421745708364845
  lag_nh_ms_untuned: 0.6202262826369154
  lag_nh_ms_tuned: -0.0008568620053495124
  nr_rmse_pct_untuned: 0.026610077534787634
  nr_rmse_pct_tuned: 0.024269154043213337
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 532
    polish_evaluations: 36
    polish_moves: 0
- step_s: 0.005
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.67284603098455
  J_untuned: 4.997282410789232
  J_tuned: 4.9881196185327585
  run_wall_s: 0.01754743800029246
  tuning_wall_s: 7.681683181999688
  objective_untuned: 4.9346273738209225
  objective_tuned: 4.953746127199299
  lag_nl_ms_untuned: 4.813380123171118
  lag_nl_ms_tuned: 2.5974608078143113
  lag_nh_ms_untuned: 2.482014323882842
  lag_nh_ms_tuned: 0.00026180706469425274
  nr_rmse_pct_untuned: 0.052356129466080016
  nr_rmse_pct_tuned: 0.04276975651812964
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 532
    polish_evaluations: 36
    polish_moves: 0
- step_s: 0.01
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 1.2038975624164927
  J_untuned: 4.986353905599154
  J_tuned: 4.946773596735014
  run_wall_s: 0.013494335999894247
  tuning_wall_s: 5.358478639000168
  objective_untuned: 4.855915645366783
  objective_tuned: 4.87969782546081
  lag_nl_ms_untuned: 10.83861001211961
  lag_nl_ms_tuned: 5.869350869474044
  lag_nh_ms_untuned: 5.583985503250899
  lag_nh_ms_tuned: 0.01704185505091438
  nr_rmse_pct_untuned: 0.09665056531103797
  nr_rmse_pct_tuned: 0.07528761530315778
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 532
    polish_evaluations: 36
    polish_moves: 0
- step_s: 0.02
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.8638685452467018
  J_untuned: 4.948388711906084
  J_tuned: 4.911489667524236
  run_wall_s: 0.00679875500009075
  tuning_wall_s: 4.522508054000355
  objective_untuned: 4.681336220993836
  objective_tuned: 4.687111169163785
  lag_nl_ms_untuned: 22.91064917711516
  lag_nl_ms_tuned: 19.72544804320364
  lag_nh_ms_untuned: 11.839454660003135
  lag_nh_ms_tuned: 8.245285140161762
  nr_rmse_pct_untuned: 0.1866039434533127
  nr_rmse_pct_tuned: 0.1690496648872494
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 532
    polish_evaluations: 36
    polish_moves: 0
- step_s: 0.025
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.5833698413298752
  J_untuned: 4.919268383374807
  J_tuned: 4.897463296135624
  run_wall_s: 0.005987857000036456
  tuning_wall_s: 4.081235753000328
  objective_untuned: 4.583473105940644
  objective_tuned: 4.585088373424171
  lag_nl_ms_untuned: 28.982558654982338
  lag_nl_ms_tuned: 27.243747692068165
  lag_nh_ms_untuned: 14.965673438017246
  lag_nh_ms_tuned: 13.006054577076709
  nr_rmse_pct_untuned: 0.2321082339383304
  nr_rmse_pct_tuned: 0.22225182273145663
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 532
    polish_evaluations: 36
    polish_moves: 0
