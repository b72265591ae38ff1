# rlasa2-spd-CShape-ambient-ts-std-pin-retuned.yaml with wider networks, longer stages and a
# heavier stage-2 projection term, nothing tuned: model.hidden, feature_hidden, icnn_hidden 64 ->
# 128; the learning rates of tangent, shoot_g and shoot_f divided by 3; 4 times the steps of
# shoot_g (147 -> 588), lyapunov (174 -> 696) and shoot_f (657 -> 2628); lyapunov_projection 1 ->
# 10. The same recipe on each SPD shape, found on Sshape (2026-12-18): there rlasa2-spd-Sshape-
# ambient-ts-from-mm3.yaml (64 units) ends stage 1b with g at 0.01104 and stage 2 with f at
# 0.01503 (final 0.008016), and rlasa2-spd-Sshape-ambient-ts-wide.yaml ends them at 0.00692 and
# 0.00685 (final 0.006542): the "RMSE at the end of each stage" line of `snmode train --dataset
# rlasa2-spd:Sshape:ambient --config CONFIG --out M.npz`.
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only CShape --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-CShape-ambient-ts-wide.yaml --out results/tuned-spd-wide-2.csv
model:
  hidden: 128
  depth: 2
  features: 16
  feature_hidden: 128
  icnn_hidden: 128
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
lyapunov_projection: 10.0
lyapunov_alive: 1.0
lyapunov_keep_best: false
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 320
  lr: 0.002869087046029291
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 588
  lr: 0.00041798588083874537
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 18
  lambda_ms: 0.06529511753188609
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 696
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
  steps: 2628
  lr: 6.929104104044375e-05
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
