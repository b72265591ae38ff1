# rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f2-ms01-ev5.yaml (not tuned; 0.00726) with 2 times stage
# 3's steps (shoot_f.steps 5256 -> 10512, 4 times those of -wide-g4), nothing else: -wide-g4 has
# 0.008512, -wide-g4-p100-f2-ev5 (2 times them, with projection weight 100) 0.007608.
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-CShape-ambient-ts-wide-g4-p100-f4-ms01-ev5.yaml --out results/tuned-spd-wide-18.csv
model:
  hidden: 128
  depth: 2
  features: 16
  feature_hidden: 128
  icnn_hidden: 128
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
lyapunov_projection: 100.0
lyapunov_alive: 1.0
lyapunov_keep_best: false
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 320
  lr: 0.002869087046029291
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 2352
  lr: 0.00041798588083874537
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 18
  lambda_ms: 0.06529511753188609
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 696
  lr: 0.0005305714018836135
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 10512
  lr: 6.929104104044375e-05
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 33
  shot_max: 89
  lambda_ms: 0.004669099507897425
  time_share: 0.45
  eval_every: 5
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
