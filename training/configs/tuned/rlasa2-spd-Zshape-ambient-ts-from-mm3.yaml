# snmode tune: trial 36, RMSE 0.00671457, the best of 52 complete trials (53 in all) of study rlasa2-spd-Zshape-ambient-ts in sqlite:////tmp/s17/tune/rlasa2-spd-Zshape-ambient-ts-mm3.db, trained in 60.9 s at ceb7e52df1c0 on vm (x86_64, 2 CPUs, Linux).
# Base config: training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml; its trial 0: RMSE 0.00758198.
# Record: results/tune/rlasa2-spd-Zshape-ambient-ts-from-mm3.tune.json. The commands that ran the study's trials:
#   snmode tune --dataset rlasa2-spd:Zshape:ambient --solver ts --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml --trials 60 --timeout 5800 --max-time-per-trial 420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Zshape-ambient-ts-mm3.yaml
# Train it: snmode train --dataset rlasa2-spd:Zshape:ambient --config training/configs/tuned/rlasa2-spd-Zshape-ambient-ts-from-mm3.yaml --seed 0 --out MODEL.npz
# Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Zshape --solvers ts \
#   --config training/configs/tuned/rlasa2-spd-Zshape-ambient-ts-from-mm3.yaml --out results/tuned-spd-from-mm3.csv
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
  steps: 246
  lr: 0.057578906525895084
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 394
  lr: 0.001221377202368214
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 15
  lambda_ms: 0.007273771132593574
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 247
  lr: 0.055049663132678915
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1157
  lr: 0.0004913529716354739
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 20
  lambda_ms: 0.047594918788025235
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
