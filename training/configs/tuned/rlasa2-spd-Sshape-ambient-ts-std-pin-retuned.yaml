# Best of 34 trials (trial 26, RMSE 0.0082) of
#   snmode tune --dataset rlasa2-spd:Sshape:ambient --solver ts \
#       --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-std-pin.yaml \
#       --trials 40 --timeout 2900 --max-time-per-trial 300 --out FILE
#   2026-12-17 at 9b65537, beside a multi:3 study and then a Leaf_1 study on the 2-core
#   machine; record in results/tune/rlasa2-spd-Sshape-ambient-ts-std-pin.tune.json (trial 0,
#   the base config: 0.01573 at this commit; its committed row, 0.01558, ran before 8d49c33).
#   Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-std-pin-retuned.yaml --out results/tuned-spd-retuned-1.csv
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
  steps: 151
  lr: 0.07235738940608898
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 471
  lr: 0.003212571879300439
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 13
  lambda_ms: 0.19384940480118054
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 226
  lr: 0.0005979353663255583
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1213
  lr: 0.00031019568034685197
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 40
  lambda_ms: 0.0492964660863933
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
