# Best of 59 trials of
#   snmode tune --dataset rlasa2-s3:Multi_Models_4:legible --solver ts --trials 12 --timeout 900 --out FILE
#   (then the same with --trials 25, and --trials 30 --timeout 540, resuming the study),
#   2026-12-16; record in results/tune/rlasa2-s3-Multi_Models_4-legible-ts.tune.json.
#   RMSE 0.0848 (the default config: 0.149).
# Row:
#   python experiments/lasa.py comparison --families rlasa2-s3:legible --only Multi_Models_4 --solvers ts \
#       --config training/configs/tuned/rlasa2-s3-Multi_Models_4-legible-ts.yaml --force --out results/tuned.csv
# Fine-tuned for 600 steps on the reproduction loss after training (RMSE 0.08479 -> 0.03159), its row:
#   python experiments/lasa.py comparison --families rlasa2-s3:legible --only Multi_Models_4 --solvers ts \
#       --config training/configs/tuned/rlasa2-s3-Multi_Models_4-legible-ts.yaml \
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
standardize: none
pin_start: false
tangent:
  steps: 251
  lr: 0.01636253628652311
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 1
  shot_max: 1
  lambda_ms: 1.0
  time_share: 0.1
  eval_every: 50
shoot_g:
  steps: 279
  lr: 0.0037010255764848817
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 6
  shot_max: 61
  lambda_ms: 0.1641390823577662
  time_share: 0.3
  eval_every: 50
lyapunov:
  steps: 298
  lr: 0.014324015491894857
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 4
  shot_max: 40
  lambda_ms: 1.0
  time_share: 0.15
  eval_every: 50
shoot_f:
  steps: 215
  lr: 0.001879106960464918
  weight_decay: 0.0001
  lr_final: 0.1
  batch: 0
  shot_min: 14
  shot_max: 96
  lambda_ms: 8.9198811562335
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
