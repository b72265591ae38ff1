# Exploratory config for the multi-manipulator models (issue 7): 3-4x the default steps.
#
#   python experiments/manytasks.py multi --ks 2 --seeds 0 \
#       --config training/configs/manytasks-long.yaml --out OUT.csv --models DIR
#
# Measured 2026-12-16 (2-core machine, load ~2): multi:2 RMSE 0.1114 (m, rad) in 242 s, against
# 0.1150 in 92 s with the defaults (paper: 0.05): the training budget is not what limits the fit.
tangent: {steps: 900}
shoot_g: {steps: 1200}
lyapunov: {steps: 600}
shoot_f: {steps: 1200}
# The defaults before stage 4 (reproduce), pinned so that this file trains as it did
# when its model and rows were made: Euler throughout, raw inputs, learned first fragments.
method: euler
shooting_method: euler
standardize: none
pin_start: false
reproduce: {steps: 0}
lyapunov_projection: 1.0
lyapunov_keep_best: false
# the stride before it came from the demos (stride 0, training/config.py), pinned
stride: 10
