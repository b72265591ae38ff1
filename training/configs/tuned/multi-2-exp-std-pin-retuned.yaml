# Best of 14 trials (trial 8, RMSE 0.0780) of a multi:2 study centred on the k = 3 config
# multi-3-exp-std-pin-retuned2.yaml (trial 0, that config unchanged: 0.08142):
#   snmode tune --dataset multi:2 --root ../shared/data/robottasks9 --solver exp \
#       --config training/configs/tuned/multi-3-exp-std-pin-retuned2.yaml --trials 30 \
#       --timeout T --max-time-per-trial 600 --sampler-seed S --out FILE
#   2026-12-18 at 4a047da, two processes (S = 0 and 1000) on the 2-core machine, stopped by
#   SIGTERM after 20 minutes (the two running trials marked failed); record, rewritten with
#   --trials 0: results/tune/multi-2-exp-retuned2.tune.json. Row:
#   python experiments/manytasks.py multi --ks 2 --config training/configs/tuned/multi-2-exp-std-pin-retuned.yaml \
#       --out results/manytasks-retuned-4.csv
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
  steps: 418
  lr: 0.017375922662946377
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 988
  lr: 0.0030447045004177954
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 12
  lambda_ms: 0.43881716694309264
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 996
  lr: 0.006141758598342896
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 2224
  lr: 0.0001983273455077899
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 23
  lambda_ms: 0.4655789238436418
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
