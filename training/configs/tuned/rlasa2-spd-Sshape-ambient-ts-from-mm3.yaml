# snmode tune: trial 19, RMSE 0.00801629, the best of 24 complete trials (24 in all) of study rlasa2-spd-Sshape-ambient-ts in sqlite:////tmp/s17/tune/rlasa2-spd-Sshape-ambient-ts-mm3.db, trained in 77.3 s at e3b2ca985020 on vm (x86_64, 2 CPUs, Linux).
# Base config: training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml; its trial 0: RMSE 0.00879682.
# Record: results/tune/rlasa2-spd-Sshape-ambient-ts-from-mm3.tune.json. The commands that ran the study's trials:
#   snmode tune --dataset rlasa2-spd:Sshape:ambient --solver ts --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml --trials 40 --timeout 2700 --max-time-per-trial 420 --sampler-seed 0 --out /tmp/s17/tune/rlasa2-spd-Sshape-ambient-ts-mm3.yaml
# Train it: snmode train --dataset rlasa2-spd:Sshape:ambient --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-from-mm3.yaml --seed 0 --out MODEL.npz
# Row: python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Sshape --solvers ts \
#   --config training/configs/tuned/rlasa2-spd-Sshape-ambient-ts-from-mm3.yaml --out results/tuned-spd-from-mm3.csv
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
  steps: 263
  lr: 0.06549760890646258
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 1197
  lr: 0.0021181931591737224
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 18
  lambda_ms: 0.008900873172178704
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 550
  lr: 0.10173313300942077
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 700
  lr: 0.00010005992879620761
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 2
  shot_max: 35
  lambda_ms: 0.10372811102309874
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
