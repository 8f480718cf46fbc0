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
  run_wall_s: 0.19532592600012322
  note: benchmark (geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.025242895384479977
    III: 0.018
    V: 0.5854353109854008
  J_untuned: 4.963526550981891
  J_tuned: 4.963794107417003
  run_wall_s: 0.08925071999988177
  tuning_wall_s: 184.15560288200004
  lag_nl_ms_untuned: 1.2420391030580902
  lag_nl_ms_tuned: 0.17466899397433622
  lag_nh_ms_untuned: 1.5619100625101634
  lag_nh_ms_tuned: -0.0013700627741197735
  nr_rmse_pct_untuned: 0.027540836553640608
  nr_rmse_pct_tuned: 0.02330154228038192
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.005
  volumes_m3:
    II: 0.026282682591000642
    III: 0.018
    V: 1.3751506274862202
  J_untuned: 4.836370576038069
  J_tuned: 4.805519424807169
  run_wall_s: 0.042444199000101435
  tuning_wall_s: 115.95424545899982
  lag_nl_ms_untuned: 4.962545460641898
  lag_nl_ms_tuned: 0.0009603786463863173
  lag_nh_ms_untuned: 6.256947218943987
  lag_nh_ms_tuned: 0.021757284395018672
  nr_rmse_pct_untuned: 0.058065049763614596
  nr_rmse_pct_tuned: 0.038878193177464354
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.01
  volumes_m3:
    II: 0.019600000000000003
    III: 0.02122559531139127
    V: 2.241553830373553
  J_untuned: 4.754424526284038
  J_tuned: 4.661483956116845
  run_wall_s: 0.03734833299995444
  tuning_wall_s: 57.301174212000205
  lag_nl_ms_untuned: 11.151129428458972
  lag_nl_ms_tuned: 1.1614028952018352
  lag_nh_ms_untuned: 14.13876539984571
  lag_nh_ms_tuned: 1.9324196073513544
  nr_rmse_pct_untuned: 0.11013823270265069
  nr_rmse_pct_tuned: 0.06758814010061674
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.02
  volumes_m3:
    II: 0.019600000000000003
    III: 0.27164730270337734
    V: 0.5650124815768925
  J_untuned: 4.614266598538875
  J_tuned: 4.568907014594018
  run_wall_s: 0.027053845000182264
  tuning_wall_s: 47.70793410500005
  lag_nl_ms_untuned: 23.631137730629526
  lag_nl_ms_tuned: 25.46337353549255
  lag_nh_ms_untuned: 30.07511159048626
  lag_nh_ms_tuned: 4.096180314376863
  nr_rmse_pct_untuned: 0.21469152453068546
  nr_rmse_pct_tuned: 0.21530981696335444
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.025
  volumes_m3:
    II: 0.019600000000000003
    III: 0.32310111342327963
    V: 0.724176620029141
  J_untuned: 4.5426642028577735
  J_tuned: 4.4823574827162656
  run_wall_s: 0.016684950999888315
  tuning_wall_s: 73.09371575199998
  lag_nl_ms_untuned: 29.873550210819833
  lag_nl_ms_tuned: 31.670591486038013
  lag_nh_ms_untuned: 38.14890623113687
  lag_nh_ms_tuned: 6.6782033772192495
  nr_rmse_pct_untuned: 0.266943772308448
  nr_rmse_pct_tuned: 0.26329489889460717
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
