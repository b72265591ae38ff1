# Best of 27 trials (trial 23, RMSE 0.0126) of
#   snmode tune --dataset rlasa2-spd:Leaf_1:ambient --solver ts \
#       --config training/configs/tuned/rlasa2-spd-Leaf_1-ambient-ts-pin.yaml \
#       --trials 40 --timeout 2600 --max-time-per-trial 300 --out FILE
#   2026-12-17 at 8e6b357, beside an Sshape study on the 2-core machine; record in
#   results/tune/rlasa2-spd-Leaf_1-ambient-ts-pin.tune.json (trial 0, the base config: 0.01528,
#   its committed row exactly). Around the pin config, not the std-pin one: Leaf_1 got worse
#   with standardisation (0.0328). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Leaf_1-ambient-ts-pin-retuned.yaml --out results/tuned-spd-retuned-2.csv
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
  steps: 256
  lr: 0.008914992934900974
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 139
  lr: 0.0021001895244769572
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 25
  lambda_ms: 1.27410451637298
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 88
  lr: 0.0002567525336502711
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1013
  lr: 0.0002152651749191081
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 24
  shot_max: 98
  lambda_ms: 0.050616448630652594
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
