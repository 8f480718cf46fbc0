# Adaptive virtual volumes (paper Table 3 analog) for CLM_ImV on E4, the paper
# setting (volumes by explicit Euler), written by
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
  setting: paper
  volume_update: explicit Euler
tuned_with:
  engine_sha256: 2e7338ecbbd57f3d1da9cba281c4556dd061de20dc7b9b654bfe5b205797ac2e
  model_code_sha256: 8186058992fa0bef1af6046f4b8aa1762c6ad90016931baf1444ed8b75f34c44
objective:
  maximised: J (Eq. 20) - lag_weight_per_ms (|nL lag| + |nH lag|) ms - nr_weight_per_pct
    (nL + nH RMSE against CLM_NR at 1 ms) %
  lag_weight_per_ms: 0.0
  nr_weight_per_pct: 0.0
labels:
- II
- III
- V
rows:
- step_s: 0.001
  volumes_m3:
    II: 2.0
    III: 2.0
    V: 5.0
  J_untuned: 5.0
  J_tuned: 5.0
  run_wall_s: 0.06231662600021082
  note: benchmark (the paper's Table 3 volumes (its 1 ms row))
- step_s: 0.002
  volumes_m3:
    II: 2.0028803034140448
    III: 2.0
    V: 4.985629533852664
  J_untuned: 4.99998731023274
  J_tuned: 4.999997646850223
  run_wall_s: 0.033215165000001434
  tuning_wall_s: 13.108022316999268
  objective_untuned: 4.99998731023274
  objective_tuned: 4.999997646850223
  lag_nl_ms_untuned: 0.0567406782376878
  lag_nl_ms_tuned: 0.41036671516048173
  lag_nh_ms_untuned: -0.12710195845988537
  lag_nh_ms_tuned: 0.180314723590147
  nr_rmse_pct_untuned: 1.6611404219871169
  nr_rmse_pct_tuned: 1.6632892354739006
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 556
    polish_evaluations: 60
    polish_moves: 4
- step_s: 0.005
  volumes_m3:
    II: 2.014443057590595
    III: 2.0
    V: 4.9641512388841855
  J_untuned: 4.999760039138824
  J_tuned: 4.999962914789377
  run_wall_s: 0.01760029700017185
  tuning_wall_s: 7.114348741999493
  objective_untuned: 4.999760039138824
  objective_tuned: 4.999962914789377
  lag_nl_ms_untuned: 0.2258482740575829
  lag_nl_ms_tuned: 1.837155300933535
  lag_nh_ms_untuned: -0.511584673930976
  lag_nh_ms_tuned: 0.9301379946635713
  nr_rmse_pct_untuned: 1.6618233373125553
  nr_rmse_pct_tuned: 1.6717541411151708
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 586
    polish_evaluations: 90
    polish_moves: 9
- step_s: 0.01
  volumes_m3:
    II: 2.0340026002963305
    III: 2.001628648642373
    V: 4.908484097841802
  J_untuned: 4.99845746189261
  J_tuned: 4.9998032668537205
  run_wall_s: 0.010239334000289091
  tuning_wall_s: 4.75230204699983
  objective_untuned: 4.99845746189261
  objective_tuned: 4.9998032668537205
  lag_nl_ms_untuned: 0.5029761768593488
  lag_nl_ms_tuned: 4.358847114181774
  lag_nh_ms_untuned: -1.1628409947763707
  lag_nh_ms_tuned: 2.171865831097186
  nr_rmse_pct_untuned: 1.6630046674795984
  nr_rmse_pct_tuned: 1.6869159431050513
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 562
    polish_evaluations: 66
    polish_moves: 5
- step_s: 0.02
  volumes_m3:
    II: 2.0663335502617217
    III: 1.9988881528001596
    V: 4.81104720984821
  J_untuned: 4.993306967004504
  J_tuned: 4.9991285904878415
  run_wall_s: 0.0057103819999611005
  tuning_wall_s: 3.406318182999712
  objective_untuned: 4.993306967004504
  objective_tuned: 4.9991285904878415
  lag_nl_ms_untuned: 1.0432956819683703
  lag_nl_ms_tuned: 8.556709884143476
  lag_nh_ms_untuned: -2.511053370409577
  lag_nh_ms_tuned: 4.2746758647829175
  nr_rmse_pct_untuned: 1.665536242219086
  nr_rmse_pct_tuned: 1.711496196403151
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 556
    polish_evaluations: 60
    polish_moves: 4
- step_s: 0.025
  volumes_m3:
    II: 2.082860877551332
    III: 1.9981320330102423
    V: 4.757409461719696
  J_untuned: 4.990758309209787
  J_tuned: 4.998575347705728
  run_wall_s: 0.003873663999911514
  tuning_wall_s: 3.221087957000236
  objective_untuned: 4.990758309209787
  objective_tuned: 4.998575347705728
  lag_nl_ms_untuned: 1.3079720772553038
  lag_nl_ms_tuned: 10.719058864538056
  lag_nh_ms_untuned: -3.209144591671542
  lag_nh_ms_tuned: 5.328858074136633
  nr_rmse_pct_untuned: 1.6668906684951224
  nr_rmse_pct_tuned: 1.7243575876638557
  pso:
    particles: 16
    iterations: 30
    seed: 1
    evaluations: 592
    polish_evaluations: 96
    polish_moves: 10
