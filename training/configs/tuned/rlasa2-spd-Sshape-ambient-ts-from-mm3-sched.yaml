# rlasa2-spd-Sshape-ambient-ts-from-mm3.yaml (trial 19 of its study, RMSE 0.008016) with the
# learning rates of both shooting stages decayed to 1/100 of their start instead of 1/10
# (shoot_g.lr_final, shoot_f.lr_final 0.1 -> 0.01), and stage 3 evaluated every 5 steps instead
# of 50 (shoot_f.eval_every), so that the best of its evaluations is taken from 10 times as
# many. Not tuned: the base of a study. An exploratory run of it (2026-12-18, seed 0) gave
# 0.00728; eval_every 5 alone gave 0.00794, and lr_final 0.001 with it 0.00807.
model:
  hidden: 64
  depth: 2
  features: 16
  feature_hidden: 64
  icnn_hidden: 64
  icnn_depth: 2
  alpha: 0.1
  eps: 0.001
  rehu_d: 0.1
  manek_kolter: false
solver: ts
method: euler
stride: 10
direct: false
direct_steps: 1200
lyapunov_rollouts: 1
lyapunov_projection: 1.0
lyapunov_alive: 1.0
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 263
  lr: 0.06549760890646258
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 1197
  lr: 0.0021181931591737224
  weight_decay: 0.0001
  lr_final: 0.01
  batch: 0
  shot_min: 2
  shot_max: 18
  lambda_ms: 0.008900873172178704
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 550
  lr: 0.10173313300942077
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 700
  lr: 0.00010005992879620761
  weight_decay: 0.0001
  lr_final: 0.01
  batch: 0
  shot_min: 2
  shot_max: 35
  lambda_ms: 0.10372811102309874
  time_share: 0.45
  eval_every: 5
