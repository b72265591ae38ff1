# Training config of the embedded shelving model (snmode_drake/models/shelving.npz):
#
#   snmode train --dataset shelving+trimmed --seed 0 --config training/configs/shelving.yaml --out FILE
#
# The defaults of training/config.py for R3xS3 (stage 4 on the reproduction loss, midpoint
# steps, the stride from the demos), on the demos with their leading rest trimmed, with stage 2
# on the paper's Lyapunov loss alone. The defaults' two extra stage-2 terms fit the demos about
# as well (continuous-flow RMSE 0.0365 against 0.0423 with this file) but give a field that
# the Panda cannot follow from perturbed starts: `snmode demo --model FILE` converged from 7 of
# 11 starts with them (four drove the hand into the table and ended ~1 m away), 11 of 11 with
# this file (issue 25's note of stop 28).
lyapunov_projection: 0.0
lyapunov_alive: 0.0
lyapunov_keep_best: false
