# Best of 12 trials of
#   snmode tune --dataset multi:4 --root ../shared/data/robottasks9 --solver exp \
#       --config training/configs/manytasks-stable.yaml --trials 12 --timeout 1800 --out FILE
#   2026-12-16 (the search centred on manytasks-stable.yaml: eps 0.5, rehu_d 1.0); record in
#   results/tune/multi-4-exp.tune.json. RMSE 0.1795 on multi:4 (manytasks-stable.yaml: 0.1971,
#   the default config: 0.2018; the paper: 0.19). The same search on multi:5 (10 trials, same
#   command with multi:5 and --trials 10 --timeout 1700; results/tune/multi-5-exp.tune.json)
#   found the same parameters best (its trial 0, same sampler seed): 0.1939 (paper 0.21).
#   Used for every k; its rows came from two runs, k = 4, 2, 3 and then k = 5 to 9:
#   python experiments/manytasks.py multi --ks 4,2,3 \
#       --config training/configs/tuned/multi-4-exp.yaml --out results/manytasks-tuned.csv
#   python experiments/manytasks.py multi --ks 5,6,7,8,9 \
#       --config training/configs/tuned/multi-4-exp.yaml --out results/manytasks-tuned.csv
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
standardize: none
pin_start: false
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
