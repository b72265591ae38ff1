# Best of 17 trials (trial 4, RMSE 0.0099) of
#   snmode tune --dataset rlasa2-spd:Zshape:ambient --solver ts \
#       --config training/configs/tuned/rlasa2-spd-Zshape-ambient-ts-std-pin.yaml \
#       --trials 30 --timeout 1500 --max-time-per-trial 300 --out FILE
#   2026-12-17, beside a multi:3 study on the 2-core machine; record in
#   results/tune/rlasa2-spd-Zshape-ambient-ts-std-pin.tune.json (trial 0, the base config:
#   0.0161). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Zshape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Zshape-ambient-ts-std-pin-retuned.yaml --out results/tuned-spd-retuned.csv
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
  steps: 154
  lr: 0.025588822181653627
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 346
  lr: 0.002670585652341371
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 18
  lambda_ms: 0.34688821992898417
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 297
  lr: 0.000194494776008544
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1264
  lr: 0.00036557203595215357
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 5
  shot_max: 31
  lambda_ms: 0.18308964668967978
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
