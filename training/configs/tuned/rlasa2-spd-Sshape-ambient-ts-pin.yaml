# training/configs/tuned/rlasa2-spd-Sshape-ambient-ts.yaml (its header: how snmode tune found it)
# with pin_start: true added, not retuned (2026-12-17). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-pin.yaml --out results/tuned-spd-pin.csv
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
shooting_method: euler
stride: 10
direct: false
direct_steps: 1200
lyapunov_rollouts: 1
lyapunov_projection: 1.0
lyapunov_alive: 1.0
lyapunov_keep_best: false
dtype: float64
standardize: none
pin_start: true
tangent:
  steps: 294
  lr: 0.016148055919154133
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 483
  lr: 0.0026733968918693663
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 25
  lambda_ms: 0.3588197006536688
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 205
  lr: 0.000578652057126712
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 706
  lr: 0.00033302779148699086
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 10
  shot_max: 51
  lambda_ms: 0.2361460571389542
  time_share: 0.45
  eval_every: 50
reproduce:
  steps: 0
  lr: 0.001
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 2.0
  eval_every: 50
