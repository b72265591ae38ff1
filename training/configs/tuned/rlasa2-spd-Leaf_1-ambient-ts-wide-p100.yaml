# rlasa2-spd-Leaf_1-ambient-ts-wide.yaml (not tuned) with lyapunov_projection 10 -> 100: its row's
# f after stage 2 (0.0317) was 5 times its g after stage 1b (0.0062); nothing else changed. Stage
# figures: the "RMSE at the end of each stage" line of `snmode train --dataset
# rlasa2-spd:Leaf_1:ambient --config CONFIG --out M.npz` for the config named first, as in its
# row's model file.
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Leaf_1-ambient-ts-wide-p100.yaml --out results/tuned-spd-wide-3.csv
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
  steps: 680
  lr: 0.007351082685711258
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 3060
  lr: 0.00025091922117692085
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 19
  lambda_ms: 0.008880281398458336
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 1412
  lr: 0.023620112500066695
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 5992
  lr: 9.26755458547108e-05
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 28
  lambda_ms: 1.1363333559176538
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
