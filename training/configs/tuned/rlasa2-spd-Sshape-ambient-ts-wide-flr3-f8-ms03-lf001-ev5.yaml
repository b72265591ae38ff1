# rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-ev5.yaml (not tuned; 0.005075) with stage 3's learning
# rate decayed by its cosine to 0.01 of itself instead of 0.1 (shoot_f.lr_final), nothing else: twice
# the learning rate had given 0.005091 (-flr6-f8-ms03), so this tries a smaller one at the end.
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-wide-flr3-f8-ms03-lf001-ev5.yaml --out results/tuned-spd-wide-26.csv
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
lyapunov_projection: 10.0
lyapunov_alive: 1.0
lyapunov_keep_best: false
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 263
  lr: 0.021832536302154194
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 4788
  lr: 0.0007060643863912408
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 18
  lambda_ms: 0.008900873172178704
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 2200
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
  steps: 22400
  lr: 0.00010005992879620761
  weight_decay: 0.0001
  lr_final: 0.01
  batch: 0
  shot_min: 2
  shot_max: 35
  lambda_ms: 0.03111843330692962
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
