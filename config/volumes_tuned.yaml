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
  run_wall_s: 0.26971266900000046
  note: benchmark (geometric volumes of the engine file)
- step_s: 0.002
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.3611221075277073
  J_untuned: 4.999869004084003
  J_tuned: 4.999290039291707
  run_wall_s: 0.13234968899996602
  tuning_wall_s: 245.5325483029992
  lag_nl_ms_untuned: 1.2641209620283256
  lag_nl_ms_tuned: 0.6945695705939947
  lag_nh_ms_untuned: 0.6794432567758246
  lag_nh_ms_tuned: -6.511484684779134e-07
  nr_rmse_pct_untuned: 0.026946684927187964
  nr_rmse_pct_tuned: 0.02467585251498904
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.005
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.6969302426311741
  J_untuned: 4.99783531544814
  J_tuned: 4.988537233410191
  run_wall_s: 0.06955605199982529
  tuning_wall_s: 123.3751925710003
  lag_nl_ms_untuned: 5.0831761164333855
  lag_nl_ms_tuned: 2.799283818418985
  lag_nh_ms_untuned: 2.7282955333820524
  lag_nh_ms_tuned: 1.2961710371683921e-05
  nr_rmse_pct_untuned: 0.053501382170161906
  nr_rmse_pct_tuned: 0.04386142308489356
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.01
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 1.264990807448657
  J_untuned: 4.988691704760191
  J_tuned: 4.9462279523215535
  run_wall_s: 0.03380185700007132
  tuning_wall_s: 78.45577914899877
  lag_nl_ms_untuned: 11.447922130115806
  lag_nl_ms_tuned: 6.298250443327547
  lag_nh_ms_untuned: 6.146106069675028
  lag_nh_ms_tuned: 3.0598699130024443e-06
  nr_rmse_pct_untuned: 0.09946642082543064
  nr_rmse_pct_tuned: 0.07741025509619637
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.02
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.9174317402298153
  J_untuned: 4.953352887621033
  J_tuned: 4.916987273222678
  run_wall_s: 0.02455763800026034
  tuning_wall_s: 55.996453835001375
  lag_nl_ms_untuned: 24.220419248905056
  lag_nl_ms_tuned: 20.843867286649775
  lag_nh_ms_untuned: 13.06404140174755
  lag_nh_ms_tuned: 9.010225669632943
  nr_rmse_pct_untuned: 0.19258369175994738
  nr_rmse_pct_tuned: 0.17402242872145582
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
- step_s: 0.025
  volumes_m3:
    II: 0.019600000000000003
    III: 0.018
    V: 0.7359721592669596
  J_untuned: 4.929509916844821
  J_tuned: 4.897617535912456
  run_wall_s: 0.009901523999360506
  tuning_wall_s: 43.37622516400006
  lag_nl_ms_untuned: 30.634569431772896
  lag_nl_ms_tuned: 28.147294786351473
  lag_nh_ms_untuned: 16.468106861055265
  lag_nh_ms_tuned: 13.527690886054655
  nr_rmse_pct_untuned: 0.23996671217376586
  nr_rmse_pct_tuned: 0.22571808531367243
  pso:
    particles: 30
    iterations: 70
    seed: 1
    evaluations: 2130
