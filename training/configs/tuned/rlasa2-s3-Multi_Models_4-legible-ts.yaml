# Best of 37 trials of
#   snmode tune --dataset rlasa2-s3:Multi_Models_4:legible --solver ts --trials 12 --timeout 900 --out FILE
#   (then the same with --trials 25, resuming the study), 2026-12-16; record in
#   results/tune/rlasa2-s3-Multi_Models_4-legible-ts.tune.json. RMSE 0.1102 (the default config: 0.149).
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
tangent:
  steps: 227
  lr: 0.011823425062380754
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 259
  lr: 0.012443379335015619
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 66
  lambda_ms: 0.15995998489283383
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 312
  lr: 0.005738325829197753
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 235
  lr: 0.003241567450805055
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 12
  shot_max: 91
  lambda_ms: 8.321816020157126
  time_share: 0.45
  eval_every: 50
