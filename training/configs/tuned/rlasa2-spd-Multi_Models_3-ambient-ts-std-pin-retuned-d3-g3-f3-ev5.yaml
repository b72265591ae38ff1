# rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned.yaml (tuned; 0.002979) with one more hidden
# layer in the base network (model.depth 2 -> 3), 3 times the steps of stages 1b and 3
# (shoot_g.steps 760 -> 2280, shoot_f.steps 1310 -> 3930) and stage 3 evaluated every 5 steps
# instead of 50, nothing else; not tuned. Found one change at a time with exploratory configs
# that are not in the repo (their figures are in the stop-19 note on issue 5). Its row ends
# stage 1b with g at 0.004409 (the base config's `snmode train` prints 0.005847 there).
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Multi_Models_3 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Multi_Models_3-ambient-ts-std-pin-retuned-d3-g3-f3-ev5.yaml --out results/tuned-spd-wide-9.csv
model:
  hidden: 64
  depth: 3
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
  steps: 373
  lr: 0.03948731420220074
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 2280
  lr: 0.0018249013636476006
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 16
  lambda_ms: 0.02961601105439934
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 337
  lr: 0.011131781201063954
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 3930
  lr: 0.00021271858921787198
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 39
  lambda_ms: 0.3197755849393261
  time_share: 0.45
  eval_every: 5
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
