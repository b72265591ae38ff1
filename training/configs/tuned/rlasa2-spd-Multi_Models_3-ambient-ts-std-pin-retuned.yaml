# Best of 146 trials (trial 108, RMSE 0.00298) of a study centred on the std-pin config:
#   snmode tune --dataset rlasa2-spd:Multi_Models_3:ambient --solver ts \
#       --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin.yaml \
#       --trials N --timeout T --max-time-per-trial 420 --sampler-seed S --out FILE
#   2026-12-17/18 on the 2-core machine: two processes (S = 0 and 1000, 60 trials each, at
#   425dd19), then two more (S = 2000 and 3000, 14 and 12 trials, at 0bd8e21); every command
#   is in the record, results/tune/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin.tune.json
#   (trial 0, the base config: 0.01407 at 425dd19; its committed row, 0.01105, ran before
#   8d49c33). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml --out results/tuned-spd-retuned-3.csv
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
  steps: 373
  lr: 0.03948731420220074
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 760
  lr: 0.0018249013636476006
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 16
  lambda_ms: 0.02961601105439934
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 337
  lr: 0.011131781201063954
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1310
  lr: 0.00021271858921787198
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 39
  lambda_ms: 0.3197755849393261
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
