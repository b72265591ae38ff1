# training/configs/tuned/rlasa2-spd-CShape-ambient-ts.yaml (its header: how snmode tune found it)
# with standardize: scalar and pin_start: true added, not retuned (2026-12-17). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-CShape-ambient-ts-std-pin.yaml --out results/tuned-spd-std.csv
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
standardize: scalar
pin_start: true
tangent:
  steps: 383
  lr: 0.015376167821516105
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 265
  lr: 0.0009711418897235379
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 21
  lambda_ms: 0.47663152482004534
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 303
  lr: 0.0011699934498637236
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 541
  lr: 0.0001596341613086509
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 19
  shot_max: 65
  lambda_ms: 0.21775508091330406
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
