# Training config of the embedded shelving model (snmode_drake/models/shelving.npz):
#
#   snmode train --dataset shelving --seed 0 --config training/configs/shelving.yaml --out FILE
#
# The defaults of training/config.py for R3xS3, with stage 2 on the paper's Lyapunov loss alone.
# The two extra stage-2 terms (default 1.0; added for rlasa2-spd, where the paper's loss left
# V = eps d^2) fit the demos as well here (RMSE 0.1726 against 0.1712) but give a field that the
# Panda follows worse away from the demos: in the robot sweep
#   snmode sweep MODEL --level robot --joint-starts 50 --pose-starts 50 --ik-centering 0.5
# 86/100 starts converge with them against 99/100 without (training seed 0, sweep seed 0; the
# centering gain of 0.5 was the default then; at 0, the default now, this file's model gives
# 100/100). At commit 6967131, before stage 2 used the solutions of g: 85/100 against 99/100.
lyapunov_projection: 0.0
lyapunov_alive: 0.0
lyapunov_keep_best: false
# The defaults before stage 4 (reproduce), pinned so that this file trains as it did
# when its model and rows were made: Euler throughout, raw inputs, learned first fragments.
method: euler
shooting_method: euler
standardize: none
pin_start: false
reproduce: {steps: 0}
# the stride before it came from the demos (stride 0, training/config.py), pinned
stride: 10
