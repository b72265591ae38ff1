# Config for the 9-task model that passes the field sweep (issue 7): the defaults with
# eps = 0.5 and ReHU width rehu_d = 1.0 instead of 1e-3 and 0.1 in
# V = ReHU(C(F(x)) - C(F(x_e)); d) + eps d(x, x_e)^2.
#
#   python experiments/manytasks.py multi --ks 9 --config training/configs/manytasks-stable.yaml
#   python experiments/manytasks.py stability \
#       --model results/models/manytasks-multi-9-s0-manytasks-stable.npz
#
# Why: with the defaults the sweep's starts slide along the edge of the ReHU zone
# (C(F(x)) ~ C(F(x_e))), where V ~ eps d^2 falls at exactly alpha and grad V turns over a
# distance ~ eps * rehu_d: an explicit step must resolve that layer, and the 9-task model's
# starts spent 50,000 step attempts for less than the ~200 s of model time the guarantee needs.
# Measured 2026-12-16 on multi:9 models (2-core machine), each trained with
# `python experiments/manytasks.py multi --ks 9 --config FILE --out OUT.csv --models DIR` and
# swept with `snmode sweep DIR/MODEL --starts N --max-steps 3000` (the model time reached in
# 3,000 step attempts): eps 0.05 / rehu_d 0.1 (FILE = training/configs/manytasks-eps0.05.yaml):
# 17-26 s (N = 4, none converged); eps 0.05 / rehu_d 1.0 (FILE: one line,
# `model: {eps: 0.05, rehu_d: 1.0}`): 18-176 s (N = 8, 1 converged); eps 0.5 / rehu_d 1.0
# (this file): 148-188 s (N = 8, 6 converged). That last model
# (RMSE 0.256 against 0.242 with the defaults) converged from 1000 of 1000 starts with
# `--starts 1000 --max-steps 10000` (139 s). The rows in results/ are from the commands above:
# `stability --starts 10000`: verify passed, 10,000 of 10,000 starts converged (at most 5,159
# steps, 1,325 s); the default config's model: verify passed, 0 of 100 converged in 10,000 step
# attempts each (`stability --model results/models/manytasks-multi-9-s0.npz --starts 100`).
# Per k (`multi --ks 2,3,4,5,6,7,8 --config ... --out results/manytasks-stable.csv`) the RMSE is
# within 0.02 of the defaults' (results/README.md).
model: {eps: 0.5, rehu_d: 1.0}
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
