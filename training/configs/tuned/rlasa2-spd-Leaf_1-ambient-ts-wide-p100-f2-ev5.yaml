# rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2.yaml (not tuned; 0.003703) with stage 3 evaluated
# every 5 steps instead of 50 (shoot_f.eval_every), nothing else: training runs the same steps,
# and the best of ten times as many evaluations is kept (every 50th step is among them, so it can
# only be as good or better).
# Row:
#   python experiments/lasa.py comparison --families rlasa2-spd:ambient --only Leaf_1 --solvers ts \
#       --config training/configs/tuned/rlasa2-spd-Leaf_1-ambient-ts-wide-p100-f2-ev5.yaml --out results/tuned-spd-wide-6.csv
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
lyapunov_projection: 100.0
lyapunov_alive: 1.0
lyapunov_keep_best: false
dtype: float64
standardize: scalar
pin_start: true
tangent:
  steps: 680
  lr: 0.007351082685711258
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 3060
  lr: 0.00025091922117692085
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 19
  lambda_ms: 0.008880281398458336
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 1412
  lr: 0.023620112500066695
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 11984
  lr: 9.26755458547108e-05
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 28
  lambda_ms: 1.1363333559176538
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
