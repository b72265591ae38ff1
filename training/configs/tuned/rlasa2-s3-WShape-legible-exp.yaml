# Best of 50 trials of
#   snmode tune --dataset rlasa2-s3:WShape:legible --solver exp --trials 12 --timeout 900 --out FILE
#   (then the same with --trials 20 --timeout 840 and --trials 30 --timeout 540, resuming the
#   study), 2026-12-16; record in results/tune/rlasa2-s3-WShape-legible-exp.tune.json.
#   RMSE 0.0564 (the default config: 0.0795).
# Row:
#   python experiments/lasa.py comparison --families rlasa2-s3:legible --only WShape --solvers exp \
#       --config training/configs/tuned/rlasa2-s3-WShape-legible-exp.yaml --force --out results/tuned.csv
# Fine-tuned for 600 steps on the reproduction loss after training (RMSE 0.05733 -> 0.04055), its row:
#   python experiments/lasa.py comparison --families rlasa2-s3:legible --only WShape --solvers exp \
#       --config training/configs/tuned/rlasa2-s3-WShape-legible-exp.yaml \
#       --fine-tune 600 --out results/finetune-tuned-s3.csv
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
  steps: 601
  lr: 0.061690065916539395
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 285
  lr: 0.00451105148176139
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 11
  shot_max: 53
  lambda_ms: 0.184994980751611
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 341
  lr: 0.006253884756150433
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 587
  lr: 0.0011842701902524174
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 7
  shot_max: 57
  lambda_ms: 0.2245970813408307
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
