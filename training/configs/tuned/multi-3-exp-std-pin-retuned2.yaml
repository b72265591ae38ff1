# Best trial (55, RMSE 0.1162) of the study that gave multi-3-exp-std-pin-retuned.yaml
# (trial 21, 0.1267), resumed a third time:
#   snmode tune --dataset multi:3 --root ../shared/data/robottasks9 --solver exp \
#       --config training/configs/tuned/multi-4-exp-std-pin.yaml --trials 40 --timeout 6000 \
#       --max-time-per-trial 600 --sampler-seed S --out FILE
#   2026-12-17 at 9b65537, two processes sharing the study (S = 0 and 1000) on the 2-core
#   machine, stopped by SIGTERM after 70 minutes once a trial was under the paper's 0.12.
#   Record: results/tune/multi-3-exp-std-pin.tune.json, rewritten from the study by the same
#   command with --trials 0 (2026-12-17, at 37bc48a): 63 trials, 61 complete, 2 failed (running
#   when SIGTERM killed the processes, before snmode tune handled it in e7248aa). Row:
#   python experiments/manytasks.py multi --ks 3 --config training/configs/tuned/multi-3-exp-std-pin-retuned2.yaml \
#       --out results/manytasks-retuned-2.csv
# Row on multi:2 (k = 2 with this k = 3 config):
#   python experiments/manytasks.py multi --ks 2 --config training/configs/tuned/multi-3-exp-std-pin-retuned2.yaml \
#       --out results/manytasks-retuned-3.csv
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
  steps: 769
  lr: 0.00699335352548574
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 780
  lr: 0.0014125756586774816
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 18
  lambda_ms: 1.026660628155854
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 904
  lr: 0.01150459144925129
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 1130
  lr: 0.000263135578083964
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 3
  shot_max: 40
  lambda_ms: 2.2150027837440414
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
