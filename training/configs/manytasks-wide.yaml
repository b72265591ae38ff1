# Exploratory config for the multi-manipulator models (issue 7): twice the default widths and
# one more hidden layer in h, on the default config otherwise.
#
#   python experiments/manytasks.py single --tasks openbox \
#       --config training/configs/manytasks-wide.yaml --out OUT.csv --models DIR
#   python experiments/manytasks.py multi --ks 2 --config training/configs/manytasks-wide.yaml \
#       --out OUT.csv --models DIR
#
# Measured 2026-12-17 (2-core machine, load ~2): openbox alone RMSE 0.0958 (m, rad) in 162 s
# against 0.1084 in 59 s with the defaults (results/manytasks-single.csv); multi:2 0.1188 in
# 263 s against 0.1150 in 92 s (paper: 0.05). Width is not what limits the fit of k = 2:
# `python experiments/manytasks.py floor` puts any field that does not separate its solutions
# at 0.073 or more there, and the paper's 0.05 needs a field that pulls some pair of the demos'
# starts more than 2.1 times further apart.
model: {hidden: 128, depth: 3, features: 32, feature_hidden: 128, icnn_hidden: 128}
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
