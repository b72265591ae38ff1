# Best of 29 trials of
#   snmode tune --dataset rlasa2-spd:CShape:ambient --solver ts \
#       --config training/configs/tuned/rlasa2-spd-CShape-ambient-ts-std-pin.yaml \
#       --trials 40 --timeout 2900 --max-time-per-trial 300 --out FILE
#   2026-12-17, beside a multi:3 study on the 2-core machine; record in
#   results/tune/rlasa2-spd-CShape-ambient-ts-std-pin.tune.json. RMSE 0.0091 in the study
#   (trial 0, the base config: 0.0111). Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-CShape-ambient-ts-std-pin-retuned.yaml --out results/tuned-spd-retuned.csv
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
  steps: 320
  lr: 0.008607261138087872
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 147
  lr: 0.0012539576425162362
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 18
  lambda_ms: 0.06529511753188609
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 174
  lr: 0.0005305714018836135
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 657
  lr: 0.00020787312312133124
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 33
  shot_max: 89
  lambda_ms: 0.04669099507897425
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
