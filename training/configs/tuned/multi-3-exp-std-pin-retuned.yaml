# Best of 15 trials of
#   snmode tune --dataset multi:3 --root ../shared/data/robottasks9 --solver exp \
#       --config training/configs/tuned/multi-4-exp-std-pin.yaml --trials 16 --timeout 2900 \
#       --max-time-per-trial 600 --out FILE
#   2026-12-17, beside a CShape study on the 2-core machine; record in
#   results/tune/multi-3-exp-std-pin.tune.json. RMSE 0.1327 on multi:3 (trial 0, the base
#   config: 0.1362; the paper: 0.12). The study ran at d230dd7; the row below, retrained from
#   this file at 4bfcd5e, has 0.1319:
#   python experiments/manytasks.py multi --ks 3 --config training/configs/tuned/multi-3-exp-std-pin-retuned.yaml \
#       --out results/manytasks-retuned.csv
model:
  hidden: 64
  depth: 2
  features: 16
  feature_hidden: 64
  icnn_hidden: 64
  icnn_depth: 2
  alpha: 0.1
  eps: 0.5
  rehu_d: 1.0
  manek_kolter: false
solver: exp
method: euler
stride: 10
direct: false
direct_steps: 1200
lyapunov_rollouts: 1
lyapunov_projection: 1.0
lyapunov_alive: 1.0
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 550
  lr: 0.010871887461454705
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 404
  lr: 0.012564537250224732
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 23
  lambda_ms: 0.08414067065531124
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 537
  lr: 0.009174642777755891
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 925
  lr: 0.0008325915697442643
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 37
  lambda_ms: 2.2613972704857237
  time_share: 0.45
  eval_every: 50
