# Best of 24 trials of
#   snmode tune --dataset rlasa2-spd:Multi_Models_3:ambient --solver ts --trials 40 --timeout 2700 --max-time-per-trial 300 --out FILE
#   2026-12-17, two studies side by side on the 2-core machine; record in
#   results/tune/rlasa2-spd-Multi_Models_3-ambient-ts.tune.json. RMSE 0.0149 in the study (the default config: 0.0187).
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts.yaml --out results/tuned-spd.csv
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
pin_start: false
tangent:
  steps: 517
  lr: 0.014463925398694366
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 590
  lr: 0.000736834803275613
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 28
  lambda_ms: 0.15010551196836971
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 264
  lr: 0.00977910336035699
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 774
  lr: 0.0005733377963906675
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 73
  lambda_ms: 1.9161083797721905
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
