# multi-2-exp-std-pin-retuned.yaml (a study's best for k = 2, 0.0780) with its networks widened
# from 64 to 128 units (model.hidden, feature_hidden, icnn_hidden), 3 times its shoot_g steps
# (988 -> 2964) and 2 times its shoot_f steps (2224 -> 4448); nothing else changed, not tuned.
# Why: with 64 units, g alone fitted the demos to 0.09005 after stage 1b (f 0.0908 after stage
# 2, final 0.07801), no better than the final f, so the stability projection was not what held
# k = 2 back; with this config g is at 0.05405 after stage 1b (f 0.05955 after stage 2, final
# 0.03036). Both from the "RMSE at the end of each stage" line of `snmode train --dataset
# multi:2 --root ../shared/data/robottasks9 --config CONFIG --out M.npz`, CONFIG the retuned
# config and this one (2026-12-18).
# Row:
#   python experiments/manytasks.py multi --ks 2 --config training/configs/tuned/multi-2-exp-wide.yaml \
#       --out results/manytasks-wide.csv
model:
  hidden: 128
  depth: 2
  features: 16
  feature_hidden: 128
  icnn_hidden: 128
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
  steps: 2964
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
  steps: 4448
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
