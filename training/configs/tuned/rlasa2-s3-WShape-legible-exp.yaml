# Best of 32 trials of
#   snmode tune --dataset rlasa2-s3:WShape:legible --solver exp --trials 12 --timeout 900 --out FILE
#   (then the same with --trials 20 --timeout 840, resuming the study), 2026-12-16; record in
#   results/tune/rlasa2-s3-WShape-legible-exp.tune.json. RMSE 0.0670 (the default config: 0.0795).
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
solver: exp
method: euler
stride: 10
direct: false
direct_steps: 1200
lyapunov_rollouts: 1
lyapunov_projection: 1.0
lyapunov_alive: 1.0
dtype: float64
tangent:
  steps: 598
  lr: 0.020545067149110446
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 229
  lr: 0.004180630337121718
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 8
  shot_max: 60
  lambda_ms: 0.21392790809717432
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 198
  lr: 0.011042916810428675
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 443
  lr: 0.0015419963469471651
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 11
  shot_max: 62
  lambda_ms: 0.3235518059926474
  time_share: 0.45
  eval_every: 50
