# training/configs/tuned/multi-4-exp.yaml (its header: how snmode tune found it on multi:4)
# with standardize: scalar and pin_start: true added, not retuned (2026-12-17). Used for
#   python experiments/manytasks.py multi --ks 9,7,4,3 --config training/configs/tuned/multi-4-exp-std-pin.yaml --out results/manytasks-std-a.csv
#   python experiments/manytasks.py multi --ks 8,6,5,2 --config training/configs/tuned/multi-4-exp-std-pin.yaml --out results/manytasks-std-b.csv
# (two processes side by side on the 2-core machine).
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
  steps: 539
  lr: 0.012520653814999465
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 425
  lr: 0.004815573400076287
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 5
  shot_max: 36
  lambda_ms: 0.7501954443620124
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 571
  lr: 0.018224988220277075
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 599
  lr: 0.0005846326121643416
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 12
  shot_max: 72
  lambda_ms: 7.098936257405906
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
