# Best of 24 trials (trial 21, RMSE 0.1267) of
#   snmode tune --dataset multi:3 --root ../shared/data/robottasks9 --solver exp \
#       --config training/configs/tuned/multi-4-exp-std-pin.yaml --trials T --timeout S \
#       --max-time-per-trial 600 --out FILE
#   run twice on 2026-12-17 (15 trials at d230dd7 with --trials 16 --timeout 2900, then
#   resumed at 4bfcd5e with --trials 12 --timeout 1500), beside an SPD study on the 2-core
#   machine; record in results/tune/multi-3-exp-std-pin.tune.json (trial 0, the base
#   config: 0.1362; the paper: 0.12). Row:
#   python experiments/manytasks.py multi --ks 3 --config training/configs/tuned/multi-3-exp-std-pin-retuned.yaml \
#       --force --out results/manytasks-retuned.csv
# The study went on past trial 23: its record now names trial 55, kept in
# multi-3-exp-std-pin-retuned2.yaml.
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
  steps: 828
  lr: 0.012955907176551675
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 520
  lr: 0.007673654090712416
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 23
  lambda_ms: 0.22149084923083048
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 617
  lr: 0.012127947790724333
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 958
  lr: 0.00033625062223381776
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 9
  shot_max: 50
  lambda_ms: 4.071802695348416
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
